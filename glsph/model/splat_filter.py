"""`splat_filter`: the density kernel as splatted, compensated for the sampling.

A particle's splat is the kernel at the cell centres, and a neighbour reads it
through the sampling stencil. Averaged over where a pair sits on the grid, what
it reads is the kernel convolved with the stencil's weight function (per axis
the hat for trilinear, Catmull-Rom's for cubic), not the kernel. The
convolution moves the kernel's peak outward, and a liquid, which has no
neighbour at the peak (a particle's own splat is made exact by the self
correction), reads denser than its direct sums: +1.9% on a lattice at h = 3.2
cells with Catmull-Rom (Wendland C2), 0.2% at 6.4 cells.

Splatting K = 2 W - c * W instead (the first step of Van Cittert's
deconvolution, averaged over directions, scaled to W's integral within h)
makes the pair's mean reading W up to the second order of the smoothing. The
table holds K at r = k h / SPLAT_TABLE_N; the shaders and the grid twin
interpolate it linearly in r. Computed once per (kernel, h, dx, sampling).
"""
from __future__ import annotations

import functools

import numpy as np

from .kernels import kernel_constants, w_of

SPLAT_TABLE_N = 64          # intervals of the table over [0, h]
_GAUSS = np.polynomial.legendre.leggauss(5)


def stencil_weight_function(sampling):
    """The 1-D weight of the sampling at offset t (cells) and its support (cells)."""
    if sampling == "cubic":
        def catmull_rom(t):
            t = np.abs(t)
            return np.where(t < 1, 1.5 * t ** 3 - 2.5 * t ** 2 + 1,
                            np.where(t < 2, -0.5 * t ** 3 + 2.5 * t ** 2 - 4 * t + 2, 0.0))
        return catmull_rom, 2
    return (lambda t: np.clip(1.0 - np.abs(t), 0.0, None)), 1


def _directions(n=48):
    """n near-uniform unit vectors (a Fibonacci sphere)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5 ** 0.5) * k
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def mean_reading(kernel, dx, sampling, radii):
    """(c * kernel)(r) averaged over directions at each radius: what a pair r apart reads,
    on average over its place on the grid, of a splat of `kernel` (a function of r), by
    Gauss quadrature over each cell of the stencil's support."""
    c, support = stencil_weight_function(sampling)
    nodes, weights = _GAUSS
    t = np.concatenate([a + 0.5 + 0.5 * nodes for a in range(-support, support)])
    wt = np.tile(0.5 * weights, 2 * support) * c(t)
    offs = np.stack(np.meshgrid(t, t, t, indexing="ij"), axis=-1).reshape(-1, 3) * dx
    w3 = (wt[:, None, None] * wt[None, :, None] * wt[None, None, :]).reshape(-1)
    dirs = _directions()
    out = np.empty(len(radii))
    for i, r in enumerate(radii):
        d = (r * dirs)[:, None, :] - offs[None]
        out[i] = np.mean(kernel(np.sqrt(np.einsum("dok,dok->do", d, d))) @ w3)
    return out


def _ball_integral(r, values):
    """int over r < h of a radial function given on the table's nodes (linear in r)."""
    fine = np.linspace(0.0, r[-1], 4001)
    return np.trapezoid(np.interp(fine, r, values) * 4 * np.pi * fine * fine, fine)


@functools.lru_cache(maxsize=32)
def _table(name, h, dx, sampling):
    r = np.linspace(0.0, h, SPLAT_TABLE_N + 1)
    kc = kernel_constants(h)
    w = w_of(name, kc, r)
    k = 2.0 * w - mean_reading(lambda d: w_of(name, kc, d), dx, sampling, r)
    return k * (_ball_integral(r, w) / _ball_integral(r, k))


def splat_table(params) -> np.ndarray:
    """K at r = k h / SPLAT_TABLE_N, k = 0 .. SPLAT_TABLE_N (float64, read-only)."""
    out = _table(params.density_kernel, float(params.h), float(params.dx), params.sampling)
    out.flags.writeable = False
    return out


def w_splat(params, r2):
    """The splatted density kernel at r^2: the table's K with splat_filter, else W."""
    r = np.sqrt(np.asarray(r2, dtype=np.float64))
    if not params.splat_filter:
        return w_of(params.density_kernel, kernel_constants(params.h), r)
    return np.interp(r, np.linspace(0.0, params.h, SPLAT_TABLE_N + 1), splat_table(params), right=0.0)
