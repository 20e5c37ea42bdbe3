"""Normalisation constants of Müller's three kernels, computed once on the CPU.

The shaders receive them as uniforms and the oracle uses the same numbers, so
both sides evaluate the same formulas (DESIGN.md section 1).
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


def kernel_constants(h: float) -> KernelConstants:
    return KernelConstants(
        h=h,
        poly6=315.0 / (64.0 * math.pi * h ** 9),
        poly6_grad=-945.0 / (32.0 * math.pi * h ** 9),
        poly6_lapl=-945.0 / (32.0 * math.pi * h ** 9),
        spiky_grad=-45.0 / (math.pi * h ** 6),
        visc_lapl=45.0 / (math.pi * h ** 6),
    )
