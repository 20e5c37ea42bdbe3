#!/usr/bin/env python3
"""Where the column at rest gets its energy: the wall and pressure force variants by direct sums.

    python3 scripts/wall_energy.py                  # all cases, about 10 min on 2 shared cores
    python3 scripts/wall_energy.py --cases A Hsp6   # some of them
    python3 scripts/wall_energy.py --scale 0.2      # shorter runs, a look only (image to /tmp)

Prints the markdown table of docs/validation.md's "Where the column at rest gets its
energy" to stdout, the progress to stderr, and writes docs/images/validation_wall_energy.png.
The runs, table and figure are glsph.tools.validation.energy's.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.tools.validation.energy import CASES, energy_table, plot_energy, run_case  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    ap.add_argument("--scale", type=float, default=1.0, help="run and settling times times this")
    ap.add_argument("--image", type=Path, default=None, help="the figure's path")
    args = ap.parse_args(argv)
    image = args.image or (ROOT / "docs" / "images" / "validation_wall_energy.png" if args.scale == 1.0
                           else Path("/tmp/glsph-validate/validation_wall_energy.png"))
    results = []
    for name in args.cases:
        t0 = time.time()
        results.append(run_case(name, args.scale, progress=lambda row: print(
            f"{name} t {row[0]:.3f} KE {row[1]:.3e} E {row[5]:.6f}", file=sys.stderr, flush=True)))
        print(f"{name}: {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
    image.parent.mkdir(parents=True, exist_ok=True)
    plot_energy(results, image)
    print(energy_table(results))


if __name__ == "__main__":
    main()
