"""The solid pass's twin: the solid cells as frozen liquid with a pressure energy of
their own (wall_force = "solid", glsph/model/walls.py).

A solid cell c (the wall field's channel 5) of mass M = rho_0 dx^3 (liquid at rest) holds
the energy M u(D[c]), D the density field there (the walls' D_w and the liquid's
splat). Its exact gradient pushes particle i with a_i = -sum_c w_c grad W(x_i - x_c), W the
density kernel,
w_c = M p(D[c]) / D[c]^2. Only cells the liquid reaches (D[c] > D_w[c]) with a
pressure carry a weight: the GPU draws no other.

`solid` is the grid twin (the field the pass splats, sampled at the particles like
every field); `solid_force` is the direct sum over the cells at the particles.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from ..model.reach import in_plane_axes, particle_cells, tile_span
from ..model.walls import cell_centres
from .pairs import accumulate, grid_pairs
from .sampling import sample
from .sph import density_kernel, internal_energy, pressure


def weights(D, walls, params) -> np.ndarray:
    """w_c over the field grid, flat in [k, j, i] order: M p(D)/D^2 at the solid cells the
    liquid reaches, 0 elsewhere."""
    D, Dw = np.asarray(D, np.float64).reshape(-1), walls[..., 3].reshape(-1)
    on = (walls[..., 5].reshape(-1) > 0) & (D > Dw)
    w = np.zeros_like(D)
    w[on] = params.solid_cell_mass * pressure(D[on], params) / D[on] ** 2
    return w


def solid(D, walls, params):
    """The solid pass's field, (nz, ny, nx, 4): xyz = sum_c w_c grad W(x - x_c) at the
    cell centres x (W the density kernel), w = 0; a particle feels -S(P_i) per unit mass."""
    w = weights(D, walls, params)
    on = np.nonzero(w)[0]
    kc, grad_w = kernel_constants(params.h), density_kernel(params)[1]
    out = np.zeros((len(w), 4))
    for s, flat, rvec, r2 in grid_pairs(cell_centres(params)[on], params):   # rvec = x - x_c
        accumulate(flat, (w[on][s] * grad_w(kc, r2))[:, None] * rvec, len(w), out[:, :3])
    return out.reshape(walls.shape[:3] + (4,))


def reached(positions, alive, blocks, reach_map, params) -> np.ndarray:
    """The wall reach pass's twin: for each block (face, tile u, tile v) of
    glsph.model.reach.reach_blocks, whether an alive particle within h of its face, in a cell
    its face's reach map marks, has the block in its span along the face (tile_span)."""
    x = np.asarray(positions, np.float64)[np.asarray(alive, bool), :3]
    cell = particle_cells(params, x)
    domain, h = np.asarray(params.domain), params.h
    out = np.zeros(len(blocks), bool)
    for b, (face, tu, tv) in enumerate(blocks):
        axis, along = face // 2, list(in_plane_axes(face))
        depth = x[:, axis] if face % 2 == 0 else domain[axis] - x[:, axis]
        on = (reach_map[face, cell[:, along[0]], cell[:, along[1]]] > 0.5) & (depth < h)
        lo, hi = tile_span(params, x[on][:, along])
        tile = np.array([tu, tv])
        out[b] = np.any(np.all((lo <= tile) & (tile <= hi), axis=1))
    return out


def solid_pairs(x, walls, params) -> list:
    """(i, flat, r_vec = x_c - x_i, r2) of every particle and solid cell closer than h."""
    solid_cell = walls[..., 5].reshape(-1) > 0
    return [(i[k], f[k], rv[k], r2[k]) for i, f, rv, r2 in grid_pairs(np.asarray(x, np.float64), params)
            for k in [solid_cell[f]]]


def cell_density(walls, params, pairs) -> np.ndarray:
    """D over the field grid, flat: D_w plus the liquid's splat at the solid cells (the exact
    sums at their centres; elsewhere D_w alone)."""
    kc, w_rho = kernel_constants(params.h), density_kernel(params)[0]
    D = walls[..., 3].reshape(-1).copy()
    for _, f, _, r2 in pairs:
        D += np.bincount(f, params.mass * w_rho(kc, r2), len(D))
    return D


def energy(D, walls, params) -> float:
    """The solid's pressure energy M sum_c u(D[c]) over the solid cells."""
    on = walls[..., 5].reshape(-1) > 0
    return float(params.solid_cell_mass * internal_energy(np.asarray(D).reshape(-1)[on], params).sum())


def solid_force(D, walls, x, rho, params, exact=True, pairs=None):
    """The solid's pressure force per unit volume at particles x (N, 3) of density rho:
    rho_i a_i, by the direct sum over the cells (exact) or sampled from `solid`. D=None
    (exact only): the cells' density from x itself (cell_density), on the same
    particle-cell pairs as the force."""
    if not exact:
        return -np.asarray(rho)[:, None] * sample(solid(D, walls, params), x, params)[:, :3]
    pairs = solid_pairs(x, walls, params) if pairs is None else pairs
    w = weights(cell_density(walls, params, pairs) if D is None else D, walls, params)
    kc, grad_w = kernel_constants(params.h), density_kernel(params)[1]
    acc = np.zeros((len(x), 3))
    for i, f, rv, r2 in pairs:
        accumulate(i, (w[f] * grad_w(kc, r2))[:, None] * rv, len(x), acc)
    return np.asarray(rho)[:, None] * acc
