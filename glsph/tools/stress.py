"""`glsph stress`: where does the simulation stay stable, and for how long?

Two measurements:

1. The largest stable dt per scene, grid, gas constant and viscosity, found by
   bisection in log space and compared with the CFL bound of glsph.sim.timestep.
   A trial is stable when the GPU health check holds for every one of its
   steps (checked every 10) and the kinetic energy never exceeds the energy
   the particles brought in (potential above the floor plus initial kinetic,
   with a 50% margin): SPH with viscosity only dissipates, so more than that
   is an instability feeding itself.
2. A long run of `tank`: free-surface height, maximum speed (spurious
   currents in liquid at rest), density spread and particle loss over time.

Both print markdown tables and draw PNG plots (pillow).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sim import timestep
from ..model.errors import GlsphError
from ..sim.health import HealthError
from ..sim.scenes import load_scene
from ..sim.simulation import Simulation
from .markdown import wrap

CHECK_EVERY = 10
ENERGY_MARGIN = 1.5


def energy_budget(scene) -> float:
    """Potential energy above the floor plus kinetic energy of every particle,
    emitted or not: nothing in the scene can supply more."""
    p = scene.params
    g = float(np.linalg.norm(p.gravity))
    height = scene.position @ (-np.asarray(p.gravity) / g) if g > 0 else np.zeros(len(scene.position))
    height -= min(0.0, height.min())
    return float(p.mass * (g * height.sum() + 0.5 * (scene.velocity ** 2).sum()))


def kinetic_energy(sim) -> float:
    r = sim.read_particles()
    v = r["velocity"][r["alive"]].astype(np.float64)
    return float(0.5 * sim.params.mass * (v ** 2).sum())


@dataclass
class Trial:
    dt: float
    stable: bool
    reason: str
    steps_done: int


def trial(scene_name, steps, dt, energy_every=50, **overrides) -> Trial:
    """Run `steps` steps at this dt; stable unless the health check fails or energy runs away."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # a dt over the bound is the point here
        sim = Simulation.from_scene(scene_name, dt=dt, **overrides)
    sim.health_every = CHECK_EVERY
    budget = ENERGY_MARGIN * energy_budget(sim.scene)
    try:
        for done in range(0, steps, energy_every):
            sim.step(min(energy_every, steps - done))
            ke = kinetic_energy(sim)
            if not ke <= budget:
                return Trial(dt, False, f"kinetic energy {ke:.3g} J over the budget {budget:.3g} J "
                                        f"at step {sim.steps_done}", sim.steps_done)
        return Trial(dt, True, "", sim.steps_done)
    except HealthError as exc:
        return Trial(dt, False, str(exc).split(":")[1].strip()[:80], sim.steps_done)
    finally:
        sim.release()


def largest_stable_dt(scene_name, steps, iterations=5, log=print, **overrides):
    """Bisection in log dt between a stable and an unstable trial."""
    scene = load_scene(scene_name, **overrides)
    bound, _ = timestep.scene_bound(scene.params, scene.velocity)
    lo, hi = None, None
    dt = bound
    # bracket: step up from the bound until a trial fails (or down until one holds)
    for _ in range(8):
        t = trial(scene_name, steps, dt, **overrides)
        log(f"  {scene_name} {overrides} dt={dt:.3g}: {'stable' if t.stable else 'UNSTABLE ' + t.reason}")
        if t.stable:
            lo = dt
            if hi is not None:
                break
            dt *= 2.0
        else:
            hi = dt
            if lo is not None:
                break
            dt /= 2.0
    if lo is None or hi is None:
        return bound, lo, hi
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        t = trial(scene_name, steps, mid, **overrides)
        log(f"  {scene_name} {overrides} dt={mid:.3g}: {'stable' if t.stable else 'UNSTABLE ' + t.reason}")
        lo, hi = (mid, hi) if t.stable else (lo, mid)
    return bound, lo, hi


def stability_sweep(cases, steps, iterations, log=print) -> list:
    rows = []
    for scene_name, overrides in cases:
        start = time.perf_counter()
        bound, lo, hi = largest_stable_dt(scene_name, steps, iterations, log=log, **overrides)
        rows.append({"scene": scene_name, **overrides, "bound": bound, "stable": lo, "unstable": hi,
                     "ratio": (lo / bound) if lo else None, "seconds": time.perf_counter() - start})
    return rows


def long_run(scene_name="tank", steps=20000, every=200, log=print, **overrides) -> list:
    """Sample the settled liquid every `every` steps."""
    sim = Simulation.from_scene(scene_name, **overrides)
    sim.health_every = CHECK_EVERY * 10
    count = sim.count
    series = []
    start = time.perf_counter()
    while sim.steps_done < steps:
        sim.step(min(every, steps - sim.steps_done))
        r = sim.read_particles()
        alive = r["alive"]
        y = r["position"][alive, 1]
        rho = r["density"][alive] / sim.params.rest_density
        speed = np.linalg.norm(r["velocity"][alive], axis=1)
        series.append({"step": sim.steps_done, "time": sim.time,
                       "surface": float(np.percentile(y, 95)), "max_speed": float(speed.max()),
                       "mean_speed": float(speed.mean()), "density_min": float(rho.min()),
                       "density_max": float(rho.max()), "density_std": float(rho.std()),
                       "lost": int(count - alive.sum())})
        if len(series) % 10 == 0:
            rate = sim.steps_done / (time.perf_counter() - start)
            log(f"  {scene_name}: step {sim.steps_done}/{steps}, {rate:.0f} steps/s, "
                f"max speed {series[-1]['max_speed']:.3g} m/s")
    sim.release()
    return series


# ---- reports ----

def sweep_table(rows) -> str:
    keys = [k for k in ("gas_constant", "viscosity", "n") if any(k in r for r in rows)]
    out = ["| scene | " + " | ".join(keys) + " | CFL bound (s) | largest stable dt (s) | first unstable (s) | stable / bound |",
           "|---|" + "---|" * (len(keys) + 4)]
    for r in rows:
        cells = [str(r.get(k, "default")) for k in keys]
        stable = f"{r['stable']:.3g}" if r["stable"] else "none found"
        unstable = f"{r['unstable']:.3g}" if r["unstable"] else "none found"
        ratio = f"{r['ratio']:.2f}" if r["ratio"] else "-"
        out.append(f"| {r['scene']} | " + " | ".join(cells) + f" | {r['bound']:.3g} | {stable} | {unstable} | {ratio} |")
    return "\n".join(out)


def long_run_table(series, every_rows=10) -> str:
    out = ["| step | t (s) | surface height (m) | max speed (m/s) | mean speed (m/s) | rho/rho0 min | max | std | lost |",
           "|---|---|---|---|---|---|---|---|---|"]
    picked = series[::max(1, len(series) // every_rows)] + ([series[-1]] if series else [])
    seen = set()
    for s in picked:
        if s["step"] in seen:
            continue
        seen.add(s["step"])
        out.append(f"| {s['step']} | {s['time']:.2f} | {s['surface']:.4f} | {s['max_speed']:.3g} | "
                   f"{s['mean_speed']:.3g} | {s['density_min']:.3f} | {s['density_max']:.3f} | "
                   f"{s['density_std']:.4f} | {s['lost']} |")
    return "\n".join(out)


def plot_long_run(series, path):
    from PIL import Image
    from .plot import Axes, limits
    image = Image.new("RGB", (900, 760), "white")
    t = [s["time"] for s in series]
    panels = [("surface", "free-surface height (95th percentile of y), m", (40, 0)),
              ("max_speed", "maximum speed, m/s (log)", (1, 1)),
              ("density_std", "std of rho/rho0", (0, 2))]
    for i, (key, title, _) in enumerate(panels):
        values = [s[key] for s in series]
        log_y = key == "max_speed" and min(values) > 0
        box = (90, 50 + i * 240, 860, 210 + i * 240)
        ax = Axes(image, box, limits(t, False), limits(values, log_y), xlog=False, ylog=log_y,
                  title=title, xlabel="simulated time, s" if i == 2 else "")
        ax.line(list(zip(t, values)), (31, 119, 180))
    image.save(path)


def plot_sweep(rows, path):
    from PIL import Image
    from .plot import Axes, limits
    good = [r for r in rows if r["stable"]]
    if not good:
        return
    image = Image.new("RGB", (700, 560), "white")
    values = [r["bound"] for r in good] + [r["stable"] for r in good] + [r["unstable"] for r in good if r["unstable"]]
    lim = limits(values, True)
    ax = Axes(image, (90, 60, 660, 480), lim, lim, title="largest stable dt against the CFL bound",
              xlabel="CFL bound, s", ylabel="measured, s")
    ax.line([(lim[0], lim[0]), (lim[1], lim[1])], (150, 150, 150), width=1)
    for r in good:
        ax.marker(r["bound"], r["stable"], (44, 160, 44), "o")
        if r["unstable"]:
            ax.marker(r["bound"], r["unstable"], (214, 39, 40), "^", filled=False)
    ax.text((100, 500), "green: largest stable dt found; red: first unstable; grey: measured = bound")
    image.save(path)


def default_cases(quick: bool):
    if quick:
        return [("tank", {"n": 16, "h": 0.2})]
    cases = []
    for scene in ("cup", "tank"):
        for n in (32, 64):
            cases.append((scene, {"n": n}))
        for k in (100.0, 1600.0):
            cases.append((scene, {"n": 32, "gas_constant": k}))
        cases.append((scene, {"n": 32, "viscosity": 0.0}))
    return cases


def add_parser(subparsers):
    p = subparsers.add_parser("stress", help="largest stable dt against the CFL bound; a long tank run",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("stress"), metavar="DIR", help="output folder")
    p.add_argument("--quick", action="store_true", help="one tiny case and a short run (a test uses it)")
    p.add_argument("--steps", type=int, metavar="N", help="steps per stability trial (default 400, quick 150)")
    p.add_argument("--long-steps", type=int, metavar="N", help="steps of the long tank run (default 20000, quick 400)")
    p.add_argument("--skip-sweep", action="store_true", help="only the long run")
    p.add_argument("--skip-long", action="store_true", help="only the stability sweep")
    return p


def run_command(args) -> int:
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    log = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    report = ["# glsph stress report", ""]
    if not args.skip_sweep:
        steps = args.steps or (150 if args.quick else 400)
        rows = stability_sweep(default_cases(args.quick), steps, 2 if args.quick else 3, log=log)
        table = sweep_table(rows)
        print(table)
        report += [f"## Largest stable dt ({steps} steps per trial, health checked every {CHECK_EVERY})", "", table, ""]
        plot_sweep(rows, out / "stress_dt.png")
    if not args.skip_long:
        steps = args.long_steps or (400 if args.quick else 20000)
        series = long_run("tank", steps, every=max(10, steps // 100), log=log,
                          **({"n": 16} if args.quick else {}))
        table = long_run_table(series)
        print(table)
        report += [f"## Long run: tank, {steps} steps", "", table, ""]
        plot_long_run(series, out / "stress_tank.png")
        np.savez(out / "tank_series.npz", **{k: np.array([s[k] for s in series]) for k in series[0]})
    (out / "stress.md").write_text(wrap("\n".join(report) + "\n"))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="stress")
    sub = parser.add_subparsers(required=True)
    add_parser(sub).set_defaults(run=run_command)
    args = parser.parse_args(["stress", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.run(args)
    except GlsphError as exc:
        print(f"stress: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
