"""The step's roofline (glsph.tools.bench.roofline): each pass's counted work, this machine's
throughput for the same formats and blend state, each pass's fraction of its limit.

    python3 scripts/roofline.py                 # the paper's cup and the peers' blocks, 2-3 minutes
    python3 scripts/roofline.py --quick         # the 2448 block at 32^3 only

Cases: `paper-cup` settled by the direct sums (tests/data/cup_direct_1800.npz) at 32^3 and 64^3;
the peers' blocks (glsph.tools.bench.peers.run.block): 2448 particles, h = 0.2, at 32^3 and 64^3,
10108 particles at h = 2.4 spacings at 128^3. Prints one markdown table.
"""
import argparse
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.gpu.context import get_context  # noqa: E402
from glsph.sim.simulation import Simulation  # noqa: E402
from glsph.tools import accuracy  # noqa: E402
from glsph.tools.bench import roofline  # noqa: E402
from glsph.tools.bench.peers.run import block  # noqa: E402


def cases(args):
    if not args.quick:
        cup = accuracy.state_from_file("paper-cup", ROOT / "tests" / "data" / "cup_direct_1800.npz")
        for n in (32, 64):
            yield (f"paper-cup ({int(cup.alive.sum())}), {n}^3", cup.params.replace(n=n), cup.position,
                   cup.velocity, cup.alive, cup.obstacles)
    todo = [(2448, "paper", 32)] + ([] if args.quick else [(2448, "paper", 64), (10108, "liquid", 128)])
    for count, regime, n in todo:
        st, params = block(count, regime)
        yield (f"block {int(st.alive.sum())}, h = {params.h:.3g}, {n}^3", params.replace(n=n), st.position,
               st.velocity, st.alive, ())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--steps", type=int, default=5, help="fenced steps per case (median)")
    args = ap.parse_args()
    ctx = get_context()
    md, rate_lines = list(roofline.HEADER), []
    for label, params, x, v, alive, obstacles in cases(args):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = Simulation(params, x, v, alive, obstacles, ctx=ctx)
        try:
            rows, rates = roofline.roofline(sim, args.steps)
        finally:
            sim.release()
        md += roofline.table(label, rows)
        seventh = roofline.seventh_attachment_ms(rows, rates)
        force_ms = next(r["ms"] for r in rows if r["name"] == "force")
        rate_lines.append(f"- {label}: " + roofline.rates_line(rates)
                          + f"; 7 force attachments instead of 8 would save {seventh:.2f} ms of the force pass's "
                          f"{force_ms:.1f} ({seventh / force_ms:.1%})")
        print(md[-1], flush=True)
    print(f"\nrenderer: {ctx.info['GL_RENDERER']}\n")
    print("\n".join(md))
    print("\nThroughput measured beside each case (atlas of that case's size):\n")
    print("\n".join(rate_lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
