"""The step time of glsph's scheme against the paper's, side by side.

    python3 scripts/speedups.py [--steps 20] [--grids 32,64]

States: `cup` settled (900 steps: 2400 particles in the cup), `tank` after
200 steps, `spray` after 400 steps (a sparse jet). For every state and grid
the step is timed (median wall clock over --steps steps with ctx.finish(),
after a warm-up step) in the "paper" scheme (one density slice per channel,
full sprites, every group drawn, every cell shaded, p(x_c) in the force field)
and in the "glsph" scheme (the default), in one run so the ratios compare.
The pressure form differs between the two (docs/bench.md gives its error).
"""
import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import glsph  # noqa: E402
from glsph.gpu.context import get_context  # noqa: E402

SCHEMES = (("paper scheme", "paper"), ("glsph scheme (default)", "glsph"))
STATES = {"cup": 900, "tank": 200, "spray": 400}


def median_step_ms(params, state, obstacles, steps, scheme):
    sim = glsph.Simulation(params, state["position"], state["velocity"], state["alive"], obstacles, scheme=scheme)
    sim.step(1)
    sim.ctx.finish()
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        sim.step(1)
        sim.ctx.finish()
        times.append(1e3 * (time.perf_counter() - t0))
    sim.release()
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--grids", default="32,64")
    args = ap.parse_args()
    grids = [int(g) for g in args.grids.split(",")]
    ctx = get_context()
    print(f"renderer: {ctx.info['GL_RENDERER']}; median ms per step over {args.steps} steps\n")
    print("| scene | grid | " + " | ".join(name for name, _ in SCHEMES) + " | speed-up |")
    print("|---|---|" + "---|" * (len(SCHEMES) + 1))
    for scene_name, settle in STATES.items():
        sim = glsph.Simulation.from_scene(scene_name)
        sim.step(settle)
        state, scene = sim.read_particles(), sim.scene
        sim.release()
        for n in grids:
            ms = [median_step_ms(scene.params.replace(n=n), state, scene.obstacles, args.steps, scheme)
                  for _, scheme in SCHEMES]
            print(f"| {scene_name} ({int(state['alive'].sum())}) | {n}^3 | " + " | ".join(f"{t:.1f}" for t in ms)
                  + f" | {ms[0] / ms[-1]:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
