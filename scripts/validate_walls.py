#!/usr/bin/env python3
"""The walls' validation: a column at rest, the settled dam break, the wall field.

    python3 scripts/validate_walls.py            # about 45 min on llvmpipe, 2 shared cores
    python3 scripts/validate_walls.py --quick    # shorter runs, a look only

Writes docs/images/validation_walls_rest.png (kinetic energy and density next
to the walls of the dam break's column at rest, walls on), validation_walls_
dambreak.png (the settled dam break on the GPU, slip and no-slip, and by the
direct sums, against Martin & Moyce 1952) and prints the tables of
docs/validation.md's sections 1 and 4 (markdown) to stdout. The cases are
glsph.tools.validation's functions.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from glsph.tools import validation as V  # noqa: E402
from glsph.tools.plot import Axes, limits  # noqa: E402
from glsph.sim.scenes import DATA  # noqa: E402
from glsph.tools.validation.rest import energy_growth, run_rest  # noqa: E402

COLORS = {"gpu": (30, 110, 200), "gpu_noslip": (214, 96, 20), "direct": (40, 150, 60),
          "gpu_mirror": (150, 150, 150), "direct_small": (130, 60, 170), "gpu_visc": (214, 96, 20),
          "data": (20, 20, 20)}
LABELS = {"gpu": "glsph, walls on, slip", "gpu_noslip": "glsph, walls on, no-slip floor",
          "direct": "direct sums, walls on, slip", "gpu_mirror": "glsph, mirror wall force (old)",
          "direct_small": "direct sums, column a/2 wide", "gpu_visc": "glsph, viscosity 0.01 (10x)"}


def log(message):
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def shipped_state():
    with np.load(DATA / "dambreak_settled.npz") as d:
        x = np.clip(np.asarray(d["position"], np.float64), 0.0, [0.1, 0.25, 0.075])
    return x, np.zeros_like(x)


def rest_runs(quick):
    t = 0.2 if quick else 1.0
    runs = {"gpu": run_rest(t, "gpu", state=shipped_state())}
    log("rest: gpu")
    runs["gpu_mirror"] = run_rest(0.3 * t, "gpu", state=shipped_state(), wall_force="mirror")
    log("rest: gpu mirror")
    runs["gpu_visc"] = run_rest(0.3 * t, "gpu", state=shipped_state(), viscosity=0.01)
    log("rest: gpu, viscosity 0.01")
    runs["direct_small"] = run_rest(0.4 * t, "direct", width=0.05, t_settle=0.15)
    log("rest: direct sums")
    return runs


def dambreak_runs(quick):
    T_gpu, T_direct = (2.6, 2.6) if quick else (9.3, 5.5)
    runs = {"gpu": V.run_dambreak(T_gpu)}
    log("dam break: gpu")
    runs["gpu_noslip"] = V.run_dambreak(T_gpu, no_slip="floor")
    log("dam break: gpu no-slip")
    runs["direct"] = V.run_dambreak(T_direct, method="direct")
    log("dam break: direct sums")
    return runs


def _image(w, h):
    from PIL import Image
    return Image.new("RGB", (w, h), "white")


def legend(ax, x, y, entries):
    for i, (label, color) in enumerate(entries):
        yy = y + 18 * i
        ax.draw.line((x, yy, x + 22, yy), fill=color, width=3)
        ax.text((x + 30, yy), label, anchor="lm")


def plot_rest(runs, path):
    img = _image(1100, 560)
    t_hi = max(r["t"][-1] for r in runs.values())
    ke = [v for r in runs.values() for v in r["kinetic"] if v > 0]
    ax = Axes(img, (90, 60, 520, 480), (0, t_hi), limits(ke + [1e-4], True), xlog=False, ylog=True,
              title="Column at rest, walls on: kinetic energy", xlabel="t (s)", ylabel="0.5 <v^2> / (g a)")
    ax.line([(0, 1e-4), (t_hi, 1e-4)], (170, 170, 170), 1)
    rho = [v for r in runs.values() for v in r["rho_wall"]] + [0.98, 1.02]
    ax2 = Axes(img, (640, 60, 1070, 480), (0, t_hi), limits(rho, False), xlog=False, ylog=False,
               title="mean rho_i / rho_0 next to the walls", xlabel="t (s)", ylabel="rho / rho_0")
    for y in (0.98, 1.02):
        ax2.line([(0, y), (t_hi, y)], (170, 170, 170), 1)
    for key, r in runs.items():
        ax.line([(t, max(e, 1e-12)) for t, e in zip(r["t"], r["kinetic"])], COLORS[key], 2)
        ax2.line(list(zip(r["t"], r["rho_wall"])), COLORS[key], 2)
    legend(ax, 110, 80, [(LABELS[k], COLORS[k]) for k in runs])
    img.save(path)


def plot_dambreak(runs, path):
    img = _image(1100, 580)
    Td, Zd = V.martin_moyce()
    T_hi = max(r["T"][-1] for r in runs.values()) + 0.2
    L = runs["gpu"]["L"] / runs["gpu"]["a"]
    ax = Axes(img, (80, 60, 660, 510), (0, T_hi), (0, L + 0.6), xlog=False, ylog=False,
              title="Dam break, settled start, walls on", xlabel="T = t sqrt(2 g / a)", ylabel="Z = z / a")
    ax.line([(0, 1), (min(T_hi, (L - 1) / 2), 1 + 2 * min(T_hi, (L - 1) / 2))], (200, 200, 200), 1)
    for key, r in runs.items():
        ax.line(list(zip(r["T"], r["Z"])), COLORS[key], 2)
    for t, z in zip(Td, Zd):
        ax.marker(t, z, COLORS["data"], "o", filled=False, r=5)
    legend(ax, 100, 80, [(LABELS[k], COLORS[k]) for k in runs] + [("Martin & Moyce (1952), rings", COLORS["data"])])
    errs = {k: V.front_error(r) for k, r in runs.items()}
    vals = [e for k in errs for e in errs[k]["err"]] + [0.0]
    ax2 = Axes(img, (760, 60, 1070, 510), (0, T_hi), limits(vals, False, 0.12), xlog=False, ylog=False,
               title="error at the data points", xlabel="T", ylabel="Z_sim - Z_data")
    ax2.line([(0, 0), (T_hi, 0)], (25, 25, 25), 1)
    for key, e in errs.items():
        if e["points"]:
            ax2.line(list(zip(e["T"], e["err"])), COLORS[key], 2)
    img.save(path)


def up_to(result, T_max):
    """front_error over the data points with T <= T_max."""
    T_data, Z_data = V.martin_moyce()
    keep = T_data <= T_max + 1e-9
    return V.front_error(result, (T_data[keep], Z_data[keep]))


def tables(rest, db):
    out = ["| run | t (s) | 0.5 <v^2> / (g a) at the end | growth over the last half | rho next to walls (mean, end) "
           "| max | ms / step |", "|---|---|---|---|---|---|---|"]
    for k, r in rest.items():
        out.append(f"| {LABELS[k]} | {r['t'][-1]:.2f} | {r['kinetic'][-1]:.1e} | {energy_growth(r, r['t'][-1] / 2):.2f} "
                   f"| {r['rho_wall'][-1]:.4f} | {r['rho_wall_max'][-1]:.3f} | {r['ms_per_step']:.0f} |")
    out += ["", "| run | up to T | points | rms error (a) | mean (a) | max (a) | rms to T = 5 (a) | ms / step |",
            "|---|---|---|---|---|---|---|---|"]
    for k, r in db.items():
        e, e5 = V.front_error(r), up_to(r, 5.0)
        out.append(f"| {LABELS[k]} | {e['T_wall']:.2f} | {e['points']} | {e['rms']:.2f} | {e['mean']:+.2f} | "
                   f"{e['max_abs']:.2f} | {e5['rms']:.2f} | {r['ms_per_step']:.0f} |")
    for k in ("gpu", "gpu_noslip"):
        d = V.front_difference(db[k], db["direct"], T_max=5.0)
        out.append(f"\n{LABELS[k]} against the direct sums up to T = {d['T_max']:.2f}: rms {d['rms']:.2f} a, "
                   f"max {d['max_abs']:.2f} a, mean {d['mean']:+.2f} a.")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    images = Path("/tmp/glsph-validate") if args.quick else ROOT / "docs" / "images"
    images.mkdir(parents=True, exist_ok=True)
    rest = rest_runs(args.quick)
    plot_rest(rest, images / "validation_walls_rest.png")
    db = dambreak_runs(args.quick)
    plot_dambreak(db, images / "validation_walls_dambreak.png")
    print(tables(rest, db))


if __name__ == "__main__":
    main()
