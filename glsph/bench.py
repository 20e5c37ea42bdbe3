"""`glsph bench`: time per step against error, and the paper's Figure 4 (issue 4).

For a sweep of configurations this measures, on the same particle state,

- time: the whole step by wall clock (`Simulation.step(1)` then `ctx.finish()`),
  median over the timed steps after warm-up; and each pass by GL timer queries
  (`ctx.query(time=True)`): while the passes are timed, every public pass
  function of `glsph.passes` is wrapped, so whatever pass list `step()` runs
  is what gets measured, by name;
- error: the GPU's per-particle terms (`Simulation.evaluate`) against the float64
  direct sums (`glsph.oracle.evaluate`; above ORACLE_MAX particles the cell-list
  twin `glsph.baseline.evaluate`, tested equal to it; with `walls` on, both add
  the same static wall field as the GPU, glsph.walls): relative L2 over the
  alive particles, and the 99th percentile of the per-particle error
  |g_i - r_i| / max(|r_i|, rms_j |r_j|) (the floor keeps near-zero terms from
  dominating), for density, pressure, viscosity and surface force and the total
  acceleration; non-finite values in the fields, the terms and the state after
  the timed steps are counted (float16 overflow shows up there);
- the CPU baseline: `glsph.baseline.step` (plain numpy, float64, cell list) on
  the same state, so every row also reads as a speed ratio.

States: `cup` (the built-in scene poured and settled, cached in the output
folder as cup_settled_<steps>.npz), `tank` (the built-in scene as loaded), a
seeded random `cloud` with surface tension, and a seeded jittered `block` in a
unit box (the dam-break block of issue 4's table of CPU peers: 17x12x12 =
2448 particles at spacing 0.04, 28x19x19 = 10108 at 4x the density).

Outputs in --out: results.csv (one row per configuration), results.md (the
tables), bench_pareto.png (acceleration error against ms per step, the Pareto
front marked) and bench_figure4.png (FPS against particle count and kernel
radius). Drawn with pillow.
"""
from __future__ import annotations

import csv
import dataclasses
import functools
import hashlib
import json
import math
import os
import platform
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import baseline, oracle, passes
from .errors import GlsphError, ParameterError
from .params import Params
from .plot import INK, PAPER_INK, Axes, font, limits, shape_marker

PAPER_FPS = {16: 14.5, 32: 12.0, 64: 2.3}          # GeForce 6800 GT, the cup, 2400 particles, h = 0.2
PAPER_CARD = "GeForce 6800 GT"
GOAL_FACTOR = {16: 2.0, 32: 2.0, 64: 1.0}           # issue 4: 2x the paper at 16^3 and 32^3, 1x at 64^3
PEER_GOAL_MS = 174.0                                # Taichi CPU, 10 108 particles, h = 0.2 (issue 4)
# issue 4's CPU peers on this machine kind, median ms per step (quoted, not measured here)
PEERS = {
    "h = 0.2 (2448 particles)": {"Taichi 1.7.4 CPU": 13.7, "Warp 1.19 CPU": 52.5, "PySPH 1.0b2 OpenMP": 55,
                                 "numpy + cKDTree": 253},
    "h = 2.3 spacings (2448 particles)": {"Taichi 1.7.4 CPU": 6.6, "Warp 1.19 CPU": 8.1, "PySPH 1.0b2 OpenMP": 8.0,
                                          "SPlisHSPlasH 2.19": 2.6, "numpy + cKDTree": 13.6},
    "10 108 particles, h = 0.2": {"Taichi 1.7.4 CPU": 174, "Warp 1.19 CPU": 704, "PySPH 1.0b2 OpenMP": 643,
                                  "numpy + cKDTree": 4650},
}
# the core's switches that change speed but not the result; off = the paper's scheme
SPEED_SWITCHES = ("packed_density", "sized_sprites", "cull_empty_slabs", "mask_cells", "fuse_color_force")
# the paper's scheme = these off and its own summands: p(x_c) in the force field
PAPER_SUMMANDS = {"split_pressure": False}
ORACLE_MAX = 5000
SEED = 20050104
TERMS = (("density", "density"), ("pressure", "pressure_force"), ("viscosity", "viscosity_force"),
         ("surface", "surface_force"), ("acceleration", "acceleration"), ("force", "force_per_mass"))
# force_per_mass = acceleration - gravity = (f_p + f_v + f_s) / rho: the same difference as the
# acceleration's, relative to the SPH force instead of the total (which is near 0 for liquid at rest)
BLOCK_SPACING = 0.04           # 2448 particles: 17 x 12 x 12 at 0.04 (0.68 x 0.48 x 0.48)
H_REGIME_SPACINGS = 2.3        # issue 4's small-kernel regime: h = 2.3 spacings, about 46 neighbours

COLUMNS = (["group", "state", "particles", "n", "h", "h_dx", "neighbours_mean", "neighbours_max",
            "precision", "sampling", "self_correction", "split_pressure", "speedups", "ms_step", "ms_step_min", "fps", "steps_timed"]
           + ["ms_" + p for p in ("density", "color", "force", "integrate", "other")] + ["passes"]
           + ["fenced_" + p for p in ("density", "color", "force", "integrate", "other")]
           + [f"{t}_{m}" for t, _ in TERMS for m in ("l2", "p99")]
           + ["nonfinite", "reference", "baseline_ms", "speedup", "load", "note"])


# ---------------------------------------------------------------- states

@dataclass
class State:
    name: str
    params: Params
    position: np.ndarray
    velocity: np.ndarray
    alive: np.ndarray
    obstacles: tuple = ()
    note: str = ""


def settled_state(name: str, out: Path, settle: int, log=print) -> State:
    """A built-in scene after `settle` steps at its own parameters; cached in `out` as a
    .npz keyed by the scene (every parameter) and the step count."""
    from .scenes import load_scene
    from .simulation import Simulation
    scene = load_scene(name)
    key = hashlib.sha1(f"{scene.to_toml()}|{settle}".encode()).hexdigest()[:16]
    path = Path(out) / f"{name}_settled_{settle}.npz"
    note = f"settled {settle} steps"
    if path.is_file():
        with np.load(path) as data:
            if str(data["key"]) == key:
                return State(name, scene.params, data["position"], data["velocity"], data["alive"],
                             scene.obstacles, note)
    t0 = time.perf_counter()
    sim = Simulation.from_scene(name)
    sim.step(settle)
    r = sim.read_particles()
    sim.release()
    log(f"  settled {name}: {settle} steps in {time.perf_counter() - t0:.0f} s, "
        f"{int(r['alive'].sum())} of {len(r['alive'])} particles alive -> {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, key=key, position=r["position"], velocity=r["velocity"], alive=r["alive"])
    os.replace(tmp, path)
    return State(name, scene.params, r["position"], r["velocity"], r["alive"], scene.obstacles, note)


def cloud_state(count: int = 2400) -> State:
    """A seeded random cloud in [0.25, 0.75]^3 at density ~1, random velocities, with
    surface tension (the only state that exercises the colour pass and f_s)."""
    rng = np.random.default_rng(SEED)
    x = rng.uniform(0.25, 0.75, (count, 3))
    v = rng.normal(0.0, 0.3, (count, 3))
    params = Params.create(n=32, h=0.2, mass=0.125 / count, rest_density=1.0, gas_constant=20.0,
                           viscosity=0.05, surface_tension=0.02, surface_threshold=0.5, dt=0.001)
    return State("cloud", params, x, v, np.ones(count, bool), (), "seeded uniform, surface tension on")


def block_dims(count: int) -> tuple:
    """Lattice (nx, ny, nz) of about `count` particles in the 17 x 12 x 12 proportions:
    2448 -> (17, 12, 12), 10108 -> (28, 19, 19)."""
    m = max(2, round(12 * (count / 2448) ** (1 / 3)))
    return max(2, round(count / (m * m))), m, m


def block_state(count: int = 2448) -> State:
    """A dam-break block in the corner of a unit box: a lattice jittered by 5% of its
    spacing (seeded), density 1, small random velocities (so viscosity is measured)."""
    nx, ny, nz = block_dims(count)
    s = BLOCK_SPACING * 12 / ny
    rng = np.random.default_rng(SEED)
    axes = [(np.arange(c) + 0.5) * s for c in (nx, ny, nz)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    x = np.clip(x + rng.uniform(-0.05, 0.05, x.shape) * s, 0.0, 1.0)
    v = rng.normal(0.0, 0.1, x.shape)
    params = Params.create(n=32, h=0.2, mass=s ** 3, rest_density=1.0, gas_constant=20.0,
                           viscosity=0.05, dt=0.001)
    return State("block", params, x, v, np.ones(len(x), bool), (), f"{nx}x{ny}x{nz} lattice, spacing {s:.4f}")


# ---------------------------------------------------------------- the sweep

@dataclass(frozen=True)
class Case:
    """One configuration; None = the state's own value or the Params default."""
    state: str
    n: int = 32
    h: float | None = None
    count: int | None = None
    precision: str | None = None
    sampling: str | None = None
    self_correction: bool | None = None
    split_pressure: bool | None = None
    speedups: bool = True      # False: the paper's scheme (SPEED_SWITCHES off, PAPER_SUMMANDS)

    @property
    def physical(self) -> tuple:
        """What the float64 reference and the CPU baseline depend on."""
        return self.state, self.count, self.h


def sweep(quick: bool) -> dict:
    """Groups of cases (a case in several groups is measured once)."""
    knobs = ([dict(precision=p, sampling=s, self_correction=c)
              for p in ("float32", "float16") for s in ("exact", "hardware") for c in (False, True)]
             + [dict(split_pressure=False, self_correction=c) for c in (False, True)])   # p(x_c) in F
    grids = (16, 32, 64) if quick else (16, 32, 64, 128)
    fs = {f.name for f in dataclasses.fields(Params)}
    has_speedups = any(s in fs for s in SPEED_SWITCHES)
    small_h = round(H_REGIME_SPACINGS * BLOCK_SPACING, 6)
    groups = {"grid": [Case("cup", n) for n in grids]}
    if quick:
        groups["pareto"] = ([Case("cup", 32, **k) for k in knobs]
                            + [Case("cup", 16, self_correction=c) for c in (False, True)])
        groups["states"] = ([Case(s, 32, self_correction=c) for s in ("tank", "cloud") for c in (False, True)]
                            + [Case(s, 32, split_pressure=False) for s in ("tank", "cloud")])
        groups["h"] = [Case("cup", 32, h=h) for h in (0.1, 0.2, 0.3)]
        groups["count"] = [Case("block", 32, count=c) for c in (2448, 10108)]
        groups["regimes"] = [Case("block", 32, count=2448), Case("block", 32, h=small_h, count=2448),
                             Case("block", 32, count=10108)]
    else:
        groups["pareto"] = ([Case("cup", n, **k) for n in (16, 32, 64) for k in knobs]
                            + [Case("cup", 128, self_correction=c) for c in (False, True)])
        if has_speedups:
            groups["paper_scheme"] = [Case("cup", n, speedups=False) for n in (16, 32, 64)]
        groups["states"] = ([Case(s, n, self_correction=c) for s in ("tank", "cloud")
                             for n in (16, 32, 64) for c in (False, True)]
                            + [Case(s, 32, precision="float16") for s in ("tank", "cloud")]
                            + [Case(s, n, split_pressure=False) for s in ("tank", "cloud") for n in (32, 64)])
        groups["h"] = [Case("cup", 32, h=h) for h in (0.0625, 0.08, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3, 0.4)]
        groups["count"] = [Case("block", 32, count=c) for c in (600, 1200, 2448, 5000, 10108, 20000, 50000)]
        groups["regimes"] = ([Case("block", n, count=2448) for n in (16, 32, 64)]
                             + [Case("block", n, h=small_h, count=2448) for n in (32, 64)]
                             + [Case("block", n, count=10108) for n in (16, 32, 64)]
                             + [Case("block", 32, count=10108, split_pressure=False)])   # the split's gain
    return groups


@dataclass
class Settings:
    out: Path
    settle: int = 900              # the cup: poured (about 600 steps) and settled
    tank_settle: int = 300         # the tank: compressed under gravity (as loaded, clamp_pressure leaves p = 0)
    warmup: int = 2
    min_steps: int = 5
    max_steps: int = 40
    budget_s: float = 6.0          # wall-clock timing per case (as many steps as fit, within the bounds)
    baseline_budget_s: float = 3.0
    baseline: bool = True


# ---------------------------------------------------------------- measuring

def neighbours(x, h, sample=1000):
    """Mean and max neighbours within r < h (itself not counted), over a seeded sample
    of up to `sample` particles against all of them."""
    x = np.asarray(x, np.float64)
    pick = x if len(x) <= sample else x[np.random.default_rng(SEED).choice(len(x), sample, replace=False)]
    counts = np.zeros(len(pick), np.int64)
    for s in range(0, len(pick), 64):
        d = pick[s:s + 64, None, :] - x[None, :, :]
        counts[s:s + 64] = (np.einsum("ijk,ijk->ij", d, d) < h * h).sum(axis=1) - 1
    return float(counts.mean()), int(counts.max())


def rel_errors(got: dict, ref: dict, alive, gravity=(0.0, 0.0, 0.0)) -> dict:
    """Relative L2 over alive particles and the 99th percentile of the per-particle error
    |g_i - r_i| / max(|r_i|, rms |r|); NaN where the reference term is zero (absent)."""
    out = {}
    for short, key in TERMS:
        if key == "force_per_mass":
            g = np.asarray(got["acceleration"], np.float64)[alive] - gravity
            r = np.asarray(ref["acceleration"], np.float64)[alive] - gravity
        else:
            g = np.asarray(got[key], np.float64)[alive].reshape(int(alive.sum()), -1)
            r = np.asarray(ref[key], np.float64)[alive].reshape(int(alive.sum()), -1)
        norm = np.linalg.norm(r)
        if norm == 0.0:
            out[f"{short}_l2"] = out[f"{short}_p99"] = math.nan
            continue
        with np.errstate(invalid="ignore", over="ignore"):
            diff = np.linalg.norm(g - r, axis=1)
            size = np.linalg.norm(r, axis=1)
            floor = norm / math.sqrt(len(r))
            out[f"{short}_l2"] = float(np.linalg.norm(diff) / norm) if np.isfinite(diff).all() else math.inf
            out[f"{short}_p99"] = (float(np.percentile(diff / np.maximum(size, floor), 99))
                                   if np.isfinite(diff).all() else math.inf)
    return out


class PassTimer:
    """While active, the public pass functions of glsph.passes are wrapped. GL timer
    queries do not nest, so `trace()` first runs one step recording which pass calls
    which; afterwards only the leaves (passes that call no other pass) are timed, each
    in a GL timer query named after it, and a pass that only calls others is timed
    through them."""

    def __init__(self, ctx, fenced=False):
        self.ctx = ctx
        # fenced: each leaf by wall clock between two ctx.finish() instead of a timer query.
        # A deferred renderer (llvmpipe) runs queued draws when something waits on them, so
        # its timer queries can charge one pass for another's work; fencing cannot.
        self.fenced = fenced
        self.pool = []
        self.pending = []          # (name, query) of the current step
        self.stack = []
        self.parents = set()       # passes seen calling another pass
        self.tracing = False
        self.saved = {}

    def _wrap(self, name, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            if self.tracing or name in self.parents:
                if self.stack:
                    self.parents.add(self.stack[-1])
                self.stack.append(name)
                try:
                    return fn(*args, **kwargs)
                finally:
                    self.stack.pop()
            if self.fenced:
                self.ctx.finish()
                t0 = time.perf_counter()
                try:
                    return fn(*args, **kwargs)
                finally:
                    self.ctx.finish()
                    self.pending.append((name, 1e3 * (time.perf_counter() - t0)))
            query = self.pool.pop() if self.pool else self.ctx.query(time=True)
            try:
                with query:
                    return fn(*args, **kwargs)
            finally:
                self.pending.append((name, query))
        return timed

    def __enter__(self):
        import inspect
        for name, fn in vars(passes).items():
            if (inspect.isfunction(fn) and fn.__module__ == passes.__name__ and not name.startswith("_")
                    and name != "evaluate" and list(inspect.signature(fn).parameters)[:1] == ["pipe"]):
                self.saved[name] = fn
                setattr(passes, name, self._wrap(name, fn))
        return self

    def __exit__(self, *exc):
        for name, fn in self.saved.items():
            setattr(passes, name, fn)
        self.saved.clear()

    def trace(self, step):
        self.tracing = True
        try:
            step()
        finally:
            self.tracing = False

    def collect(self) -> dict:
        """Milliseconds per pass name for the passes run since the last collect."""
        ms = {}
        for name, query in self.pending:
            if isinstance(query, float):
                ms[name] = ms.get(name, 0.0) + query
                continue
            ms[name] = ms.get(name, 0.0) + query.elapsed / 1e6
            self.pool.append(query)
        self.pending.clear()
        return ms


def time_simulation(sim, settings: Settings) -> dict:
    """Median wall-clock ms per step and median GL-timer ms per pass."""
    ctx = sim.ctx
    sim.step(settings.warmup)
    ctx.finish()
    t0 = time.perf_counter()
    sim.step(1)
    ctx.finish()
    first = time.perf_counter() - t0
    steps = int(min(settings.max_steps, max(settings.min_steps, settings.budget_s / 2 / max(first, 1e-4))))
    wall = []
    for _ in range(steps):
        t0 = time.perf_counter()
        sim.step(1)
        ctx.finish()
        wall.append(1e3 * (time.perf_counter() - t0))
    medians = {}
    for fenced in (False, True):
        per_pass = {}
        with PassTimer(ctx, fenced) as timer:
            timer.trace(lambda: sim.step(1))
            for _ in range(max(3, steps // 2)):
                sim.step(1)
                for name, ms in timer.collect().items():
                    per_pass.setdefault(name, []).append(ms)
        medians[fenced] = {name: statistics.median(v) for name, v in per_pass.items()}
    return {"ms_step": statistics.median(wall), "ms_step_min": min(wall), "steps_timed": steps,
            "passes": medians[False], "fenced": medians[True]}


def _nonfinite(*arrays) -> int:
    return int(sum(np.size(a) - np.count_nonzero(np.isfinite(a)) for a in arrays if a is not None))


def case_params(case: Case, state: State) -> Params:
    changes = {"n": case.n}
    for name in ("h", "precision", "sampling", "self_correction", "split_pressure"):
        if getattr(case, name) is not None:
            changes[name] = getattr(case, name)
    if not case.speedups:
        fields = {f.name for f in dataclasses.fields(Params)}
        changes.update({s: False for s in SPEED_SWITCHES if s in fields})
        changes.update({k: v for k, v in PAPER_SUMMANDS.items() if k in fields})
    return state.params.replace(**changes)


class Bench:
    def __init__(self, settings: Settings, log=print):
        from .context import get_context
        self.settings = settings
        self.log = log
        self.ctx = get_context()
        self.states = {}
        self.references = {}
        self.baselines = {}
        self.neighbour_stats = {}

    def state(self, case: Case) -> State:
        key = (case.state, case.count)
        if key not in self.states:
            if case.state == "cup":
                self.states[key] = settled_state("cup", self.settings.out, self.settings.settle, self.log)
            elif case.state == "tank":
                self.states[key] = settled_state("tank", self.settings.out, self.settings.tank_settle, self.log)
            elif case.state == "cloud":
                self.states[key] = cloud_state(case.count or 2400)
            elif case.state == "block":
                self.states[key] = block_state(case.count or 2448)
            else:
                raise ParameterError(f"unknown bench state {case.state!r}")
        return self.states[key]

    def walls(self, case: Case, state: State, params: Params):
        """The static wall field when params.walls is on (glsph.walls), else None: the
        reference and the baseline add it as the GPU does. It depends on the grid."""
        if not getattr(params, "walls", False):
            return None
        key = ("walls", case.state, case.count, params.h, params.grid)
        if key not in self.references:
            from .walls import wall_field
            self.references[key] = wall_field(params, state.obstacles)
        return self.references[key]

    def reference(self, case: Case, state: State, params: Params):
        walls = self.walls(case, state, params)
        key = case.physical + ((params.grid,) if walls is not None else ())
        if key not in self.references:
            alive = state.alive
            which = oracle.evaluate if alive.sum() <= ORACLE_MAX else baseline.evaluate
            kw = {"walls": walls} if walls is not None else {}
            self.references[key] = (which(state.position, state.velocity, params, alive, **kw),
                                    ("oracle" if which is oracle.evaluate else "cell-list")
                                    + (" + walls" if walls is not None else ""))
        if case.physical not in self.neighbour_stats:
            self.neighbour_stats[case.physical] = neighbours(state.position[state.alive], params.h)
        return self.references[key]

    def baseline_ms(self, case: Case, state: State, params: Params) -> float:
        walls = self.walls(case, state, params)
        key = case.physical + ((params.grid,) if walls is not None else ())
        if key not in self.baselines:
            kw = {"walls": walls} if walls is not None else {}
            times = []
            while True:
                t0 = time.perf_counter()
                baseline.step(state.position, state.velocity, state.alive, params, state.obstacles, **kw)
                times.append(1e3 * (time.perf_counter() - t0))
                if len(times) >= 5 or sum(times) > 1e3 * self.settings.baseline_budget_s:
                    break
            self.baselines[key] = statistics.median(times)
        return self.baselines[key]

    def resolve(self, case: Case):
        """(state, params or None, note): the concrete configuration of a case."""
        state = self.state(case)
        try:
            return state, case_params(case, state), ""
        except ParameterError as exc:
            return state, None, f"skipped: {exc}"

    def measure(self, case: Case) -> dict:
        import warnings
        from .simulation import Simulation
        state, params, note = self.resolve(case)
        row = {"state": case.state, "n": case.n, "speedups": case.speedups, "note": note}
        if params is None:
            return row
        alive = np.asarray(state.alive, bool)
        row.update(particles=int(alive.sum()), h=params.h, h_dx=params.h / params.dx,
                   precision=params.precision, sampling=params.sampling,
                   self_correction=params.self_correction, split_pressure=params.split_pressure)
        ref, row["reference"] = self.reference(case, state, params)
        row["neighbours_mean"], row["neighbours_max"] = self.neighbour_stats[case.physical]
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                sim = Simulation(params, state.position, state.velocity, alive, state.obstacles, ctx=self.ctx)
        except GlsphError as exc:
            row["note"] = f"skipped: {exc}"
            return row
        notes = [str(w.message).split(";")[0] for w in caught]
        try:
            got = sim.evaluate()
            fields = sim.read_fields()
            row.update(rel_errors(got, ref, alive, np.asarray(params.gravity)))
            bad = _nonfinite(*got.values(), *fields.values())
            timing = time_simulation(sim, self.settings)
            after = sim.read_particles()
            bad += _nonfinite(after["position"], after["velocity"])
        finally:
            sim.release()
        row["nonfinite"] = bad
        row["ms_step"] = timing["ms_step"]
        row["ms_step_min"] = timing["ms_step_min"]
        row["load"] = os.getloadavg()[0]          # other work on the machine shows up in the times
        row["fps"] = 1e3 / timing["ms_step"]
        row["steps_timed"] = timing["steps_timed"]
        known = ("density", "color", "force", "integrate")
        for prefix, ms in (("ms_", timing["passes"]), ("fenced_", timing["fenced"])):
            for name in known:
                row[prefix + name] = ms.get(name, math.nan)
            row[prefix + "other"] = sum(t for name, t in ms.items() if name not in known)
        row["passes"] = " ".join(f"{name}={ms:.3g}" for name, ms in timing["passes"].items())
        if any(name not in known for name in timing["passes"]):
            notes.append("other passes: " + ", ".join(sorted(set(timing["passes"]) - set(known))))
        row["note"] = "; ".join(notes)
        if self.settings.baseline:
            row["baseline_ms"] = self.baseline_ms(case, state, params)
            row["speedup"] = row["baseline_ms"] / row["ms_step"]
        return row


def run(groups: dict, settings: Settings, log=print, command: str = "") -> list:
    """Measure every case of `groups`, write the outputs into settings.out, return the rows."""
    out = Path(settings.out)
    out.mkdir(parents=True, exist_ok=True)
    bench = Bench(settings, log)
    info = machine(bench.ctx)
    log(f"renderer: {info['renderer']} | {info['version']} | {info['cpus']} CPUs | {info['python']}")
    t_start = time.perf_counter()
    membership = {}            # one measurement per concrete configuration, whichever groups name it
    for group, cases in groups.items():
        for case in cases:
            state, params, _ = bench.resolve(case)
            key = (case.state, case.count, params) if params is not None else case
            entry = membership.setdefault(key, [case, []])
            entry[1].append(group)
    rows = []
    for k, (case, names) in enumerate(membership.values(), 1):
        t0 = time.perf_counter()
        row = bench.measure(case)
        row["group"] = "+".join(names)
        rows.append(row)
        log(f"[{k}/{len(membership)}] {describe(row)}  ({time.perf_counter() - t0:.0f} s)")
    elapsed = time.perf_counter() - t_start
    write_csv(rows, out / "results.csv")
    (out / "machine.json").write_text(json.dumps({"info": info, "command": command, "elapsed": elapsed}, indent=1))
    write_outputs(rows, out, info, command, elapsed, log)
    log(f"wrote {out / 'results.csv'}, results.md, bench_pareto.png, bench_figure4.png in {elapsed:.0f} s")
    return rows


def write_outputs(rows, out: Path, info: dict, command: str = "", elapsed=None, log=print):
    """results.md and the two plots from the rows (as measured, or read back from results.csv)."""
    (out / "results.md").write_text(report(rows, info, command, elapsed))
    try:
        plot_pareto(rows, out / "bench_pareto.png", info)
        plot_figure4(rows, out / "bench_figure4.png", info)
    except Exception as exc:  # a plot is a convenience; the numbers are already written
        log(f"glsph: warning: plot failed: {exc}")


def rebuild(out: Path, log=print):
    """Write results.md and the plots again from out/results.csv and out/machine.json."""
    out = Path(out)
    meta = json.loads((out / "machine.json").read_text())
    write_outputs(read_csv(out / "results.csv"), out, meta["info"], meta.get("command", ""), meta.get("elapsed"), log)
    log(f"rewrote {out / 'results.md'}, bench_pareto.png, bench_figure4.png from results.csv")


def _source() -> str:
    """The git commit the code came from (+ "dirty" with uncommitted changes), or $GLSPH_COMMIT."""
    import subprocess
    root = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if head.returncode == 0:
            dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=10).stdout.strip()
            return head.stdout.strip() + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return os.environ.get("GLSPH_COMMIT", "unknown")


def machine(ctx) -> dict:
    from . import __version__
    info = ctx.info
    return {"renderer": info.get("GL_RENDERER", "?"), "vendor": info.get("GL_VENDOR", "?"),
            "version": info.get("GL_VERSION", "?"), "cpus": os.cpu_count(),
            "python": f"Python {platform.python_version()}, numpy {np.__version__}",
            "glsph": f"{__version__} ({_source()})", "date": time.strftime("%Y-%m-%d %H:%M")}


def describe(row: dict) -> str:
    if "ms_step" not in row:
        return f"{row['state']} n={row['n']}: {row.get('note', '')}"
    knobs = (f"{row['precision']} {row['sampling']} corr={'on' if row['self_correction'] else 'off'}"
             + ("" if _split(row) else " p(x_c)")
             + ("" if row["speedups"] else " paper-scheme"))
    text = (f"{row['state']} N={row['particles']} n={row['n']} h={row['h']:g} {knobs}: "
            f"{row['ms_step']:.1f} ms/step, accel L2 {_fmt(row.get('acceleration_l2'))}, "
            f"density L2 {_fmt(row.get('density_l2'))}")
    if row.get("nonfinite"):
        text += f", {row['nonfinite']} non-finite"
    if "speedup" in row:
        text += f", numpy {row['baseline_ms']:.0f} ms ({row['speedup']:.1f}x)"
    return text


# ---------------------------------------------------------------- outputs

def write_csv(rows: list, path: Path):
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: _csv(row.get(k)) for k in COLUMNS})
    os.replace(tmp, path)


def _csv(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else float.__repr__(value)   # round-trips exactly: --report-only == the run
    return value


def read_csv(path) -> list:
    """Rows of results.csv with numbers and booleans back as Python values."""
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for k, v in raw.items():
                if v in ("True", "False"):
                    row[k] = v == "True"
                elif v == "":
                    continue
                else:
                    try:
                        row[k] = int(v) if k in ("particles", "n", "steps_timed", "nonfinite") else float(v)
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows


def _fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if abs(value) >= 0.1:
        return f"{100 * value:.1f}%" if value < 10 else f"{value:.3g}"
    return f"{100 * value:.{digits}g}%"


def _ms(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.1f}" if value < 1000 else f"{value:.0f}"


def _table(headers, lines) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out) + "\n"


def _in(row, group):
    return group in row.get("group", "").split("+") and "ms_step" in row


def _split(row) -> bool:
    return row.get("split_pressure", True)    # rows of runs before the switch: treat as the default


def _knobs(row):
    return (f"{row['precision']}, {row['sampling']}, corr {'on' if row['self_correction'] else 'off'}, "
            f"{'p_i split' if _split(row) else 'p(x_c)'}")


def pareto_front(rows: list, error="acceleration_l2") -> list:
    """The rows no other row beats in both ms per step and `error` (lower is better)."""
    ok = [r for r in rows if "ms_step" in r and math.isfinite(r.get(error, math.nan))]
    ok.sort(key=lambda r: (r["ms_step"], r[error]))
    front, best = [], math.inf
    for r in ok:
        if r[error] < best:
            front.append(r)
            best = r[error]
    return front


def report(rows: list, info: dict, command: str = "", elapsed: float | None = None) -> str:
    """results.md: every table of the run."""
    md = [f"# glsph bench\n\nRenderer: **{info['renderer']}** ({info['vendor']}, {info['version']}), "
          f"{info['cpus']} CPUs; {info['python']}; glsph {info['glsph']}; {info['date']}"
          + (f"; {elapsed / 60:.1f} min" if elapsed else "") + ".\n"]
    if command:
        md.append(f"Command: `{command}`\n")
    loads = [r["load"] for r in rows if "load" in r]
    if loads:
        md.append(f"1-minute load average while measuring: {min(loads):.1f} to {max(loads):.1f} "
                  f"({info['cpus']} CPUs: above {info['cpus']}, other work competed for them and the "
                  "times are inflated; `min` columns are the fastest step).\n")
    md.append("Times: median ms per step by wall clock (`step(1)` + `ctx.finish()`); per pass the median of "
              "GL timer queries and (`fenced_*` columns; the grid table shows both) of wall clock between two `ctx.finish()`: "
              "llvmpipe runs queued draws when something waits on them, so its timer queries can charge "
              "one pass with another's work. Errors: per particle against the float64 direct sums on the same state; "
              "L2 = relative L2 over particles, p99 = 99th percentile of |g - r| / max(|r|, rms |r|). "
              "`numpy` = glsph.baseline (cell list, float64) on the same state; `x` = its time / glsph's.\n")

    grid = sorted((r for r in rows if _in(r, "grid")), key=lambda r: r["n"])
    if grid:
        md.append("## The paper's cup at three grid sizes (2400 particles, h = 0.2)\n")
        lines = []
        for r in grid:
            paper = PAPER_FPS.get(r["n"])
            goal = GOAL_FACTOR.get(r["n"])
            met = "-" if paper is None else ("yes" if r["fps"] >= goal * paper else "no")
            lines.append([f"{r['n']}^3", *(f"{_ms(r.get('ms_' + p))} / {_ms(r.get('fenced_' + p))}"
                                           for p in ("density", "color", "force", "integrate", "other")),
                          _ms(r["ms_step"]), _ms(r.get("ms_step_min")),
                          f"{r['fps']:.1f}",
                          paper if paper else "-", f"{r['fps'] / paper:.1f}x" if paper else "-",
                          f"{goal:g}x: {met}" if paper else "-", _fmt(r.get("acceleration_l2")),
                          _fmt(r.get("force_l2")),
                          _ms(r.get("baseline_ms")), f"{r['speedup']:.1f}x" if "speedup" in r else "-"])
        md.append(_table(["grid", *(f"{p} query / fenced" for p in ("density", "color", "force", "integrate",
                                                                     "other")), "full step ms", "min", "FPS",
                          f"paper FPS ({PAPER_CARD})", "ratio", "goal", "accel L2", "force/mass L2", "numpy ms", "x"],
                         lines))
        paper_scheme = {r["n"]: r for r in rows if _in(r, "paper_scheme")}
        if paper_scheme:
            md.append("\nThe paper's scheme: its summands (p(x_c) in the force field) and the core's speed "
                      "switches off (" + ", ".join(SPEED_SWITCHES) + " where present):\n")
            lines = [[f"{n}^3", _ms(r["ms_step"]), f"{r['fps']:.1f}",
                      next((f"{r['ms_step'] / g['ms_step']:.1f}x" for g in grid if g["n"] == n), "-"),
                      _fmt(r.get("acceleration_l2"))] for n, r in sorted(paper_scheme.items())]
            md.append(_table(["grid", "ms/step", "FPS", "speed-up of the defaults", "accel L2"], lines))

    count = sorted((r for r in rows if _in(r, "count")), key=lambda r: r["particles"])
    if count:
        md.append("\n## Figure 4, top: FPS against particle count (block, 32^3, h = 0.2)\n")
        lines = [[r["particles"], f"{r['neighbours_mean']:.0f} / {r['neighbours_max']:.0f}", _ms(r["ms_step"]),
                  f"{r['fps']:.2f}", _fmt(r.get("density_l2")), _fmt(r.get("acceleration_l2")),
                  _ms(r.get("baseline_ms")), f"{r['speedup']:.1f}x" if "speedup" in r else "-"] for r in count]
        md.append(_table(["particles", "neighbours mean / max", "ms/step", "FPS", "density L2", "accel L2",
                          "numpy ms", "x"], lines))

    hs = sorted((r for r in rows if _in(r, "h")), key=lambda r: r["h"])
    if hs:
        md.append("\n## Figure 4, bottom: FPS against kernel radius (settled cup, 2400 particles, 32^3)\n")
        lines = [[f"{r['h']:g}", f"{r['h_dx']:.1f}", f"{r['neighbours_mean']:.0f}", _ms(r["ms_step"]),
                  f"{r['fps']:.1f}", _fmt(r.get("density_l2")), _fmt(r.get("acceleration_l2")),
                  _fmt(r.get("force_l2")), _ms(r.get("baseline_ms")),
                  f"{r['speedup']:.1f}x" if "speedup" in r else "-"] for r in hs]
        md.append(_table(["h", "h/dx", "neighbours", "ms/step", "FPS", "density L2", "accel L2", "force/mass L2",
                          "numpy ms", "x"], lines))

    regimes = [r for r in rows if _in(r, "regimes")]
    if regimes:
        md.append("\n## Issue 4's regimes: glsph against numpy measured here and the CPU peers quoted in the issue\n")
        lines = []
        for r in sorted(regimes, key=lambda r: (r["particles"], -r["h"], r["n"])):
            name = _regime(r)
            peers = PEERS.get(_regime(r, form=False), {})
            fastest = min(peers.items(), key=lambda kv: kv[1]) if peers else None
            lines.append([name, f"{r['neighbours_mean']:.0f} / {r['neighbours_max']:.0f}", f"{r['n']}^3",
                          f"{r['h_dx']:.1f}", _ms(r["ms_step"]), _fmt(r.get("density_l2")),
                          _fmt(r.get("acceleration_l2")), _ms(r.get("baseline_ms")),
                          f"{r['speedup']:.1f}x" if "speedup" in r else "-",
                          f"{fastest[0]} {fastest[1]:g}" if fastest else "-",
                          f"{fastest[1] / r['ms_step']:.2f}x" if fastest else "-"])
        md.append(_table(["regime", "neighbours mean / max", "grid", "h/dx", "glsph ms", "density L2", "accel L2",
                          "numpy ms (here)", "x numpy", "fastest peer ms (issue)", "x peer"], lines))
        md.append("\nThe peers' full table (issue 4, median ms per step on this machine kind):\n")
        names = sorted({p for v in PEERS.values() for p in v})
        md.append(_table(["regime"] + names, [[k] + [v.get(p, "not run") for p in names] for k, v in PEERS.items()]))

    pareto = [r for r in rows if _in(r, "pareto")]
    if pareto:
        front = {id(r) for r in pareto_front(pareto)}
        md.append("\n## Error against time: the settled cup (2400 particles, h = 0.2), every knob\n")
        md.append("`*` marks the Pareto front of (ms/step, acceleration L2).\n")
        lines = []
        for r in sorted(pareto, key=lambda r: (r["n"], r["precision"], r["sampling"], _split(r), r["self_correction"])):
            lines.append([("* " if id(r) in front else "") + f"{r['n']}^3", _knobs(r), _ms(r["ms_step"]),
                          *(f"{_fmt(r.get(t + '_l2'))} / {_fmt(r.get(t + '_p99'))}"
                            for t in ("density", "pressure", "viscosity", "acceleration", "force")),
                          r.get("nonfinite", 0)])
        md.append(_table(["grid", "precision, sampling, correction, pressure", "ms/step", "density L2 / p99",
                          "pressure L2 / p99", "viscosity L2 / p99", "accel L2 / p99", "force/mass L2 / p99",
                          "non-finite"], lines))
        md.append("\n" + summary(rows) + "\n")

    states = [r for r in rows if _in(r, "states")]
    if states:
        md.append("\n## The other states (defaults, correction off / on, p(x_c) in F)\n")
        lines = []
        for r in sorted(states, key=lambda r: (r["state"], r["n"], r["precision"], _split(r), r["self_correction"])):
            lines.append([r["state"], r["particles"], f"{r['n']}^3", _knobs(r), _ms(r["ms_step"]),
                          *(f"{_fmt(r.get(t + '_l2'))} / {_fmt(r.get(t + '_p99'))}" for t, _ in TERMS),
                          r.get("nonfinite", 0)])
        md.append(_table(["state", "particles", "grid", "precision, sampling, correction, pressure", "ms/step",
                          *(f"{t} L2 / p99" for t, _ in TERMS), "non-finite"], lines))

    skipped = [r for r in rows if "ms_step" not in r]
    if skipped:
        md.append("\nNot measured: " + "; ".join(f"{r['state']} n={r['n']}: {r['note']}" for r in skipped) + "\n")
    return "\n".join(md)


def _regime(r, form=True) -> str:
    """The regime's name as PEERS keys it; form: add ", p(x_c)" to rows without the split."""
    form = "" if _split(r) or not form else ", p(x_c)"
    if r["particles"] > 5000:
        return f"{r['particles']:,}".replace(",", " ") + f" particles, h = {r['h']:g}" + form
    if abs(r["h"] - 0.2) < 1e-9:
        return f"h = 0.2 ({r['particles']} particles){form}"
    return f"h = {H_REGIME_SPACINGS:g} spacings ({r['particles']} particles){form}"


def _versus(a: dict, b: dict) -> str:
    """What changing configuration a into b does to the errors and the time."""
    ea, eb = a["acceleration_l2"], b["acceleration_l2"]
    change = (f"{ea / eb:.2f}x lower" if eb <= ea else f"{eb / ea:.2f}x higher") if ea > 0 and eb > 0 else "-"
    return (f"acceleration L2 {_fmt(ea)} -> {_fmt(eb)} ({change}), "
            f"pressure {_fmt(a['pressure_l2'])} -> {_fmt(b['pressure_l2'])}, density {_fmt(a['density_l2'])} -> "
            f"{_fmt(b['density_l2'])}; time {a['ms_step']:.1f} -> {b['ms_step']:.1f} ms")


def summary(rows: list) -> str:
    """The sentences the issue asks for: the default's error at 32^3, what the correction
    buys, what float16 costs, which configurations are on the Pareto front."""
    pareto = [r for r in rows if _in(r, "pareto")]
    by = {(r["n"], r["precision"], r["sampling"], r["self_correction"], _split(r)): r for r in pareto}
    defaults = Params()
    lines = []
    d = by.get((32, defaults.precision, defaults.sampling, defaults.self_correction, defaults.split_pressure))
    if d:
        lines.append(f"- Default configuration at 32^3 ({_knobs(d)}): acceleration error {_fmt(d['acceleration_l2'])} "
                     f"(L2), {_fmt(d['acceleration_p99'])} (p99); density {_fmt(d['density_l2'])}; "
                     f"{d['ms_step']:.1f} ms/step.")
    for n in sorted({r["n"] for r in pareto}):
        off, on = by.get((n, "float32", "exact", False, True)), by.get((n, "float32", "exact", True, True))
        if off and on:
            lines.append(f"- Self-correction at {n}^3 (float32, exact, p_i split): " + _versus(off, on) + ".")
    for n in sorted({r["n"] for r in pareto}):
        for corr in (False, True):
            a, b = by.get((n, "float32", "exact", corr, False)), by.get((n, "float32", "exact", corr, True))
            if a and b:
                lines.append(f"- p_i split out of the force field at {n}^3 (float32, exact, corr "
                             f"{'on' if corr else 'off'}): " + _versus(a, b) + ".")
    for n in sorted({r["n"] for r in pareto}):
        for corr in (False, True):
            a, b = by.get((n, "float32", "exact", corr, True)), by.get((n, "float16", "exact", corr, True))
            if a and b:
                lines.append(f"- float16 at {n}^3 (exact, corr {'on' if corr else 'off'}): " + _versus(a, b)
                             + f", {b.get('nonfinite', 0)} non-finite values.")
    front = pareto_front(pareto)
    if front:
        lines.append("- Pareto front (ms/step, acceleration L2): " + "; ".join(
            f"{r['n']}^3 {_knobs(r)} {r['ms_step']:.1f} ms {_fmt(r['acceleration_l2'])}" for r in front) + ".")
    return "\n".join(lines)


# ---------------------------------------------------------------- plots (pillow)

GRID_COLORS = {16: (31, 119, 180), 32: (44, 160, 44), 64: (255, 127, 14), 128: (148, 103, 189)}


SHAPES = {("float32", "exact"): "o", ("float32", "hardware"): "s", ("float16", "exact"): "^",
          ("float16", "hardware"): "d"}


def plot_pareto(rows, path, info):
    from PIL import Image
    pts = [r for r in rows if _in(r, "pareto") and math.isfinite(r.get("acceleration_l2", math.nan))]
    if not pts:
        return
    image = Image.new("RGB", (980, 640), "white")
    ax = Axes(image, (110, 60, 710, 560), limits([r["ms_step"] for r in pts], True),
              limits([r["acceleration_l2"] for r in pts], True),
              title="settled cup, 2400 particles, h = 0.2: error against time",
              xlabel="ms per step (wall clock, median)", ylabel="acceleration error (relative L2)")
    front = pareto_front(pts)
    ax.line([(r["ms_step"], r["acceleration_l2"]) for r in front], (120, 120, 120), width=3)
    for r in pts:
        ax.marker(r["ms_step"], r["acceleration_l2"], GRID_COLORS.get(r["n"], INK),
                  SHAPES.get((r["precision"], r["sampling"]), "o") if _split(r) else "x", filled=r["self_correction"])
    placed = []
    for r in front:
        px, py = ax.px(r["ms_step"], r["acceleration_l2"])
        ax.draw.ellipse((px - 9, py - 9, px + 9, py + 9), outline=INK, width=1)
        label = (f"{r['n']}^3{' corr' if r['self_correction'] else ''}{'' if _split(r) else ' p(x_c)'}"
                 f"{' f16' if r['precision'] == 'float16' else ''}{' hw' if r['sampling'] == 'hardware' else ''}")
        for dy in (-12, 16, -26, 30):        # first free spot beside the point, else no label
            box = ax.draw.textbbox((px + 12, py + dy), label, font=font(12), anchor="ld")
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed):
                placed.append(box)
                ax.text((px + 12, py + dy), label, anchor="ld", fill=(90, 90, 90), size=12)
                break
    # legend
    x, y = 720, 80
    ax.text((x, y), "grid", size=14)
    for n, color in GRID_COLORS.items():
        if any(r["n"] == n for r in pts):
            y += 22
            ax.draw.ellipse((x, y - 5, x + 10, y + 5), fill=color)
            ax.text((x + 18, y), f"{n}^3", anchor="lm")
    y += 34
    ax.text((x, y), "precision, sampling", size=14)
    for (prec, samp), shape in SHAPES.items():
        y += 22
        shape_marker(ax.draw, x + 5, y, shape, INK, filled=False)
        ax.text((x + 18, y), f"{prec}, {samp}", anchor="lm")
    y += 22
    shape_marker(ax.draw, x + 5, y, "x", INK, filled=False)
    ax.text((x + 18, y), "float32, exact, p(x_c) in F", anchor="lm")
    y += 34
    ax.text((x, y), "filled: self-correction on", anchor="lm")
    y += 20
    ax.text((x, y), "hollow: off", anchor="lm")
    y += 20
    ax.text((x, y), "ringed + grey line: Pareto front", anchor="lm")
    ax.text((480, 620), f"{info['renderer']}, {info['cpus']} CPUs", anchor="mm", fill=(90, 90, 90))
    image.save(path)


def plot_figure4(rows, path, info):
    from PIL import Image
    count = sorted((r for r in rows if _in(r, "count")), key=lambda r: r["particles"])
    hs = sorted((r for r in rows if _in(r, "h")), key=lambda r: r["h"])
    if not count and not hs:
        return
    image = Image.new("RGB", (1140, 520), "white")
    ours, paper = (44, 160, 44), PAPER_INK
    for k, (data, key, xlog, title, xlabel) in enumerate(
            ((count, "particles", True, "FPS against particle count (block, 32^3, h = 0.2)", "particles"),
             (hs, "h", False, "FPS against kernel radius (cup, 2400 particles, 32^3)", "kernel radius h"))):
        if not data:
            continue
        xs = [r[key] for r in data] + [2400 if key == "particles" else 0.2]
        ys = [r["fps"] for r in data] + [PAPER_FPS[32]]
        x0 = 110 + k * 560
        ax = Axes(image, (x0, 50, x0 + 430, 420), limits(xs, xlog), limits(ys, True), xlog=xlog, ylog=True,
                  title=title, xlabel=xlabel, ylabel="frames (steps) per second")
        ax.line([(r[key], r["fps"]) for r in data], ours)
        for r in data:
            ax.marker(r[key], r["fps"], ours)
        ax.marker(2400 if key == "particles" else 0.2, PAPER_FPS[32], paper, "s")
        if key == "particles":
            cup = [r for r in rows if _in(r, "grid") and r["n"] == 32]
            for r in cup:
                ax.marker(r["particles"], r["fps"], (31, 119, 180), "d")
    from PIL import ImageDraw
    d, lx = ImageDraw.Draw(image), 110
    for color, shape, label in ((ours, "o", f"glsph ({info['renderer']}, {info['cpus']} CPUs)"),
                                ((31, 119, 180), "d", "glsph, the settled cup at 32^3"),
                                (paper, "s", f"paper: the cup, 32^3, h = 0.2 ({PAPER_CARD})")):
        shape_marker(d, lx + 5, 497, shape, color)
        d.text((lx + 16, 497), label, fill=INK, font=font(), anchor="lm")
        lx += 330
    image.save(path)


# ---------------------------------------------------------------- command line

DESCRIPTION = ("Measure ms per step (wall clock and per pass by GL timer queries) and the error against the "
               "float64 direct sums over a sweep of grids, kernel radii, particle counts, precision, sampling "
               "and self-correction, beside a plain-numpy cell-list baseline; write DIR/results.csv, "
               "results.md, bench_pareto.png, bench_figure4.png.")


def add_parser(subparsers):
    return _options(subparsers.add_parser("bench", help="time per step against error; the paper's Figure 4",
                                           description=DESCRIPTION))


def _options(p):
    p.add_argument("--quick", action="store_true", help="a small sweep (under 3 minutes on llvmpipe, 2 cores)")
    p.add_argument("--out", type=Path, default=Path("bench"), metavar="DIR",
                   help="output folder (default ./bench); the settled cup is cached there")
    p.add_argument("--settle", type=int, default=900, metavar="STEPS",
                   help="steps the cup is poured and settled before it is measured (default 900)")
    p.add_argument("--budget", type=float, metavar="SECONDS",
                   help="wall-clock timing per configuration (default 6, --quick 2)")
    p.add_argument("--no-baseline", action="store_true", help="skip the numpy baseline")
    p.add_argument("--report-only", action="store_true",
                   help="measure nothing: rewrite results.md and the plots from DIR/results.csv")
    p.add_argument("--only", metavar="GROUPS", help="comma-separated groups of the sweep to run: grid, pareto, "
                   "paper_scheme, states, h, count, regimes (e.g. --only grid,regimes for the issue's goals)")
    return p


def run_command(args) -> int:
    if args.report_only:
        rebuild(args.out)
        return 0
    settings = Settings(out=args.out, settle=args.settle, baseline=not args.no_baseline,
                        budget_s=args.budget or (2.0 if args.quick else 6.0))
    if args.quick:
        settings.max_steps, settings.min_steps = 12, 4
        settings.baseline_budget_s = 1.0
    flags = [("--quick" if args.quick else ""), f"--out {args.out}",
             (f"--settle {args.settle}" if args.settle != 900 else ""),
             (f"--budget {args.budget:g}" if args.budget else ""), ("--no-baseline" if args.no_baseline else "")]
    groups = sweep(args.quick)
    if args.only:
        wanted = [g.strip() for g in args.only.split(",") if g.strip()]
        unknown = sorted(set(wanted) - set(groups))
        if unknown:
            raise ParameterError(f"--only: unknown group(s) {unknown}; this sweep has {sorted(groups)}")
        groups = {g: groups[g] for g in wanted}
        flags.append(f"--only {','.join(wanted)}")
    prefix = getattr(args, "command_prefix", "glsph bench")
    run(groups, settings, command=prefix + " " + " ".join(f for f in flags if f))
    return 0


def main(argv=None) -> int:
    """scripts/bench.py: the same command without the console entry point."""
    from .cli import Parser
    args = _options(Parser(prog="scripts/bench.py", description=DESCRIPTION)).parse_args(argv)
    args.command_prefix = "python3 scripts/bench.py"
    return run_command(args)
