"""`glsph compare`'s outputs: SCENE_numbers.csv, SCENE_curves.csv and SCENE.png of one run
(glsph.tools.compare.run), and docs/compare.md over the scenes (scripts/compare.py)."""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ..model.files import write_atomic
from .markdown import wrap

COLORS = {"gpu": (30, 110, 200), "direct": (40, 150, 60), "data": (20, 20, 20), "line": (150, 150, 150)}


def write_csvs(out: Path, scene: str, numbers: dict, curves: dict):
    """SCENE_numbers.csv (name, value) and SCENE_curves.csv (curve, x, gpu, direct)."""
    for name, rows, header in ((f"{scene}_numbers.csv", [[k, v] for k, v in numbers.items()], ["name", "value"]),
                               (f"{scene}_curves.csv", [[c, *vals] for c, xs in curves.items()
                                                        for vals in zip(*xs)], ["curve", "x", "gpu", "direct"])):
        text = io.StringIO(newline="")
        w = csv.writer(text)
        w.writerow(header)
        w.writerows([[repr(float(c)) if isinstance(c, (float, np.floating)) else c for c in row]
                     for row in rows])
        write_atomic(out / name, text.getvalue().encode())


def read_numbers(path) -> dict:
    """SCENE_numbers.csv back as {name: number, or the text where it is none}."""
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            v = row["value"]
            try:
                out[row["name"]] = int(v) if v.lstrip("-").isdigit() else float(v)
            except ValueError:
                out[row["name"]] = v if v else None
    return out


def plot(path: Path, curves: dict, panels: list):
    """One panel per entry of `panels`: the GPU and the direct sums (and data or a
    reference line where the panel names one), drawn with glsph.tools.plot."""
    from PIL import Image
    from .plot import Axes, limits
    width = 520
    image = Image.new("RGB", (width * len(panels) + 40, 500), "white")
    for k, panel in enumerate(panels):
        x, g, d = (np.asarray(v, float) for v in curves[panel["curve"]])
        series = [("glsph (GPU)", x, g, COLORS["gpu"]), ("direct sums", x, d, COLORS["direct"])]
        if panel.get("extra"):
            series.append(("", *(np.asarray(v, float) for v in curves[panel["extra"]][:2]), COLORS["line"]))
        xs = np.concatenate([s[1] for s in series])
        ys = np.concatenate([s[2] for s in series])
        data = panel.get("data")
        if data is not None:
            keep = data[0] <= x.max()
            data = (data[0][keep], data[1][keep])
            xs, ys = np.concatenate([xs, data[0]]), np.concatenate([ys, data[1]])
        fin = np.isfinite(xs) & np.isfinite(ys)
        box = (90 + k * width, 50, 90 + k * width + width - 130, 420)
        ax = Axes(image, box, limits(list(xs[fin]), False), limits(list(ys[fin]), False), xlog=False,
                  ylog=False, title=panel["title"], xlabel=panel["xlabel"], ylabel=panel["ylabel"])
        for label, sx, sy, color in series:
            ok = np.isfinite(sx) & np.isfinite(sy)
            ax.line(list(zip(sx[ok], sy[ok])), color, 2 if label else 1)
        if data is not None:
            for tx, ty in zip(*data):
                ax.marker(tx, ty, COLORS["data"], "o", filled=False, r=4)
        for j, (label, _, _, color) in enumerate(s for s in series if s[0]):
            ax.draw.line((box[0] + 12, box[1] + 16 + 18 * j, box[0] + 36, box[1] + 16 + 18 * j), fill=color, width=3)
            ax.text((box[0] + 42, box[1] + 16 + 18 * j), label, anchor="lm")
    write_atomic(path, write=lambda f: image.save(f, format="PNG"))


# ---------------------------------------------------------------- docs/compare.md

WHAT = {"cup": "fill height over the pour and the settled fill profile",
        "tank": "pressure p_i / 2 against depth after settling",
        "dambreak": "surge front z / a against T", "drop": "l = 4 amplitude and its period"}
WHAT["paper-cup"] = WHAT["cup"]               # the same cup, the paper's regime


def _value(v):
    if v is None or v == "":
        return "-"
    if isinstance(v, (int, np.integer)) or isinstance(v, str):
        return str(v)
    return f"{v:.4g}" if math.isfinite(v) else "-"


def markdown(results: dict, command: str, info: str, images: str) -> str:
    """docs/compare.md from {scene: numbers}: every number run() returned, per scene."""
    md = ["# glsph against the direct sums: what a user sees\n",
          "Each scene runs twice from the same start: on the GPU (`glsph.Simulation`, the scene's defaults) "
          "and by Müller's float64 direct sums with exact neighbours (`glsph.reference.baseline.step`, the same wall "
          "field, emitter and collisions). The direct sums are the model's own truth; what differs is the "
          "grid's error, accumulated over the run. Differences are in the quantity's unit (m, a, "
          "rho_0 g H, s), never a ratio to a value that can vanish.\n",
          f"Command: `{command}`; {info}.\n",
          "| scene | compared | steps | grid | seconds | GPU ms/step | direct ms/step |", "|---|---|---|---|---|---|---|"]
    for scene, n in results.items():
        md.append(f"| {scene} | {WHAT[scene]} | {n['steps']} | {n['grid']} | {n['seconds']:.0f} | "
                  f"{_value(n['gpu_ms_per_step'])} | {_value(n['direct_ms_per_step'])} |")
    md.append("\nThe ms per step are each run's own (stepping and readback for the curves), on a shared machine: "
              "they say how long the comparison takes, not how fast either method is.\n")
    for scene, n in results.items():
        md.append(f"\n## {scene}: {WHAT[scene]}\n\n![{scene}]({images}/{scene}.png)\n")
        md.append("| quantity | value |\n|---|---|")
        md.extend(f"| {k} | {_value(v)} |" for k, v in n.items()
                  if k not in ("steps", "grid", "seconds", "gpu_ms_per_step", "direct_ms_per_step"))
        md.append("")
    md.append("\nNames: `_gpu` / `_direct` the two runs; `_difference` GPU minus direct at the end; "
              "`_rms_difference` RMS over the curve (the cup's fill height over time, its profile over height; "
              "the tank's p_i / 2 over depth, in rho_0 g H; the dam break's front over T, in a; the drop's a4 "
              "over t). The curves are in DIR/SCENE_curves.csv.\n")
    return wrap("\n".join(md))
