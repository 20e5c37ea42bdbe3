"""MeshSettings: how the surface field is built and where its level set lies.

Lengths are in particle spacings s = (m / rho_0)^(1/3), so one setting suits
every scene. The defaults are the ones glsph/mesh/__init__.py argues for
(a smoothed indicator with support 3 s on a grid of s / 2, level 0.4;
scikit-image's marching cubes where it is installed, else marching tetrahedra).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..model.errors import ParameterError

WEIGHTS = ("rest", "density")
METHODS = ("auto", "tetra", "skimage")     # auto: scikit-image's marching cubes where installed
MAX_CELLS = 1 << 24          # 16M cells: a 64 MiB float32 readback, seconds of extraction
MAX_SPRITE = 64.0            # point-size bound every GL 4.3 driver we met exceeds


@dataclass(frozen=True)
class MeshSettings:
    cell: float = 0.5        # surface-grid cell edge / s
    radius: float = 3.0      # kernel support r_s / s
    level: float = 0.4       # the isovalue of the smoothed indicator (1 in the bulk, 0 outside)
    weights: str = "rest"    # particle volume m / rho_0 ("rest") or m / rho_j ("density")
    method: str = "auto"     # extraction: numpy marching tetrahedra, or scikit-image's marching cubes
    max_cells: int = MAX_CELLS

    def __post_init__(self):
        def check(name, value, lo, hi, open_lo=False):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    (lo < value if open_lo else lo <= value) and value <= hi):
                raise ParameterError(f"mesh {name} = {value!r} must lie in {'(' if open_lo else '['}{lo:g}, {hi:g}]")
        check("cell", self.cell, 0.05, 2.0)
        check("radius", self.radius, 1.0, 8.0)
        check("level", self.level, 0.0, 0.95, open_lo=True)
        if not isinstance(self.max_cells, int) or isinstance(self.max_cells, bool) or not 64 <= self.max_cells <= 1 << 27:
            raise ParameterError(f"mesh max_cells = {self.max_cells!r} must be an integer in [64, {1 << 27}]")
        if self.method not in METHODS:
            raise ParameterError(f"mesh method {self.method!r} must be one of {', '.join(METHODS)}")
        if self.weights not in WEIGHTS:
            raise ParameterError(f"mesh weights {self.weights!r} must be one of {', '.join(WEIGHTS)}")
        ratio = self.radius / self.cell
        if not 2.0 <= ratio <= (MAX_SPRITE - 1.0) / 2.0:
            raise ParameterError(f"mesh radius / cell = {ratio:g} must lie in [2, {(MAX_SPRITE - 1) / 2:g}]: "
                                 "the kernel needs two cells, and its sprite at most "
                                 f"{MAX_SPRITE:g} px")
