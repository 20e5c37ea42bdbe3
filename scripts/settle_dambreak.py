#!/usr/bin/env python3
"""Settle the dam break's column behind its gate and ship it as glsph/data/dambreak_settled.npz.

    python3 scripts/settle_dambreak.py [--method gpu|direct] [--t-settle 0.5] [--tau 0.01]

The lattice of the `dambreak` scene in a box exactly a long (the gate a wall
like the others, walls on), its velocities damped as exp(-t / tau) for
t_settle (glsph.tools.validation.settle_dambreak); 0.5 s, the shipped state's,
leaves 1-2e-3 g a of kinetic energy when it is released in its box, 0.2 s twice
that. The scene then starts from these positions at rest, at the release.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from glsph.tools.validation.dambreak import dambreak_spec, settle_dambreak  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="gpu", choices=("gpu", "direct"))
    ap.add_argument("--t-settle", type=float, default=0.5)
    ap.add_argument("--tau", type=float, default=0.01)
    ap.add_argument("--out", default=str(ROOT / "glsph" / "data" / "dambreak_settled.npz"))
    args = ap.parse_args()
    spec = dambreak_spec()
    start = time.perf_counter()
    position = settle_dambreak(spec, args.method, args.t_settle, args.tau)
    np.savez_compressed(args.out, position=position.astype(np.float32),
                        note=np.array(f"dambreak column settled behind the gate: method {args.method}, "
                                      f"t_settle {args.t_settle} s, tau {args.tau} s, params {spec['params']}"))
    print(f"{len(position)} particles settled in {time.perf_counter() - start:.0f} s -> {args.out}")


if __name__ == "__main__":
    main()
