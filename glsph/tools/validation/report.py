"""The validation reports: docs/validation.md and its figures (sections 1-3, `scripts/validate.py`)
and the walls' tables (sections 1 and 4, `scripts/validate_walls.py`), from the runs of
glsph.tools.validation.runs."""
from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from ...model.files import write_atomic
from ..markdown import wrap
from . import plots
from .core import koshizuka_oka_mps, martin_moyce
from .dambreak import front_difference, front_error, release_delay, time_scale
from .discussion import dambreak_discussion, drop_discussion, tank_discussion
from .rest import energy_growth
from .runs import (DEEP, SAME_MODEL, WALL_LABELS, dambreak_runs, db_label, drop_runs, grid_name, ms, num, pct,
                   starts_runs,
                   rest_runs, stamped, tank_label, tank_runs, walls_dambreak_runs)


def table(headers, rows):
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def machine():
    """The renderer, CPUs, glsph revision and date (glsph.tools.bench.results.machine) and the load."""
    from ...gpu.context import get_context
    from ..bench.results import machine as bench_machine
    info = bench_machine(get_context())
    try:
        info["load"] = "%.1f %.1f %.1f" % os.getloadavg()
    except OSError:
        info["load"] = "?"
    return info


# ---------------------------------------------------------------- docs/validation.md, sections 1-3

def _intro(db, info, command, elapsed):
    lines = ["# Validation", "",
             "glsph against experiment and physics: the dam break of Martin & Moyce (1952), a pool at rest, "
             "and a drop pulled round by surface tension. The cases are `glsph.tools.validation`; this page and "
             "its plots are written by",
             "", f"    {command}", "",
             f"on {info.get('renderer', '?')} ({info.get('cpus', '?')} CPUs, load average at the end "
             f"{info.get('load', '?')}), glsph {info.get('glsph', '?')}, {info.get('date', '')}; "
             f"the whole run took {elapsed / 60:.1f} min. Short versions with stated tolerances are "
             "`tests/tools/test_validation.py`.",
             "", "\"Direct sums\" are Müller's model without any grid: the float64 sums over neighbour pairs of "
             "`glsph.reference.baseline` (a cell list that visits exactly the pairs of `glsph.reference.oracle.evaluate`). "
             f"Checked against `glsph.reference.oracle.step(direct=True)` itself over the first {db['check']['steps']} "
             f"steps of the dam break ({db['check']['count']} particles, {db['check']['seconds']:.0f} s of "
             f"oracle time): positions agree to {db['check']['position']:.1e} a, densities to "
             f"{db['check']['density']:.1e} relative. Their difference from glsph is the method's (the grid's) "
             "error; their difference from the data is the model's.", ""]
    return lines


def _dambreak_section(db):
    runs, errs = db["runs"], db["errors"]
    c = runs["coarse"]
    lines = ["## 1. Dam break (`dambreak`)", "",
              "![dam break](images/validation_dambreak.png)", "",
              f"A column a = {c['a']:g} m wide and 2a high, {c['count']} particles (a / {round(c['a'] / c['spacing'])} "
              f"spacing, h = {c['h']:g} m), in a tank {c['L'] / c['a']:g} a long; gas constant "
              f"{c['gas_constant']:g} (c = {math.sqrt(c['gas_constant']):.0f} m/s), viscosity {c['viscosity']:g}, "
              f"dt = {c['dt'] * 1e3:g} ms, the wall field on with slip walls, from the column settled behind the gate. The front is the foremost particle plus half a spacing. "
              "Errors are Z_sim - Z_data (in a) at the data's times, up to the point where the front comes within "
              "a / 2 of the far wall.", ""]
    rows = []
    for key in ("coarse", "fine", "direct", "direct_fine"):
        if key not in runs:
            continue
        r, e = runs[key], errs[key]
        rows.append([db_label(key, r), e["points"], f"{e['T'][-1]:.2f}" if e["points"] else "-",
                     num(e["rms"]), num(e["mean"], signed=True), num(e["max_abs"]), pct(e["rel_rms"]),
                     f"{np.nanmax(r['rho_p99']):.3f}", f"{r['ms_per_step']:.0f}", f"{r['seconds']:.0f}"])
    lines += [table(["run", "points", "up to T", "rms error (a)", "mean (a)", "max (a)", "rms relative",
                     "max rho_99% / rho_0", "ms / step", "s"], rows), ""]
    vd = db["vs_direct"]
    lines += [f"Method error, glsph against the direct sums on the same particles (rms / max |Z_glsph - Z_direct| "
              f"up to the wall): grid {grid_name(runs['coarse'])}: {vd['coarse']['rms']:.2f} / {vd['coarse']['max_abs']:.2f} a; "
              f"grid {grid_name(runs['fine'])}: {vd['fine']['rms']:.2f} / {vd['fine']['max_abs']:.2f} a "
              f"(ratio {vd['coarse']['rms'] / max(vd['fine']['rms'], 1e-9):.1f} for twice the resolution).", ""]
    lines += dambreak_discussion(db)
    return lines


def _tank_section(tk):
    lines = ["## 2. Hydrostatic tank (`tank`)", "", "![tank](images/validation_tank.png)", ""]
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
        rows.append([f"{'tank' if key.startswith('tank') else 'deep'}: {tank_label(key, r)}",
                     f"{r['H']:g}", num(r["top_over_H"]), pct(r["p_all"]), pct(r["p_half_all"]),
                     pct(r["p_bulk"]), pct(r["p_half_bulk"]), pct(r["p_half_weight"]),
                     pct(r["p_floor"], signed=True), num(r["rho_sph_floor"], 3), num(r["rho_actual_floor"], 3),
                     num(r["rho_sph_bulk"], 3), num(r["rho_actual_bulk"], 3), pct(r["floor_sheet"]),
                     f"{r['v_rms'][-1]:.3f}", f"{r['seconds']:.0f}"])
    lines += [table(["run", "H (m)", "top / H", "p_i vs line", "p_i / 2 vs line", "bulk: p_i", "bulk: p_i / 2",
                     "bulk: p_i / 2 vs weight", "floor: p_i / 2", "rho_i floor", "actual floor", "rho_i bulk",
                     "actual bulk", "on the floor", "v_rms (m/s)", "s"], rows), ""]
    lines += tank_discussion(tk)
    return lines


def _drop_section(dr):
    lines = []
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
    for key, label in (("gpu", f"glsph {grid_name(g)}"), ("direct", "direct sums"), ("still", "glsph, sigma = 0")):
        r = dr[key]
        f, fl = r["fit"], r.get("fit_late") or {}
        rows.append([label, num(r["sphericity"][0], 3), num(r["sphericity"].max(), 3),
                     f"{1e3 * r['t'][int(np.argmax(r['sphericity']))]:.0f}", num(r["sphericity"][-1], 3),
                     ms(f.get("period")), "-" if not f.get("period") else f"{f['period'] / P:.2f}",
                     num(f.get("r2")), ms(fl.get("period")),
                     "-" if not fl.get("period") else f"{fl['period'] / P:.2f}", num(fl.get("r2")),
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
    return lines


def summary(db, tk, dr, info, command, elapsed):
    """docs/validation.md from the runs of dambreak_runs, tank_runs and drop_runs."""
    lines = _intro(db, info, command, elapsed) + _dambreak_section(db) + _tank_section(tk) + _drop_section(dr)
    return "\n".join(lines) + "\n"


WALLS_HEADING = "## 4. The walls"


def walls_section(path) -> str:
    """Section 4 of an existing validation.md (from scripts/validate_walls.py's and
    scripts/wall_energy.py's tables and their discussion), kept as it is: this report
    rewrites sections 1-3 only."""
    path = Path(path)
    text = path.read_text() if path.exists() else ""
    at = text.find(WALLS_HEADING)
    return "\n" + text[at:] if at >= 0 else ""


def write_validation(out, quick=False, command="python3 scripts/validate.py", log=print):
    """Run every case, draw OUT/images/validation_{dambreak,tank,drop}.png and write OUT/validation.md."""
    out = Path(out)
    images = out / "images"
    images.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    db = dambreak_runs(quick, log)
    plots.plot_dambreak(db, images / "validation_dambreak.png")
    tk = tank_runs(quick, log)
    plots.plot_tank(tk, images / "validation_tank.png")
    dr = drop_runs(quick, log)
    plots.plot_drop(dr, images / "validation_drop.png")
    elapsed = time.perf_counter() - start
    text = summary(db, tk, dr, machine(), command, elapsed) + walls_section(out / "validation.md")
    write_atomic(out / "validation.md", wrap(text).encode())
    log(stamped(f"wrote {out / 'validation.md'} and {images}/validation_*.png in {elapsed / 60:.1f} min"))


# ---------------------------------------------------------------- the walls, sections 1 and 4

def up_to(result, T_max):
    """front_error over the data points with T <= T_max."""
    T_data, Z_data = martin_moyce()
    keep = T_data <= T_max + 1e-9
    return front_error(result, (T_data[keep], Z_data[keep]))


def rest_table(rest):
    """The markdown table of the column at rest (rest_runs)."""
    out = ["| run | t (s) | 0.5 <v^2> / (g a) at the end | growth over the last half | rho next to walls (mean, end) "
           "| max | the end state by the direct sums: rho next to walls, all | stand-off x, z, floor (spacings, end) "
           "| on a face (end) | paired (end) | ms / step |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, r in rest.items():
        so = r["stand_off"]
        out.append(f"| {WALL_LABELS[k]} | {r['t'][-1]:.2f} | {r['kinetic'][-1]:.1e} | "
                   f"{energy_growth(r, r['t'][-1] / 2):.2f} | {r['rho_wall'][-1]:.4f} | {r['rho_wall_max'][-1]:.3f} | "
                   f"{r['rho_wall_direct']:.4f}, {r['rho_mean_direct']:.4f} | "
                   f"{so['x']:.2f}, {so['z']:.2f}, {so['floor']:.2f} | {so['on_face']} | {r['paired']:.1%} | "
                   f"{r['ms_per_step']:.0f} |")
    return "\n".join(out)


def walls_dambreak_table(db):
    """The settled dam break's table (walls_dambreak_runs): the front against the data, the
    release delay that fits it best up to T = 5, against Koshizuka & Oka's MPS front (to
    its last point, T = 2.94), and the GPU's runs against the direct sums."""
    out = ["| run | up to T | points | rms error (a) | mean (a) | max (a) | rms to T = 5 (a) "
           "| best release delay to T = 5: dT (ms), rms (a) | MPS front: rms, mean (a) | ms / step |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for k, r in db.items():
        e, e5, d, m = front_error(r), up_to(r, 5.0), release_delay(r), front_error(r, koshizuka_oka_mps())
        out.append(f"| {WALL_LABELS[k]} | {e['T_wall']:.2f} | {e['points']} | {e['rms']:.2f} | {e['mean']:+.2f} | "
                   f"{e['max_abs']:.2f} | {e5['rms']:.2f} | {d['delay']:.2f} ({1e3 * d['delay'] / t_scale(r):.0f}), "
                   f"{d['rms']:.2f} | {m['rms']:.2f}, {m['mean']:+.2f} | {r['ms_per_step']:.0f} |")
    for k, ref in SAME_MODEL:
        if k in db and ref in db:
            d = front_difference(db[k], db[ref], T_max=5.0)
            out.append(f"\n{WALL_LABELS[k]} against the {WALL_LABELS[ref]} up to T = {d['T_max']:.2f}: "
                       f"rms {d['rms']:.2f} a, max {d['max_abs']:.2f} a, mean {d['mean']:+.2f} a.")
    return "\n".join(out)


def t_scale(r):
    """T per second of the dam break run r."""
    return time_scale(r["g"], r["a"])


def write_walls(images, quick=False, log=print, parts=("rest", "dambreak")):
    """Run the walls' cases (`parts`: the column at rest, the dam break, and "starts": the
    dam break's start and resolution), draw IMAGES/validation_walls_{rest,dambreak,
    starts}.png; returns their tables."""
    images = Path(images)
    images.mkdir(parents=True, exist_ok=True)
    out = []
    if "rest" in parts:
        rest = rest_runs(quick, log)
        plots.plot_rest(rest, images / "validation_walls_rest.png")
        out.append(rest_table(rest))
    if "dambreak" in parts:
        db = walls_dambreak_runs(quick, log)
        plots.plot_walls_dambreak(db, images / "validation_walls_dambreak.png")
        out.append(walls_dambreak_table(db))
    if "starts" in parts:
        st = starts_runs(quick, log)
        plots.plot_walls_dambreak(st, images / "validation_walls_starts.png",
                                  "Dam break: the start and the particles' resolution")
        out.append(walls_dambreak_table(st))
    return "\n\n".join(out)
