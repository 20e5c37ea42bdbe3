"""Measuring the cases of `glsph bench`: each on its state, timed (timing.py) and
judged against the float64 direct sums (glsph.tools.accuracy), beside the numpy
baseline; run() measures a sweep and writes the outputs."""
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

from .. import accuracy
from ...model.errors import GlsphError, ParameterError
from ...model.params import Params
from ...reference import baseline
from .plots import write_outputs
from .report import describe
from .results import BASE_KNOBS, TERMS, machine, write_csv
from .sweep import Case, case_params
from .timing import time_simulation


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


class Bench:
    def __init__(self, settings: Settings, log=print):
        from ...gpu.context import get_context
        self.settings = settings
        self.log = log
        self.ctx = get_context()
        self.states = dict(settings.states)
        self.references = {}
        self.baselines = {}
        self.neighbour_stats = {}

    def state(self, case: Case) -> accuracy.State:
        key = case.state if case.count is None else (case.state, case.count)
        if key not in self.states:
            if case.state == "block":
                self.states[key] = accuracy.block_state(case.count or 2448)
            elif case.state == "cloud":
                self.states[key] = accuracy.cloud_state(case.count or 2400)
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
            from ...model.walls import wall_field
            self.references[key] = wall_field(params, state.obstacles)
        return self.references[key]

    def reference(self, case: Case, state: accuracy.State, params: Params):
        """(direct sums, label) on the state; shared by every case of the same physics."""
        walls = self._walls(case, state, params)
        key = case.physical + ((params.grid,) if walls is not None else ())
        if key not in self.references:
            ref = baseline.evaluate(state.position, state.velocity, params, state.alive, walls=walls)
            self.references[key] = (ref, "direct sums (cell list)" + (" + walls" if walls is not None else ""))
        if case.physical not in self.neighbour_stats:
            counts = baseline.neighbour_counts(state.position, params.h, state.alive)
            self.neighbour_stats[case.physical] = (float(counts.mean()), int(counts.max()))
        return self.references[key]

    def baseline_ms(self, case: Case, state: accuracy.State, params: Params) -> float:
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
        from ...sim.simulation import Simulation
        state, params, note = self.resolve(case)
        row = {"state": case.state, "n": case.n, "scheme": case.scheme, "note": note,
               "knobs": ", ".join(f"{k}={v}" for k, v in case.knobs if k not in BASE_KNOBS)}
        if params is None:
            return row
        alive = np.asarray(state.alive, bool)
        row.update(particles=int(alive.sum()), h=params.h, h_dx=params.h / params.dx,
                   grid="x".join(map(str, params.grid)),
                   **{k: getattr(params, k) for k in BASE_KNOBS if k != "scheme"})
        row["reference"] = self.reference(case, state, params)[1]
        row["neighbours_mean"], row["neighbours_max"] = self.neighbour_stats[case.physical]
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                sim = Simulation(params, state.position, state.velocity, alive, state.obstacles, ctx=self.ctx,
                                 scheme=case.scheme)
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
            key = (case.state, case.count, case.scheme, params) if params is not None else case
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
