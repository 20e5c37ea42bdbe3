"""The colour map of the particle style: one table for the shader and the colour bar.

The table (viridis at nine stops: perceptually uniform, readable in grey and
by most colour-blind viewers) feeds both the shader's lookup, as a uniform
array, and the bar drawn into the finished image (overlay.py), so the two can
never disagree.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.errors import ParameterError

VIRIDIS = np.array([
    (0.267004, 0.004874, 0.329415), (0.278826, 0.175490, 0.483397), (0.229739, 0.322361, 0.545706),
    (0.172719, 0.448791, 0.557885), (0.127568, 0.566949, 0.550556), (0.157851, 0.683765, 0.501686),
    (0.369214, 0.788888, 0.382914), (0.678489, 0.863742, 0.189503), (0.993248, 0.906157, 0.143936),
], dtype=np.float32)

QUANTITIES = {"speed": (0, "speed [m/s]"), "density": (1, "density [rho0]")}


def default_range(quantity: str, params) -> tuple[float, float]:
    """A fixed range for the whole run, so colours mean the same in every frame (and no
    per-frame min/max readback is needed): speed up to that of a free fall through the
    domain height, density within +-50 % of the rest density."""
    if quantity == "speed":
        g = math.sqrt(sum(c * c for c in params.gravity))
        top = math.sqrt(2.0 * g * params.domain[1]) if g > 0 else 1.0
        return 0.0, top
    if quantity == "density":
        return 0.5 * params.rest_density, 1.5 * params.rest_density
    raise ParameterError(f"colour quantity {quantity!r} must be one of {sorted(QUANTITIES)}")


def lookup(t) -> np.ndarray:
    """The shader's colormap_lookup on the CPU: t in [0, 1] -> RGB floats."""
    x = np.clip(np.asarray(t, np.float64), 0.0, 1.0) * (len(VIRIDIS) - 1)
    i = np.minimum(x.astype(int), len(VIRIDIS) - 2)
    f = (x - i)[..., None]
    return (1 - f) * VIRIDIS[i] + f * VIRIDIS[i + 1]
