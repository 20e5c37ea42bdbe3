"""Measures of a triangle mesh: closedness, enclosed volume, area, curvature radius.

The tests, the benchmark and the README numbers all use these, so each is
checked on meshes whose answers are known (tests/render/test_mesh.py).
"""
from __future__ import annotations

import numpy as np


def directed_edges(faces) -> np.ndarray:
    f = np.asarray(faces, np.int64)
    return np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])


def closed_and_oriented(faces) -> bool:
    """Every edge shared by exactly two faces that traverse it in opposite
    directions: a watertight, consistently oriented surface."""
    edges = directed_edges(faces)
    if not len(edges):
        return False
    n = int(edges.max()) + 1
    forward = edges[:, 0] * n + edges[:, 1]
    backward = edges[:, 1] * n + edges[:, 0]
    if len(np.unique(forward)) != len(forward):   # an edge used twice the same way
        return False
    return bool(np.array_equal(np.sort(forward), np.sort(backward)))


def _corners(vertices, faces):
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    return v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]


def enclosed_volume(vertices, faces) -> float:
    """By the divergence theorem: the sum of the signed tetrahedra (origin, triangle);
    positive when the faces are wound counter-clockwise seen from outside."""
    a, b, c = _corners(vertices, faces)
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def area(vertices, faces) -> float:
    a, b, c = _corners(vertices, faces)
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def _dihedral(vertices, faces):
    """Each undirected edge once: its (E, 2) ends, length and signed angle between the
    faces' normals (positive where convex); and every face's area."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    a, b, c = _corners(v, f)
    cross = np.cross(b - a, c - a)
    face_area = 0.5 * np.linalg.norm(cross, axis=1)
    normal = cross / np.maximum(2.0 * face_area[:, None], 1e-300)
    edges = directed_edges(f)
    face_of = np.tile(np.arange(len(f)), 3)
    n = len(v)
    key = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(key)
    twin = order[np.searchsorted(key[order], edges[:, 1] * n + edges[:, 0])]
    once = edges[:, 0] < edges[:, 1]                 # each undirected edge once
    n1, n2 = normal[face_of[once]], normal[face_of[twin[once]]]
    e = v[edges[once, 1]] - v[edges[once, 0]]
    length = np.linalg.norm(e, axis=1)
    angle = np.arctan2(np.einsum("ij,ij->i", np.cross(n1, n2), e / length[:, None]),
                       np.einsum("ij,ij->i", n1, n2))
    return edges[once], length, angle, face_area


def total_mean_curvature(vertices, faces) -> float:
    """Integral of the mean curvature, (1/2) sum over edges of |e| times the signed
    angle between the faces' normals (positive where convex); 4 pi R for a sphere."""
    _, length, angle, _ = _dihedral(vertices, faces)
    return float(0.5 * (length * angle).sum())


def vertex_mean_curvature(vertices, faces) -> np.ndarray:
    """(V,) the mean curvature at each vertex: a quarter of length x angle from each of
    its edges over a third of its faces' area, so that sum H_v A_v is the total above;
    1/R on a sphere, 0 on a plane (and 0 at a vertex of no face)."""
    n = len(vertices)
    ends, length, angle, face_area = _dihedral(vertices, faces)
    share = 0.25 * length * angle                   # half of the edge's (1/2) L angle to each end
    total = np.bincount(ends[:, 0], share, n) + np.bincount(ends[:, 1], share, n)
    vertex_area = np.bincount(np.asarray(faces, np.int64).ravel(), np.repeat(face_area / 3.0, 3), n)
    return np.divide(total, vertex_area, out=np.zeros(n), where=vertex_area > 0)


def mean_curvature_radius(vertices, faces) -> float:
    """Area over total mean curvature: the radius of a sphere, for a sphere."""
    return area(vertices, faces) / total_mean_curvature(vertices, faces)
