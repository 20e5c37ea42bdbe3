"""`glsph compare SCENE`: a scene run on the GPU and by Müller's direct sums, side by side.

The model's own truth is the same scene stepped by the float64 direct sums with
exact neighbours (glsph.reference.baseline.step, the scene's wall field included, as in
glsph.tools.validation's "direct" method). What is compared is what a user sees:

- cup and paper-cup: the settled vertical profile (fill fraction: the particles' volume
  m / rho_0 per 2 cm of height over the cup's inner cross-section) and the fill
  height over time (where that fraction first falls below 1/2);
- tank: the pressure against depth after settling (glsph.tools.validation.run_tank:
  p_i / 2, the mechanical pressure of Müller's symmetric force, beside
  rho_0 g (H - y));
- dambreak: the surge front z / a against T = t sqrt(2 g / a)
  (glsph.tools.validation.run_dambreak), with Martin & Moyce's points;
- drop: the l = 4 amplitude a4 over time and its fitted period
  (glsph.tools.validation.run_drop), beside Rayleigh's.

`run(scene, out, steps, grid)` writes SCENE.png, SCENE_curves.csv (curve, x, gpu,
direct) and SCENE_numbers.csv (name, value) into `out` (glsph.tools.compare_report)
and returns the numbers, differences in the quantity's own unit (never a ratio to a
value that can vanish).
"""
from __future__ import annotations

import functools
import math
import time
from pathlib import Path

import numpy as np

from . import validation as V
from .accuracy import direct_run, grid_at
from .compare_report import plot, write_csvs
from ..model.errors import ParameterError

SCENES = ("cup", "paper-cup", "tank", "dambreak", "drop")
# the cup's 3400 steps of 0.8 ms and paper-cup's 1800 of 1.5 ms are 2.7 s, the pour and its settling;
# the drop's 2830 steps of 5.3e-5 s are 0.15 s, three of its l = 4 periods
DEFAULT_STEPS = {"cup": 3400, "paper-cup": 1800, "tank": 1000, "dambreak": 2450, "drop": 2830}
FILL_LEVEL = 0.5             # the fill fraction that marks the liquid's surface


def _log(log, start, message):
    if log:
        log(f"[{time.perf_counter() - start:6.0f} s] {message}")


def _rms(d):
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(d ** 2))) if len(d) else math.nan


# ---------------------------------------------------------------- the cup

def _cup_geometry(scene):
    wall = max(scene.obstacles, key=lambda o: o.r_in)
    base = max((o for o in scene.obstacles if o.r_in == 0), key=lambda o: o.y1)
    return wall, base.y1


def fill_height(position, alive, scene) -> float:
    """The liquid's height above the cup's floor: the top of the highest height where the
    fill fraction (fill_profile) reaches FILL_LEVEL, interpolated to where it falls below
    (0 while it reaches it nowhere). The falling jet fills a fraction far below it."""
    z, f = fill_profile(position, alive, scene)
    full = np.flatnonzero(f >= FILL_LEVEL)
    if not len(full):
        return 0.0
    k = int(full[-1])
    if k == len(z) - 1:
        return float(z[k])
    return float(z[k] + (f[k] - FILL_LEVEL) / (f[k] - f[k + 1]) * (z[k + 1] - z[k]))


def fill_profile(position, alive, scene, step=0.005):
    """(heights above the floor, fill fraction): the particles' volume m / rho_0 inside the
    cup's inner radius per height over its cross-section (1: full at rest density),
    smoothed by a Gaussian of one particle spacing (m / rho_0)^(1/3) and mirrored at the
    floor: plain bins alias with the liquid's layers."""
    wall, floor = _cup_geometry(scene)
    p = scene.params
    x = np.asarray(position)[np.asarray(alive, bool)]
    inside = np.hypot(x[:, 0] - wall.center[0], x[:, 2] - wall.center[1]) < wall.r_in
    y = x[inside, 1] - floor
    sigma = (p.mass / p.rest_density) ** (1.0 / 3.0)
    z = np.arange(0.0, wall.y1 - floor + 0.5 * step, step)
    gauss = lambda d: np.exp(-0.5 * (d / sigma) ** 2) / (math.sqrt(2 * math.pi) * sigma)  # noqa: E731
    density = (gauss(z[:, None] - y[None, :]) + gauss(z[:, None] + y[None, :])).sum(axis=1)
    return z, density * p.mass / p.rest_density / (math.pi * wall.r_in ** 2)


def run_cup(steps, grid=None, every=10, log=None, start=None, name="cup"):
    """A cup scene (`cup`, or the paper's `paper-cup`) poured for `steps` steps on the GPU and by
    the direct sums."""
    from ..sim.scenes import load_scene
    from ..sim.simulation import Simulation
    start = time.perf_counter() if start is None else start
    overrides = {} if grid is None else {"grid": grid_at(load_scene(name).params, grid)}
    scene = load_scene(name, **overrides)
    marks = list(range(every, steps + 1, every))
    sim = Simulation.from_scene(name, **overrides)
    gpu, t0 = [], time.perf_counter()
    try:
        for k in marks:
            sim.step(k - sim.steps_done)
            r = sim.read_particles()
            gpu.append((r["position"], r["alive"]))
            if k % 100 == 0 or k == steps:
                _log(log, start, f"{name} on the GPU: step {k}/{steps}")
    finally:
        sim.release()
    gpu_ms = 1e3 * (time.perf_counter() - t0) / steps
    t0 = time.perf_counter()
    snaps = direct_run(scene, steps, set(marks), lambda m: _log(log, start, m.strip()))
    direct_ms = 1e3 * (time.perf_counter() - t0) / steps
    direct = [(snaps[k][0], snaps[k][2]) for k in marks]
    t = np.array(marks) * scene.params.dt
    h_gpu = np.array([fill_height(x, a, scene) for x, a in gpu])
    h_dir = np.array([fill_height(x, a, scene) for x, a in direct])
    z, f_gpu = fill_profile(*gpu[-1], scene)
    _, f_dir = fill_profile(*direct[-1], scene)
    numbers = {"steps": steps, "grid": "x".join(map(str, scene.params.grid)), "t_end_s": float(t[-1]),
               "fill_height_gpu_m": float(h_gpu[-1]), "fill_height_direct_m": float(h_dir[-1]),
               "fill_height_difference_m": float(h_gpu[-1] - h_dir[-1]),
               "fill_height_rms_difference_m": _rms(h_gpu - h_dir),
               "profile_rms_difference": _rms(f_gpu - f_dir),
               "in_cup_gpu": _count_in_cup(*gpu[-1], scene),
               "in_cup_direct": _count_in_cup(*direct[-1], scene),
               "gpu_ms_per_step": gpu_ms, "direct_ms_per_step": direct_ms}
    curves = {"fill height": (t, h_gpu, h_dir), "settled profile": (z, f_gpu, f_dir)}
    panels = [dict(curve="fill height", title=f"{name}: fill height above its floor", xlabel="t (s)",
                   ylabel="height (m)"),
              dict(curve="settled profile", title=f"{name} at t = {t[-1]:.2f} s: fill fraction by height",
                   xlabel="height above the floor (m)", ylabel="volume fraction at rho_0", flip=True)]
    return numbers, curves, panels


def _count_in_cup(position, alive, scene) -> int:
    wall, floor = _cup_geometry(scene)
    x = np.asarray(position)[np.asarray(alive, bool)]
    inside = np.hypot(x[:, 0] - wall.center[0], x[:, 2] - wall.center[1]) < wall.r_in
    return int((inside & (x[:, 1] >= floor) & (x[:, 1] <= wall.y1)).sum())


# ---------------------------------------------------------------- tank, dam break, drop (glsph.tools.validation)

def _settle(run, steps, samples, gap, log, start):
    """Advance a validation Run by `steps` (progress every 200), then record `samples` states
    `gap` steps apart."""
    while run.steps < steps:
        run.advance(min(200, steps - run.steps))
        _log(log, start, f"{run.scene.name}, {run.method}: step {run.steps}/{steps + samples * gap}")
    states = []
    for _ in range(samples):
        run.advance(gap)
        states.append(run.state())
    return states


def run_tank(steps, grid=None, log=None, start=None):
    """The tank settled for `steps` steps, then its pressure profile averaged over 5 states
    in steps / 4 more (glsph.tools.validation.hydrostatic_profile, bins one lattice spacing high:
    finer bins alias with the particles' layers)."""
    from ..sim.scenes import load_scene
    start = time.perf_counter() if start is None else start
    params = load_scene("tank").params
    sc = load_scene("tank", **({} if grid is None else {"grid": grid_at(params, grid)}))
    p = sc.params
    spacing = (p.mass / p.rest_density) ** (1.0 / 3.0)
    res = {}
    for method in ("gpu", "direct"):
        run = V.Run(sc, method)
        try:
            states = _settle(run, steps, 5, max(1, steps // 20), log, start)
        finally:
            run.release()
        prof = V.hydrostatic_profile(states, p, bin_width=spacing)
        v = states[-1]["velocity"][states[-1]["alive"]]
        res[method] = (prof, float(np.sqrt(np.mean(np.sum(v ** 2, axis=1)))), 1e3 * run.seconds / run.steps)
    (g, vg, mg), (d, vd, md) = res["gpu"], res["direct"]
    H = int(sc.alive.sum()) * p.mass / (p.rest_density * p.domain[0] * p.domain[2])
    scale = p.rest_density * float(np.linalg.norm(p.gravity)) * H
    ok = (g["bin_count"] > 0) & (d["bin_count"] > 0)
    depth = H - g["y"][ok]
    line = scale * np.clip(depth / H, 0.0, None)
    numbers = {"steps": steps, "grid": "x".join(map(str, p.grid)), "H_m": H,
               "p_half_rms_difference": _rms(0.5 * (g["p_sph"] - d["p_sph"])[ok]) / scale,
               "p_half_floor_gpu": 0.5 * float(g["p_sph"][ok][0]) / scale,
               "p_half_floor_direct": 0.5 * float(d["p_sph"][ok][0]) / scale,
               "p_half_vs_hydrostatic_rms_gpu": _rms(0.5 * g["p_sph"][ok] - line) / scale,
               "p_half_vs_hydrostatic_rms_direct": _rms(0.5 * d["p_sph"][ok] - line) / scale,
               "top_over_H_gpu": g["top"] / H, "top_over_H_direct": d["top"] / H,
               "v_rms_end_gpu": vg, "v_rms_end_direct": vd, "gpu_ms_per_step": mg, "direct_ms_per_step": md}
    curves = {"pressure": (depth, 0.5 * g["p_sph"][ok], 0.5 * d["p_sph"][ok]),
              "hydrostatic": (depth, line, line)}
    panels = [dict(curve="pressure", title="tank: p_i / 2 against depth (grey: rho_0 g (H - y))",
                   xlabel="depth H - y (m)", ylabel="pressure (kPa)", extra="hydrostatic")]
    return numbers, curves, panels


def run_dambreak(steps, grid=None, log=None, start=None):
    from ..sim.scenes import load_scene
    start = time.perf_counter() if start is None else start
    sc = load_scene("dambreak")
    a, _, _ = V.dambreak_geometry(sc)
    T_end = steps * sc.params.dt * V.time_scale(float(np.linalg.norm(sc.params.gravity)), a)
    overrides = {} if grid is None else {"grid": grid_at(sc.params, grid)}
    res = {}
    for method in ("gpu", "direct"):
        _log(log, start, f"dam break, {method}: to T = {T_end:.2f} ({steps} steps)")
        res[method] = V.run_dambreak(T_end, method=method, **overrides)
    g, d = res["gpu"], res["direct"]
    diff = V.front_difference(g, d)
    eg, ed = V.front_error(g), V.front_error(d)
    numbers = {"steps": steps, "grid": "x".join(map(str, g["grid"])), "T_end": T_end,
               "front_rms_difference_a": diff["rms"], "front_max_difference_a": diff["max_abs"],
               "front_rms_vs_data_gpu_a": eg["rms"], "front_rms_vs_data_direct_a": ed["rms"],
               "gpu_ms_per_step": g["ms_per_step"], "direct_ms_per_step": d["ms_per_step"]}
    T = g["T"]
    curves = {"front": (T, g["Z"], np.interp(T, d["T"], d["Z"]))}
    panels = [dict(curve="front", title="dam break: surge front (dots: Martin & Moyce 1952)",
                   xlabel="T = t sqrt(2 g / a)", ylabel="z / a", data=V.martin_moyce())]
    return numbers, curves, panels


def run_drop(steps, grid=None, log=None, start=None):
    from ..sim.scenes import load_scene
    start = time.perf_counter() if start is None else start
    sc = load_scene("drop")
    overrides = {} if grid is None else {"grid": grid_at(sc.params, grid)}
    res = {}
    for method in ("gpu", "direct"):
        _log(log, start, f"drop, {method}: {steps} steps")
        res[method] = V.run_drop(steps * sc.params.dt, method=method, **overrides)
    g, d = res["gpu"], res["direct"]
    ray = g["rayleigh"][4]
    numbers = {"steps": steps, "grid": "x".join(map(str, g["grid"])),
               "period_gpu_s": g["period"], "period_direct_s": d["period"],
               "period_difference_s": (g["period"] - d["period"]) if g["period"] and d["period"] else None,
               "rayleigh_l4_period_s": ray["damped_period"] or ray["period"],
               "a4_rms_difference": _rms(g["a4"] - np.interp(g["t"], d["t"], d["a4"])),
               "sphericity_end_gpu": float(g["sphericity"][-1]), "sphericity_end_direct": float(d["sphericity"][-1]),
               "gpu_ms_per_step": g["ms_per_step"], "direct_ms_per_step": d["ms_per_step"]}
    curves = {"a4": (g["t"], g["a4"], np.interp(g["t"], d["t"], d["a4"])),
              "sphericity": (g["t"], g["sphericity"], np.interp(g["t"], d["t"], d["sphericity"]))}
    panels = [dict(curve="a4", title="drop: l = 4 amplitude a4", xlabel="t (s)", ylabel="a4"),
              dict(curve="sphericity", title="drop: sphericity", xlabel="t (s)", ylabel="1 - std(r) / mean(r)")]
    return numbers, curves, panels


RUNNERS = {"cup": run_cup, "paper-cup": functools.partial(run_cup, name="paper-cup"), "tank": run_tank,
           "dambreak": run_dambreak, "drop": run_drop}


def run(scene: str, out, steps=None, grid=None, log=print) -> dict:
    """Run SCENE both ways; write SCENE.png, SCENE_curves.csv and SCENE_numbers.csv into `out`."""
    if scene not in RUNNERS:
        raise ParameterError(f"compare: unknown scene {scene!r}; choose one of {', '.join(SCENES)}")
    steps = DEFAULT_STEPS[scene] if steps is None else steps
    if steps < 10:
        raise ParameterError(f"compare: --steps {steps} is too short to compare; use at least 10")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    numbers, curves, panels = RUNNERS[scene](steps, grid, log=log, start=start)
    numbers["seconds"] = time.perf_counter() - start
    write_csvs(out, scene, numbers, curves)
    plot(out / f"{scene}.png", curves, panels)
    _log(log, start, f"wrote {out / scene}.png, {scene}_curves.csv, {scene}_numbers.csv")
    return numbers


# ---------------------------------------------------------------- command line

def add_parser(subparsers):
    p = subparsers.add_parser(
        "compare", help="run a scene on the GPU and by the direct sums; plot and tabulate both",
        description="Run SCENE on the GPU (glsph.Simulation) and by Müller's float64 direct sums with exact "
                    "neighbours (glsph.reference.baseline), and write what a user sees side by side: DIR/SCENE.png, "
                    "DIR/SCENE_curves.csv, DIR/SCENE_numbers.csv. cup: fill height and settled profile; "
                    "tank: pressure against depth; dambreak: surge front; drop: l = 4 period.")
    p.add_argument("scene", choices=SCENES, metavar="SCENE", help="one of " + ", ".join(SCENES))
    p.add_argument("--out", type=Path, default=Path("compare"), metavar="DIR", help="output folder (default ./compare)")
    p.add_argument("--steps", type=int, metavar="N", help="steps to run (default: " + ", ".join(
        f"{k} {v}" for k, v in DEFAULT_STEPS.items()) + "; the tank averages over N/4 more)")
    p.add_argument("--grid", type=int, metavar="N", help="the GPU's grid: N^3 (the dam break: its grid scaled "
                   "by N/32); the direct sums use it only for the wall field")
    return p


def run_command(args) -> int:
    run(args.scene, args.out, args.steps, args.grid)
    return 0
