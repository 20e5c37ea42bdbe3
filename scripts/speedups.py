"""Each speed-up against the paper's full scheme, side by side.

    python3 scripts/speedups.py [--steps 20] [--grids 32,64]

States: `cup` settled (900 steps: 2400 particles in the cup), `tank` after
200 steps, `spray` after 400 steps (a sparse jet). For every state and grid
the step is timed (median wall clock over --steps steps with ctx.finish(),
after a warm-up step) with all speed-ups off (the paper's scheme, p(x_c) in
the force field), with each one alone, with split_pressure alone (not a pure
speed-up: it changes f_p to Müller's own p_i, see docs/bench.md for its
error), with all speed-ups but p(x_c), and with all on (the default), in one
run so the ratios compare.
"""
import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import glsph  # noqa: E402

SWITCHES = ("packed_density", "sized_sprites", "cull_empty_slabs", "mask_cells", "fuse_color_force")
PLAIN = dict({k: False for k in SWITCHES}, split_pressure=False)
STATES = {"cup": 900, "tank": 200, "spray": 400}


def median_step_ms(params, state, obstacles, steps):
    sim = glsph.Simulation(params, state["position"], state["velocity"], state["alive"], obstacles)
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
    ctx = glsph.gpu.context.get_context()
    print(f"renderer: {ctx.info['GL_RENDERER']}; median ms per step over {args.steps} steps\n")
    configs = ([("paper scheme (all off)", PLAIN)] + [(f"+ {k}", dict(PLAIN, **{k: True})) for k in SWITCHES]
               + [("+ split_pressure", dict(PLAIN, split_pressure=True)),
                  ("all but split_pressure", {"split_pressure": False}), ("all on (default)", {})])
    print("| scene | grid | " + " | ".join(name for name, _ in configs) + " | speed-up |")
    print("|---|---|" + "---|" * (len(configs) + 1))
    for scene_name, settle in STATES.items():
        sim = glsph.Simulation.from_scene(scene_name)
        sim.step(settle)
        state, scene = sim.read_particles(), sim.scene
        sim.release()
        for n in grids:
            ms = [median_step_ms(scene.params.replace(n=n, **kw), state, scene.obstacles, args.steps)
                  for _, kw in configs]
            print(f"| {scene_name} ({int(state['alive'].sum())}) | {n}^3 | " + " | ".join(f"{t:.1f}" for t in ms)
                  + f" | {ms[0] / ms[-1]:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
