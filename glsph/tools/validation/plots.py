"""The validation reports' figures (docs/images/validation_*.png), drawn with glsph.tools.plot."""
from __future__ import annotations

import math

import numpy as np

from ..plot import INK, Axes, limits, shape_marker
from .core import koshizuka_oka_mps, martin_moyce
from .dambreak import front_error, release_delay
from .runs import WALL_LABELS, db_label, grid_name, ms, tank_label

COLORS = {"data": (20, 20, 20), "coarse": (214, 96, 20), "fine": (30, 110, 200), "direct": (40, 150, 60),
          "direct_fine": (130, 60, 170),
          "nowalls": (214, 96, 20), "line": (20, 20, 20), "weight": (150, 150, 150), "raw": (160, 190, 230)}
WALL_COLORS = {"gpu": (170, 60, 160), "gpu_noslip": (214, 96, 20), "direct": (40, 150, 60),
               "gpu_slip": (30, 110, 200), "direct_slip": (120, 190, 120),
               "gpu_gradient": (150, 150, 150), "direct_small": (40, 150, 60), "gpu_visc": (214, 96, 20),
               "gpu_poly6": (200, 40, 40), "direct_own": (20, 90, 40), "direct_a16": (130, 60, 170),
               "data": (20, 20, 20)}
DB_ORDER = ("coarse", "fine", "direct", "direct_fine")


def image(w, h):
    from PIL import Image
    return Image.new("RGB", (w, h), "white")


def legend(ax, x, y, entries):
    """entries: (label, color, 'line' | 'o' | 'ring' | 'square')."""
    for i, (label, color, kind) in enumerate(entries):
        yy = y + 18 * i
        if kind == "line":
            ax.draw.line((x, yy, x + 22, yy), fill=color, width=3)
        elif kind == "square":
            shape_marker(ax.draw, x + 11, yy, "s", color, True, 2)
        else:
            r = 4
            ax.draw.ellipse((x + 11 - r, yy - r, x + 11 + r, yy + r), outline=color, width=2,
                            fill=color if kind == "o" else (255, 255, 255))
        ax.text((x + 30, yy), label, anchor="lm")


def _light(c):
    return tuple(int(255 - 0.45 * (255 - v)) for v in c)


# ---------------------------------------------------------------- the dam break

def _front_panel(img, title, T_hi, L):
    """The left panel: Z against T, the far wall's height and Ritter's shallow-water front."""
    ax = Axes(img, (80, 60, 660, 510), (0, T_hi), (0, L + 0.6), xlog=False, ylog=False,
              title=title, xlabel="T = t sqrt(2 g / a)", ylabel="Z = z / a")
    T_ritter = min(T_hi, (L - 1) / 2)
    ax.line([(0, 1), (T_ritter, 1 + 2 * T_ritter)], (200, 200, 200), 1)
    return ax


def _error_panel(img, errs, colors, T_hi, markers):
    """The right panel: Z_sim - Z_data at the data's points, one curve a run."""
    vals = [e for k in errs for e in errs[k]["err"]] + [0.0]
    ax = Axes(img, (760, 60, 1070, 510), (0, T_hi), limits(vals, False, 0.12), xlog=False, ylog=False,
              title="error at the data points", xlabel="T", ylabel="Z_sim - Z_data")
    ax.line([(0, 0), (T_hi, 0)], INK, 1)
    for key, e in errs.items():
        if e and e["points"]:
            ax.line(list(zip(e["T"], e["err"])), colors[key], 2)
            if markers:
                for t, d in zip(e["T"], e["err"]):
                    ax.marker(t, d, colors[key], "o", r=3)
    return ax


def plot_dambreak(db, path):
    """The surge front of every run of dambreak_runs, with Martin & Moyce's points and the errors."""
    img = image(1100, 580)
    runs, (Td, Zd) = db["runs"], db["data"]
    T_hi = max(r["T"][-1] for r in runs.values()) + 0.2
    L = runs["coarse"]["L"] / runs["coarse"]["a"]
    ax = _front_panel(img, "Dam break, n^2 = 2: the surge front", T_hi, L)
    ax.line([(0, L), (T_hi, L)], (170, 170, 170), 1)
    ax.text(ax.px(T_hi - 0.1, L), "far wall", anchor="rd", fill=(120, 120, 120))
    ax.text(ax.px(1.85, 1 + 2 * 1.95), "shallow water (Ritter): Z = 1 + 2T", anchor="rb",
            fill=(150, 150, 150), size=12)
    entries = []
    for key in (k for k in DB_ORDER if k in runs):
        ax.line(list(zip(runs[key]["T"], runs[key]["Z"])), COLORS[key], 2)
        entries.append((db_label(key, runs[key]), COLORS[key], "line"))
    for t, z in zip(Td, Zd):
        if t <= T_hi:
            ax.marker(t, z, COLORS["data"], "o", filled=False, r=5)
    entries.append(("Martin & Moyce (1952)", COLORS["data"], "ring"))
    legend(ax, 100, 80, entries)
    _error_panel(img, {k: db["errors"][k] for k in DB_ORDER if k in db["errors"]}, COLORS, T_hi, True)
    img.save(path)


def _delay_panel(img, runs, colors):
    """The third panel: the rms error up to T = 5 if the release came dT later (release_delay)."""
    fits = {k: release_delay(r) for k, r in runs.items()}
    top = max(max(f["rms_of"]) for f in fits.values())
    ax = Axes(img, (1160, 60, 1470, 510), (0, fits["gpu"]["delays"][-1]), (0, 1.1 * top), xlog=False, ylog=False,
              title="rms to T = 5, release delayed by dT", xlabel="dT", ylabel="rms (a)")
    for key, f in fits.items():
        ax.line(list(zip(f["delays"], f["rms_of"])), colors[key], 2)
        ax.marker(f["delay"], f["rms"], colors[key], "o", r=4)
    return ax


def plot_walls_dambreak(runs, path, title="Dam break, settled start, walls on"):
    """The settled dam break (walls_dambreak_runs, starts_runs) against Martin & Moyce, the
    errors, and the rms error against a delay of the release."""
    img = image(1500, 580)
    Td, Zd = martin_moyce()
    T_hi = max(r["T"][-1] for r in runs.values()) + 0.2
    L = runs["gpu"]["L"] / runs["gpu"]["a"]
    ax = _front_panel(img, title, T_hi, L)
    for key, r in runs.items():
        ax.line(list(zip(r["T"], r["Z"])), WALL_COLORS[key], 2)
    for t, z in zip(Td, Zd):
        if t <= T_hi:                               # a short run's axes end before the data do
            ax.marker(t, z, WALL_COLORS["data"], "o", filled=False, r=5)
    for t, z in zip(*koshizuka_oka_mps()):
        if t <= T_hi:
            ax.marker(t, z, WALL_COLORS["data"], "s", r=2)
    legend(ax, 100, 80, [(WALL_LABELS[k], WALL_COLORS[k], "line") for k in runs]
           + [("Martin & Moyce (1952)", WALL_COLORS["data"], "ring"),
              ("MPS front, Koshizuka & Oka (1996)", WALL_COLORS["data"], "square")])
    _error_panel(img, {k: front_error(r) for k, r in runs.items()}, WALL_COLORS, T_hi, False)
    _delay_panel(img, runs, WALL_COLORS)
    img.save(path)


# ---------------------------------------------------------------- the tank

def _tank_names(key):
    return [key, key + "_direct"] + (["tank_nowalls"] if key == "tank" else [])


def _styles(key):
    return {key: "fine", key + "_direct": "direct", "tank_nowalls": "nowalls"}


def _pressure_panel(img, tk, key, r, box):
    H = r["H"]
    title = f"{'tank scene' if key == 'tank' else 'deeper pool'}: {H:g} m = {H / r['h']:.1f} h deep"
    names, styles = _tank_names(key), _styles(key)
    pmax = max(np.nanmax(tk[n]["p_sph"]) for n in names)
    ax = Axes(img, box, (0, 1.08 * pmax), (0, 1.15 * H), xlog=False, ylog=False,
              title=f"pressure, {title}", xlabel="p (kPa)", ylabel="y (m)")
    ys = np.linspace(0, H, 60)
    ax.line([(r["rest_density"] * r["g"] * (H - y), y) for y in ys], COLORS["line"], 2)
    ax.line([(2 * r["rest_density"] * r["g"] * (H - y), y) for y in ys], (200, 200, 200), 1)
    entries = [("rho_0 g (H - y)   (grey: twice that)", COLORS["line"], "line")]
    for n in names:
        q = tk[n]
        ok = q["bin_count"] > 0
        ax.line(list(zip(q["p_sph"][ok], q["y"][ok])), COLORS["raw"] if n == key else _light(COLORS[styles[n]]), 1)
        ax.line(list(zip(0.5 * q["p_sph"][ok], q["y"][ok])), COLORS[styles[n]], 2)
        entries.append((tank_label(n, q) + ": p_i / 2", COLORS[styles[n]], "line"))
    entries.append(("thin: p_i = k (rho_i - rho_0) itself", COLORS["raw"], "line"))
    legend(ax, box[0] + 150, box[1] + 22, entries)


def _density_panel(img, tk, key, r, box):
    H = r["H"]
    names, styles = _tank_names(key), _styles(key)
    hi = max(max(np.nanmax(tk[n]["rho_actual"]), np.nanmax(tk[n]["rho_sph"])) for n in names)
    ax = Axes(img, box, (0, 1.05 * hi), (0, 1.15 * H), xlog=False, ylog=False,
              title="density (line: SPH rho_i; dots: mass / volume)", xlabel="rho / rho_0", ylabel="y (m)")
    ax.line([(1.0, 0), (1.0, H)], (170, 170, 170), 1)
    ax.line([(0, H), (1.0, H)], (170, 170, 170), 1)
    entries = []
    for n in names:
        q = tk[n]
        ok = q["bin_count"] > 0
        ax.line(list(zip(q["rho_sph"][ok], q["y"][ok])), COLORS[styles[n]], 2)
        for x, y in zip(q["rho_actual"][::2], q["y"][::2]):
            if 0.02 < x < 1.05 * hi and y < 1.15 * H:
                ax.marker(x, y, COLORS[styles[n]], "o", filled=False, r=3)
        entries.append((tank_label(n, q), COLORS[styles[n]], "line"))
    legend(ax, box[0] + 20, box[1] + 22, entries)


def plot_tank(tk, path):
    """Pressure (top row) and density (bottom row) against height, tank scene and deeper pool."""
    img = image(1100, 960)
    for key, box in (("tank", (90, 60, 500, 430)), ("deep", (640, 60, 1050, 430))):
        _pressure_panel(img, tk, key, tk[key], box)
        _density_panel(img, tk, key, tk[key], (box[0], box[1] + 480, box[2], box[3] + 480))
    img.save(path)


# ---------------------------------------------------------------- the drop

def _fitted(r):
    """The damped cosine fitted to a4 (run_drop's fit) at 300 times from t_skip on."""
    f = r["fit"]
    tt = np.linspace(r["t_skip"], r["t"][-1], 300)
    env = np.exp(-(tt - r["t_skip"]) / f["decay_time"]) if f["decay_time"] else 1.0
    return tt, f["offset"] + f["amplitude"] * env * np.cos(2 * math.pi * (tt - r["t_skip"]) / f["period"] + f["phase"])


def plot_drop(dr, path):
    """Sphericity and the l = 4 amplitude a4 against time, with the fitted oscillations."""
    img = image(1100, 520)
    g, d, s = dr["gpu"], dr["direct"], dr["still"]
    t_hi = max(g["t"][-1], d["t"][-1]) * 1e3
    lo = min(np.min(g["sphericity"]), np.min(d["sphericity"]), np.min(s["sphericity"]))
    ax = Axes(img, (80, 60, 500, 440), (0, t_hi), (min(lo, 0.85) - 0.01, 1.0), xlog=False, ylog=False,
              title="drop: sphericity", xlabel="t (ms)", ylabel="1 - std(r) / mean(r)")
    for r, key in ((s, "coarse"), (d, "direct"), (g, "fine")):
        ax.line(list(zip(r["t"] * 1e3, r["sphericity"])), COLORS[key], 2)
    legend(ax, 240, 330, [(f"glsph {grid_name(g)}", COLORS["fine"], "line"), ("direct sums", COLORS["direct"], "line"),
                          ("glsph, no surface tension", COLORS["coarse"], "line")])
    ax2 = Axes(img, (620, 60, 1060, 440), (0, t_hi), limits(list(g["a4"]) + list(d["a4"]), False, 0.1),
               xlog=False, ylog=False, title="drop: l = 4 (cubic) amplitude a4", xlabel="t (ms)", ylabel="a4")
    ax2.line([(0, 0), (t_hi, 0)], INK, 1)
    for r, key in ((d, "direct"), (g, "fine")):
        ax2.line(list(zip(r["t"] * 1e3, r["a4"])), COLORS[key], 2)
        if r["fit"].get("period"):
            tt, yy = _fitted(r)
            ax2.line(list(zip(tt * 1e3, yy)), _light(COLORS[key]), 1)
    P = g["rayleigh"][4]["damped_period"] * 1e3
    ax2.text((630, 492), f"Rayleigh l = 4: {P:.1f} ms.  Fitted (thin lines): glsph {ms(g['period'])}, "
             f"direct sums {ms(d['period'])}", anchor="la", size=12)
    img.save(path)


# ---------------------------------------------------------------- the column at rest

def plot_rest(runs, path):
    """Kinetic energy (log) and rho_i / rho_0 next to the walls of the column at rest (rest_runs)."""
    img = image(1100, 560)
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
        ax.line([(t, max(e, 1e-12)) for t, e in zip(r["t"], r["kinetic"])], WALL_COLORS[key], 2)
        ax2.line(list(zip(r["t"], r["rho_wall"])), WALL_COLORS[key], 2)
    legend(ax, 110, 80, [(WALL_LABELS[k], WALL_COLORS[k], "line") for k in runs])
    img.save(path)


SAMPLING_NAMES = {"cubic6": "six-point (cubic6)", "cubic": "Catmull-Rom (cubic)", "exact": "trilinear (exact)",
                  "hardware": "hardware bilinear"}


def plot_reading(curves, path):
    """The mean reading's error against r / h (grid_bias.reading_curves), one panel per sampling:
    a plain splat's and the filtered one's."""
    img = image(1100, 460)
    lo = min(min(c[1].min(), c[2].min()) for c in curves.values())
    hi = max(max(c[1].max(), c[2].max()) for c in curves.values())
    for i, (sampling, (q, plain, filtered)) in enumerate(curves.items()):
        ax = Axes(img, (90 + 540 * i, 60, 520 + 540 * i, 400), (0.0, 1.0), limits([lo, hi, 0.0], False),
                  xlog=False, ylog=False, title=f"what a pair reads of a splat, {SAMPLING_NAMES.get(sampling, sampling)}",
                  xlabel="r / h", ylabel="mean reading - W(r), in W(0)")
        ax.line([(0.0, 0.0), (1.0, 0.0)], (170, 170, 170), 1)
        ax.line(list(zip(q, plain)), WALL_COLORS["gpu_gradient"], 2)
        ax.line(list(zip(q, filtered)), WALL_COLORS["gpu"], 2)
        legend(ax, 110 + 540 * i, 300, [("splat of W", WALL_COLORS["gpu_gradient"], "line"),
                                         ("splat of K (splat_filter)", WALL_COLORS["gpu"], "line")])
    img.save(path)
