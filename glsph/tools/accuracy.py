"""Per-particle accuracy in units a CFD engineer reads, and the states it is measured on.

The relative L2 of the total acceleration is no measure near rest: a settled
liquid's net acceleration is near zero, so the ratio reports how far the
reference is from balance, not how wrong the GPU is. Here instead, for the
GPU's terms (`Simulation.evaluate`) against Müller's float64 direct sums on the
same state (`glsph.reference.baseline.evaluate`, the cell-list twin of
`glsph.reference.oracle.evaluate`, tested equal to it to 1e-12):

- force per mass of each term, f/rho (pressure, viscosity, surface) and the
  total acceleration, as |a_gpu - a_ref| per particle in units of |g|: RMS and
  99th percentile over the alive particles, and the net error, |mean of
  a_gpu - a_ref| (the error of the total force on the liquid over its mass:
  a systematic error, a pressure force 10% off, shows here above the noise);
- the pressure force's relative L2 over the particles, |f_p,gpu - f_p,ref| / |f_p,ref|;
- density: |rho_gpu - rho_ref| / rho_0 (RMS, p99), and its RMS over the RMS
  compression |rho_ref - rho_0| of the reference itself (above 1: the density
  error is larger than the liquid's own compression);
- both again for particles within WALL_BAND h of a wall (a face of the domain
  box or of an obstacle; 0.05 in the unit-box scenes at h = 0.2, the same
  particles at every grid) and for the rest, "inside".

The states are none of them the equilibrium of the configuration measured:
the cup and the tank settled by the direct sums (glsph.reference.baseline.step with the
scene's wall field, exact neighbours), the pool (the built-in tank, on the liquid model) settled
by them from its lattice (1.5 s damped, 0.1 s free), the cup mid-pour from the same run, a
seeded random cloud, the dam break at T = 1 by the direct sums, and a stiff
lattice block (rho_0 = 1000, k = 1000) after 5 direct-sum steps. The direct
runs take minutes (the cup: 900 steps), so their results are cached as .npz,
keyed by every parameter the direct sums depend on (`physics_key`).
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.files import write_atomic
from ..model.params import PLAIN_MODEL, Params
from ..reference import baseline, oracle

STANDARD_G = 9.80665            # the unit of force per mass where a scene has no gravity
WALL_BAND = 0.25                # "near a wall": within 0.25 h of a wall (0.05 at h = 0.2)
FORCE_TERMS = (("pressure", "pressure_force"), ("viscosity", "viscosity_force"),
               ("surface", "surface_force"))
# The GPU's approximation, kept out of a direct-sum state's key (`sampling` also reads the wall field)
GPU_ONLY = frozenset({"precision", "sampling", "self_correction", "splat_filter", "adaptive_dt"})
SEED = 20050104
# direct-sum steps: the cup pours for about 1.3 s (870 steps); at 900 steps its liquid still
# moves at 1.1 m/s RMS, at 1800 (2.7 s) at 0.08 m/s; the tank starts as a lattice at rest.
# The pool starts as a lattice too; undamped, its low viscosity lets it ring (0.23 m/s RMS
# after 0.3 s), so 1.5 s of its 1 ms steps are damped at tau = 0.05 s, then 0.1 s run free
CUP_SETTLE, CUP_POUR, TANK_SETTLE, POOL_DAMPED, POOL_SETTLE, POOL_TAU = 1800, 400, 300, 1500, 1600, 0.05
DAMBREAK_T = 1.0
STIFF_STEPS = 5
SETTLED = ("cup", "tank")                              # the states near rest: the Pareto axis
STATES = ("cup", "tank", "pool", "cup_pour", "cloud", "dambreak", "stiff_block")


@dataclass
class State:
    name: str
    params: Params
    position: np.ndarray
    velocity: np.ndarray
    alive: np.ndarray
    obstacles: tuple = ()
    note: str = ""


# ---------------------------------------------------------------- metrics

def gravity_unit(params) -> float:
    g = float(np.linalg.norm(params.gravity))
    return g if g > 0 else STANDARD_G


def wall_distance(points, params, obstacles=()) -> np.ndarray:
    """Distance of each point to the nearest face of the domain box or of an obstacle
    (an Annulus solid: radial and vertical gaps combined); 0 inside a solid."""
    x = np.asarray(points, np.float64)
    d = np.minimum(x, np.asarray(params.domain) - x).min(axis=1)
    for ob in obstacles:
        rho = np.hypot(x[:, 0] - ob.center[0], x[:, 2] - ob.center[1])
        dr = np.maximum(rho - ob.r_out, 0.0)
        if ob.r_in > 0:
            dr = np.maximum(dr, ob.r_in - rho)
        dy = np.maximum(np.maximum(ob.y0 - x[:, 1], x[:, 1] - ob.y1), 0.0)
        d = np.minimum(d, np.hypot(dr, dy))
    return np.maximum(d, 0.0)


def _stats(prefix, err, out):
    with np.errstate(all="ignore"):      # an infinite error stays infinite
        _stats_of(prefix, err, out)


def _stats_of(prefix, err, out):
    out[prefix + "_rms"] = float(np.sqrt(np.mean(err ** 2))) if len(err) else math.nan
    out[prefix + "_p99"] = float(np.percentile(err, 99)) if len(err) else math.nan


def metrics(got: dict, ref: dict, params, alive, near=None) -> dict:
    """The errors of `got` (Simulation.evaluate's keys) against `ref` (the direct sums)
    over the alive particles; `near` (bool per particle) splits them into wall and inside.
    Force per mass in units of |g|; density as a fraction of rho_0. Non-finite GPU values
    make the errors infinite, never smaller."""
    alive = np.asarray(alive, bool)
    g, rho0 = gravity_unit(params), params.rest_density
    rg = np.asarray(got["density"], np.float64)[alive]
    rr = np.asarray(ref["density"], np.float64)[alive]
    out = {}
    with np.errstate(all="ignore"):
        errs = {"density": np.abs(rg - rr) / rho0}
        for short, key in FORCE_TERMS:
            ag = np.asarray(got[key], np.float64)[alive] / rg[:, None]
            ar = np.asarray(ref[key], np.float64)[alive] / rr[:, None]
            errs[short] = np.linalg.norm(ag - ar, axis=1) / g
            out[short + "_ref_g_rms"] = float(np.sqrt(np.mean(np.sum(ar ** 2, axis=1)))) / g
        diff = np.asarray(got["acceleration"], np.float64)[alive] - np.asarray(ref["acceleration"], np.float64)[alive]
        errs["total"] = np.linalg.norm(diff, axis=1) / g
        out["total_net_g"] = float(np.linalg.norm(diff.mean(axis=0))) / g if len(diff) else math.nan
        force_ref = np.asarray(ref["acceleration"], np.float64)[alive] - np.asarray(params.gravity)
        out["total_ref_g_rms"] = float(np.sqrt(np.mean(np.sum(force_ref ** 2, axis=1)))) / g
        # the pressure force holds a liquid's weight at rest, so unlike the net
        # acceleration its relative L2 does not divide by a vanishing reference
        fp_ref = np.asarray(ref["pressure_force"], np.float64)[alive]
        fp_err = np.linalg.norm(np.asarray(got["pressure_force"], np.float64)[alive] - fp_ref)
        out["pressure_rel_l2"] = float(fp_err / np.linalg.norm(fp_ref)) if np.isfinite(fp_err) else math.inf
    for name, err in errs.items():
        err = np.where(np.isfinite(err), err, np.inf)
        _stats(name if name == "density" else name + "_g", err, out)
    compression = float(np.sqrt(np.mean((rr - rho0) ** 2))) / rho0
    out["compression_rms"] = compression
    out["density_vs_compression"] = out["density_rms"] / compression if compression > 0 else math.nan
    if near is not None:
        near = np.asarray(near, bool)[alive]
        out["wall_particles"] = int(near.sum())
        for region, mask in (("wall", near), ("inside", ~near)):
            for name, err in (("density", errs["density"]), ("total_g", errs["total"])):
                e = err[mask]
                out[f"{name}_rms_{region}"] = float(np.sqrt(np.mean(e ** 2))) if len(e) else math.nan
    return out


def grid_at(params, n: int) -> tuple:
    """The grid "n" names for a state: n^3 on a cubic domain; otherwise the state's own
    grid scaled by n / 32 (the dam break: its own 480x80x24 at 32, 240x40x12 at 16)."""
    if len(set(params.domain)) == 1:
        return (n, n, n)
    grid = [max(4, round(c * n / 32)) for c in params.grid]
    grid[2] = max(4, 4 * round(grid[2] / 4))
    return tuple(grid)


def at_grid(params, n: int, **changes):
    """params at the grid n names (grid_at), with any other fields changed."""
    return params.replace(grid=grid_at(params, n), **changes)


def reference(state: State, params) -> dict:
    """Müller's direct sums on the state (cell list, exact neighbours), with the same
    static wall field as the GPU where params.walls is on."""
    return baseline.evaluate(state.position, state.velocity, params, state.alive, walls=_walls(params, state))


def _walls(params, state):
    if not getattr(params, "walls", False):
        return None
    from ..model.walls import wall_field
    return wall_field(params, state.obstacles)


def gpu_terms(state: State, params, ctx=None) -> dict:
    """Simulation.evaluate() on the state: density and the separate force terms."""
    import warnings
    from ..sim.simulation import Simulation
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # a dt warning says nothing about one evaluation
        sim = Simulation(params, state.position, state.velocity, state.alive, state.obstacles, ctx=ctx)
    try:
        return sim.evaluate()
    finally:
        sim.release()


def measure(state: State, params=None, ctx=None, ref=None) -> dict:
    """metrics() of the GPU on `state` at `params` (default: the state's), split at the
    walls; `ref` reuses direct sums already computed for these physics."""
    params = state.params if params is None else params
    ref = reference(state, params) if ref is None else ref
    near = wall_distance(state.position, params, state.obstacles) < WALL_BAND * params.h
    return metrics(gpu_terms(state, params, ctx), ref, params, state.alive, near)


# ---------------------------------------------------------------- states

def physics_key(params, extra="") -> str:
    """A hash of every Params field the direct sums depend on (GPU_ONLY left out; the
    grid stays: the wall field lives on it)."""
    fields = {k: v for k, v in dataclasses.asdict(params).items() if k not in GPU_ONLY}
    return hashlib.sha1(f"{sorted(fields.items())}|{extra}".encode()).hexdigest()[:16]


def cache_dir(path=None) -> Path:
    """Where direct-sum states are kept: `path`, else $GLSPH_CACHE, else ~/.cache/glsph."""
    return Path(path or os.environ.get("GLSPH_CACHE") or Path.home() / ".cache" / "glsph")


def _cached(path: Path, key: str):
    if path.is_file():
        with np.load(path) as data:
            if str(data["key"]) == key:
                return {k: data[k] for k in data.files}
    return None


def _save(path: Path, **arrays):
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, write=lambda f: np.savez_compressed(f, **arrays), prefix="")


def direct_step(scene, x, v, alive, t, walls):
    """One step of the scene by the direct sums from time t, emission included. Returns
    position, velocity, alive and the step's density (0 where nothing was summed)."""
    p = scene.params
    if alive.any():
        r = baseline.step(x, v, alive, p, scene.obstacles, time=t, emit_times=scene.emit_time, walls=walls)
        return r["position"], r["velocity"], r["alive"], r["density"]
    # before the first emission: nothing to sum (the cell list needs a particle)
    x, v, alive = oracle.integrate(x, v, alive, np.zeros_like(x), p, scene.obstacles, None, t, scene.emit_time)
    return x, v, alive, np.zeros(len(x))


def direct_run(scene, steps, snapshots=(), log=None, damped=0, tau=0.05):
    """Step a scene by the direct sums (glsph.reference.baseline.step: emission, obstacles and the
    scene's wall field as on the GPU), the first `damped` steps' velocities damped as
    exp(-t / tau). Returns {step: (position, velocity, alive)} at each step of `snapshots`
    and at `steps`."""
    p = scene.params
    x, v = np.array(scene.position, np.float64), np.array(scene.velocity, np.float64)
    alive = np.array(scene.alive, bool)
    walls = _walls(p, scene)
    out, t0 = {}, time.perf_counter()
    for k in range(1, steps + 1):
        x, v, alive, _ = direct_step(scene, x, v, alive, (k - 1) * p.dt, walls)
        if k <= damped:
            v = v * math.exp(-p.dt / tau)
        if k in snapshots or k == steps:
            out[k] = (x.copy(), v.copy(), alive.copy())
        if log and (k % 100 == 0 or k == steps):
            log(f"  {scene.name} by the direct sums: step {k}/{steps}, {time.perf_counter() - t0:.0f} s")
    return out


def start_key(scene) -> str:
    """"" for a scene built from its description alone; for one with a block settled from a
    file, a hash of its start, so that settling the file again (scripts/settle_dambreak.py)
    does not reuse the direct-sum runs from the old one."""
    if not any("settled" in b for b in scene.spec.get("block", ())):
        return ""
    return "|" + hashlib.sha1(np.ascontiguousarray(scene.position, np.float64).tobytes()).hexdigest()[:16]


def paper_tank_spec() -> dict:
    """The tank as the paper's regime had it, the accuracy study's state near rest: a pool 0.3 m
    deep in a 1 m box, 2400 particles 0.05 apart on the lattice, h = 0.2 (4 spacings) on 32^3,
    the paper cup's model (builtin.PAPER_MODEL) and a numerical viscosity of 0.2."""
    from ..sim.builtin import PAPER_MODEL
    return {"name": "paper-tank", "description": "the tank in the paper's regime: h = 0.2 = 4 spacings on 32^3",
            "params": {"n": 32, "h": 0.2, "mass": 0.05 ** 3, "rest_density": 1.0, "gas_constant": 400.0,
                       "viscosity": 0.2, "dt": 0.0015, **PAPER_MODEL},
            "block": [{"lo": [0.0, 0.0, 0.0], "hi": [1.0, 0.3, 1.0], "spacing": 0.05}],
            "camera": {"eye": [0.5, 1.0, 2.3], "target": [0.5, 0.2, 0.5], "fov": 40.0}}


def state_scene(name):
    """The scene behind an accuracy state: the paper's cup and tank for "cup" and "tank" (the
    study's Pareto axis and Figure 4 stand on the paper's regime); "pool", the built-in tank (the
    liquid model at 2.4 spacings) from its lattice, not the start the GPU settled; else the
    built-in scene."""
    from ..sim.builtin import SCENES
    from ..sim.scenes import build_scene, load_scene
    if name == "tank":
        return build_scene(paper_tank_spec())
    if name == "pool":
        spec = SCENES["tank"]()
        spec["block"][0].pop("settled")
        return build_scene({**spec, "name": "pool"})
    return load_scene("paper-cup" if name == "cup" else name)


def _scene_state(name, steps, snapshot, cache, log, damped=0, tau=POOL_TAU):
    """A built-in scene after `snapshot` of `steps` direct-sum steps (`damped` damped at tau), cached."""
    scene = state_scene(name)
    start = start_key(scene) + (f"|damped {damped} at {tau:g}" if damped else "")
    key = physics_key(scene.params, f"{name}|{steps}|{snapshot}|{len(scene.position)}{start}")
    path = cache_dir(cache) / f"{name}_direct_{snapshot}.npz"
    data = _cached(path, key)
    if data is None:
        runs = direct_run(scene, steps, {snapshot} | ({CUP_POUR} if name == "cup" else set()), log, damped, tau)
        for k, (x, v, a) in runs.items():
            kk = physics_key(scene.params, f"{name}|{steps}|{k}|{len(scene.position)}{start}")
            _save(cache_dir(cache) / f"{name}_direct_{k}.npz", key=kk, position=x, velocity=v, alive=a)
        x, v, a = runs[snapshot]
        data = {"position": x, "velocity": v, "alive": a}
    return State(name, scene.params, data["position"], data["velocity"], data["alive"].astype(bool),
                 scene.obstacles, f"{name} after {snapshot} steps of the direct sums")


def state_from_file(scene_name: str, path) -> State:
    """A state written by load_state (its .npz), read whatever its key: the particles stay
    a valid state to measure at the scene's current parameters (tests ship two)."""
    scene = state_scene(scene_name)
    with np.load(path) as data:
        x, v, a = data["position"], data["velocity"], data["alive"].astype(bool)
    return State(scene_name, scene.params, x, v, a, scene.obstacles, f"{scene_name} from {Path(path).name}")


def cloud_state(count: int = 2400) -> State:
    """A seeded random cloud in [0.25, 0.75]^3 at density ~1, random velocities, with
    surface tension (the only state that exercises the colour pass and f_s)."""
    rng = np.random.default_rng(SEED)
    x = rng.uniform(0.25, 0.75, (count, 3))
    v = rng.normal(0.0, 0.3, (count, 3))
    params = Params.create(n=32, h=0.2, mass=0.125 / count, rest_density=1.0, gas_constant=20.0,
                           viscosity=0.05, surface_tension=0.02, surface_threshold=0.5, dt=0.001, **PLAIN_MODEL)
    return State("cloud", params, x, v, np.ones(count, bool), (), "seeded uniform, surface tension on")


def block_dims(count: int) -> tuple:
    """Lattice (nx, ny, nz) of about `count` particles in the 17 x 12 x 12 proportions:
    2448 -> (17, 12, 12), 10108 -> (28, 19, 19)."""
    m = max(2, round(12 * (count / 2448) ** (1 / 3)))
    return max(2, round(count / (m * m))), m, m


def block_state(count: int = 2448, rest_density=1.0, gas_constant=20.0, spacing=0.04) -> State:
    """A dam-break block in the corner of a unit box: a lattice jittered by 5% of its
    spacing (seeded), at rest density, small random velocities (so viscosity is measured)."""
    nx, ny, nz = block_dims(count)
    s = spacing * 12 / ny
    rng = np.random.default_rng(SEED)
    axes = [(np.arange(c) + 0.5) * s for c in (nx, ny, nz)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    x = np.clip(x + rng.uniform(-0.05, 0.05, x.shape) * s, 0.0, 1.0)
    v = rng.normal(0.0, 0.1, x.shape)
    params = Params.create(n=32, h=0.2, mass=rest_density * s ** 3, rest_density=rest_density,
                           gas_constant=gas_constant, viscosity=0.05 * rest_density, dt=0.001, **PLAIN_MODEL)
    return State("block", params, x, v, np.ones(len(x), bool), (), f"{nx}x{ny}x{nz} lattice, spacing {s:.4f}")


def stiff_block() -> State:
    """The 2448-particle block at rho_0 = 1000, k = 1000 after STIFF_STEPS direct-sum steps:
    large pressures, a liquid far from any balance of the grid's."""
    b = block_state(2448, rest_density=1000.0, gas_constant=1000.0)
    x, v, a = b.position, b.velocity, b.alive
    for _ in range(STIFF_STEPS):
        r = baseline.step(x, v, a, b.params)
        x, v, a = r["position"], r["velocity"], r["alive"]
    return State("stiff_block", b.params, x, v, a, (), f"{b.note}, rho_0 = 1000, k = 1000, {STIFF_STEPS} steps")


def dambreak_state(cache=None, log=None) -> State:
    """The dam break at T = t sqrt(2 g / a) = DAMBREAK_T by the direct sums, cached."""
    from ..sim.scenes import load_scene
    from .validation import dambreak_geometry, time_scale
    scene = load_scene("dambreak")
    a, _, _ = dambreak_geometry(scene)
    steps = int(round(DAMBREAK_T / time_scale(gravity_unit(scene.params), a) / scene.params.dt))
    state = _scene_state("dambreak", steps, steps, cache, log)
    state.note = f"the dam break at T = {DAMBREAK_T:g} ({steps} steps of the direct sums)"
    return state


def load_state(name: str, cache=None, log=None) -> State:
    """One of STATES (direct-sum runs cached in cache_dir(cache))."""
    if name == "cup":
        return _scene_state("cup", CUP_SETTLE, CUP_SETTLE, cache, log)
    if name == "cup_pour":
        state = _scene_state("cup", CUP_SETTLE, CUP_POUR, cache, log)
        state.name, state.note = "cup_pour", f"the cup mid-pour, step {CUP_POUR} of the direct sums"
        return state
    if name == "tank":
        return _scene_state("tank", TANK_SETTLE, TANK_SETTLE, cache, log)
    if name == "pool":
        return _scene_state("pool", POOL_SETTLE, POOL_SETTLE, cache, log, damped=POOL_DAMPED)
    if name == "cloud":
        return cloud_state()
    if name == "dambreak":
        return dambreak_state(cache, log)
    if name == "stiff_block":
        return stiff_block()
    raise ValueError(f"unknown accuracy state {name!r}; known: {', '.join(STATES)}")
