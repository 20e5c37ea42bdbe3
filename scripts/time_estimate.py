"""`glsph info`'s time per step: the runs it is fitted to, and the fit.

    python3 scripts/time_estimate.py [CASE ...]

A case is a built-in scene, a TOML file or a checkpoint (.npz), then @STEPS to run that
many steps first (default 10; `cup@1500`: after its pour) and :KEY=VALUE,... Params
overrides (`paper-cup@1500:n=64`). Each is timed by glsph.tools.bench.time_simulation
(the median step). The table gives the particles alive, the solid
cells within h of them (glsph.sim.resources.reached_solid_cells), the measured step,
the estimate and their ratio; below it, the least-squares fit of the step to
glsph.sim.resources.TIME_TERMS, weighted by 1 / step (relative errors), which is
TIME_FIT when the cases are the default ones.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import glsph  # noqa: E402
from glsph.cli import parse_override  # noqa: E402
from glsph.sim import resources  # noqa: E402
from glsph.tools.bench import time_simulation  # noqa: E402

CASES = ["tank", "dambreak", "spray", "spray@1500", "cup", "cup@1500", "paper-cup@1500:n=16",
         "paper-cup@1500", "paper-cup@1500:n=48", "paper-cup@1500:n=64"]
SETTINGS = SimpleNamespace(warmup=0, min_steps=5, max_steps=20, budget_s=20.0)


def measure(case: str) -> dict:
    head, _, overrides = case.partition(":")
    name, _, steps = head.partition("@")
    changes = dict(parse_override(t) for t in overrides.split(",") if t)
    if name.endswith(".npz"):
        sim = glsph.Simulation.load_checkpoint(name)
    else:
        sim = glsph.Simulation.from_scene(name, **changes)
    try:
        sim.step(int(steps or 10))
        parts = sim.read_particles()
        alive = parts["alive"].astype(bool)
        cells = resources.reached_solid_cells(sim.params, parts["position"][alive], sim.obstacles)
        t = time_simulation(sim, SETTINGS)
        return {"case": case, "count": int(alive.sum()), "cells": cells, "step_ms": t["ms_step"],
                "terms": resources.time_terms(sim.params, int(alive.sum()), cells),
                "estimate": resources.ms_per_step(sim.params, int(alive.sum()), cells)}
    finally:
        sim.release()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="*", default=CASES)
    args = ap.parse_args(argv)
    print("| case | particles | solid cells within h | step, ms | estimate, ms (ratio) |")
    print("|---|---|---|---|---|")
    rows = []
    for case in args.cases:
        r = measure(case)
        rows.append(r)
        print(f"| {r['case']} | {r['count']} | {r['cells']} | {r['step_ms']:.1f} | {r['estimate']:.1f} "
              f"({r['estimate'] / r['step_ms']:.2f}) |", flush=True)
    X = np.array([r["terms"] for r in rows])
    y = np.array([r["step_ms"] for r in rows])
    fit, *_ = np.linalg.lstsq(X / y[:, None], np.ones(len(y)), rcond=None)
    ratio = X @ fit / y
    print(f"\nfit to {', '.join(resources.TIME_TERMS)}: ({', '.join(f'{c:.3g}' for c in fit)}), "
          f"within {ratio.min():.2f}-{ratio.max():.2f}x of these runs")


if __name__ == "__main__":
    main()
