"""Normalisation constants of the kernels, computed once on the CPU.

Müller, Charypar & Gross's three (poly6 for density and colour, spiky for
the pressure gradient, the viscosity kernel's Laplacian) and Wendland's C2,
whose gradient replaces spiky's with `pressure_kernel = "wendland"` and which
replaces poly6 as the density's with `density_kernel = "wendland"`. The
shaders receive them as uniforms and the oracle uses the same numbers, so
both sides evaluate the same formulas. The formulas themselves, in float64 as
functions of the distance (r2 = |r_vec|^2 for the polynomials in r^2, r for the
others; a gradient is its radial factor times r_vec), are here once for the
reference (glsph.reference.sph) and the wall field (glsph.model.walls); each is
zero for r >= h.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError


@dataclass(frozen=True)
class KernelConstants:
    h: float
    poly6: float        # W_poly6       = poly6 (h^2 - r^2)^3
    poly6_grad: float   # grad W_poly6  = poly6_grad (h^2 - r^2)^2 r_vec
    poly6_lapl: float   # lapl W_poly6  = poly6_lapl (h^2 - r^2) (3 h^2 - 7 r^2)
    spiky_grad: float   # grad W_spiky  = spiky_grad (h - r)^2 r_vec / r
    visc_lapl: float    # lapl W_visc   = visc_lapl (h - r)
    wendland: float     # W_wendland    = wendland (1 - r/h)^4 (1 + 4 r/h)   (Wendland C2, 3-D)
    wendland_grad: float  # grad W_wendland = wendland_grad (1 - r/h)^3 r_vec


def kernel_constants(h: float) -> KernelConstants:
    return KernelConstants(
        h=h,
        poly6=315.0 / (64.0 * math.pi * h ** 9),
        poly6_grad=-945.0 / (32.0 * math.pi * h ** 9),
        poly6_lapl=-945.0 / (32.0 * math.pi * h ** 9),
        spiky_grad=-45.0 / (math.pi * h ** 6),
        visc_lapl=45.0 / (math.pi * h ** 6),
        wendland=21.0 / (2.0 * math.pi * h ** 3),
        wendland_grad=-210.0 / (math.pi * h ** 5),
    )


def w_poly6(kc, r2):
    """W_poly6(r) = 315/(64 pi h^9) (h^2 - r^2)^3."""
    return kc.poly6 * np.clip(kc.h ** 2 - r2, 0.0, None) ** 3


def grad_poly6(kc, r2):
    """grad W_poly6 = grad_poly6(r2) r_vec."""
    return kc.poly6_grad * np.clip(kc.h ** 2 - r2, 0.0, None) ** 2


def lapl_poly6(kc, r2):
    h2 = kc.h ** 2
    return np.where(r2 < h2, kc.poly6_lapl * (h2 - r2) * (3 * h2 - 7 * r2), 0.0)


def grad_spiky(kc, r):
    """grad W_spiky = grad_spiky(r) r_vec, with grad W_spiky(0) = 0: the direction
    is undefined there (CONVENTIONS.md)."""
    return np.divide(kc.spiky_grad * np.clip(kc.h - r, 0.0, None) ** 2, r,
                     out=np.zeros_like(r), where=r > 0)


def grad_wendland(kc, r):
    """grad W_wendland = grad_wendland(r) r_vec."""
    return kc.wendland_grad * np.clip(1.0 - r / kc.h, 0.0, None) ** 3


def w_wendland(kc, r2):
    """W_wendland(r) = 21/(2 pi h^3) (1 - r/h)^4 (1 + 4 r/h), as a function of r^2 like W_poly6."""
    q = np.clip(np.sqrt(r2) / kc.h, 0.0, 1.0)
    return kc.wendland * (1.0 - q) ** 4 * (1.0 + 4.0 * q)


def grad_wendland_r2(kc, r2):
    """grad_wendland as a function of r^2, as the density kernel's gradient is called."""
    return grad_wendland(kc, np.sqrt(r2))


def lapl_visc(kc, r):
    return kc.visc_lapl * np.clip(kc.h - r, 0.0, None)


def w_spiky(kc, r):
    """W_spiky(r) = 15/(pi h^6) (h - r)^3 (its gradient is spiky_grad's)."""
    return 15.0 / (math.pi * kc.h ** 6) * np.clip(kc.h - r, 0.0, None) ** 3


def w_of(name, kc, r):
    """W(r) of the kernel `name` ("poly6", "wendland" or "spiky"), 0 for r >= h."""
    if name == "wendland":
        return w_wendland(kc, r * r)
    if name == "poly6":
        return w_poly6(kc, r * r)
    return w_spiky(kc, r)


def plane_integral(name, kc, h, d):
    """The kernel `name`'s integral over a plane at distance d, on samples 0 = d[0] < ... <= h
    (the wall field's 1-D profiles)."""
    if name == "poly6":
        # poly6 over the plane at distance z: (pi/4) poly6 (h^2 - z^2)^4
        return np.pi / 4 * kc.poly6 * (h * h - d * d) ** 4
    # a radial kernel over the plane at distance z: 2 pi int_z^h W(r) r dr
    inner = cumulative_trapezoid(2 * np.pi * w_of(name, kc, d) * d, d)
    return inner[-1] - inner


def cumulative_trapezoid(y, x):
    """int_x[0]^x[i] y dx by the trapezoid rule, for every i (0 at i = 0)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])


def repulsion_constants(params):
    """(p_r, 1 / W_rho(s)) of Params.repulsion: its pressure p_r = repulsion k rho_0 and the
    density kernel's inverse at the spacing s = (m / rho_0)^(1/3), so that the pair pressure's
    short-range part p_r (W_rho(r) / W_rho(s))^4 is p_r at one spacing (CONVENTIONS.md)."""
    s = (params.mass / params.rest_density) ** (1.0 / 3.0)
    w_s = float(w_of(params.density_kernel, kernel_constants(params.h), s))
    if params.repulsion > 0 and not w_s > 0:
        raise ParameterError(f"repulsion = {params.repulsion:g} needs h = {params.h:g} wider than the particles' "
                             f"spacing {s:.4g} (set repulsion = 0 or a larger h)", key="repulsion")
    return params.repulsion * params.gas_constant * params.rest_density, (1.0 / w_s if w_s > 0 else 0.0)
