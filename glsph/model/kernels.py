"""Normalisation constants of the kernels, computed once on the CPU.

Müller, Charypar & Gross's three (poly6 for density and colour, spiky for
the pressure gradient, the viscosity kernel's Laplacian) and Wendland's C2,
whose gradient replaces spiky's with `pressure_kernel = "wendland"` and which
replaces poly6 as the density's with `density_kernel = "wendland"`. The
shaders receive them as uniforms and the oracle uses the same numbers, so
both sides evaluate the same formulas.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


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
