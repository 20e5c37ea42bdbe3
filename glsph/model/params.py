"""The simulation parameters: one validated, immutable dataclass.

Units are the caller's; the built-in scenes use metres and seconds with a rest
density of 1 (density measured in units of 1000 kg/m^3), which keeps every
field O(1) so that the paper's 16-bit float attachments do not overflow.

The domain is the box [0, Lx] x [0, Ly] x [0, Lz] with y up; it is cut into
nx x ny x nz cubic cells of edge dx = Lx / nx (= Ly / ny = Lz / nz).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from . import inputs
from .errors import ParameterError

INTEGRATORS = ("symplectic_euler", "verlet")
SAMPLINGS = ("cubic6", "cubic", "exact", "hardware")
PRESSURE_KERNELS = ("spiky", "wendland", "poly6")
DENSITY_KERNELS = ("poly6", "wendland")
# Cells of field grid beyond each face of the domain, at least, per sampling: a
# particle on a wall then has its whole stencil (half of its 4 or 6 cells per axis
# for cubic and cubic6, rounded up to an even count so the field grid stays a
# multiple of 4) on cells that really hold the splatted sums, instead of clamped
# copies half a cell inside. Params.field_margin is more where the solid lies in it.
FIELD_MARGIN = {"cubic6": 4, "cubic": 2, "exact": 2, "hardware": 2}
PRECISIONS = ("float32", "float16")
WALL_FORCES = ("gradient", "solid")
NO_SLIP = ("none", "floor", "all")
# How the step computes the model (not a Params field: the same model either way up to the
# pressure form; CONVENTIONS.md): glsph's passes, or Kolb & Cuntz's scheme as published
SCHEMES = ("glsph", "paper")


# Müller's model with nothing added: poly6's density, no walls, negative pressure kept (the
# defaults before the liquid model above). The tests of one pass or one term, and states
# recorded on it, name it; no built-in scene runs on it.
PLAIN_MODEL = {"density_kernel": "poly6", "walls": False, "clamp_pressure": False, "wall_force": "gradient",
               "repulsion": 0.0, "wall_layers": False}

# The short-range repulsion's upper bound: at 1e-3 of k rho_0 it is already a pressure of its
# own, the dam break's surge running 2.3 a ahead of the data (docs/validation.md, "What pairs a
# flowing liquid")
MAX_REPULSION = 1e-2


def scheme_name(scheme) -> str:
    """A scheme's name, checked: "glsph" or "paper" (or an object with such a .name)."""
    name = getattr(scheme, "name", scheme)
    if name not in SCHEMES:
        raise ParameterError(f"scheme = {scheme!r}: expected one of {', '.join(SCHEMES)}")
    return name


def _vec3(name, value):
    return inputs.vector(name, value)


@dataclass(frozen=True)
class Params:
    grid: tuple = (32, 32, 32)          # cells (nx, ny, nz); nz a multiple of 4
    domain: tuple = (1.0, 1.0, 1.0)     # box size (Lx, Ly, Lz)
    h: float = 0.2                      # kernel radius
    mass: float = 4.3e-5                # mass of one particle
    rest_density: float = 1.0
    gas_constant: float = 400.0         # k in p = k (rho - rho_0)
    viscosity: float = 1e-3             # mu = rho_0 nu; with rest_density 1, nu in m^2/s (water: 1e-6)
    surface_tension: float = 0.0        # sigma; 0 drops the colour pass
    surface_threshold: float = 1.5      # eps: no surface force where |n| <= eps
    gravity: tuple = (0.0, -9.81, 0.0)
    dt: float = 0.002                   # the step; with adaptive_dt its upper limit
    adaptive_dt: bool = False           # dt from the CFL bound of GPU-measured maxima, every 10 steps
    restitution: float = 0.3            # normal velocity kept after a wall hit
    integrator: str = "symplectic_euler"
    sampling: str = "cubic6"            # cubic6: Keys' cubic convolution over 6^3 cells; cubic:
                                        # Catmull-Rom over 4^3; exact: trilinear texelFetch of 8
                                        # cells; hardware: bilinear texture()
    density_kernel: str = "wendland"    # W of the density (and the walls' and the solid's): Wendland C2,
                                        # whose gradient peaks at h / 4, inside the spacing, so its own
                                        # pressure gradient does not pair particles, or Müller's poly6
    pressure_kernel: str = "wendland"   # grad W of the pressure force: Müller's spiky,
                                        # Wendland C2 (smooth at r = 0, so the grid resolves it), or
                                        # poly6; the density kernel's own is energy-consistent
    self_correction: bool = True        # remove the particle's own interpolated splat (CONVENTIONS.md);
                                        # on the Pareto front at no measurable cost (docs/bench.md)
    splat_filter: bool = False          # splat the density kernel compensated for the sampling's smoothing
                                        # (glsph/model/splat_filter.py): a pair reads W on average
    clamp_pressure: bool = True         # p = k max(rho - rho_0, 0): no suction at the free surface
    repulsion: float = 1e-4             # p_r / (k rho_0): a pair's pressure gains p_r (W_rho(r) / W_rho(s))^4,
                                        # s the spacing, so that particles keep apart where the clamped
                                        # pressure is 0 (a thin sheet, a drop); 0 is Müller's pair force.
                                        # 1e-5 is enough for the direct sums, not for a grid that sees
                                        # the part smoothed (the dam break's surge pairs 14% at it)
    walls: bool = True                  # solids count as liquid at rest (glsph/model/walls.py)
    wall_force: str = "solid"           # solid: the box's half of grad D_w plus the solid's own pressure,
                                        # which keeps the energy (glsph/model/walls.py); gradient:
                                        # -(p_i/rho_i) grad D_w
    wall_layers: bool | None = None     # the solid (the box's and the obstacles') as layers of the particles'
                                        # spacing, not a continuum: a lattice reads at a face what it reads
                                        # inside; None: on wherever the walls are
    no_slip: str = "none"               # walls with friction (-mu v_i L_w): none, floor (y = 0) or all
    skin_friction: float = 0.0          # c_f > 0: the no-slip walls' friction is the stress rho c_f |v| v
                                        # of a boundary layer thinner than h (glsph/model/walls.py)
    precision: str = "float32"          # attachment format of the fields

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        grid = inputs.vector("grid", self.grid, integer=True)
        for axis, c in zip("xyz", grid):
            if not 4 <= c <= 1024 or c % 4:
                raise ParameterError(
                    f"grid n{axis} = {c}: each axis must be a multiple of 4 in [4, 1024]")
        set_("grid", grid)
        set_("domain", _vec3("domain", self.domain))
        if min(self.domain) <= 0:
            raise ParameterError(f"domain {self.domain}: every side must be > 0")
        dxs = [L / c for L, c in zip(self.domain, grid)]
        if max(dxs) - min(dxs) > 1e-9 * max(dxs):
            raise ParameterError(
                f"domain {self.domain} and grid {grid} give non-cubic cells {dxs}: "
                "domain[a] / grid[a] must be equal on all three axes")
        set_("gravity", _vec3("gravity", self.gravity))
        for name in ("h", "mass", "rest_density", "gas_constant", "viscosity",
                     "surface_tension", "surface_threshold", "dt", "restitution",
                     "skin_friction"):
            set_(name, inputs.number(name, getattr(self, name)))
        positive = ("h", "mass", "rest_density", "dt")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ParameterError(f"{name} = {getattr(self, name)} must be > 0")
        for name in ("gas_constant", "viscosity", "surface_tension", "surface_threshold",
                     "skin_friction"):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name} = {getattr(self, name)} must be >= 0")
        set_("repulsion", inputs.number("repulsion", self.repulsion, 0.0, MAX_REPULSION))
        if not 0.0 <= self.restitution <= 1.0:
            raise ParameterError(f"restitution = {self.restitution} must lie in [0, 1]")
        if self.adaptive_dt is True and self.integrator == "verlet":
            raise ParameterError("adaptive_dt needs integrator = 'symplectic_euler' (Verlet assumes a constant dt)")
        if self.h < 2 * self.dx:
            raise ParameterError(
                f"h = {self.h:g} is under two cells: allowed h >= 2 dx = {2 * self.dx:g} "
                f"(dx = {self.dx:g} for grid {grid}); use a coarser grid or a larger h")
        if self.h > 0.5 * min(self.domain):
            raise ParameterError(
                f"h = {self.h:g} must be at most half the smallest domain side ({0.5 * min(self.domain):g})")
        for name, allowed in (("integrator", INTEGRATORS), ("sampling", SAMPLINGS),
                              ("precision", PRECISIONS), ("pressure_kernel", PRESSURE_KERNELS),
                              ("density_kernel", DENSITY_KERNELS),
                              ("wall_force", WALL_FORCES), ("no_slip", NO_SLIP)):
            inputs.choice(name, getattr(self, name), allowed)
        if self.wall_layers is None:
            set_("wall_layers", self.walls)
        for name in ("self_correction", "splat_filter", "clamp_pressure", "walls", "adaptive_dt", "wall_layers"):
            inputs.boolean(name, getattr(self, name))
        if self.wall_layers and not self.walls:
            raise ParameterError("wall_layers = True corrects the wall field's density: it needs walls = True")
        if self.skin_friction > 0 and self.no_slip == "none":
            raise ParameterError(
                f"skin_friction = {self.skin_friction:g} is the no-slip walls' friction: "
                "set no_slip = 'floor' or 'all' with it (or skin_friction = 0)")

    @classmethod
    def create(cls, n=None, **fields):
        """Build Params; `n` is shorthand for a cubic grid (n, n, n) on a cubic domain."""
        unknown = set(fields) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ParameterError(f"unknown parameter(s) {sorted(unknown)}; allowed: {sorted(names())}")
        if n is not None:
            if "grid" in fields:
                raise ParameterError("give either n or grid, not both")
            domain = _vec3("domain", fields.get("domain", cls.domain))
            if len(set(domain)) != 1:
                raise ParameterError(f"n = {n} needs a cubic domain, got {domain}; set grid = (nx, ny, nz)")
            n = inputs.number("n", n, integer=True)
            fields["grid"] = (n, n, n)
        return cls(**fields)

    def replace(self, **changes):
        """A copy with some fields changed (n allowed, as in create)."""
        current = dataclasses.asdict(self)
        if "n" in changes:
            current.pop("grid")
        if "walls" in changes and "wall_layers" not in changes:
            current.pop("wall_layers")          # it follows the walls unless given
        current.update(changes)
        return Params.create(**current)

    @property
    def dx(self) -> float:
        return self.domain[0] / self.grid[0]

    @property
    def field_margin(self) -> int:
        """Field cells beyond each face of the box: FIELD_MARGIN[sampling], and with solid walls
        at least h, so that the frozen solid behind a face is as deep as a kernel
        reaches into it (even, so that the field grid stays a multiple of 4)."""
        margin = FIELD_MARGIN[self.sampling]
        if not self.solid_walls:
            return margin
        return max(margin, 2 * math.ceil(self.h / self.dx / 2 - 1e-9))

    @property
    def field_grid(self) -> tuple:
        """Cells of the splatted fields: the grid plus field_margin on every side.
        Field cell (i, j, k) has its centre at ((i, j, k) - field_margin + 0.5) dx."""
        return tuple(c + 2 * self.field_margin for c in self.grid)

    @property
    def solid_walls(self) -> bool:
        """The solid cells' own pressure is on (walls with wall_force = "solid")."""
        return self.walls and self.wall_force == "solid"

    @property
    def solid_cell_mass(self) -> float:
        """M = rho_0 dx^3: one solid cell is frozen liquid at rest density."""
        return self.rest_density * self.dx ** 3

    @property
    def groups(self) -> int:
        """Slice groups: four z slices each, one draw per group."""
        return self.grid[2] // 4

    @property
    def point_size(self) -> float:
        """Sprite edge in pixels: the kernel's diameter 2h/dx plus one pixel of guard
        against rounding, so that every cell centre within h of the particle is covered."""
        return 2.0 * self.h / self.dx + 1.0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def names():
    return {f.name for f in dataclasses.fields(Params)} | {"n"}
