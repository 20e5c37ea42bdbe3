"""The built-in scenes as declarative descriptions: the structure a TOML scene file
holds (glsph.sim.scenes reads both through one path). Each builder's comments say
why its parameters are what they are."""
from __future__ import annotations


# Every scene runs on one model, Params' defaults (glsph/model/params.py): Wendland C2 for the
# density and its pressure gradient, walls that keep the energy, no suction at the free surface.
# The walls' solid is layers of the particles' spacing (wall_layers): a continuum reads a
# lattice's layer next to a face 3.2% over its interior, and the liquid stood nearer the walls
# (the tank 0.24-0.31 spacings off them, the cup 0.27 off its wall; with the layers 0.41-0.44 and
# 0.41, docs/walls.md). A scene states its physics: geometry, the particles' spacing, the liquid's
# rest density, sound speed (gas_constant = c^2), viscosity and surface tension, and gravity; h,
# the grid and dt follow from the spacing unless given (glsph/model/resolution.py). Viscosities
# are kinematic in m^2/s (rest_density 1): water's is 1e-6.

# The dam break's floor: a turbulent boundary layer's skin friction on a smooth floor,
# c_f = 0.0592 Re_x^(-1/5) at Re_x = U x / nu of 1e5 to 1e6 (the surge's 1-2 m/s over
# 0.1-0.5 m of water), is 0.003 to 0.006; that layer is far thinner than the kernel
# (h = 20 mm), so the floor takes the law, not the viscosity, and the side walls slip.
FLOOR_FRICTION = {"no_slip": "floor", "skin_friction": 0.004}
# Kolb & Cuntz's cup as published: Müller's poly6 density at h = 6.25 spacings, the walls' whole
# gradient force from a continuous solid, a numerical viscosity (about 0.025 h c) that keeps the
# large kernel from churning, and Müller's pair force with no short-range repulsion; in the liquid
# model's terms, the paper's own choices; read back by Catmull-Rom, as the paper's figures and the
# bench were measured (the six-point stencil would read the cup closer: 0.026 against 0.061 g RMS
# at 32^3 on the state the direct sums settled; docs/accuracy.md)
PAPER_MODEL = {"density_kernel": "poly6", "wall_force": "gradient", "repulsion": 0.0, "wall_layers": False,
               "sampling": "cubic"}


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
        # It keeps the paper's model (PAPER_MODEL): at 6.25 spacings per h Müller's model pairs
        # 87% of its particles whatever the walls and kernels (docs/walls.md), the main job
        # moved to `cup`; this scene serves the paper's Figure 4, the bench and its numbers.
        "params": {"n": 32, "h": 0.2, "mass": 0.032 ** 3, "rest_density": 1.0, "gas_constant": 400.0,
                   "viscosity": 0.1, "dt": 0.0015, "restitution": 0.2, **PAPER_MODEL},
        "emitter": {"center": [0.5, 0.85, 0.5], "radius": 0.1, "velocity": [0.0, -2.0, 0.0],
                    "spacing": 0.032, "count": 2400, "jitter": 0.05},
        "obstacle": [{"type": "cup", "center": [0.5, 0.5], "r_in": 0.26, "r_out": 0.32,
                      "height": 0.5, "base": 0.05}],
        "camera": {"eye": [0.5, 1.25, 2.2], "target": [0.5, 0.3, 0.5], "fov": 40.0},
    }


def _tank_spec() -> dict:
    return {
        "name": "tank",
        "description": "a pool 0.3 m deep at rest in a 0.6 m box, 864 particles, h = 2.4 spacings, 32^3 grid",
        # At rest: the test of a model that is a liquid (tests/sim/test_liquid.py). 12 x 6 x 12
        # particles 0.05 apart; h = 0.12 and the 32^3 grid (6.4 cells per h) follow from the
        # spacing. gas_constant 400 is a sound speed of 20 m/s, eight times sqrt(2 g H), the
        # fastest a collapse of the pool could move; nu = 1e-3 m^2/s, 1000 x water's.
        "params": {"domain": [0.6, 0.6, 0.6], "rest_density": 1.0, "gas_constant": 400.0, "viscosity": 1e-3},
        # It starts where the lattice settled under its weight, damped in stages (scripts/settle_tank.py):
        # a lattice rings with its compression of 0.7% at the floor for seconds; after 1 s of damping
        # it still crept (its top sank 2.9% in 2 s at rest), and a damping strong throughout left a
        # slow mode that, released, rose to 1.3e-4 g H.
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [0.6, 0.3, 0.6], "spacing": 0.05, "settled": "tank_settled.npz"}],
        "camera": {"eye": [0.3, 0.6, 1.4], "target": [0.3, 0.12, 0.3], "fov": 40.0},
    }


def _spray_spec() -> dict:
    return {
        "name": "spray",
        "description": "a thin jet shot sideways across an empty box: sparse, few slice groups occupied",
        # 1200 particles 0.03 apart, three across the jet; h and the 92^3 grid follow from
        # the spacing. c = 24.5 m/s is 6.8 times the jet's 3.6 m/s: it meets no wall until it
        # lands; at c = 20 m/s 3.1% of it paired by 1 s, at 24.5 m/s 1.8%, and 3.6% once the walls'
        # solid was layers (the landing's splash, 0.8-2.7% from 0.3 to 0.9 s). At the end of its
        # 3 s run 2.0% (the direct sums 1.6%), after 4-9% while it spreads over the floor
        # (docs/validation.md); nu = 1e-3 m^2/s.
        "params": {"rest_density": 1.0, "gas_constant": 600.0, "viscosity": 1e-3},
        "emitter": {"center": [0.08, 0.35, 0.5], "radius": 0.045, "velocity": [3.0, 2.0, 0.0],
                    "spacing": 0.03, "count": 1200, "jitter": 0.05},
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
                       "a tank 1.5 m long (Martin & Moyce 1952), 2592 particles, 480x80x24 grid",
        # The column is 12 particles wide, 24 high and 9 deep (the tank is 0.75 a
        # deep in z; the flow runs along x); h = 2.4 spacings and the 480x80x24 grid
        # (6.4 cells per h) follow from the spacing, dt from the stability bound. On
        # half that grid, where the scene ran before, the GPU's force on the flowing
        # column was 9.1-17 g rms from the direct sums' (1.3 g here, docs/accuracy.md).
        # gas_constant 400 is a sound speed of 20 m/s, ten times sqrt(2 g 2a);
        # viscosity 1e-3 (nu = 1e-3 m^2/s, 1000 x water's; Monaghan's alpha h c / 8
        # with alpha = 0.02). Walls on; the floor pulls by a skin friction (FLOOR_FRICTION).
        # The particles start where the column settled behind the gate, walls on,
        # not on the lattice (3.7% over rest density at the walls); the tank is
        # long enough for the data's last point (Z = 14 at T = 9.2).
        "params": {"domain": [15 * a, 2.5 * a, 0.75 * a], "rest_density": 1.0, "gas_constant": 400.0,
                   "viscosity": 1e-3, "restitution": 0.0, **FLOOR_FRICTION},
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
        # gas_constant 55 (c = 7.4 m/s) holds the Laplace pressure 2 sigma / R to
        # 0.04% compression and keeps the particles apart (1.4% paired at 0.1 s;
        # 8.0% at c = 3.2 m/s, which rang slower: docs/validation.md); dt follows
        # from the stability bound. Viscosity 3e-5, 30 times water's (Ohnesorge
        # number 0.05), damps the lattice's noise. No wall is within h of the drop.
        "params": {"n": 48, "domain": [2.4 * edge] * 3, "h": h, "rest_density": 1.0,
                   "gas_constant": 55.0, "viscosity": 3e-5, "surface_tension": 7.28e-5,
                   "surface_threshold": 0.3 / h, "gravity": [0.0, 0.0, 0.0],
                   "clamp_pressure": True},
        "block": [{"lo": [0.7 * edge] * 3, "hi": [1.7 * edge] * 3, "spacing": edge / 12}],
        "camera": {"eye": [0.012, 0.02, 0.05], "target": [0.012, 0.012, 0.012], "fov": 40.0},
    }


def _cup_spec() -> dict:
    """The paper's cup and pour as a liquid: the same cup, nozzle and jet as paper-cup, with the
    kernel 2.4 particle spacings wide instead of 6.25, and the cup filled to 59% instead of 81%."""
    s = 0.1 / 2.4
    return {
        "name": "cup",
        "description": "the paper's cup and pour as a liquid: 800 particles, h = 2.4 spacings, 64^3 grid",
        # 800 particles of 0.0417 m fill 59% of the cup's inside (paper-cup's 2400 of 0.032 m would
        # fill 81%: its liquid held only because it compresses, pairing 87%). Filled to 81%, the
        # liquid cup's splash threw 6.7% of its particles over the rim within 3 s, at 59% 3.8%
        # (during the pour; none after 1.75 s), 6.0% by 4 s once the cup's own cells were solid
        # cells. 12 across the cup where the paper has 16. h = 0.1 and the 64^3 grid (6.4 cells
        # per h) follow from the spacing, dt from the stability bound.
        # c = 20 m/s (gas_constant 400) is 4.5 times the jet's 4.4 m/s at the cup's floor; at c = 45
        # m/s (twice the steps) the splash was not calmer (docs/validation.md, "Is it a liquid").
        # nu = 1e-3 m^2/s, 1000 x water's; the paper's cup needs 0.1 to keep its 6.25-spacing
        # kernel from churning.
        "params": {"rest_density": 1.0, "gas_constant": 400.0, "viscosity": 1e-3},
        "emitter": {"center": [0.5, 0.85, 0.5], "radius": 0.1, "velocity": [0.0, -2.0, 0.0],
                    "spacing": s, "count": 800, "jitter": 0.05},
        "obstacle": [{"type": "cup", "center": [0.5, 0.5], "r_in": 0.26, "r_out": 0.32,
                      "height": 0.5, "base": 0.05}],
        "camera": {"eye": [0.5, 1.25, 2.2], "target": [0.5, 0.3, 0.5], "fov": 40.0},
    }


SCENES = {"cup": _cup_spec, "paper-cup": _paper_cup_spec, "tank": _tank_spec, "spray": _spray_spec,
          "dambreak": _dambreak_spec, "drop": _drop_spec}
