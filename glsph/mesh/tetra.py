"""Marching tetrahedra on a grid field, vectorised in numpy.

Each cube of 2 x 2 x 2 grid points is cut into the six tetrahedra around its
main diagonal, one per order (a, b, c) of the axes: (0, e_a, e_a + e_b,
(1, 1, 1)). Two cubes then cut their shared face along the same diagonal, so
the pieces meet edge to edge; the field is linear in each tetrahedron and the
surface is a closed 2-manifold wherever the grid's outer layer lies below the
level (extract() makes sure it does). Every tetrahedron edge joins two grid
points whose offset is one of seven directions in {0, 1}^3, so an edge, and the
vertex on it, is named by (lower grid point, direction): vertices shared by
neighbouring tetrahedra are merged by np.unique, not by position.

The case table is generated here from the geometry, not typed in: for each of
the 16 inside/outside patterns of a positively oriented tetrahedron the
crossing edges' midpoints are ordered around the inside-to-outside direction,
so every triangle's winding puts its normal outwards (towards lower field).
"""
from __future__ import annotations

import itertools

import numpy as np

from ..model.errors import ParameterError

EDGES = tuple(itertools.combinations(range(4), 2))           # six edges of a tetrahedron
DIRECTIONS = np.array([d for d in itertools.product((0, 1), repeat=3) if any(d)])   # (7, 3) x, y, z
EPS = 1e-3      # vertices are kept this fraction of an edge off the grid points: no two coincide


def _det(v) -> float:
    v = np.asarray(v, float)
    return float(np.linalg.det(np.array([v[1] - v[0], v[2] - v[0], v[3] - v[0]])))


def kuhn_tetrahedra() -> list[np.ndarray]:
    """The six tetrahedra of the unit cube as (4, 3) corner offsets, each positively oriented."""
    axes = np.eye(3, dtype=int)
    tets = []
    for a, b, _ in itertools.permutations(range(3)):
        v = [np.zeros(3, int), axes[a], axes[a] + axes[b], np.ones(3, int)]
        if _det(v) < 0:
            v[1], v[2] = v[2], v[1]
        tets.append(np.array(v))
    return tets


def case_table():
    """(counts (16,), triangles (16, 2, 3)): triangles per pattern as edge ids into EDGES.

    Pattern bit v is set when vertex v is inside (field above the level)."""
    reference = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], float)
    if _det(reference) < 0:
        reference = reference[[1, 0, 2, 3]]
    counts = np.zeros(16, np.int64)
    triangles = np.zeros((16, 2, 3), np.int64)
    for case in range(16):
        inside = [(case >> v) & 1 for v in range(4)]
        if sum(inside) in (0, 4):
            continue
        crossing = [e for e, (u, v) in enumerate(EDGES) if inside[u] != inside[v]]
        points = np.array([reference[list(EDGES[e])].mean(axis=0) for e in crossing])
        outward = reference[[v for v in range(4) if not inside[v]]].mean(axis=0) - \
            reference[[v for v in range(4) if inside[v]]].mean(axis=0)
        e1 = points[0] - points.mean(axis=0)
        e1 -= outward * (e1 @ outward) / (outward @ outward)
        e2 = np.cross(outward, e1)
        rel = points - points.mean(axis=0)
        order = [crossing[i] for i in np.argsort(np.arctan2(rel @ e2, rel @ e1))]   # counter-clockwise
        fan = [order[:3]] if len(order) == 3 else [order[:3], [order[0], order[2], order[3]]]
        for t, tri in enumerate(fan):
            p = [reference[list(EDGES[e])].mean(axis=0) for e in tri]
            assert np.cross(p[1] - p[0], p[2] - p[0]) @ outward > 0, "case table winding"
            triangles[case, t] = tri
        counts[case] = len(fan)
    return counts, triangles


COUNTS, TRIANGLES = case_table()
TETRAHEDRA = kuhn_tetrahedra()


def _edge_tables(strides):
    """Per tetrahedron and edge: flat offset of its lower grid point, and its direction id."""
    low = np.zeros((len(TETRAHEDRA), 6), np.int64)
    direction = np.zeros((len(TETRAHEDRA), 6), np.int64)
    for t, tet in enumerate(TETRAHEDRA):
        for e, (u, v) in enumerate(EDGES):
            a, b = tet[u], tet[v]
            if (b < a).any():          # the corners of a Kuhn tetrahedron form a chain
                a, b = b, a
            low[t, e] = a @ strides
            direction[t, e] = int(np.flatnonzero((DIRECTIONS == b - a).all(axis=1))[0])
    return low, direction


def _active_cubes(inside):
    """Flat index of the lowest point of every cube whose corners are not all on one side."""
    nz, ny, nx = inside.shape
    count = np.zeros((nz - 1, ny - 1, nx - 1), np.uint8)
    for dz, dy, dx in itertools.product((0, 1), repeat=3):
        count += inside[dz:nz - 1 + dz, dy:ny - 1 + dy, dx:nx - 1 + dx]
    k, j, i = np.nonzero((count > 0) & (count < 8))
    return (k.astype(np.int64) * ny + j) * nx + i


def _edge_keys(inside, strides):
    """(F, 3) int64 names of the edges each triangle's vertices lie on: 7 * lower point + direction."""
    flat = inside.ravel()
    base = _active_cubes(inside)
    low, direction = _edge_tables(strides)
    keys = []
    for t, tet in enumerate(TETRAHEDRA):
        case = np.zeros(base.shape, np.int64)
        for v in range(4):
            case |= flat[base + tet[v] @ strides].astype(np.int64) << v
        for slot in (0, 1):
            sel = np.flatnonzero(COUNTS[case] > slot)
            edges = TRIANGLES[case[sel], slot]                       # (m, 3)
            keys.append((base[sel, None] + low[t][edges]) * 7 + direction[t][edges])
    return np.concatenate(keys) if keys else np.zeros((0, 3), np.int64)


def _gradient(f, index):
    """Central-difference gradient (per cell) of f [k, j, i] at (m, 3) integer (i, j, k) points."""
    shape = np.array(f.shape[::-1])
    g = np.empty(index.shape, np.float64)
    for axis in range(3):
        hi, lo = index.copy(), index.copy()
        hi[:, axis] = np.minimum(index[:, axis] + 1, shape[axis] - 1)
        lo[:, axis] = np.maximum(index[:, axis] - 1, 0)
        g[:, axis] = (f[hi[:, 2], hi[:, 1], hi[:, 0]] - f[lo[:, 2], lo[:, 1], lo[:, 0]]) / (hi[:, axis] - lo[:, axis])
    return g


def extract(field: np.ndarray, level: float, origin, cell: float):
    """The closed surface {field = level} of a (nz, ny, nx) field on cell centres
    origin + (i + 0.5) cell: float32 vertices (V, 3), int32 faces (F, 3) wound
    counter-clockwise seen from outside (where the field is lower), float32 unit
    normals (V, 3) from the field's gradient."""
    if not level > 0.0:
        raise ParameterError(f"mesh level = {level!r} must be > 0: the field is 0 outside the liquid")
    f = np.array(field, np.float64)
    # the outer layer below the level: the surface can never leave the grid open
    f[[0, -1]] = f[:, [0, -1]] = f[:, :, [0, -1]] = 0.0
    nz, ny, nx = f.shape
    strides = np.array([1, nx, nx * ny], np.int64)
    keys = _edge_keys(f > level, strides)
    names, inverse = np.unique(keys, return_inverse=True)
    faces = inverse.reshape(-1, 3).astype(np.int32)
    lower = names // 7
    step = DIRECTIONS[names % 7]
    a = np.column_stack([lower % nx, lower // nx % ny, lower // (nx * ny)])
    b = a + step
    fa, fb = f[a[:, 2], a[:, 1], a[:, 0]], f[b[:, 2], b[:, 1], b[:, 0]]
    t = np.clip((level - fa) / (fb - fa), EPS, 1.0 - EPS)[:, None]
    vertices = np.asarray(origin, np.float64) + (a + t * step + 0.5) * cell
    gradient = (1.0 - t) * _gradient(f, a) + t * _gradient(f, b)
    normals = -gradient
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    # a vanishing gradient (a saddle exactly at the level): the edge's inside-to-outside direction
    fallback = np.where((fa > level)[:, None], step, -step).astype(np.float64)
    normals = np.where(length > 1e-12, normals / np.maximum(length, 1e-300),
                       fallback / np.linalg.norm(fallback, axis=1, keepdims=True))
    return vertices.astype(np.float32), faces, normals.astype(np.float32)
