"""Solid obstacles the particles collide with, besides the domain box.

One primitive covers the paper's cup: an annular cylinder around the y axis,
the solid {r_in <= rho <= r_out, y0 <= y <= y1} with rho the distance from the
axis through (cx, cz). A disc is an annulus with r_in = 0, a cup is a wall
annulus standing on a disc. The response is analytic (no signed-distance
gradients by finite differences) so the shader and the oracle agree exactly.

Collision of a particle strictly inside the solid: the four penetration depths
  top: y1 - y, bottom: y - y0, outer: r_out - rho, inner: rho - r_in (r_in > 0 only)
(a disc, r_in = 0, counts its axis as inside) are compared in that order and
the first smallest wins; the particle moves onto
that face, and if its velocity points into the solid (v.n < 0, n the outward
normal of the face) it becomes v - (1 + restitution)(v.n) n. At rho = 0 the
radial direction is +x.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ParameterError

MAX_OBSTACLES = 8  # uniform array size in integrate.frag


@dataclass(frozen=True)
class Annulus:
    center: tuple   # (cx, cz): the axis, parallel to y
    r_in: float
    r_out: float
    y0: float
    y1: float

    def __post_init__(self):
        try:
            center = tuple(float(c) for c in self.center)
        except TypeError:
            center = ()
        if len(center) != 2 or not all(math.isfinite(c) for c in center):
            raise ParameterError(f"obstacle center must be 2 finite numbers (cx, cz), got {self.center!r}")
        object.__setattr__(self, "center", center)
        for name in ("r_in", "r_out", "y0", "y1"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"obstacle {name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.0 <= self.r_in < self.r_out:
            raise ParameterError(f"obstacle radii must satisfy 0 <= r_in < r_out, got r_in={self.r_in}, r_out={self.r_out}")
        if not self.y0 < self.y1:
            raise ParameterError(f"obstacle heights must satisfy y0 < y1, got y0={self.y0}, y1={self.y1}")

    def as_vec4s(self):
        """Two vec4 uniforms per obstacle: (cx, cz, r_in, r_out), (y0, y1, 0, 0)."""
        return (self.center[0], self.center[1], self.r_in, self.r_out), (self.y0, self.y1, 0.0, 0.0)

    def contains(self, points, depth=0.0):
        """Boolean mask of points (numpy (N, 3)) inside the solid by more than depth."""
        import numpy as np
        p = np.asarray(points, dtype=np.float64)
        rho = np.hypot(p[:, 0] - self.center[0], p[:, 2] - self.center[1])
        radial = ((rho > self.r_in + depth) | (self.r_in == 0.0)) & (rho < self.r_out - depth)
        return radial & (p[:, 1] > self.y0 + depth) & (p[:, 1] < self.y1 - depth)


def cup(center=(0.5, 0.5), r_in=0.26, r_out=0.32, height=0.5, base=0.05, floor=0.0):
    """A cup standing on y = floor: a wall annulus and a base disc."""
    return (
        Annulus(center, r_in, r_out, floor, floor + height),
        Annulus(center, 0.0, r_out, floor, floor + base),
    )
