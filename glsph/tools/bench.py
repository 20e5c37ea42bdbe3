"""`glsph bench`: time per step against error, and the paper's Figure 4.

For a sweep of configurations, on the same particle state: time (the whole step by
wall clock, median after warm-up; each pass by GL timer queries and by fenced wall
clock, glsph.tools.bench_timing); error (glsph.tools.accuracy: `Simulation.evaluate` against
Müller's float64 direct sums, `glsph.reference.baseline.evaluate` with the same wall field:
force per mass of each term and of the total in units of |g|, RMS, p99 and net;
density against rho_0 and against the reference's own compression; near walls and
inside; the old relative L2 stays as a column); non-finite values in the fields,
the terms and the state after the timed steps (float16 overflow); and the CPU
baseline `glsph.reference.baseline.step` on the same state, a speed ratio measured in the run.

States (glsph.tools.accuracy, direct-sum runs cached in the output folder): the cup and
the tank settled by the direct sums, the cup mid-pour, the dam break at T = 1, a
random cloud with surface tension, the stiff lattice block; for timing against the
particle count, the jittered `block` (17x12x12 = 2448 particles at spacing 0.04,
28x19x19 = 10108 at 4x the density). The Pareto front: ms per step of the cup
against the force error in g RMS over the settled cup and tank together. Outputs
in --out: results.csv, results.md, bench_pareto.png, bench_figure4.png, machine.json.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import accuracy
from ..reference import baseline
from .accuracy import State, block_dims, block_state, cloud_state  # noqa: F401 (the bench's states)
from .bench_report import (BASE_KNOBS, COLUMNS, PAPER_FPS, TERMS, describe, machine, pareto_front, read_csv,  # noqa: F401
                           report, write_csv)
from .bench_plots import rebuild, write_outputs  # noqa: F401 (--report-only)
from .bench_timing import neighbours, time_simulation
from ..model.errors import GlsphError, ParameterError
from ..model.params import Params

# the core's switches that change speed but not the result; off = the paper's scheme
SPEED_SWITCHES = ("packed_density", "sized_sprites", "cull_empty_slabs", "mask_cells", "fuse_color_force")
# the paper's scheme = these off and its own summands: p(x_c) in the force field, the
# particle's own splat left in, trilinear sampling and Müller's spiky gradient
PAPER_SUMMANDS = {"split_pressure": False, "self_correction": False, "sampling": "exact",
                  "pressure_kernel": "spiky"}
# The knobs tried at every grid of the Pareto sweep: Params fields and values. A new knob is
# one more entry (a field this Params lacks is reported as skipped, not an error).
KNOBS = ([dict(sampling=s, pressure_kernel=k) for s in ("cubic", "exact", "hardware")
          for k in ("wendland", "spiky")]
         + [dict(precision="float16"), dict(self_correction=False), dict(split_pressure=False),
            dict(sampling="exact", pressure_kernel="spiky", self_correction=False)])
QUICK_KNOBS = [dict(), dict(sampling="exact", pressure_kernel="spiky"), dict(sampling="cubic", pressure_kernel="spiky"),
               dict(sampling="exact", pressure_kernel="wendland"), dict(self_correction=False),
               dict(split_pressure=False)]
BLOCK_SPACING = 0.04           # 2448 particles: 17 x 12 x 12 at 0.04 (0.68 x 0.48 x 0.48)
H_REGIME_SPACINGS = 2.3        # the small-kernel regime: h = 2.3 spacings, about 46 neighbours


# ---------------------------------------------------------------- the sweep

@dataclass(frozen=True)
class Case:
    """One configuration; knobs = ((Params field, value), ...) over the state's own params."""
    state: str
    n: int = 32
    h: float | None = None
    count: int | None = None
    speedups: bool = True      # False: the paper's scheme (SPEED_SWITCHES off, PAPER_SUMMANDS)
    knobs: tuple = ()

    @property
    def physical(self) -> tuple:
        """What the float64 reference and the CPU baseline depend on."""
        return self.state, self.count, self.h


def case(state, n=32, h=None, count=None, speedups=True, **knobs) -> Case:
    return Case(state, n, h, count, speedups, tuple(sorted(knobs.items())))


def sweep(quick: bool) -> dict:
    """Groups of cases (a case in several groups is measured once)."""
    grids = (16, 32, 64) if quick else (16, 32, 64, 128)
    fs = {f.name for f in dataclasses.fields(Params)}
    small_h = round(H_REGIME_SPACINGS * BLOCK_SPACING, 6)
    groups = {"grid": [case("cup", n) for n in grids],
              "accuracy": [case(s, n) for s in accuracy.STATES for n in (32, 64)]}
    if quick:
        groups["pareto"] = [case("cup", n, **k) for n in (32, 64) for k in QUICK_KNOBS]
        groups["h"] = [case("cup", 32, h=h) for h in (0.1, 0.2, 0.3)]
        groups["count"] = [case("block", 32, count=c) for c in (2448, 10108)]
        groups["regimes"] = [case("block", 32, count=2448), case("block", 32, h=small_h, count=2448)]
        return groups
    groups["pareto"] = ([case("cup", n, **k) for n in (16, 32, 64) for k in KNOBS]
                        + [case("cup", 128), case("cup", 128, sampling="exact", pressure_kernel="spiky")])
    if any(s in fs for s in SPEED_SWITCHES):
        groups["paper_scheme"] = [case("cup", n, speedups=False) for n in (16, 32, 64)]
    groups["states"] = ([case(s, n, **k) for s in ("tank", "cloud") for n in (16, 32, 64)
                         for k in (dict(), dict(sampling="exact", pressure_kernel="spiky"), dict(self_correction=False))]
                        + [case(s, 32, precision="float16") for s in ("tank", "cloud")]
                        + [case(s, n, split_pressure=False) for s in ("tank", "cloud") for n in (32, 64)])
    groups["h"] = [case("cup", 32, h=h) for h in (0.0625, 0.08, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3, 0.4)]
    groups["count"] = [case("block", 32, count=c) for c in (600, 1200, 2448, 5000, 10108, 20000, 50000)]
    groups["regimes"] = ([case("block", n, count=2448) for n in (16, 32, 64)]
                         + [case("block", n, h=small_h, count=2448) for n in (32, 64)]
                         + [case("block", n, count=10108) for n in (16, 32, 64)]
                         + [case("block", 32, count=10108, split_pressure=False)])   # the split's gain
    return groups


@dataclass
class Settings:
    out: Path
    warmup: int = 2
    min_steps: int = 5
    max_steps: int = 40
    budget_s: float = 6.0          # wall-clock timing per case (as many steps as fit, within the bounds)
    baseline_budget_s: float = 3.0
    baseline: bool = True
    states: dict = field(default_factory=dict)   # name -> State given in advance (tests: shipped states)


def _nonfinite(*arrays) -> int:
    return int(sum(np.size(a) - np.count_nonzero(np.isfinite(a)) for a in arrays if a is not None))


def case_params(case: Case, state: State) -> Params:
    changes = {"grid": accuracy.grid_at(state.params, case.n)}
    if case.h is not None:
        changes["h"] = case.h
    fields = {f.name for f in dataclasses.fields(Params)}
    unknown = sorted(k for k, _ in case.knobs if k not in fields)
    if unknown:
        raise ParameterError(f"this Params has no field {', '.join(unknown)}")
    changes.update(dict(case.knobs))
    if not case.speedups:
        changes.update({s: False for s in SPEED_SWITCHES if s in fields})
        changes.update({k: v for k, v in PAPER_SUMMANDS.items() if k in fields})
    return state.params.replace(**changes)


def rel_errors(got: dict, ref: dict, alive, gravity=(0.0, 0.0, 0.0)) -> dict:
    """The old relative errors, kept as columns: L2 over alive particles ({term}_rel_l2) and
    the 99th percentile of |g_i - r_i| / max(|r_i|, rms |r|) ({term}_rel_p99); NaN where the
    reference term is zero (absent). Near rest the acceleration's L2 divides by ~0."""
    out = {}
    n = int(np.count_nonzero(alive))
    for short, key in TERMS:
        if key == "force_per_mass":
            g = np.asarray(got["acceleration"], np.float64)[alive] - gravity
            r = np.asarray(ref["acceleration"], np.float64)[alive] - gravity
        else:
            g = np.asarray(got[key], np.float64)[alive].reshape(n, -1)
            r = np.asarray(ref[key], np.float64)[alive].reshape(n, -1)
        norm = np.linalg.norm(r)
        if norm == 0.0:
            out[f"{short}_rel_l2"] = out[f"{short}_rel_p99"] = math.nan
            continue
        with np.errstate(invalid="ignore", over="ignore"):
            diff = np.linalg.norm(g - r, axis=1)
            floor = norm / math.sqrt(len(r))
            finite = np.isfinite(diff).all()
            out[f"{short}_rel_l2"] = float(np.linalg.norm(diff) / norm) if finite else math.inf
            out[f"{short}_rel_p99"] = (float(np.percentile(diff / np.maximum(np.linalg.norm(r, axis=1), floor), 99))
                                       if finite else math.inf)
    return out


# ---------------------------------------------------------------- measuring

class Bench:
    def __init__(self, settings: Settings, log=print):
        from ..gpu.context import get_context
        self.settings = settings
        self.log = log
        self.ctx = get_context()
        self.states = dict(settings.states)
        self.references = {}
        self.baselines = {}
        self.neighbour_stats = {}

    def state(self, case: Case) -> State:
        key = case.state if case.count is None else (case.state, case.count)
        if key not in self.states:
            if case.state == "block":
                self.states[key] = block_state(case.count or 2448)
            elif case.state == "cloud":
                self.states[key] = cloud_state(case.count or 2400)
            elif case.state in accuracy.STATES:
                self.states[key] = accuracy.load_state(case.state, self.settings.out, self.log)
            else:
                raise ParameterError(f"unknown bench state {case.state!r}")
        return self.states[key]

    def _walls(self, case, state, params):
        """The static wall field when params.walls is on (it depends on the grid), else None."""
        if not getattr(params, "walls", False):
            return None
        key = ("walls", case.physical, params.grid)
        if key not in self.references:
            from ..model.walls import wall_field
            self.references[key] = wall_field(params, state.obstacles)
        return self.references[key]

    def reference(self, case: Case, state: State, params: Params):
        """(direct sums, label) on the state; shared by every case of the same physics."""
        walls = self._walls(case, state, params)
        key = case.physical + ((params.grid,) if walls is not None else ())
        if key not in self.references:
            ref = baseline.evaluate(state.position, state.velocity, params, state.alive, walls=walls)
            self.references[key] = (ref, "direct sums (cell list)" + (" + walls" if walls is not None else ""))
        if case.physical not in self.neighbour_stats:
            self.neighbour_stats[case.physical] = neighbours(state.position[state.alive], params.h)
        return self.references[key]

    def baseline_ms(self, case: Case, state: State, params: Params) -> float:
        walls = self._walls(case, state, params)
        key = case.physical + ((params.grid,) if walls is not None else ())
        if key not in self.baselines:
            times = []
            while True:
                t0 = time.perf_counter()
                baseline.step(state.position, state.velocity, state.alive, params, state.obstacles, walls=walls)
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

    def errors(self, case: Case, got: dict) -> dict:
        """The accuracy metrics and the old relative errors of a GPU result on the case's state."""
        state, params, _ = self.resolve(case)
        ref, _ = self.reference(case, state, params)
        near = accuracy.wall_distance(state.position, params, state.obstacles) < accuracy.WALL_BAND * params.h
        out = accuracy.metrics(got, ref, params, state.alive, near)
        out.update(rel_errors(got, ref, np.asarray(state.alive, bool), np.asarray(params.gravity)))
        return out

    def settled(self, case: Case, row: dict) -> dict:
        """The force error in g RMS on both settled states at this case's knobs and grid, and
        the two together (RMS over their particles): the Pareto front's error axis."""
        errors = {}
        for name in accuracy.SETTLED:
            if name == case.state:
                errors[name] = row.get("total_g_rms", math.nan)
                continue
            other = dataclasses.replace(case, state=name)
            state, params, _ = self.resolve(other)
            got = accuracy.gpu_terms(state, params, self.ctx)
            errors[name] = self.errors(other, got)["total_g_rms"]
        counts = {name: int(self.state(dataclasses.replace(case, state=name)).alive.sum()) for name in errors}
        total = sum(errors[k] ** 2 * counts[k] for k in errors) / sum(counts.values())
        return {"cup_g_rms": errors["cup"], "tank_g_rms": errors["tank"], "settled_g_rms": math.sqrt(total)}

    def measure(self, case: Case) -> dict:
        import warnings
        from ..sim.simulation import Simulation
        state, params, note = self.resolve(case)
        row = {"state": case.state, "n": case.n, "speedups": case.speedups, "note": note,
               "knobs": ", ".join(f"{k}={v}" for k, v in case.knobs if k not in BASE_KNOBS)}
        if params is None:
            return row
        alive = np.asarray(state.alive, bool)
        row.update(particles=int(alive.sum()), h=params.h, h_dx=params.h / params.dx,
                   grid="x".join(map(str, params.grid)), **{k: getattr(params, k) for k in BASE_KNOBS})
        row["reference"] = self.reference(case, state, params)[1]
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
            row.update(self.errors(case, got))
            bad = _nonfinite(*got.values(), *sim.read_fields().values())
            timing = time_simulation(sim, self.settings)
            after = sim.read_particles()
            bad += _nonfinite(after["position"], after["velocity"])
        finally:
            sim.release()
        if case.state in accuracy.SETTLED and case.h is None and case.count is None:
            row.update(self.settled(case, row))
        row.update(nonfinite=bad, ms_step=timing["ms_step"], ms_step_min=timing["ms_step_min"],
                   load=os.getloadavg()[0], fps=1e3 / timing["ms_step"], steps_timed=timing["steps_timed"])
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


# ---------------------------------------------------------------- command line

DESCRIPTION = ("Measure ms per step (wall clock and per pass by GL timer queries) and the error against "
               "Müller's float64 direct sums (force per mass in g, density against rho_0, near walls and "
               "inside) over a sweep of grids, knobs, kernel radii and particle counts, beside a plain-numpy "
               "cell-list baseline; write DIR/results.csv, results.md, bench_pareto.png, bench_figure4.png.")


def add_parser(subparsers):
    return _options(subparsers.add_parser("bench", help="time per step against error; the paper's Figure 4",
                                           description=DESCRIPTION))


def _options(p):
    p.add_argument("--quick", action="store_true", help="a small sweep (a few minutes on llvmpipe, 2 cores; the "
                   "first run also builds the direct-sum states)")
    p.add_argument("--out", type=Path, default=Path("bench"), metavar="DIR",
                   help="output folder (default ./bench); the direct-sum states are cached there")
    p.add_argument("--budget", type=float, metavar="SECONDS",
                   help="wall-clock timing per configuration (default 6, --quick 2)")
    p.add_argument("--no-baseline", action="store_true", help="skip the numpy baseline")
    p.add_argument("--report-only", action="store_true",
                   help="measure nothing: rewrite results.md and the plots from DIR/results.csv")
    p.add_argument("--only", metavar="GROUPS", help="comma-separated groups of the sweep to run: grid, pareto, "
                   "accuracy, paper_scheme, states, h, count, regimes (e.g. --only accuracy,pareto)")
    return p


def run_command(args) -> int:
    if args.report_only:
        rebuild(args.out)
        return 0
    settings = Settings(out=args.out, baseline=not args.no_baseline,
                        budget_s=args.budget or (2.0 if args.quick else 6.0))
    if args.quick:
        settings.max_steps, settings.min_steps = 12, 4
        settings.baseline_budget_s = 1.0
    flags = [("--quick" if args.quick else ""), f"--out {args.out}", (f"--budget {args.budget:g}" if args.budget else ""),
             ("--no-baseline" if args.no_baseline else "")]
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
    from .commands import Parser
    args = _options(Parser(prog="scripts/bench.py", description=DESCRIPTION)).parse_args(argv)
    args.command_prefix = "python3 scripts/bench.py"
    return run_command(args)
