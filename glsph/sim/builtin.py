"""The built-in scenes as declarative descriptions: the structure a TOML scene file
holds (glsph.sim.scenes reads both through one path). Each builder's comments say
why its parameters are what they are."""
from __future__ import annotations


# Box walls that keep the energy: half the wall-density force, the solid cells' own
# pressure, and the density's kernel for the pressure gradient (glsph/model/walls.py),
# Wendland C2 for both: poly6's own gradient pairs particles at h = 2.4 spacings;
# the field margin is then at least h, the frozen solid's depth (Params.field_margin)
ENERGY_WALLS = {"walls": True, "wall_force": "solid", "density_kernel": "wendland", "pressure_kernel": "wendland"}
# The dam break's floor: a turbulent boundary layer's skin friction on a smooth floor,
# c_f = 0.0592 Re_x^(-1/5) at Re_x = U x / nu of 1e5 to 1e6 (the surge's 1-2 m/s over
# 0.1-0.5 m of water), is 0.003 to 0.006; that layer is far thinner than the kernel
# (h = 20 mm), so the floor takes the law, not the viscosity, and the side walls slip.
FLOOR_FRICTION = {"no_slip": "floor", "skin_friction": 0.004}


def _container_params(mass, viscosity, **more) -> dict:
    """The cup's and the tank's: the paper's 32^3 field, h = 0.2, walls, c = 20 m/s, no suction."""
    return {"n": 32, "h": 0.2, "mass": mass, "rest_density": 1.0, "clamp_pressure": True, "walls": True,
            "gas_constant": 400.0, "viscosity": viscosity, "dt": 0.0015, **more}


def _paper_cup_spec() -> dict:
    """The paper's Figure 3: about 2400 particles poured from above into a cup,
    a 32^3 force field, kernel radius 0.2 of the field's size."""
    return {
        "name": "paper-cup",
        "description": "the paper's Figure 3: 2400 particles poured into a cup, 32^3 grid, h = 0.2",
        # The cup is only 2.6 kernel radii wide: without the wall field a kernel
        # near its walls is half empty and the liquid piles up on the floor
        # (walls, glsph/model/walls.py). Negative pressure is cut so the falling jet
        # does not clump by suction. The viscosity is numerical (about 0.025 h c)
        # and keeps the large-kernel liquid from churning.
        # Its walls are obstacles, which keep the whole wall force, and the box's walls
        # only meet spilled liquid: the box's energy-keeping walls would change little,
        # and the poly6 pressure gradient clumps a liquid this many spacings per h wide
        # (6.25; the settled surface mesh holds 24% less than N m / rho_0, against 1%
        # with Wendland's), so the cup keeps the full wall force and Wendland's gradient.
        "params": _container_params(0.032 ** 3, 0.1, restitution=0.2),
        "emitter": {"center": [0.5, 0.85, 0.5], "radius": 0.1, "velocity": [0.0, -2.0, 0.0],
                    "spacing": 0.032, "count": 2400, "jitter": 0.05},
        "obstacle": [{"type": "cup", "center": [0.5, 0.5], "r_in": 0.26, "r_out": 0.32,
                      "height": 0.5, "base": 0.05}],
        "camera": {"eye": [0.5, 1.25, 2.2], "target": [0.5, 0.3, 0.5], "fov": 40.0},
    }


def _tank_spec() -> dict:
    return {
        "name": "tank",
        "description": "a box of water at rest under gravity, 2400 particles, 32^3 grid",
        # at rest: the wall field holds the floor layer up; a numerical viscosity of
        # 0.05 h c damps the spurious currents of the large kernel
        # The whole wall force and Wendland's gradient, as the cup: with the energy-keeping
        # walls the pool sank to 0.83 H by 1.5 s (0.86 H with these) even with the solid
        # h = 6.4 cells deep, and 0.80 H by 2 s with the 2 cells before (docs/validation.md)
        "params": _container_params(0.05 ** 3, 0.2),
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [1.0, 0.3, 1.0], "spacing": 0.05, "jitter": 0.0}],
        "camera": {"eye": [0.5, 1.0, 2.3], "target": [0.5, 0.2, 0.5], "fov": 40.0},
    }


def _spray_spec() -> dict:
    return {
        "name": "spray",
        "description": "a thin jet shot sideways across an empty box: sparse, few slice groups occupied",
        "params": {"n": 32, "h": 0.1, "mass": 0.02 ** 3, "rest_density": 1.0, "clamp_pressure": True,
                   "gas_constant": 400.0, "viscosity": 0.01, "dt": 0.0007},
        "emitter": {"center": [0.08, 0.35, 0.5], "radius": 0.03, "velocity": [3.0, 2.0, 0.0],
                    "spacing": 0.02, "count": 2400, "jitter": 0.05},
        "camera": {"eye": [0.5, 0.6, 2.3], "target": [0.5, 0.4, 0.5], "fov": 40.0},
    }


def _dambreak_spec() -> dict:
    """Martin & Moyce's (1952) collapsing column, n^2 = 2: water a = 0.1 m wide and
    2a high against the back wall (x = 0) of a tank 15a long, settled behind a gate
    at x = a and released at t = 0, its floor a smooth one's skin friction.
    glsph.tools.validation compares its surge front with their data."""
    a = 0.1
    return {
        "name": "dambreak",
        "description": "a water column 0.1 m wide and 0.2 m high, settled behind a gate, collapsing along "
                       "a tank 1.5 m long (Martin & Moyce 1952), 2592 particles, 240x40x12 grid",
        # The column is 12 particles wide, 24 high and 9 deep (the tank is 0.75 a
        # deep in z; the flow runs along x), h = 2.4 spacings = 3.2 cells. gas_constant
        # 400 is a sound speed of 20 m/s, ten times sqrt(2 g 2a); viscosity 1e-3
        # (nu = 1e-3 m^2/s, Monaghan's alpha h c / 8 with alpha = 0.02) damps the
        # grid's noise. dt 1.5e-4 s is inside the acoustic bound (1.57e-4 s at
        # h / c = 1e-3 s). Walls on; the floor pulls by a skin friction (FLOOR_FRICTION).
        # The solid is layers of the particles' spacing (wall_layers): a continuum
        # reads a lattice's layer next to a face 3.2% over its interior, and with it
        # the column's first layer settled 0.14-0.22 spacings off the faces (0.24-0.43
        # with the layers; half a spacing wants a finer grid, docs/validation.md).
        # The density is splatted compensated for the sampling (splat_filter): at
        # h = 3.2 cells a neighbour's plain splat reads 2% high on average, and the
        # GPU's force error on the flowing column is 9.1 g rms with it against 16.6 g
        # without (scripts/grid_bias.py).
        # The particles start where the column settled behind the gate, walls on,
        # not on the lattice (3.7% over rest density at the walls); the tank is
        # long enough for the data's last point (Z = 14 at T = 9.2).
        "params": {"grid": [240, 40, 12], "domain": [15 * a, 2.5 * a, 0.75 * a], "h": 0.2 * a,
                   "rest_density": 1.0, "gas_constant": 400.0, "viscosity": 1e-3, "dt": 1.5e-4,
                   "restitution": 0.0, "clamp_pressure": True, "wall_layers": True, "splat_filter": True,
                   **ENERGY_WALLS,
                   **FLOOR_FRICTION},
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [a, 2 * a, 0.75 * a], "spacing": a / 12,
                   "settled": "dambreak_settled.npz"}],
        "camera": {"eye": [0.75, 0.3, 1.9], "target": [0.75, 0.06, 0.0375], "fov": 40.0},
    }


def _drop_spec() -> dict:
    """A 1 cm cube of water in zero gravity: surface tension pulls it towards a
    sphere and it rings in Rayleigh's l = 4 mode (glsph.tools.validation)."""
    edge = 0.01
    h = 0.2 * edge
    return {
        "name": "drop",
        "description": "a 1 cm cube of water in zero gravity pulled into a sphere by surface tension, "
                       "1728 particles, 48^3 grid",
        # Water's surface tension 0.0728 N/m is 7.28e-5 in these units (density
        # in 1000 kg/m^3). 12^3 particles, h = 2.4 spacings = 4 cells; the
        # threshold eps = 0.3 / h keeps the surface force on the outer layer.
        # gas_constant 10 (c = 3.2 m/s) holds the Laplace pressure 2 sigma / R to
        # 0.2% compression; viscosity 3e-5, 30 times water's (Ohnesorge number
        # 0.05), damps the lattice's noise. No wall is within h of the drop.
        "params": {"n": 48, "domain": [2.4 * edge] * 3, "h": h, "rest_density": 1.0,
                   "gas_constant": 10.0, "viscosity": 3e-5, "surface_tension": 7.28e-5,
                   "surface_threshold": 0.3 / h, "gravity": [0.0, 0.0, 0.0], "dt": 1e-4,
                   "clamp_pressure": True},
        "block": [{"lo": [0.7 * edge] * 3, "hi": [1.7 * edge] * 3, "spacing": edge / 12}],
        "camera": {"eye": [0.012, 0.02, 0.05], "target": [0.012, 0.012, 0.012], "fov": 40.0},
    }


def _cup_spec() -> dict:
    return {**_paper_cup_spec(), "name": "cup"}


SCENES = {"cup": _cup_spec, "paper-cup": _paper_cup_spec, "tank": _tank_spec, "spray": _spray_spec,
          "dambreak": _dambreak_spec, "drop": _drop_spec}
