"""The GPU's error against Müller's direct sums on one accuracy state, at several grids.

    python3 scripts/state_error.py [--state dambreak] [--grids 32 64] [--cache DIR]

A state is one of glsph.tools.accuracy.STATES (the direct-sum runs are cached in DIR);
a grid n is glsph.tools.accuracy.grid_at's (the dam break: its scene's own 480x80x24 at 32,
6.4 cells per h; 240x40x12 at 16, 3.2 cells per h). Force per
mass in g, density against rho_0, overall and at the walls (glsph.tools.accuracy.metrics).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.tools import accuracy  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--state", default="dambreak", choices=accuracy.STATES)
    ap.add_argument("--grids", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--cache", default=None, help="where the direct-sum runs are kept")
    args = ap.parse_args(argv)
    state = accuracy.load_state(args.state, args.cache, lambda s: print(s, file=sys.stderr, flush=True))
    print(f"{state.note}\n")
    print("| grid | cells per h | force per mass, g RMS (at walls) | p99 | density error / rho_0 (at walls) |"
          " rho / rho_0 - 1, RMS (direct sums) |")
    print("|---|---|---|---|---|---|")
    for n in args.grids:
        p = accuracy.at_grid(state.params, n)
        m = accuracy.measure(state, p)
        grid = "x".join(str(c) for c in p.grid)
        print(f"| {grid} | {p.h / p.dx:.1f} | {m['total_g_rms']:.3f} ({m['total_g_rms_wall']:.3f}) | "
              f"{m['total_g_p99']:.2f} | {m['density_rms']:.3%} ({m['density_rms_wall']:.3%}) | "
              f"{m['compression_rms']:.1%} |", flush=True)


if __name__ == "__main__":
    main()
