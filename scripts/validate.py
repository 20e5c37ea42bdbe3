#!/usr/bin/env python3
"""Run glsph's validation cases and write the plots and the summary.

    python3 scripts/validate.py              # the full run (about 35 min on llvmpipe, 2 shared cores)
    python3 scripts/validate.py --quick      # shorter runs, a look only (writes to /tmp/glsph-validate)

Writes docs/images/validation_dambreak.png, validation_tank.png,
validation_drop.png and docs/validation.md (the numbers, the command, the
machine). The runs, plots and tables are glsph.tools.validation.report's;
this script only reads the command line.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.tools.validation.report import write_validation  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs, written to --out (default /tmp/glsph-validate)")
    ap.add_argument("--out", type=Path, default=None, help="folder for validation.md and images/")
    args = ap.parse_args(argv)
    out = args.out or (Path("/tmp/glsph-validate") if args.quick else ROOT / "docs")
    write_validation(out, args.quick, "python3 scripts/validate.py" + (" --quick" if args.quick else ""),
                     log=lambda m: print(m, flush=True))


if __name__ == "__main__":
    main()
