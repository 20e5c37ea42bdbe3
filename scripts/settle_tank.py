#!/usr/bin/env python3
"""Settle the tank's pool and ship it as glsph/data/tank_settled.npz.

    python3 scripts/settle_tank.py [--t-settle 5.0] [--tau 0.05]

The lattice of the `tank` scene, walls on, its velocities damped as exp(-t / tau)
for t_settle (glsph.tools.validation.settle): the lattice's start compresses
under its weight (0.7% at the floor, rho_0 g H / c^2) and rings; damped, the pool
finds the positions its own forces hold at rest. Its slowest mode, the pool's
sloshing across the box, has omega = sqrt(g k tanh(k H)) = 6.9 rad/s (k = pi / L,
L = 0.6 m, H = 0.3 m); tau = 0.05 s overdamps it to a creep at omega^2 tau = 2.4
/ s, but the pool's start has no sloshing in it, only the compression's
acoustic modes (omega = c pi / (2 H) = 105 rad/s at c = 20 m/s), which tau
damps at once. The scene then starts from these positions at rest.

It settles for 5 s: after 1 s the lattice was still creeping into place, and the
pool at rest for 2 s from there kept 3.7e-4 g H of kinetic energy, its fastest
particle at 0.072 sqrt(2 g H) and its top sank 2.9%; from 3 s, 1.1e-4, 0.048 and
0.13%; from 5 s, 5.8e-5, 0.040 and 0.09% (scripts/liquid_table.py --scenes tank).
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
from glsph.tools.validation.core import Run, settle  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="gpu", choices=("gpu", "direct"))
    ap.add_argument("--t-settle", type=float, default=5.0)
    ap.add_argument("--tau", type=float, default=0.05)
    ap.add_argument("--out", default=str(ROOT / "glsph" / "data" / "tank_settled.npz"))
    args = ap.parse_args()
    spec = SCENES["tank"]()
    spec["block"][0].pop("settled", None)        # settle the lattice, not the shipped state
    scene = build_scene(spec)
    start = time.perf_counter()
    run = Run(scene, args.method)
    try:
        position, _ = settle(run, args.t_settle, args.tau)
    finally:
        run.release()
    note = (f"tank pool settled: method {args.method}, t_settle {args.t_settle} s, tau {args.tau} s, "
            f"params {spec['params']}")
    write_atomic(Path(args.out), write=lambda f: np.savez_compressed(f, position=position.astype(np.float32),
                                                                     note=np.array(note)))
    print(f"{len(position)} particles settled in {time.perf_counter() - start:.0f} s -> {args.out}")


if __name__ == "__main__":
    main()
