"""`splat_filter`: the density kernel as splatted, compensated for the sampling.

A particle's splat is the kernel at the cell centres, and a neighbour reads it
through the sampling stencil. Averaged over where a pair sits on the grid, what
it reads is the kernel convolved with the stencil's weight function (per axis
the hat for trilinear, Catmull-Rom's for cubic), not the kernel. The
convolution moves the kernel's peak outward, and a liquid, which has no
neighbour at the peak (a particle's own splat is made exact by the self
correction), reads denser than its direct sums: +1.9% on a lattice at h = 3.2
cells with Catmull-Rom (Wendland C2), 0.2% at 6.4 cells.

Splatting K = K_2 instead, two steps of Van Cittert's deconvolution
(K_0 = W, K_(n+1) = K_n + W - c * K_n, averaged over directions, scaled to W's
integral within h), leaves (1 - c)^3 * W of the pair's mean reading wrong, where
the plain splat leaves (1 - c) * W. On the dam break's flowing state (the direct
sums' at T = 1, from the shipped column) the grid twin reads the liquid +0.44%
denser on average than the sums after one step, +0.23% after two and +0.19%
after three (VAN_CITTERT_STEPS), its force per mass 10.0, 9.1 and 9.0 g rms from
theirs (plain: 16.6 g). A least-squares K (its mean reading fitted to W within
2e-3 W(0)) read -0.24% on average but 2.4% rms (1.2% with the steps), at 11.2 g: a
sharper K aliases more. K is
held as a Chebyshev series of degree SPLAT_DEGREE in q = r / h, fitted to the
quadrature at 65 radii, which the shaders sum by Clenshaw's recurrence (in
float32 to 1e-7 of W(0); monomials lost 1e-5 to cancellation). On llvmpipe the
dam break steps 1.14-1.30x slower with the filter (scripts/grid_bias.py says
what it buys); a table read in the shader cost more (1.45x in one run).
Computed once per (kernel, h, dx, sampling).
"""
from __future__ import annotations

import functools

import numpy as np

from .kernels import kernel_constants, w_of
from .stencils import keys

SPLAT_DEGREE = 8            # K in q = r / h: within 5e-4 W(0) of the quadrature's K, at r = 0 (10: 7e-5, and slower)
VAN_CITTERT_STEPS = 2       # the module's docstring gives 1, 2 and 3 steps' errors
_NODES = 65                 # radii of the quadrature the polynomial is fitted to
_GAUSS = np.polynomial.legendre.leggauss(5)


def stencil_weight_function(sampling):
    """The 1-D weight of the sampling at offset t (cells) and its support (cells)."""
    if sampling == "cubic":
        def catmull_rom(t):
            t = np.abs(t)
            return np.where(t < 1, 1.5 * t ** 3 - 2.5 * t ** 2 + 1,
                            np.where(t < 2, -0.5 * t ** 3 + 2.5 * t ** 2 - 4 * t + 2, 0.0))
        return catmull_rom, 2
    if sampling == "cubic6":
        return keys, 3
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


def _of_radius(k, h):
    """K at the nodes q = 0..1 as a function of r (0 beyond h), for the next step's
    quadrature: a Chebyshev fit of twice the shader's degree, far below the steps' effect."""
    c = np.polynomial.chebyshev.chebfit(np.linspace(-1.0, 1.0, len(k)), k, 2 * SPLAT_DEGREE)
    return lambda r: np.where(r < h, np.polynomial.chebyshev.chebval(2.0 * np.minimum(r / h, 1.0) - 1.0, c), 0.0)


@functools.lru_cache(maxsize=32)
def _coefficients(name, h, dx, sampling):
    q = np.linspace(0.0, 1.0, _NODES)
    kc = kernel_constants(h)
    w = w_of(name, kc, q * h)
    k = w
    for _ in range(VAN_CITTERT_STEPS):
        k = k + w - mean_reading(_of_radius(k, h), dx, sampling, q * h)
    # weighted by the shell's volume, as the neighbours that read it are (plus a floor at the centre)
    c = np.polynomial.chebyshev.chebfit(2.0 * q - 1.0, k, SPLAT_DEGREE, w=np.sqrt(q * q + 0.01))
    # W's integral over the ball is 1: 4 pi h^3 int_0^1 K(q) q^2 dq (Gauss-Legendre, exact here)
    x, w = np.polynomial.legendre.leggauss(SPLAT_DEGREE + 2)
    qg = 0.5 * (x + 1.0)
    ball = 4.0 * np.pi * h ** 3 * np.sum(0.5 * w * np.polynomial.chebyshev.chebval(2.0 * qg - 1.0, c) * qg * qg)
    return c / ball


def splat_polynomial(params) -> np.ndarray:
    """Chebyshev coefficients c_0 .. c_SPLAT_DEGREE of K(r) = sum_k c_k T_k(2 r / h - 1) for
    r < h (float64, read-only): the Chebyshev form keeps float32's Clenshaw sum to 1e-7 of
    W(0), where the monomials' cancellation cost 1e-5."""
    out = _coefficients(params.density_kernel, float(params.h), float(params.dx), params.sampling)
    out.flags.writeable = False
    return out


def w_splat(params, r2):
    """The splatted density kernel at r^2: the polynomial K with splat_filter, else W."""
    r = np.sqrt(np.asarray(r2, dtype=np.float64))
    if not params.splat_filter:
        return w_of(params.density_kernel, kernel_constants(params.h), r)
    q = r / params.h
    return np.where(q < 1.0, np.polynomial.chebyshev.chebval(2.0 * q - 1.0, splat_polynomial(params)), 0.0)
