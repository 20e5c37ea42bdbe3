"""Step time of this checkout against another git revision, side by side.

Each round runs every scene once with each version, in alternating order, in
fresh processes (each with its own GL context), so both see the same machine
load; the table gives medians over the rounds and their ratio. The other
revision is exported with `git archive` into a temporary folder.

    python3 scripts/step_time.py --against REV [--scenes tank cup] [--rounds 5]

A scene is warmed up first (`--warm` steps: the cup has to pour before it
holds its particles), then `--steps` steps are timed between fences. A scene
may be a checkpoint instead (a path ending in .npz, e.g. the checkpoint.npz of
`glsph render cup`: the cup after its pour), warmed up by 5 steps.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PROBE = """
import sys, time
import glsph
load = glsph.Simulation.load_checkpoint if sys.argv[1].endswith(".npz") else glsph.Simulation.from_scene
sim = load(sys.argv[1])
sim.step(int(sys.argv[2]))
sim.ctx.finish()
t = time.perf_counter()
sim.step(int(sys.argv[3]))
sim.ctx.finish()
print((time.perf_counter() - t) / int(sys.argv[3]) * 1e3, int(sim.read_particles()["alive"].sum()))
"""


def export(rev: str, into: Path) -> Path:
    archive = into / "rev.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), rev], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into / "tree", filter="data")
    return into / "tree"


def probe(tree: Path, scene: str, warm: int, steps: int) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", PROBE, scene, str(warm), str(steps)], cwd=tree, env=env,
                         check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", required=True, help="git revision to compare with (e.g. a commit)")
    ap.add_argument("--scenes", nargs="+", default=["tank", "cup"], help="scene names or checkpoint files")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warm", type=int, default=None, help="steps before timing (default: 10, cup 700, a checkpoint 5)")
    args = ap.parse_args(argv)
    args.scenes = [str(Path(s).resolve()) if s.endswith(".npz") else s for s in args.scenes]
    with tempfile.TemporaryDirectory() as tmp:
        trees = {args.against: export(args.against, Path(tmp)), "this checkout": ROOT}
        times = {}
        for r in range(args.rounds):
            for scene in args.scenes:
                warm = args.warm if args.warm is not None else {"cup": 700}.get(scene, 5 if scene.endswith(".npz") else 10)
                order = list(trees.items()) if r % 2 == 0 else list(trees.items())[::-1]
                for name, tree in order:
                    ms, alive = probe(tree, scene, warm, args.steps)
                    times.setdefault((scene, name), []).append(ms)
                    print(f"round {r + 1}: {Path(scene).name:6s} {name:14s} {ms:7.1f} ms/step ({alive} alive)", flush=True)
    print(f"\nmedian ms per step over {args.rounds} rounds of {args.steps} steps")
    print(f"| scene | {args.against} | this checkout | ratio |\n|---|---|---|---|")
    for scene in args.scenes:
        a = statistics.median(times[(scene, args.against)])
        b = statistics.median(times[(scene, "this checkout")])
        print(f"| {Path(scene).name} | {a:.1f} | {b:.1f} | {b / a:.2f}x |")


if __name__ == "__main__":
    main()
