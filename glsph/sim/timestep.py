"""Time step limits of weakly compressible SPH (a CFL-style bound).

With Müller's p = k (rho - rho_0) the speed of sound is c = sqrt(k). The
usual conditions (Monaghan 1992; Müller 2003 uses h as the support radius, so
the smoothing length here is h/2):

    acoustic     dt <= 0.4 (h/2) / (c + v_max)
    force        dt <= 0.25 sqrt((h/2) / a_max)
    viscous      dt <= 0.125 (h/2)^2 rho_0 / mu
    tension      dt <= sqrt(rho_0 (h/2)^3 / (2 pi sigma))      (Brackbill et al. 1992)

`bound` takes measured maxima (from the GPU health reduction); `scene_bound`
estimates v_max before any step from the initial speeds and a free fall over
the domain's height (by energy), and leaves out the force term it cannot know.
"""
from __future__ import annotations

import math

import numpy as np


def bound(params, max_speed: float, max_accel: float | None = None) -> tuple[float, dict]:
    """The largest stable dt for these maxima, and each condition's own limit."""
    s = 0.5 * params.h
    c = math.sqrt(params.gas_constant)
    limits = {"acoustic": 0.4 * s / max(c + max_speed, 1e-12)}
    if max_accel:
        limits["force"] = 0.25 * math.sqrt(s / max_accel)
    if params.viscosity > 0:
        limits["viscous"] = 0.125 * s * s * params.rest_density / params.viscosity
    if params.surface_tension > 0:
        limits["tension"] = math.sqrt(params.rest_density * s ** 3 / (2 * math.pi * params.surface_tension))
    return min(limits.values()), limits


def free_fall_speed(params, velocities) -> float:
    """The fastest a particle should get by energy: sqrt(v0^2 + 2 g H), its start
    speed and a fall through the domain's full height."""
    g = float(np.linalg.norm(params.gravity))
    v0 = float(np.linalg.norm(np.asarray(velocities, float), axis=1).max()) if len(velocities) else 0.0
    return math.sqrt(v0 * v0 + 2.0 * g * max(params.domain))


def scene_bound(params, velocities) -> tuple[float, dict]:
    return bound(params, free_fall_speed(params, velocities))
