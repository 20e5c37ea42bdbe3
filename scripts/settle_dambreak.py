#!/usr/bin/env python3
"""Settle the dam break's column behind its gate and ship it as glsph/data/dambreak_settled.npz.

    python3 scripts/settle_dambreak.py [--method gpu|direct] [--t-settle 1.0] [--tau 0.03]

The lattice of the `dambreak` scene in a box exactly a long (the gate a wall
like the others, walls on), its velocities damped as exp(-t / tau) for
t_settle (glsph.tools.validation.settle_dambreak). The slowest mode, the
column's sloshing across its width, has omega = sqrt(g k tanh(k 2a)) = 17.5
rad/s (k = pi / a); tau = 1 / (2 omega) = 0.03 s damps it critically, while
tau = 0.01 s overdamps it to a creep at omega^2 tau = 3 / s that 0.5 s of
settling left at e^-1.5 (1-2e-3 g a of kinetic energy on release in its box,
with poly6 then; the shipped state, Wendland C2 for the density and its
gradient, 1 s at tau = 0.03, leaves 2.7e-5 g a). The scene then starts from
these positions at rest, at the release.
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
from glsph.tools.validation.dambreak import dambreak_spec, settle_dambreak  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="gpu", choices=("gpu", "direct"))
    ap.add_argument("--t-settle", type=float, default=1.0)
    ap.add_argument("--tau", type=float, default=0.03)
    ap.add_argument("--out", default=str(ROOT / "glsph" / "data" / "dambreak_settled.npz"))
    args = ap.parse_args()
    spec = dambreak_spec()
    start = time.perf_counter()
    position = settle_dambreak(spec, args.method, args.t_settle, args.tau, log=lambda line: print(line, flush=True))
    note = (f"dambreak column settled behind the gate: method {args.method}, t_settle {args.t_settle} s, "
            f"tau {args.tau} s, params {spec['params']}")
    write_atomic(Path(args.out), write=lambda f: np.savez_compressed(f, position=position.astype(np.float32),
                                                                     note=np.array(note)))
    print(f"{len(position)} particles settled in {time.perf_counter() - start:.0f} s -> {args.out}")


if __name__ == "__main__":
    main()
