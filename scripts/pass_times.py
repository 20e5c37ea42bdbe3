"""Milliseconds per step of the cup scene at 16^3, 32^3 and 64^3, each pass
separately, beside the paper's frame rates (GeForce 6800 GT, 2005).

    python3 scripts/pass_times.py [--steps 50] [--settle 900]

The cup is first poured and settled at 32^3 (all 2400 particles emitted), then
the same particle state is timed at each grid. Per pass: wall clock around the
pass with ctx.finish() on both sides (GL timer queries on llvmpipe measure the
same thing; finish makes the number mean 'done'), median over the steps after
one warm-up step.
"""
import argparse
import statistics
import time

import glsph
from glsph import passes

PAPER_FPS = {16: 14.5, 32: 12.0, 64: 2.3}


def settled_cup(settle):
    sim = glsph.Simulation.from_scene("cup")
    sim.step(settle)
    r = sim.read_particles()
    return sim.scene, r


def time_passes(scene, r, n, steps):
    params = scene.params.replace(n=n)
    sim = glsph.Simulation(params, r["position"], r["velocity"], r["alive"], scene.obstacles)
    pipe, ctx = sim.pipeline, sim.ctx
    plan = [("density", lambda: passes.density(pipe))]
    if pipe.has_surface_tension:
        plan.append(("color", lambda: passes.color(pipe)))
    plan += [("force", lambda: passes.force(pipe)),
             ("integrate", lambda: passes.integrate(pipe, sim.time + params.dt))]
    samples = {name: [] for name, _ in plan}
    samples["step"] = []
    for i in range(steps + 1):
        ctx.finish()
        t_step = time.perf_counter()
        for name, run in plan:
            t0 = time.perf_counter()
            run()
            ctx.finish()
            if i:
                samples[name].append(1e3 * (time.perf_counter() - t0))
        if i:
            samples["step"].append(1e3 * (time.perf_counter() - t_step))
    sim.release()
    return {k: statistics.median(v) for k, v in samples.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--settle", type=int, default=900)
    args = ap.parse_args()
    scene, r = settled_cup(args.settle)
    ctx = glsph.context.get_context()
    print(f"renderer: {ctx.info['GL_RENDERER']} | {ctx.info['GL_VERSION']}")
    print(f"cup: {int(r['alive'].sum())} particles, h = {scene.params.h}, "
          f"median of {args.steps} steps after warm-up, ms\n")
    rows = {n: time_passes(scene, r, n, args.steps) for n in (16, 32, 64)}
    names = [k for k in rows[32] if k != "step"]
    print("| grid | " + " | ".join(names) + " | full step | FPS | paper FPS (6800 GT) | ratio |")
    print("|---|" + "---|" * (len(names) + 4))
    for n, t in rows.items():
        fps = 1e3 / t["step"]
        print(f"| {n}^3 | " + " | ".join(f"{t[k]:.1f}" for k in names)
              + f" | {t['step']:.1f} | {fps:.1f} | {PAPER_FPS[n]} | {fps / PAPER_FPS[n]:.1f}x |")


if __name__ == "__main__":
    main()
