"""The full benchmark sweep of docs/bench.md: `glsph bench` without --quick.

    python3 scripts/bench.py --out bench_full        # 10-20 minutes on llvmpipe, 2 cores

Same code and options as `glsph bench` (glsph/bench.py): --quick, --out DIR,
--settle STEPS, --budget SECONDS, --no-baseline. It also replaces the old
scripts/pass_times.py: the "grid" table of results.md is the per-pass table of
the settled cup at 16^3, 32^3, 64^3 (and 128^3) beside the paper's FPS.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.bench import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
