"""The interacting pairs of the reference, in chunks of bounded memory: particle
with particle (the direct sums) and particle with field cell (the grid twin)."""
from __future__ import annotations

import numpy as np

# Elements per temporary array in the chunked loops: about 16-50 MB per float64
# array, so that 10 000 particles fit in well under 2 GB.
PAIR_BUDGET = 2_000_000


def direct_pairs(x, h):
    """Yield (i, j, r_vec = x_i - x_j, r2) for every pair with r < h, self included.
    Pairs at r = h are skipped: every kernel is zero there."""
    n = len(x)
    rows = max(1, PAIR_BUDGET // max(n, 1))
    for s in range(0, n, rows):
        d = x[s:s + rows, None, :] - x[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d)
        i, j = np.nonzero(r2 < h * h)
        yield s + i, j, d[i, j], r2[i, j]


def grid_pairs(x, params):
    """Yield (p, flat, r_vec = x_c - x_p, r2) for every particle p and grid cell c
    with |x_c - x_p| < h; flat is the cell's index into field.reshape(-1).

    Per particle only a cube of K^3 cells around it is examined: K = ceil(2h/dx)
    is the most cell centres strictly inside an interval of length 2h; one more,
    starting one lower, so that rounding in floor() can never drop a cell."""
    dx, h, m = params.dx, params.h, params.field_margin
    n = np.array(params.field_grid)               # (nx, ny, nz) of the field
    nx, ny = n[0], n[1]
    k = int(np.ceil(2 * h / dx)) + 1
    offs = np.arange(k)
    start = np.floor(x / dx - 0.5 - h / dx).astype(np.int64) + m  # last cell centre below x - h
    rows = max(1, PAIR_BUDGET // k ** 3)
    for s in range(0, len(x), rows):
        idx = start[s:s + rows, :, None] + offs                    # (b, 3, K)
        d = (idx - m + 0.5) * dx - x[s:s + rows, :, None]         # x_c - x_p per axis
        d2 = np.where((idx >= 0) & (idx < n[None, :, None]), d * d, np.inf)
        r2 = d2[:, 2, :, None, None] + d2[:, 1, None, :, None] + d2[:, 0, None, None, :]
        inside = r2 < h * h                                       # (b, K, K, K) as [k, j, i]
        b, kk, jj, ii = np.nonzero(inside)
        flat = (idx[b, 2, kk] * ny + idx[b, 1, jj]) * nx + idx[b, 0, ii]
        rvec = np.stack([d[b, 0, ii], d[b, 1, jj], d[b, 2, kk]], axis=1)
        yield s + b, flat, rvec, r2[inside]


def accumulate(index, values, size, out):
    """out[:, ch] += values[:, ch] summed per index (np.bincount: faster than add.at)."""
    for ch in range(values.shape[1]):
        out[:, ch] += np.bincount(index, weights=values[:, ch], minlength=size)
