"""Shader levers side by side in one process: this checkout's glsl/ against another revision's.

    python3 scripts/shader_ab.py --against HEAD [--grids 32 64] [--rounds 5] [--steps 5]

The other revision's glsl/ is exported with `git show` into a temporary folder; two Simulations
per case are built, one compiled from each folder (glsph.gpu.shaders.glsl_dir is pointed at
it while the Simulation compiles its programs), and timed in alternating rounds on the same
state: the median of the rounds' medians of each pass (fenced wall clock) and of the step.
The fastest round is given too: on a
shared machine it is the least disturbed. The forces of both are checked against each other (Simulation.evaluate) so a lever that
changes the step shows as an error. Cases: the paper's cup settled by the direct sums
(tests/data/cup_direct_1800.npz, the scene paper-cup) and the peers' 2448-particle block.
"""
import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.gpu import shaders  # noqa: E402
from glsph.gpu.context import get_context  # noqa: E402
from glsph.sim.simulation import Simulation  # noqa: E402
from glsph.tools import accuracy  # noqa: E402
from glsph.tools.bench.peers.run import block  # noqa: E402
from glsph.tools.bench.timing import _per_pass  # noqa: E402


def export_glsl(rev: str, into: Path) -> Path:
    names = subprocess.run(["git", "ls-tree", "--name-only", f"{rev}:glsl"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    out = into / "glsl"
    out.mkdir()
    for name in names:
        text = subprocess.run(["git", "show", f"{rev}:glsl/{name}"], cwd=ROOT, check=True,
                              capture_output=True).stdout
        (out / name).write_bytes(text)
    return out


def build(directory, params, st, ctx):
    original = shaders.glsl_dir
    shaders.glsl_dir = (lambda: directory) if directory else original
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = Simulation(params, st.position, st.velocity, st.alive, st.obstacles, ctx=ctx)
            got = sim.evaluate()                # compiles the evaluate variants too
            sim.step(2)                         # and the step's
            sim.ctx.finish()
    finally:
        shaders.glsl_dir = original
    return sim, got


def step_ms(sim, steps):
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        sim.step(1)
        sim.ctx.finish()
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def cases(grids):
    cup = accuracy.state_from_file("paper-cup", ROOT / "tests" / "data" / "cup_direct_1800.npz")
    st, params = block(2448, "paper")
    for n in grids:
        yield f"paper-cup ({int(cup.alive.sum())}), {n}^3", cup.params.replace(n=n), cup
        yield f"block 2448, h = 0.2, {n}^3", params.replace(n=n), st


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True)
    ap.add_argument("--grids", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()
    ctx = get_context()
    print(f"renderer: {ctx.info['GL_RENDERER']}; this checkout against {args.against}; medians of "
          f"{args.rounds} alternating rounds of {args.steps} steps\n")
    print(f"| case | force ms, {args.against} / here, median | fastest round | step ms, median | fastest round "
          "| max |a| difference g |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        other = export_glsl(args.against, Path(tmp))
        for label, params, st in cases(args.grids):
            a, got_a = build(other, params, st, ctx)
            b, got_b = build(None, params, st, ctx)
            diff = np.abs(got_a["acceleration"] - got_b["acceleration"]).max() / accuracy.gravity_unit(params)
            force = {0: [], 1: []}
            step = {0: [], 1: []}
            for r in range(args.rounds):
                for k, sim in ((0, a), (1, b)) if r % 2 == 0 else ((1, b), (0, a)):
                    step[k].append(step_ms(sim, args.steps))
                    force[k].append(_per_pass(sim, True, args.steps)["force"])
            cells = []
            for series in (force, step):
                for pick in (statistics.median, min):
                    ta, tb = pick(series[0]), pick(series[1])
                    cells.append(f"{ta:.1f} / {tb:.1f} = {tb / ta:.3f}")
            print(f"| {label} | " + " | ".join(cells) + f" | {diff:.2g} |", flush=True)
            a.release()
            b.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
