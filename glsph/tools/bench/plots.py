"""The plots of `glsph bench`, drawn with pillow (glsph.tools.plot): the Pareto front of
time against the force error on the settled states, and the paper's Figure 4;
write_outputs / rebuild write them with results.md."""
from __future__ import annotations

import json
import math
from pathlib import Path

from ..plot import INK, PAPER_INK, Axes, font, limits, shape_marker
from .report import in_group, is_split, pareto_front, report
from .results import PAPER_CARD, PAPER_FPS, PARETO_ERROR, read_csv

GRID_COLORS = {16: (31, 119, 180), 32: (44, 160, 44), 64: (255, 127, 14), 128: (148, 103, 189)}


SHAPES = {("float32", "exact"): "o", ("float32", "hardware"): "s", ("float16", "exact"): "^",
          ("float16", "hardware"): "d"}


def plot_pareto(rows, path, info):
    from PIL import Image
    pts = [r for r in rows if in_group(r, "pareto") and math.isfinite(r.get(PARETO_ERROR, math.nan))]
    if not pts:
        return
    image = Image.new("RGB", (980, 640), "white")
    ax = Axes(image, (110, 60, 710, 560), limits([r["ms_step"] for r in pts], True),
              limits([r[PARETO_ERROR] for r in pts], True),
              title="settled cup and tank (direct sums), h = 0.2: force error against time",
              xlabel="ms per step of the cup (wall clock, median)",
              ylabel="force per mass error, RMS (units of |g|)")
    front = pareto_front(pts)
    ax.line([(r["ms_step"], r[PARETO_ERROR]) for r in front], (120, 120, 120), width=3)
    for r in pts:
        ax.marker(r["ms_step"], r[PARETO_ERROR], GRID_COLORS.get(r["n"], INK),
                  SHAPES.get((r["precision"], r["sampling"]), "o") if is_split(r) else "x", filled=r["self_correction"])
    placed = []
    for r in front:
        px, py = ax.px(r["ms_step"], r[PARETO_ERROR])
        ax.draw.ellipse((px - 9, py - 9, px + 9, py + 9), outline=INK, width=1)
        label = (f"{r['n']}^3{' corr' if r['self_correction'] else ''}{'' if is_split(r) else ' p(x_c)'}"
                 f"{' f16' if r['precision'] == 'float16' else ''}{' hw' if r['sampling'] == 'hardware' else ''}"
                 + (f" {r['knobs']}" if r.get("knobs") else ""))
        for dy in (-12, 16, -26, 30):        # first free spot beside the point, else no label
            box = ax.draw.textbbox((px + 12, py + dy), label, font=font(12), anchor="ld")
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed):
                placed.append(box)
                ax.text((px + 12, py + dy), label, anchor="ld", fill=(90, 90, 90), size=12)
                break
    # legend
    x, y = 720, 80
    ax.text((x, y), "grid", size=14)
    for n, color in GRID_COLORS.items():
        if any(r["n"] == n for r in pts):
            y += 22
            ax.draw.ellipse((x, y - 5, x + 10, y + 5), fill=color)
            ax.text((x + 18, y), f"{n}^3", anchor="lm")
    y += 34
    ax.text((x, y), "precision, sampling", size=14)
    for (prec, samp), shape in SHAPES.items():
        y += 22
        shape_marker(ax.draw, x + 5, y, shape, INK, filled=False)
        ax.text((x + 18, y), f"{prec}, {samp}", anchor="lm")
    y += 22
    shape_marker(ax.draw, x + 5, y, "x", INK, filled=False)
    ax.text((x + 18, y), "float32, exact, p(x_c) in F", anchor="lm")
    y += 34
    ax.text((x, y), "filled: self-correction on", anchor="lm")
    y += 20
    ax.text((x, y), "hollow: off", anchor="lm")
    y += 20
    ax.text((x, y), "ringed + grey line: Pareto front", anchor="lm")
    ax.text((480, 620), f"{info['renderer']}, {info['cpus']} CPUs", anchor="mm", fill=(90, 90, 90))
    image.save(path)


def plot_figure4(rows, path, info):
    from PIL import Image
    count = sorted((r for r in rows if in_group(r, "count")), key=lambda r: r["particles"])
    hs = sorted((r for r in rows if in_group(r, "h")), key=lambda r: r["h"])
    if not count and not hs:
        return
    image = Image.new("RGB", (1140, 520), "white")
    ours, paper = (44, 160, 44), PAPER_INK
    for k, (data, key, xlog, title, xlabel) in enumerate(
            ((count, "particles", True, "FPS against particle count (block, 32^3, h = 0.2)", "particles"),
             (hs, "h", False, "FPS against kernel radius (cup, 2400 particles, 32^3)", "kernel radius h"))):
        if not data:
            continue
        xs = [r[key] for r in data] + [2400 if key == "particles" else 0.2]
        ys = [r["fps"] for r in data] + [PAPER_FPS[32]]
        x0 = 110 + k * 560
        ax = Axes(image, (x0, 50, x0 + 430, 420), limits(xs, xlog), limits(ys, True), xlog=xlog, ylog=True,
                  title=title, xlabel=xlabel, ylabel="frames (steps) per second")
        ax.line([(r[key], r["fps"]) for r in data], ours)
        for r in data:
            ax.marker(r[key], r["fps"], ours)
        ax.marker(2400 if key == "particles" else 0.2, PAPER_FPS[32], paper, "s")
        if key == "particles":
            cup = [r for r in rows if in_group(r, "grid") and r["n"] == 32]
            for r in cup:
                ax.marker(r["particles"], r["fps"], (31, 119, 180), "d")
    from PIL import ImageDraw
    d, lx = ImageDraw.Draw(image), 110
    for color, shape, label in ((ours, "o", f"glsph ({info['renderer']}, {info['cpus']} CPUs)"),
                                ((31, 119, 180), "d", "glsph, the settled cup at 32^3"),
                                (paper, "s", f"paper: the cup, 32^3, h = 0.2 ({PAPER_CARD})")):
        shape_marker(d, lx + 5, 497, shape, color)
        d.text((lx + 16, 497), label, fill=INK, font=font(), anchor="lm")
        lx += 330
    image.save(path)


def write_outputs(rows, out: Path, info: dict, command: str = "", elapsed=None, log=print):
    """results.md and the two plots from the rows (as measured, or read back from results.csv)."""
    (out / "results.md").write_text(report(rows, info, command, elapsed))
    try:
        plot_pareto(rows, out / "bench_pareto.png", info)
        plot_figure4(rows, out / "bench_figure4.png", info)
    except Exception as exc:  # a plot is a convenience; the numbers are already written
        log(f"glsph: warning: plot failed: {exc}")


def rebuild(out: Path, log=print):
    """Write results.md and the plots again from out/results.csv and out/machine.json."""
    out = Path(out)
    meta = json.loads((out / "machine.json").read_text())
    write_outputs(read_csv(out / "results.csv"), out, meta["info"], meta.get("command", ""), meta.get("elapsed"), log)
    log(f"rewrote {out / 'results.md'}, bench_pareto.png, bench_figure4.png from results.csv")
