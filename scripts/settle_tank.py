#!/usr/bin/env python3
"""Settle the tank's pool and ship it as glsph/data/tank_settled.npz.

    python3 scripts/settle_tank.py [--stages 5:0.05 3:0.5 0.5:0.05]

The lattice of the `tank` scene, walls on, its velocities damped as exp(-t / tau)
through stages of (seconds, tau) (glsph.tools.validation.settle_stages): the lattice's start compresses
under its weight (0.7% at the floor, rho_0 g H / c^2) and rings; damped, the pool
finds the positions its own forces hold at rest. Its slowest mode, the pool's
sloshing across the box, has omega = sqrt(g k tanh(k H)) = 6.9 rad/s (k = pi / L,
L = 0.6 m, H = 0.3 m); tau = 0.05 s overdamps it to a creep at omega^2 tau = 2.4
/ s, but the pool's start has no sloshing in it, only the compression's
acoustic modes (omega = c pi / (2 H) = 105 rad/s at c = 20 m/s), which tau
damps at once. The scene then starts from these positions at rest.

Damped at tau = 0.05 s for 1 s the lattice was still creeping into place, and the
pool at rest for 2 s from there kept 3.7e-4 g H of kinetic energy, its fastest
particle at 0.072 sqrt(2 g H) and its top sank 2.9%; from 3 s, 1.1e-4, 0.048 and
0.13%; from 5 s, 5.8e-5, 0.040 and 0.09% (scripts/liquid_table.py --scenes tank).
With the pair pressure's short-range part at 1e-4 of k rho_0, 5 s at tau = 0.05 s
left a creep that, released, rose to 1.3e-4 g H at 0.75 s: a mode that tau = 0.05 s
overdamps to a crawl. Then 3 s at tau = 0.5 s let it run out, and 0.5 s at 0.05 s took
its last motion; from there the pool kept 1.7e-5 g H at 2 s, its fastest at 0.018.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from glsph.model.files import write_atomic  # noqa: E402
from glsph.sim.builtin import SCENES  # noqa: E402
from glsph.sim.scenes import build_scene  # noqa: E402
from glsph.tools.validation.core import Run, settle_stages  # noqa: E402


def _stage(text):
    try:
        seconds, tau = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"stage {text!r}: expected SECONDS:TAU, e.g. 5:0.05") from None
    if not (seconds > 0 and tau > 0):
        raise argparse.ArgumentTypeError(f"stage {text!r}: seconds and tau must be > 0")
    return seconds, tau


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="gpu", choices=("gpu", "direct"))
    ap.add_argument("--stages", nargs="+", type=_stage, default=[(5.0, 0.05), (3.0, 0.5), (0.5, 0.05)],
                    metavar="SECONDS:TAU", help="damping stages, one after the other (default 5:0.05 3:0.5 0.5:0.05)")
    ap.add_argument("--out", default=str(ROOT / "glsph" / "data" / "tank_settled.npz"))
    args = ap.parse_args()
    spec = SCENES["tank"]()
    spec["block"][0].pop("settled", None)        # settle the lattice, not the shipped state
    scene = build_scene(spec)
    start = time.perf_counter()
    run = Run(scene, args.method)
    try:
        position, _ = settle_stages(run, args.stages, log=lambda line: print(line, flush=True))
    finally:
        run.release()
    stages = " ".join(f"{t:g}:{tau:g}" for t, tau in args.stages)
    note = (f"tank pool settled: method {args.method}, stages (s:tau) {stages}, "
            f"params {spec['params']}")
    write_atomic(Path(args.out), write=lambda f: np.savez_compressed(f, position=position.astype(np.float32),
                                                                     note=np.array(note)))
    print(f"{len(position)} particles settled in {time.perf_counter() - start:.0f} s -> {args.out}")


if __name__ == "__main__":
    main()
