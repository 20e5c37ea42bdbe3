"""S(P): a field read at points by the stencil of CONVENTIONS.md 'Sampling'.

Trilinear (S = 2 cells per axis) for sampling "exact" and "hardware" (the
hardware filter only changes the GPU's rounding), Catmull-Rom (S = 4) for
"cubic", Keys' six-point cubic convolution (S = 6) for "cubic6"; also the
stencil itself, which the self correction needs.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from ..model.stencils import keys, keys_slope


def _keys(f, slope):
    """Keys' weights (or their d/df) at the six nodes k = -2 .. 3, at s = f - k from f."""
    s = f[..., None] - np.arange(-2, 4)
    return keys_slope(s) if slope else keys(s)


def axis_weights(f, params):
    """Per-axis weights (N, 3, S) of the sampling stencil at fractions f (N, 3)."""
    if params.sampling == "cubic6":
        return _keys(f, slope=False)
    if params.sampling != "cubic":
        return np.stack([1.0 - f, f], axis=-1)
    f2, f3 = f * f, f * f * f
    return 0.5 * np.stack([2 * f2 - f - f3, 2 - 5 * f2 + 3 * f3, f + 4 * f2 - 3 * f3, f3 - f2], axis=-1)


def axis_derivatives(f, params):
    """d/df of axis_weights (N, 3, S): what the gradient of a sampled field needs."""
    if params.sampling == "cubic6":
        return _keys(f, slope=True)
    if params.sampling != "cubic":
        return np.stack([-np.ones_like(f), np.ones_like(f)], axis=-1)
    f2 = f * f
    return 0.5 * np.stack([4 * f - 1 - 3 * f2, -10 * f + 9 * f2, 1 + 8 * f - 9 * f2, 3 * f2 - 2 * f], axis=-1)


def _offsets(S):
    """Corner c's offsets (c % S, (c // S) % S, c // S^2) from the stencil's lowest cell, (S^3, 3)."""
    c = np.arange(S ** 3)
    return np.stack([c % S, (c // S) % S, c // (S * S)], axis=1)


def corners(points, params):
    """The sampling stencil of each point: field cell indices (N, S^3, 3) as (i, j, k),
    kept on the field grid, and weights (N, S^3), exactly as CONVENTIONS.md
    'Sampling' (S = 2 trilinear, 4 Catmull-Rom, 6 Keys); corner c has offsets
    (c % S, (c // S) % S, c // S^2) from the stencil's lowest cell."""
    n = np.array(params.field_grid)
    u = points / params.dx - 0.5 + params.field_margin
    i0 = np.floor(u)
    f = u - i0
    wa = axis_weights(f, params)                  # (N, 3, S)
    S = wa.shape[-1]
    base = i0.astype(np.int64) - (S // 2 - 1)
    if S > 2:                                     # a cubic stencil moves as a whole
        base = np.clip(base, 0, n - S)
    offs = _offsets(S)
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


def sample_gradient(field, points, params):
    """grad S(P) of a scalar field (nz, ny, nx) at points (N, 3): the exact derivative of
    the sampling (so -grad S(D_w) is the force whose potential is S(D_w))."""
    idx, _ = corners(points, params)
    f = points / params.dx - 0.5 + params.field_margin
    f = f - np.floor(f)
    wa, da = axis_weights(f, params), axis_derivatives(f, params) / params.dx
    offs = _offsets(wa.shape[-1])
    vals = gather(np.asarray(field, np.float64), idx)
    out = np.zeros((len(points), 3))
    for ax in range(3):
        w = np.ones(vals.shape)
        for b in range(3):
            w = w * (da if b == ax else wa)[:, b, offs[:, b]]
        out[:, ax] = np.einsum("nc,nc->n", w, vals)
    return out


def own_splat(points, params):
    """What the self correction needs of each particle's own splat: the kernel
    constants, its stencil's cells and weights, and r_vec = x_c - P (flattened to
    (N*S^3, 3)) and r2 to those cells."""
    idx, w = corners(points, params)
    rvec = ((idx - params.field_margin + 0.5) * params.dx - points[:, None, :]).reshape(-1, 3)
    return kernel_constants(params.h), idx, w, rvec, np.einsum("ij,ij->i", rvec, rvec)
