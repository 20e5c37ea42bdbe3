"""The full benchmark sweep of docs/bench.md: `glsph bench` without --quick.

    python3 scripts/bench.py --out bench_full        # 10-20 minutes on llvmpipe, 2 cores

Same code and options as `glsph bench` (glsph/tools/bench/): --quick, --out DIR,
--budget SECONDS, --no-baseline, --only GROUPS, --report-only. The "grid" table
of results.md is the per-pass table of the settled cup at 16^3, 32^3, 64^3 and
128^3 beside the paper's FPS; the headline error is the force per mass in g on
states settled by the direct sums (glsph.tools.accuracy), cached in DIR.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.tools.bench import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
