"""The accuracy levers side by side: sampling stencil x pressure kernel x grid.

For each configuration it measures, on the same particle states, the GPU's
per-particle terms (sim.evaluate()) against the float64 direct sums of the
same model (glsph.reference.baseline.evaluate, the cell-list twin of
glsph.reference.oracle.evaluate), in units that stay meaningful near rest:

- density error / rho_0 (RMS), over all particles and those within 0.05 of a wall;
- pressure force per mass error / |g| (RMS) and the total acceleration's
  (RMS, 99th percentile, and RMS within 0.05 of a wall);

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

The metrics are glsph.tools.accuracy's (`metrics`: force per mass in units of
|g|, density in rho_0, "at walls" within WALL_BAND h of a face of the box).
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
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import glsph  # noqa: E402
import glsph.gpu.context  # noqa: E402
from glsph.sim.scenes import load_scene  # noqa: E402
from glsph.tools import accuracy  # noqa: E402

CONFIGS = [("exact", "spiky"), ("cubic", "spiky"), ("exact", "wendland"), ("cubic", "wendland")]
TERMS = ("density", "pressure_force", "viscosity_force", "surface_force", "acceleration")


def tank_state(rng):
    sc = load_scene("tank")
    s = 0.05
    x = np.clip(sc.position + rng.uniform(-0.3, 0.3, sc.position.shape) * s, 0.0, 1.0)
    x[:, 1] = np.clip(x[:, 1] - 0.5 * s, 0.0, 1.0)        # the bottom layer on the floor
    # the scene's own settings only, so that a revision under --against keeps its defaults
    params = {k: v for k, v in sc.spec["params"].items() if k != "n"}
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


def measure(name, params, x, v, got=None, ref=None):
    """glsph.tools.accuracy's metrics of the GPU on one state against the direct sums `ref`
    (computed when None), or of `got` (a revision's own terms) against `ref`, split at the walls."""
    state = accuracy.State(name, params, x, v, np.ones(len(x), bool))
    if got is None:
        return {"state": name, **accuracy.measure(state, ref=ref)}
    near = accuracy.wall_distance(x, params) < accuracy.WALL_BAND * params.h
    return {"state": name, **accuracy.metrics(got, ref, params, state.alive, near)}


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


# Runs under the revision's own glsph, so it uses only what every revision since the
# levers has: Params.create, Simulation.evaluate, pipeline.walls and oracle.evaluate.
REVISION_PROBE = """
import json, sys
import numpy as np
import glsph
try:
    from glsph.reference import oracle
except ImportError:                     # a revision before the layer folders
    from glsph import oracle
cases, states, out = json.loads(sys.argv[1]), np.load(sys.argv[2]), {}
for i, case in enumerate(cases):
    x, v = states[f"x{i}"], states[f"v{i}"]
    params = glsph.Params.create(n=case["grid"], **case["params"])
    sim = glsph.Simulation(params, x, v)
    got, walls = sim.evaluate(), sim.pipeline.walls
    sim.release()
    ref = oracle.evaluate(x, v, params, walls=walls)
    for k in json.loads(sys.argv[4]):
        out[f"got{i}_{k}"], out[f"ref{i}_{k}"] = got[k], ref[k]
np.savez(sys.argv[3], **out)
"""


def measure_revision(rev, grids):
    """The metrics of `rev`'s own defaults on the same states: its GPU terms and its own
    direct sums from a subprocess importing that revision, measured here."""
    cases, arrays = [], {}
    for name, build in STATES.items():
        base, x, v = build(np.random.default_rng(123))
        for n in grids:
            arrays[f"x{len(cases)}"], arrays[f"v{len(cases)}"] = x, v
            cases.append({"state": name, "grid": n, "params": base})
    with tempfile.TemporaryDirectory() as tmp:
        archive = Path(tmp) / "rev.tar"
        subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), rev], check=True)
        subprocess.run(["tar", "-xf", str(archive), "-C", tmp], check=True)
        states, terms = Path(tmp) / "states.npz", Path(tmp) / "terms.npz"
        np.savez(states, **arrays)
        subprocess.run([sys.executable, "-c", REVISION_PROBE, json.dumps(cases), str(states), str(terms),
                        json.dumps(TERMS)], cwd=tmp, env={**os.environ, "PYTHONPATH": tmp}, check=True)
        with np.load(terms) as data:
            out = {k: data[k] for k in data.files}
    rows = []
    for i, case in enumerate(cases):
        params = glsph.Params.create(n=case["grid"], **case["params"])
        got, ref = ({k: out[f"{side}{i}_{k}"] for k in TERMS} for side in ("got", "ref"))
        row = measure(case["state"], params, arrays[f"x{i}"], arrays[f"v{i}"], got, ref)
        rows.append(dict(row, grid=case["grid"], sampling=f"{rev} defaults", pressure_kernel=""))
    return rows


def describe(row) -> str:
    return (f"{row['state']:5s} {row['grid']:3d}^3 {row['sampling']:5s} {row['pressure_kernel']:8s}  "
            f"density {row['density_rms']:.3%} (walls {row['density_rms_wall']:.3%})  "
            f"pressure {row['pressure_g_rms']:.3f} g  accel {row['total_g_rms']:.3f} g rms, "
            f"{row['total_g_p99']:.3f} g p99 (walls {row['total_g_rms_wall']:.3f} g)  "
            f"pressure rel. L2 {row['pressure_rel_l2']:.2%}")


def measure_configs(grids, log=print):
    """One row per state, grid and configuration of CONFIGS, on this checkout."""
    rows = []
    for name, build in STATES.items():
        base, x, v = build(np.random.default_rng(123))
        for n in grids:
            refs = {}
            for sampling, kernel in CONFIGS:
                p = glsph.Params.create(n=n, **{**base, "sampling": sampling, "pressure_kernel": kernel})
                # the direct sums depend on the kernel, and with walls on on how they sample the wall field
                key = (kernel, sampling if p.walls else None)
                if key not in refs:
                    refs[key] = accuracy.reference(accuracy.State(name, p, x, v, np.ones(len(x), bool)), p)
                row = measure(name, p, x, v, ref=refs[key])
                rows.append(dict(row, grid=n, sampling=sampling, pressure_kernel=kernel))
                log(describe(rows[-1]))
    return rows


def time_configs(grids, steps, repeats, log=print):
    """{(grid, sampling, kernel): median tank ms per step} over `repeats` interleaved rounds."""
    times = {}
    for _ in range(repeats):
        for n in grids:
            for sampling, kernel in CONFIGS:
                ms = step_ms(dict(n=n, sampling=sampling, pressure_kernel=kernel), steps)
                times.setdefault((n, sampling, kernel), []).append(ms)
    log(f"\ntank step time, median of {repeats} interleaved rounds of {steps} steps:")
    for (n, sampling, kernel), ms in times.items():
        base = np.median(times[(n, "exact", "spiky")])
        log(f"  {n:3d}^3 {sampling:5s} {kernel:8s} {np.median(ms):7.1f} ms  ({np.median(ms) / base:.2f}x exact+spiky)")
    return {key: float(np.median(ms)) for key, ms in times.items()}


def _run_header(argv) -> str:
    """What the table was measured on: command, commit, renderer, load, date."""
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    ctx = glsph.gpu.context.get_context()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    args = " ".join(sys.argv[1:] if argv is None else argv)
    text = (f"`python3 scripts/levers.py {args}` at {rev}, "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {ctx.info['GL_RENDERER']}, "
            f"{os.cpu_count()} cores, load average {load} at the end. See docs/accuracy.md.")
    # the docs' prose is wrapped at 100 characters (tests/docs/test_docs_wrap.py)
    return "# Accuracy levers, measured\n\n" + textwrap.fill(text, 100, break_long_words=False,
                                                          break_on_hyphens=False) + "\n\n"


def markdown(rows) -> str:
    """One table row per state, grid and configuration, errors in physical units."""
    head = ("| state | grid | configuration | density RMS / rho_0 (at walls) | pressure force / m, RMS "
            "| acceleration RMS, p99 (at walls) | pressure rel. L2 | tank ms/step |\n|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        config = f"{r['sampling']} {r['pressure_kernel']}".strip()
        walls = f" ({r['density_rms_wall']:.3%})" if r["density_rms_wall"] == r["density_rms_wall"] else ""
        awalls = f" ({r['total_g_rms_wall']:.3f} g)" if r["total_g_rms_wall"] == r["total_g_rms_wall"] else ""
        ms = f"{r['tank_ms_step']:.1f}" if r.get("tank_ms_step", float("nan")) == r.get("tank_ms_step") else "-"
        lines.append(f"| {r['state']} | {r['grid']}^3 | {config} | {r['density_rms']:.3%}{walls} | "
                     f"{r['pressure_g_rms']:.3f} g | {r['total_g_rms']:.3f} g, {r['total_g_p99']:.3f} g"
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
    log = lambda message: print(message, flush=True)  # noqa: E731
    rows = []
    if args.against:
        rows = measure_revision(args.against, args.grids)
        for row in rows:
            log(describe(row))
    rows += measure_configs(args.grids, log)
    times = time_configs(args.grids, args.steps, args.repeats, log)
    for row in rows:
        row["tank_ms_step"] = times.get((row["grid"], row["sampling"], row["pressure_kernel"]), float("nan"))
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
