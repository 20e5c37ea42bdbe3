"""glsph beside Taichi and Warp on the same blocks, in one run: `glsph bench --peers`.

    pip install -e .[peers]                                   # taichi, warp-lang
    python3 scripts/peers.py --out bench_peers                # about 5 minutes on 2 cores
    python3 scripts/peers.py --quick --out /tmp/peers         # one block per regime, a minute
    python3 scripts/peers.py --device cuda --large            # on an NVIDIA machine (scripts/gpu_bench.sh)

Writes DIR/peers.md (the tables of docs/bench.md) and DIR/peers.json (every row).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.tools.bench import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["--peers"] + sys.argv[1:], prog="scripts/peers.py"))
