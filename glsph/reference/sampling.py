"""S(P): a field read at points by the stencil of CONVENTIONS.md 'Sampling'.

Trilinear (S = 2 cells per axis) for sampling "exact" and "hardware" (the
hardware filter only changes the GPU's rounding), Catmull-Rom (S = 4) for
"cubic"; also the stencil itself, which the self correction needs.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from ..model.params import FIELD_MARGIN


def axis_weights(f, params):
    """Per-axis weights (N, 3, S) of the sampling stencil at fractions f (N, 3)."""
    if params.sampling != "cubic":
        return np.stack([1.0 - f, f], axis=-1)
    f2, f3 = f * f, f * f * f
    return 0.5 * np.stack([2 * f2 - f - f3, 2 - 5 * f2 + 3 * f3, f + 4 * f2 - 3 * f3, f3 - f2], axis=-1)


def corners(points, params):
    """The sampling stencil of each point: field cell indices (N, S^3, 3) as (i, j, k),
    kept on the field grid, and weights (N, S^3), exactly as CONVENTIONS.md
    'Sampling' (S = 2 trilinear, 4 Catmull-Rom); corner c has offsets
    (c % S, (c // S) % S, c // S^2) from the stencil's lowest cell."""
    n = np.array(params.field_grid)
    u = points / params.dx - 0.5 + FIELD_MARGIN
    i0 = np.floor(u)
    f = u - i0
    wa = axis_weights(f, params)                  # (N, 3, S)
    S = wa.shape[-1]
    base = i0.astype(np.int64) - (S // 2 - 1)
    if S == 4:                                    # the cubic stencil moves as a whole
        base = np.clip(base, 0, n - 4)
    c = np.arange(S ** 3)
    offs = np.stack([c % S, (c // S) % S, c // (S * S)], axis=1)          # (S^3, 3)
    idx = np.clip(base[:, None, :] + offs[None], 0, n - 1)
    w = wa[:, 0, offs[:, 0]] * wa[:, 1, offs[:, 1]] * wa[:, 2, offs[:, 2]]
    return idx, w


def gather(field, idx):
    """field[k, j, i] at the stencil cells idx (..., 3) given as (i, j, k)."""
    return field[idx[..., 2], idx[..., 1], idx[..., 0]]


def sample(field, points, params):
    """S(P) with clamped indices; field (nz, ny, nx) -> (N,), (nz, ny, nx, C) -> (N, C)."""
    field = np.asarray(field, dtype=np.float64)
    idx, w = corners(np.asarray(points, dtype=np.float64)[:, :3], params)
    vals = gather(field, idx)                     # (N, S^3) or (N, S^3, C)
    return np.einsum("nc,nc...->n...", w, vals)


def own_splat(points, params):
    """What the self correction needs of each particle's own splat: the kernel
    constants, its stencil's cells and weights, and r_vec = x_c - P (flattened to
    (N*S^3, 3)) and r2 to those cells."""
    idx, w = corners(points, params)
    rvec = ((idx - FIELD_MARGIN + 0.5) * params.dx - points[:, None, :]).reshape(-1, 3)
    return kernel_constants(params.h), idx, w, rvec, np.einsum("ij,ij->i", rvec, rvec)
