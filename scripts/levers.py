"""The accuracy levers side by side: sampling stencil x pressure kernel x grid.

For each configuration it measures, on the same particle states, the GPU's
per-particle terms (sim.evaluate()) against the float64 direct sums of the
same model (glsph.reference.oracle.evaluate), in units that stay meaningful near rest:

- density error / rho_0 (RMS), for particles within 0.05 of a wall and inside;
- pressure force per mass and total acceleration error / |g| (RMS and 99th
  percentile), likewise at walls and inside;

and the step time of the tank scene (2400 particles, walls on) with that
configuration, all in one run, interleaved.
The states are not any configuration's own equilibrium:

- tank: the tank scene's lattice, jittered by 0.3 spacings and clipped into
  the box, so that a layer of particles rests exactly on the floor and walls
  (walls on; the reference samples the same wall field);
- cloud: 600 random particles in the middle of the unit box (no walls);
- lattice: the cup's 2400 particles as a jittered lattice in mid-air (no walls);
- stiff: a lattice block of 2448 particles with rho_0 = 1000, k = 1000 (c = 32 m/s),
  jittered by 0.1 spacings, on the floor.

The pressure force's relative L2 is reported too: unlike the net acceleration
it does not vanish near rest.

    python3 scripts/levers.py [--grids 32 64] [--steps 20] [--csv out.csv] [--markdown out.md] [--against REV]

--against REV also measures a git revision's own defaults on the same states
(in a subprocess importing that revision; its truth is its own oracle), e.g.
the commit before the field margin, to show what the margin alone buys.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))      # this checkout's glsph (a revision's own, under --against)

import glsph  # noqa: E402
import glsph.gpu.context  # noqa: E402
from glsph.reference import oracle  # noqa: E402
from glsph.sim.scenes import load_scene  # noqa: E402

CONFIGS = [("exact", "spiky"), ("cubic", "spiky"), ("exact", "wendland"), ("cubic", "wendland")]
G = 9.81


def tank_state(rng):
    sc = load_scene("tank")
    s = 0.05
    x = np.clip(sc.position + rng.uniform(-0.3, 0.3, sc.position.shape) * s, 0.0, 1.0)
    x[:, 1] = np.clip(x[:, 1] - 0.5 * s, 0.0, 1.0)        # the bottom layer on the floor
    params = {k: v for k, v in sc.params.to_dict().items() if k != "grid"}
    return params, x, rng.normal(0, 0.05, x.shape)


def cloud_state(rng):
    params = dict(h=0.2, mass=1.0 / 600 * 0.125, rest_density=1.0, gas_constant=20.0, viscosity=0.05)
    return params, rng.uniform(0.25, 0.75, (600, 3)), rng.normal(0.0, 0.3, (600, 3))


def stiff_state(rng):
    s = 0.2 / 6
    g = np.stack(np.meshgrid(np.arange(17), np.arange(9), np.arange(16), indexing="ij"), -1).reshape(-1, 3)
    x = np.clip((g + 0.5 + rng.uniform(-0.1, 0.1, g.shape)) * s + [0.2, 0.0, 0.2], 0.0, 1.0)
    params = dict(h=0.2, mass=1000.0 * s ** 3, rest_density=1000.0, gas_constant=1000.0, viscosity=0.0)
    return params, x[:2448], np.zeros_like(x[:2448])


def lattice_state(rng):
    """The cup's 2400 particles as a jittered lattice in mid-air: plain Müller terms,
    no walls, no pressure clamp."""
    s = 4.3e-5 ** (1 / 3)
    g = np.stack(np.meshgrid(np.arange(12), np.arange(20), np.arange(10), indexing="ij"), -1).reshape(-1, 3)
    x = 0.3 + (g + rng.uniform(-0.2, 0.2, g.shape)) * s
    params = dict(h=0.2, mass=4.3e-5, rest_density=1.0, gas_constant=400.0, viscosity=0.02)
    return params, x, np.zeros_like(x)


STATES = {"tank": tank_state, "cloud": cloud_state, "lattice": lattice_state, "stiff": stiff_state}


def _stats(err, mask):
    e = err[mask]
    if len(e) == 0:
        return float("nan"), float("nan")
    return float(np.sqrt(np.mean(e ** 2))), float(np.percentile(e, 99))


def measure(state, params, x, v):
    sim = glsph.Simulation(params, x, v)
    got = sim.evaluate()
    walls = sim.pipeline.walls
    sim.release()
    ref = oracle.evaluate(x, v, params, walls=walls)
    L = np.array(params.domain)
    near = np.minimum(x, L - x).min(axis=1) < 0.05 if params.walls else np.zeros(len(x), bool)
    rho_err = np.abs(got["density"] - ref["density"]) / params.rest_density
    fp_err = np.linalg.norm(got["pressure_force"] / got["density"][:, None]
                            - ref["pressure_force"] / ref["density"][:, None], axis=1) / G
    acc_err = np.linalg.norm(got["acceleration"] - ref["acceleration"], axis=1) / G
    compression = np.sqrt(np.mean((ref["density"] - params.rest_density) ** 2)) / params.rest_density
    # the pressure force itself does not vanish at rest (it holds the weight), so
    # its relative L2 is a fair measure; the net acceleration's would not be
    rel = np.linalg.norm(got["pressure_force"] - ref["pressure_force"]) / np.linalg.norm(ref["pressure_force"])
    row = {"state": state, "compression": compression, "pressure_rel_l2": float(rel)}
    for name, err in (("density", rho_err), ("pressure", fp_err), ("acceleration", acc_err)):
        for where, mask in (("all", np.ones(len(x), bool)), ("walls", near), ("inside", ~near)):
            rms, p99 = _stats(err, mask)
            row[f"{name}_{where}_rms"], row[f"{name}_{where}_p99"] = rms, p99
    return row


def step_ms(params, steps):
    sim = glsph.Simulation.from_scene("tank", **params)
    sim.step(10)
    sim.ctx.finish()
    t = time.perf_counter()
    sim.step(steps)
    sim.ctx.finish()
    ms = (time.perf_counter() - t) / steps * 1e3
    sim.release()
    return ms


REVISION_PROBE = """
import importlib.util, json, sys
import numpy as np
spec = importlib.util.spec_from_file_location("levers", sys.argv[1])
levers = importlib.util.module_from_spec(spec); spec.loader.exec_module(levers)
import glsph
rows = []
for name, build in levers.STATES.items():
    base, x, v = build(np.random.default_rng(123))
    for n in json.loads(sys.argv[2]):
        rows.append(dict(levers.measure(name, glsph.Params.create(n=n, **base), x, v), grid=n))
print(json.dumps(rows))
"""


def measure_revision(rev, grids):
    """The metrics of `rev`'s own defaults on the same states, from a subprocess."""
    with tempfile.TemporaryDirectory() as tmp:
        archive = Path(tmp) / "rev.tar"
        subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), rev], check=True)
        subprocess.run(["tar", "-xf", str(archive), "-C", tmp], check=True)
        out = subprocess.run([sys.executable, "-c", REVISION_PROBE, str(Path(__file__).resolve()), json.dumps(grids)],
                             cwd=tmp, env={**os.environ, "PYTHONPATH": tmp}, check=True,
                             capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _run_header(argv) -> str:
    """What the table was measured on: command, commit, renderer, load, date."""
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    ctx = glsph.gpu.context.get_context()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    args = " ".join(sys.argv[1:] if argv is None else argv)
    return (f"# Accuracy levers, measured\n\n`python3 scripts/levers.py {args}` at {rev}, "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {ctx.info['GL_RENDERER']}, "
            f"{os.cpu_count()} cores, load average {load} at the end. See docs/accuracy.md.\n\n")


def markdown(rows) -> str:
    """One table row per state, grid and configuration, errors in physical units."""
    head = ("| state | grid | configuration | density RMS / rho_0 (at walls) | pressure force / m, RMS "
            "| acceleration RMS, p99 (at walls) | pressure rel. L2 | tank ms/step |\n|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        config = f"{r['sampling']} {r['pressure_kernel']}".strip()
        walls = f" ({r['density_walls_rms']:.3%})" if r["density_walls_rms"] == r["density_walls_rms"] else ""
        awalls = f" ({r['acceleration_walls_rms']:.3f} g)" if r["acceleration_walls_rms"] == r["acceleration_walls_rms"] else ""
        ms = f"{r['tank_ms_step']:.1f}" if r.get("tank_ms_step", float("nan")) == r.get("tank_ms_step") else "-"
        lines.append(f"| {r['state']} | {r['grid']}^3 | {config} | {r['density_all_rms']:.3%}{walls} | "
                     f"{r['pressure_all_rms']:.3f} g | {r['acceleration_all_rms']:.3f} g, {r['acceleration_all_p99']:.3f} g"
                     f"{awalls} | {r['pressure_rel_l2']:.2%} | {ms} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grids", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--steps", type=int, default=20, help="tank steps timed per configuration and grid")
    ap.add_argument("--repeats", type=int, default=3, help="timing rounds, interleaved (median reported)")
    ap.add_argument("--csv", type=Path, default=None)
    ap.add_argument("--against", default=None, help="also measure this git revision's own defaults")
    ap.add_argument("--markdown", type=Path, default=None, help="write the table as markdown")
    args = ap.parse_args(argv)
    rows = []
    if args.against:
        for row in measure_revision(args.against, args.grids):
            row.update(sampling=f"{args.against} defaults", pressure_kernel="")
            rows.append(row)
            print(f"{row['state']:5s} {row['grid']:3d}^3 {args.against} defaults  density {row['density_all_rms']:.3%} "
                  f"(walls {row['density_walls_rms']:.3%})  pressure {row['pressure_all_rms']:.3f} g  "
                  f"accel {row['acceleration_all_rms']:.3f} g rms, {row['acceleration_all_p99']:.3f} g p99 "
                  f"(walls {row['acceleration_walls_rms']:.3f} g)  pressure rel. L2 {row['pressure_rel_l2']:.2%}",
                  flush=True)
    for name, build in STATES.items():
        base, x, v = build(np.random.default_rng(123))
        for n in args.grids:
            for sampling, kernel in CONFIGS:
                p = glsph.Params.create(n=n, **{**base, "sampling": sampling, "pressure_kernel": kernel})
                row = measure(name, p, x, v)
                row.update(grid=n, sampling=sampling, pressure_kernel=kernel)
                rows.append(row)
                print(f"{name:5s} {n:3d}^3 {sampling:5s} {kernel:8s}  density {row['density_all_rms']:.3%} "
                      f"(walls {row['density_walls_rms']:.3%})  pressure {row['pressure_all_rms']:.3f} g  "
                      f"accel {row['acceleration_all_rms']:.3f} g rms, {row['acceleration_all_p99']:.3f} g p99 "
                      f"(walls {row['acceleration_walls_rms']:.3f} g)  pressure rel. L2 {row['pressure_rel_l2']:.2%}", flush=True)
    times = {}
    for _ in range(args.repeats):
        for n in args.grids:
            for sampling, kernel in CONFIGS:
                ms = step_ms(dict(n=n, sampling=sampling, pressure_kernel=kernel), args.steps)
                times.setdefault((n, sampling, kernel), []).append(ms)
    print("\ntank step time, median of", args.repeats, "interleaved rounds of", args.steps, "steps:")
    for (n, sampling, kernel), ms in times.items():
        base = np.median(times[(n, "exact", "spiky")])
        print(f"  {n:3d}^3 {sampling:5s} {kernel:8s} {np.median(ms):7.1f} ms  ({np.median(ms) / base:.2f}x exact+spiky)")
    for row in rows:
        key = (row["grid"], row["sampling"], row["pressure_kernel"])
        row["tank_ms_step"] = float(np.median(times[key])) if key in times else float("nan")
    if args.markdown:
        args.markdown.write_text(_run_header(argv) + markdown(rows))
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
