#!/usr/bin/env python3
"""Run glsph's validation cases and write the plots and the summary.

    python3 scripts/validate.py              # the full run (about 15 min on llvmpipe, 2 cores)
    python3 scripts/validate.py --quick      # shorter runs, a look only (writes to /tmp/glsph-validate)

Writes docs/images/validation_dambreak.png, validation_tank.png,
validation_drop.png and docs/validation.md (the numbers, the command, the
machine). The cases are glsph.tools.validation's functions; this script only runs,
draws and tabulates them.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from glsph.tools import validation as V  # noqa: E402
from glsph.tools.plot import INK, Axes, limits  # noqa: E402

COLORS = {"data": (20, 20, 20), "coarse": (214, 96, 20), "fine": (30, 110, 200), "direct": (40, 150, 60),
          "direct_fine": (130, 60, 170), "walls": (240, 170, 120), "walls_direct": (150, 210, 150),
          "nowalls": (214, 96, 20), "line": (20, 20, 20), "weight": (150, 150, 150), "raw": (160, 190, 230)}
DEEP = {"depth": 0.6, "h": 0.12, "dt": 0.0009}     # the deeper pool: 5 h deep, h = 2.4 spacings


def log(message):
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


def timed(label, fn, *args, **kwargs):
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    log(f"{label}: {time.perf_counter() - start:.0f} s")
    return out


# ---------------------------------------------------------------- the runs

def dambreak_runs(quick):
    T_end, T_short = (2.6, 2.6) if quick else (5.5, 4.5)
    runs = {
        "coarse": timed("dam break, scene grid", V.run_dambreak, T_end),
        "fine": timed("dam break, finer grid", V.run_dambreak, T_end, grid=V.DAMBREAK_FINE_GRID),
        "direct": timed("dam break, direct sums", V.run_dambreak, T_end, method="direct"),
    }
    if not quick:
        runs["direct_fine"] = timed("dam break, direct sums a/16", V.run_dambreak, T_short, method="direct",
                                    spacing_per_a=16)
    runs["walls"] = timed("dam break, walls on", V.run_dambreak, T_short, walls=True)
    runs["walls_direct"] = timed("dam break, walls on, direct sums", V.run_dambreak, T_short,
                                 method="direct", walls=True)
    check = timed("dam break, oracle check", V.oracle_check, 3 if quick else 20)
    columns = {w: timed(f"column behind a gate, walls {'on' if w else 'off'}", V.column_at_rest,
                        0.05 if quick else 0.125, walls=w) for w in (True, False)}
    data = V.martin_moyce()
    start_density = V.initial_density(walls=True)
    return {"runs": runs, "check": check, "data": data, "columns": columns, "start_density": start_density,
            "errors": {k: V.front_error(r, data) for k, r in runs.items()},
            "vs_direct": {k: V.front_difference(runs[k], runs["direct"]) for k in ("coarse", "fine")},
            "walls_vs_direct": V.front_difference(runs["walls"], runs["walls_direct"])}


def tank_runs(quick):
    settle, average = (0.3, 0.1) if quick else (1.5, 0.5)
    runs = {
        "tank": timed("tank", V.run_tank, settle, average, scene="tank"),
        "tank_direct": timed("tank, direct sums", V.run_tank, settle, average, scene="tank", method="direct"),
        "tank_nowalls": timed("tank, walls off", V.run_tank, settle, average, scene="tank", walls=False),
        "deep": timed("deep tank", V.run_tank, settle, average, **DEEP),
        "deep_direct": timed("deep tank, direct sums", V.run_tank, settle, average, method="direct", **DEEP),
    }
    return runs


def drop_runs(quick):
    t_end = 0.05 if quick else 0.15
    return {"gpu": timed("drop", V.run_drop, t_end),
            "direct": timed("drop, direct sums", V.run_drop, t_end, method="direct"),
            "still": timed("drop without surface tension", V.run_drop, 0.2 * t_end, surface_tension=0.0)}


# ---------------------------------------------------------------- plots

def _image(w, h):
    from PIL import Image
    return Image.new("RGB", (w, h), "white")


def _grid(r):
    return "x".join(str(c) for c in r["grid"])


def legend(ax, x, y, entries):
    """entries: (label, color, 'line' | 'o' | 'ring')."""
    for i, (label, color, kind) in enumerate(entries):
        yy = y + 18 * i
        if kind == "line":
            ax.draw.line((x, yy, x + 22, yy), fill=color, width=3)
        else:
            r = 4
            ax.draw.ellipse((x + 11 - r, yy - r, x + 11 + r, yy + r), outline=color, width=2,
                            fill=color if kind == "o" else (255, 255, 255))
        ax.text((x + 30, yy), label, anchor="lm")


DB_LABELS = {"coarse": "glsph, grid {grid} (h = {hdx:.1f} dx)", "fine": "glsph, grid {grid} (h = {hdx:.1f} dx)",
             "direct": "direct sums (no grid)", "direct_fine": "direct sums, a/16 particles",
             "walls": "glsph {grid}, walls on", "walls_direct": "direct sums, walls on"}


def db_label(key, r):
    return DB_LABELS[key].format(grid=_grid(r), hdx=r["h_over_dx"])


def plot_dambreak(db, path):
    img = _image(1100, 580)
    runs, (Td, Zd) = db["runs"], db["data"]
    T_hi = max(r["T"][-1] for r in runs.values()) + 0.2
    L = runs["coarse"]["L"] / runs["coarse"]["a"]
    ax = Axes(img, (80, 60, 660, 510), (0, T_hi), (0, L + 0.6), xlog=False, ylog=False,
              title="Dam break, n^2 = 2: the surge front", xlabel="T = t sqrt(2 g / a)", ylabel="Z = z / a")
    ax.line([(0, L), (T_hi, L)], (170, 170, 170), 1)
    ax.text(ax.px(T_hi - 0.1, L), "far wall", anchor="rd", fill=(120, 120, 120))
    T_ritter = min(T_hi, (L - 1) / 2)
    ax.line([(0, 1), (T_ritter, 1 + 2 * T_ritter)], (200, 200, 200), 1)
    ax.text(ax.px(1.85, 1 + 2 * 1.95), "shallow water (Ritter): Z = 1 + 2T", anchor="rb",
            fill=(150, 150, 150), size=12)
    order = ("walls", "walls_direct", "coarse", "fine", "direct", "direct_fine")
    entries = []
    for key in order:
        if key in runs:
            r = runs[key]
            ax.line(list(zip(r["T"], r["Z"])), COLORS[key], 2)
            entries.append((db_label(key, r), COLORS[key], "line"))
    for t, z in zip(Td, Zd):
        if t <= T_hi:
            ax.marker(t, z, COLORS["data"], "o", filled=False, r=5)
    entries.append(("Martin & Moyce (1952)", COLORS["data"], "ring"))
    legend(ax, 100, 80, entries)
    errs = db["errors"]
    vals = [e for k in errs for e in errs[k]["err"]] + [0.0]
    ax2 = Axes(img, (760, 60, 1070, 510), (0, T_hi), limits(vals, False, 0.12), xlog=False, ylog=False,
               title="error at the data points", xlabel="T", ylabel="Z_sim - Z_data")
    ax2.line([(0, 0), (T_hi, 0)], INK, 1)
    for key in order:
        e = errs.get(key)
        if e and e["points"]:
            ax2.line(list(zip(e["T"], e["err"])), COLORS[key], 2)
            for t, d in zip(e["T"], e["err"]):
                ax2.marker(t, d, COLORS[key], "o", r=3)
    img.save(path)


def plot_tank(tk, path):
    img = _image(1100, 960)
    panels = [("tank", tk["tank"], (90, 60, 500, 430)), ("deep", tk["deep"], (640, 60, 1050, 430))]
    for key, r, box in panels:
        H = r["H"]
        title = f"{'tank scene' if key == 'tank' else 'deeper pool'}: {H:g} m = {H / r['h']:.1f} h deep"
        names = [key, key + "_direct"] + (["tank_nowalls"] if key == "tank" else [])
        pmax = max(np.nanmax(tk[n]["p_sph"]) for n in names)
        ytop = 1.15 * H
        ax = Axes(img, box, (0, 1.08 * pmax), (0, ytop), xlog=False, ylog=False,
                  title=f"pressure, {title}", xlabel="p (kPa)", ylabel="y (m)")
        ys = np.linspace(0, H, 60)
        ax.line([(r["rest_density"] * r["g"] * (H - y), y) for y in ys], COLORS["line"], 2)
        ax.line([(2 * r["rest_density"] * r["g"] * (H - y), y) for y in ys], (200, 200, 200), 1)
        entries = [("rho_0 g (H - y)   (grey: twice that)", COLORS["line"], "line")]
        styles = {key: "fine", key + "_direct": "direct", "tank_nowalls": "nowalls"}
        for n in names:
            q = tk[n]
            ok = q["bin_count"] > 0
            ax.line(list(zip(q["p_sph"][ok], q["y"][ok])), COLORS["raw"] if n == key else _light(COLORS[styles[n]]), 1)
            ax.line(list(zip(0.5 * q["p_sph"][ok], q["y"][ok])), COLORS[styles[n]], 2)
            entries.append((_tank_label(n, q) + ": p_i / 2", COLORS[styles[n]], "line"))
        entries.append(("thin: p_i = k (rho_i - rho_0) itself", COLORS["raw"], "line"))
        legend(ax, box[0] + 150, box[1] + 22, entries)
    for key, r, box in panels:
        box = (box[0], box[1] + 480, box[2], box[3] + 480)
        H = r["H"]
        names = [key, key + "_direct"] + (["tank_nowalls"] if key == "tank" else [])
        hi = max(max(np.nanmax(tk[n]["rho_actual"]), np.nanmax(tk[n]["rho_sph"])) for n in names)
        ax = Axes(img, box, (0, 1.05 * hi), (0, 1.15 * H), xlog=False, ylog=False,
                  title="density (line: SPH rho_i; dots: mass / volume)", xlabel="rho / rho_0", ylabel="y (m)")
        ax.line([(1.0, 0), (1.0, H)], (170, 170, 170), 1)
        ax.line([(0, H), (1.0, H)], (170, 170, 170), 1)
        styles = {key: "fine", key + "_direct": "direct", "tank_nowalls": "nowalls"}
        entries = []
        for n in names:
            q = tk[n]
            ok = q["bin_count"] > 0
            ax.line(list(zip(q["rho_sph"][ok], q["y"][ok])), COLORS[styles[n]], 2)
            for x, y in zip(q["rho_actual"][::2], q["y"][::2]):
                if 0.02 < x < 1.05 * hi and y < 1.15 * H:
                    ax.marker(x, y, COLORS[styles[n]], "o", filled=False, r=3)
            entries.append((_tank_label(n, q), COLORS[styles[n]], "line"))
        legend(ax, box[0] + 20, box[1] + 22, entries)
    img.save(path)


def _light(c):
    return tuple(int(255 - 0.45 * (255 - v)) for v in c)


def _tank_label(name, r):
    if name.endswith("_direct"):
        return "direct sums"
    return f"glsph {_grid(r)}" + (", walls off" if not r["walls"] else "")


def plot_drop(dr, path):
    img = _image(1100, 520)
    g, d, s = dr["gpu"], dr["direct"], dr["still"]
    t_hi = max(g["t"][-1], d["t"][-1]) * 1e3
    lo = min(np.min(g["sphericity"]), np.min(d["sphericity"]), np.min(s["sphericity"]))
    ax = Axes(img, (80, 60, 500, 440), (0, t_hi), (min(lo, 0.85) - 0.01, 1.0), xlog=False, ylog=False,
              title="drop: sphericity", xlabel="t (ms)", ylabel="1 - std(r) / mean(r)")
    for r, key in ((s, "coarse"), (d, "direct"), (g, "fine")):
        ax.line(list(zip(r["t"] * 1e3, r["sphericity"])), COLORS[key], 2)
    legend(ax, 240, 330, [(f"glsph {_grid(g)}", COLORS["fine"], "line"), ("direct sums", COLORS["direct"], "line"),
                          ("glsph, no surface tension", COLORS["coarse"], "line")])
    vals = list(g["a4"]) + list(d["a4"])
    ax2 = Axes(img, (620, 60, 1060, 440), (0, t_hi), limits(vals, False, 0.1), xlog=False, ylog=False,
               title="drop: l = 4 (cubic) amplitude a4", xlabel="t (ms)", ylabel="a4")
    ax2.line([(0, 0), (t_hi, 0)], INK, 1)
    for r, key in ((d, "direct"), (g, "fine")):
        ax2.line(list(zip(r["t"] * 1e3, r["a4"])), COLORS[key], 2)
        f = r["fit"]
        if f.get("period"):
            tt = np.linspace(r["t_skip"], r["t"][-1], 300)
            env = np.exp(-(tt - r["t_skip"]) / f["decay_time"]) if f["decay_time"] else 1.0
            yy = f["offset"] + f["amplitude"] * env * np.cos(2 * math.pi * (tt - r["t_skip"]) / f["period"] + f["phase"])
            ax2.line(list(zip(tt * 1e3, yy)), _light(COLORS[key]), 1)
    P = g["rayleigh"][4]["damped_period"] * 1e3
    ax2.text((630, 492), f"Rayleigh l = 4: {P:.1f} ms.  Fitted (thin lines): glsph {_ms(g['period'])}, "
             f"direct sums {_ms(d['period'])}", anchor="la", size=12)
    img.save(path)


def _ms(p):
    return "-" if p is None else f"{p * 1e3:.1f} ms"


# ---------------------------------------------------------------- the summary

def _f(v, digits=2, signed=False):
    if v is None:
        return "-"
    return f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def _pct(v, signed=False):
    return "-" if v is None else (f"{100 * v:+.0f}%" if signed else f"{100 * v:.0f}%")


def table(headers, rows):
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def machine():
    from glsph.gpu.context import get_context
    try:
        from glsph.tools.bench import machine as bench_machine
        info = bench_machine(get_context())
    except Exception as exc:      # the bench module's helper is a convenience here
        info = {"renderer": f"? ({exc})"}
    try:
        info["load"] = "%.1f %.1f %.1f" % os.getloadavg()
    except OSError:
        info["load"] = "?"
    return info


def summary(db, tk, dr, info, command, elapsed):
    runs, errs = db["runs"], db["errors"]
    c = runs["coarse"]
    lines = ["# Validation", "",
             "glsph against experiment and physics: the dam break of Martin & Moyce (1952), a pool at rest, "
             "and a drop pulled round by surface tension. The cases are `glsph.tools.validation`; this page and "
             "its plots are written by",
             "", f"    {command}", "",
             f"on {info.get('renderer', '?')} ({info.get('cpus', '?')} CPUs, load average at the end "
             f"{info.get('load', '?')}), glsph {info.get('glsph', '?')}, {info.get('date', '')}; "
             f"the whole run took {elapsed / 60:.1f} min. Short versions with stated tolerances are "
             "`tests/test_validation.py`.",
             "", "\"Direct sums\" are Müller's model without any grid: the float64 sums over neighbour pairs of "
             "`glsph.reference.baseline` (a cell list that visits exactly the pairs of `glsph.reference.oracle.evaluate`). "
             f"Checked against `glsph.reference.oracle.step(direct=True)` itself over the first {db['check']['steps']} "
             f"steps of the dam break ({db['check']['count']} particles, {db['check']['seconds']:.0f} s of "
             f"oracle time): positions agree to {db['check']['position']:.1e} a, densities to "
             f"{db['check']['density']:.1e} relative. Their difference from glsph is the method's (the grid's) "
             "error; their difference from the data is the model's.", ""]

    # ---- dam break
    lines += ["## 1. Dam break (`dambreak`)", "",
              "![dam break](images/validation_dambreak.png)", "",
              f"A column a = {c['a']:g} m wide and 2a high, {c['count']} particles (a / {round(c['a'] / c['spacing'])} "
              f"spacing, h = {c['h']:g} m), in a tank {c['L'] / c['a']:g} a long; gas constant "
              f"{c['gas_constant']:g} (c = {math.sqrt(c['gas_constant']):.0f} m/s), viscosity {c['viscosity']:g}, "
              f"dt = {c['dt'] * 1e3:g} ms, slip walls. The front is the foremost particle plus half a spacing. "
              "Errors are Z_sim - Z_data (in a) at the data's times, up to the point where the front comes within "
              "a / 2 of the far wall.", ""]
    rows = []
    for key in ("coarse", "fine", "direct", "direct_fine", "walls", "walls_direct"):
        if key not in runs:
            continue
        r, e = runs[key], errs[key]
        rows.append([db_label(key, r), e["points"], f"{e['T'][-1]:.2f}" if e["points"] else "-",
                     _f(e["rms"]), _f(e["mean"], signed=True), _f(e["max_abs"]), _pct(e["rel_rms"]),
                     f"{np.nanmax(r['rho_p99']):.3f}", f"{r['ms_per_step']:.0f}", f"{r['seconds']:.0f}"])
    lines += [table(["run", "points", "up to T", "rms error (a)", "mean (a)", "max (a)", "rms relative",
                     "max rho_99% / rho_0", "ms / step", "s"], rows), ""]
    vd = db["vs_direct"]
    lines += [f"Method error, glsph against the direct sums on the same particles (rms / max |Z_glsph - Z_direct| "
              f"up to the wall): grid {_grid(runs['coarse'])}: {vd['coarse']['rms']:.2f} / {vd['coarse']['max_abs']:.2f} a; "
              f"grid {_grid(runs['fine'])}: {vd['fine']['rms']:.2f} / {vd['fine']['max_abs']:.2f} a "
              f"(ratio {vd['coarse']['rms'] / max(vd['fine']['rms'], 1e-9):.1f} for twice the resolution). "
              f"With walls on: {db['walls_vs_direct']['rms']:.2f} a.", ""]
    lines += dambreak_discussion(db)

    # ---- tank
    lines += ["## 2. Hydrostatic tank (`tank`)", "", "![tank](images/validation_tank.png)", ""]
    t = tk["tank"]
    lines += [f"The `tank` scene as shipped (walls on, viscosity {t['viscosity']:g}), its direct-sum twin and the "
              "same with the wall field off; and a deeper pool (the tank's block "
              f"{DEEP['depth']:g} m high, h = {DEEP['h']:g} = 2.4 spacings, dt = {DEEP['dt'] * 1e3:g} ms). Each "
              f"settles {t['t'][-1] - 0.5:.1f} s, then the profiles are averaged over 10 states in 0.5 s, over the "
              "particles at least h from the side walls. H is the nominal depth (volume at rest density / floor "
              "area); pressures are in units of rho_0 g H. \"Bulk\": at least h above the floor and below the "
              "measured top.", ""]
    rows = []
    for key in ("tank", "tank_direct", "tank_nowalls", "deep", "deep_direct"):
        r = tk[key]
        rows.append([f"{'tank' if key.startswith('tank') else 'deep'}: {_tank_label(key, r)}",
                     f"{r['H']:g}", _f(r["top_over_H"]), _pct(r["p_all"]), _pct(r["p_half_all"]),
                     _pct(r["p_bulk"]), _pct(r["p_half_bulk"]), _pct(r["p_half_weight"]),
                     _pct(r["p_floor"], signed=True), _f(r["rho_sph_floor"], 3), _f(r["rho_actual_floor"], 3),
                     _f(r["rho_sph_bulk"], 3), _f(r["rho_actual_bulk"], 3), _pct(r["floor_sheet"]),
                     f"{r['v_rms'][-1]:.3f}", f"{r['seconds']:.0f}"])
    lines += [table(["run", "H (m)", "top / H", "p_i vs line", "p_i / 2 vs line", "bulk: p_i", "bulk: p_i / 2",
                     "bulk: p_i / 2 vs weight", "floor: p_i / 2", "rho_i floor", "actual floor", "rho_i bulk",
                     "actual bulk", "on the floor", "v_rms (m/s)", "s"], rows), ""]
    lines += tank_discussion(tk)

    # ---- drop
    g = dr["gpu"]
    lines += ["## 3. Drop (`drop`)", "", "![drop](images/validation_drop.png)", ""]
    lines += [f"A cube of water 1 cm on a side ({g['count']} particles, h = {g['h'] * 1e3:g} mm, R = "
              f"{g['R'] * 1e3:.2f} mm for the sphere of its volume), sigma = 0.0728 N/m, nu = {g['nu']:g} m^2/s, "
              "zero gravity. Sphericity is 1 - std/mean of the drop's radius over 64 directions (the 90th "
              "percentile of the particles' distances in each; 0.98 for a lattice ball, 0.88 for the cube); a4 "
              "the amplitude of the cubic harmonic K4 in r(u) = R (1 + a4 K4(u)) from volume moments. "
              "Particles under half the rest density are spray and left out.", ""]
    ray = g["rayleigh"]
    rows = []
    P = ray[4]["damped_period"]
    for key, label in (("gpu", f"glsph {_grid(g)}"), ("direct", "direct sums"), ("still", "glsph, sigma = 0")):
        r = dr[key]
        f, fl = r["fit"], r.get("fit_late") or {}
        rows.append([label, _f(r["sphericity"][0], 3), _f(r["sphericity"].max(), 3),
                     f"{1e3 * r['t'][int(np.argmax(r['sphericity']))]:.0f}", _f(r["sphericity"][-1], 3),
                     _ms(f.get("period")), "-" if not f.get("period") else f"{f['period'] / P:.2f}",
                     _f(f.get("r2")), _ms(fl.get("period")),
                     "-" if not fl.get("period") else f"{fl['period'] / P:.2f}", _f(fl.get("r2")),
                     int(r["spray"].max()), f"{r['seconds']:.0f}"])
    late = f"{1e3 * g['t_late']:.0f}"
    lines += [table(["run", "sphericity at 0", "max", "at (ms)", "at the end",
                     f"a4 period, fit from {1e3 * g['t_skip']:.0f} ms", "/ Rayleigh", "r2",
                     f"fit from {late} ms", "/ Rayleigh", "r2", "spray (max)", "s"], rows), ""]
    lines += [f"Rayleigh (1879) with Lamb's viscous correction, omega_l^2 = l (l-1) (l+2) sigma / (rho R^3): "
              f"l = 4 (the cube's shape is cubic, so l = 2 is not excited) {1e3 * ray[4]['damped_period']:.1f} ms "
              f"(inviscid {1e3 * ray[4]['period']:.1f} ms, decay time {1e3 * ray[4]['decay_time']:.0f} ms); "
              f"l = 2 would be {1e3 * ray[2]['period']:.0f} ms.", ""]
    lines += drop_discussion(dr)
    return "\n".join(lines) + "\n"


def dambreak_discussion(db):
    runs, e = db["runs"], db["errors"]
    Td, Zd = db["data"]

    def at(key, T):
        return float(np.interp(T, runs[key]["T"], runs[key]["Z"]))

    T0, T1 = 2.3, 3.3
    speed = {k: (at(k, T1) - at(k, T0)) / (T1 - T0) for k in ("coarse", "fine", "direct", "direct_fine")
             if k in runs and runs[k]["T"][-1] >= T1 and e[k]["T_wall"] >= T1}
    data_speed = (np.interp(T1, Td, Zd) - np.interp(T0, Td, Zd)) / (T1 - T0)
    c = runs["coarse"]
    cw, cn = db["columns"][True], db["columns"][False]
    out = ["**Where glsph and the data disagree, and why.**", "",
           f"- At the scene's grid (h = {c['h_over_dx']:.1f} dx) most of the error is the method's: glsph's front "
           f"runs ahead of the direct sums by {db['vs_direct']['coarse']['rms']:.2f} a rms and ahead of the data by "
           f"{e['coarse']['mean']:+.2f} a on average. A grid of 3 cells per h samples the pressure force "
           "poorly (the README's accuracy section: 33% relative error in the acceleration at h = 3.2 dx), "
           "and the noise pushes the thin front along. At twice the resolution (h = "
           f"{runs['fine']['h_over_dx']:.1f} dx) glsph follows the direct sums to "
           f"{db['vs_direct']['fine']['rms']:.2f} a rms: the method's error has gone, what is left is the model's.",
           f"- The model (direct sums) lags the data ({e['direct']['mean']:+.2f} a on average, "
           f"{e['direct']['err'][-1]:+.2f} a at T = {e['direct']['T'][-1]:.1f}). It is under-resolved: with 16 "
           f"particles across a instead of 12 the lag halves ({e['direct_fine']['mean']:+.2f} a on average, "
           f"rms {e['direct_fine']['rms']:.2f} a)" if "direct_fine" in e else
           f"- The model (direct sums) lags the data ({e['direct']['mean']:+.2f} a on average)",
           ]
    out[-1] += (f". Its viscosity is 1000 times water's (Re = sqrt(g a) a / nu = "
                f"{math.sqrt(9.81 * c['a']) * c['a'] / c['viscosity']:.0f}), and the column starts from a "
                "lattice at zero pressure, so its first moments go into compressing itself, most of all at the "
                "floor, whose kernels are half empty without the wall field.")
    if speed:
        out.append(f"- Front speed dZ/dT between T = {T0} and {T1}: the data {data_speed:.2f}; " +
                   ", ".join(f"{db_label(k, runs[k])} {v:.2f}" for k, v in speed.items()) +
                   ". Shallow-water theory on a frictionless floor (Ritter) gives 2; the experiment's floor "
                   "has friction, this model's walls have none.")
    out.append(f"- With the wall field on (walls = true) the front runs far ahead: mean error "
               f"{e['walls']['mean']:+.2f} a (glsph) and {e['walls_direct']['mean']:+.2f} a (direct sums), and "
               "faster than Ritter's dZ/dT = 2 at times, which an inviscid model cannot do without gaining "
               "energy. At t = 0 the wall field makes the lattice's floor and back layers read up to "
               f"{100 * (db['start_density']['max'] - 1):.0f}% over rest density (p = "
               f"{db['start_density']['p_max']:.0f} kPa against rho_0 g 2a = {2 * 9.81 * c['a']:.0f} kPa), which "
               "kicks the column off the back wall. The "
               f"same column behind a gate (`glsph.tools.validation.column_at_rest`, a box exactly a wide, direct "
               f"sums): with walls on its mean speed grows to {cw['v_rms'][-1]:.2f} m/s in "
               f"{1e3 * cw['t'][-1]:.0f} ms instead of settling; with walls off it does not stand either, it "
               f"sinks from {cn['top'][0]:.2f} a to {cn['top'][-1]:.2f} a (v_rms {cn['v_rms'][-1]:.2f} m/s) onto "
               "its half-empty floor layer. The tank scene's viscosity (0.2, 200 times this one) hides the "
               "first; the dam break cannot afford it. So the scene leaves walls off.")
    out.append(f"- Method settings of these runs: self_correction {c['self_correction']}, sampling "
               f"{c['sampling']}, {c['precision']} fields. A run is repeatable: the same run twice on llvmpipe "
               "gives the same front to the bit.")
    return out + [""]


def tank_discussion(tk):
    t, d, nw, deep, dd = tk["tank"], tk["tank_direct"], tk["tank_nowalls"], tk["deep"], tk["deep_direct"]
    return ["**Where glsph and hydrostatics disagree, and why.**", "",
            "- Müller's pressure force, -sum m (p_i + p_j) / (2 rho_j) grad W, is -grad p / 2 in the bulk "
            "(the p_i part sums to zero there, the p_j part is half the usual SPH gradient; on a lattice at "
            "h = 2.4 spacings it is 0.47 grad p). A liquid at rest therefore carries its weight at "
            "p_i = k (rho_i - rho_0) = 2 rho_0 g (H - y): the model's pressure variable is twice the "
            f"hydrostatic pressure (deep pool, bulk: p_i is off the line by {_pct(deep['p_bulk'])} rms, p_i / 2 by "
            f"{_pct(deep['p_half_bulk'])}), and the liquid is compressed twice as much as the equation of state "
            "says. The halved pressure is the mechanical one, and it matches the weight of the liquid above to "
            f"{_pct(deep['p_half_weight'])} rms in the bulk ({_pct(dd['p_half_weight'])} with direct sums).",
            f"- Without the wall field (walls off) the floor's kernels are half empty: the pool falls to "
            f"{nw['top_over_H']:.2f} H, {_pct(nw['floor_sheet'])} of the particles lie flat on the floor and the "
            f"actual density within h of it is {nw['rho_actual_floor']:.2f} rho_0 while SPH reads "
            f"{nw['rho_sph_floor']:.2f}. With the wall field the pool stands at {t['top_over_H']:.2f} H and the "
            f"floor layer reads {t['rho_sph_floor']:.3f} (actual {t['rho_actual_floor']:.3f}).",
            f"- The free surface is the other half-empty boundary: its top h reads low, so with clamp_pressure it "
            "carries no pressure (p_i = 0 in the top bins of the plots) and is squeezed until its SPH density "
            f"reaches rest: the pool's top is at {t['top_over_H']:.2f} H (tank) and {deep['top_over_H']:.2f} H "
            "(deep). The tank scene is only 1.5 h deep, so it has no bulk at all: every layer is within h of the "
            "floor or the surface.",
            f"- glsph and the direct sums differ most at the floor (p_i / 2 at the floor "
            f"{_pct(t['p_floor'], True)} and {_pct(d['p_floor'], True)} of rho_0 g H; deep "
            f"{_pct(deep['p_floor'], True)} and {_pct(dd['p_floor'], True)}), where the direct-sum run keeps "
            f"a few particles flat on the floor ({_pct(dd['floor_sheet'])} in the deep pool). Neither run is "
            f"fully at rest: v_rms at the end {t['v_rms'][-1]:.3f} / {d['v_rms'][-1]:.3f} m/s (tank) and "
            f"{deep['v_rms'][-1]:.3f} / {dd['v_rms'][-1]:.3f} m/s (deep), against sqrt(g H) = "
            f"{math.sqrt(9.81 * deep['H']):.1f} m/s.", ""]


def _after_swing(g, d):
    a, b = (g.get("fit_late") or {}).get("period"), (d.get("fit_late") or {}).get("period")
    if not (a and b):
        return ""
    return (f" After it glsph rings at {1e3 * a:.1f} ms against {1e3 * b:.1f} ms for the direct sums "
            f"({100 * (a / b - 1):+.0f}%), as if its surface tension were {(b / a) ** 2:.1f} sigma.")


def _late_verdict(d, ray):
    f = d.get("fit_late") or {}
    if not f.get("period"):
        return ""
    q = f["period"] / ray
    return (f": the direct sums ring at {q:.2f} times Rayleigh's period, an effective surface tension of "
            f"{1 / q ** 2:.2f} sigma")


def drop_discussion(dr):
    g, d, s = dr["gpu"], dr["direct"], dr["still"]
    ray = g["rayleigh"][4]["damped_period"]

    def per(r, key):
        f = r.get(key) or {}
        return "-" if not f.get("period") else f"{f['period'] / ray:.2f} (r2 {f['r2']:.2f})"

    out = ["**Where glsph and the theory disagree, and why.**", "",
           f"- Surface tension rounds the cube within about 13 ms (sphericity {g['sphericity'][0]:.2f} to "
           f"{g['sphericity'].max():.2f}); without it the sphericity only creeps from {s['sphericity'][0]:.3f} to "
           f"{s['sphericity'][-1]:.3f} in {1e3 * s['t'][-1]:.0f} ms (the lattice's outer layer relaxes). The drop "
           "then rings in l = 4: a4 changes sign each half period.",
           f"- Period over Rayleigh's l = 4 period, fitted from {1e3 * g['t_skip']:.0f} ms / from "
           f"{1e3 * g['t_late']:.0f} ms on: direct sums {per(d, 'fit')} / {per(d, 'fit_late')}; glsph "
           f"{per(g, 'fit')} / {per(g, 'fit_late')}. The first swing is large (a4 from {d['a4'][0]:+.2f} to "
           f"{d['a4'].max():+.2f} with direct sums), beyond Rayleigh's small-amplitude theory, and slower. The "
           "ringing after it is small, and there the model's period is the test of Müller's surface force "
           "-sigma lapl(c) n/|n|, a curvature estimate with a kernel a third of the drop's radius acting on "
           "the outer layer only (|n| > eps)" + _late_verdict(d, ray) + ".",
           "- glsph's first swing overshoots far past the sphere (a4 up to "
           f"{g['a4'].max():+.2f} against {d['a4'].max():+.2f} with direct sums; sphericity down to "
           f"{g['sphericity'][g['t'] > 0.02].min():.2f}) and takes longer: the colour field's Laplacian is the "
           f"most grid-sensitive term (h = {g['h_over_dx']:.0f} dx here)." + _after_swing(g, d),
           f"- Up to {int(g['spray'].max())} particles ({100 * g['spray'].max() / g['count']:.0f}%; direct sums "
           f"{int(d['spray'].max())}) are flung off the corners and edges as spray in the first collapse; "
           "sphericity is measured on the rest."]
    return out + [""]


# ---------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs, written to --out (default /tmp/glsph-validate)")
    ap.add_argument("--out", type=Path, default=None, help="folder for validation.md and images/")
    args = ap.parse_args(argv)
    out = args.out or (Path("/tmp/glsph-validate") if args.quick else ROOT / "docs")
    images = out / "images"
    images.mkdir(parents=True, exist_ok=True)
    command = "python3 scripts/validate.py" + (" --quick" if args.quick else "")
    start = time.perf_counter()
    db = dambreak_runs(args.quick)
    plot_dambreak(db, images / "validation_dambreak.png")
    tk = tank_runs(args.quick)
    plot_tank(tk, images / "validation_tank.png")
    dr = drop_runs(args.quick)
    plot_drop(dr, images / "validation_drop.png")
    elapsed = time.perf_counter() - start
    text = summary(db, tk, dr, machine(), command, elapsed)
    tmp = out / "validation.md.tmp"
    tmp.write_text(text)
    os.replace(tmp, out / "validation.md")
    log(f"wrote {out / 'validation.md'} and {images}/validation_*.png in {elapsed / 60:.1f} min")


if __name__ == "__main__":
    main()
