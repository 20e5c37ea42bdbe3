"""The sets of runs the validation reports draw and tabulate, and the names they go by.

`scripts/validate.py` (docs/validation.md, sections 1-3) runs dambreak_runs,
tank_runs and drop_runs; `scripts/validate_walls.py` (sections 1 and 4) runs
rest_runs and walls_dambreak_runs. `quick` shortens every run to a look only.
"""
from __future__ import annotations

import time

import numpy as np

from ...sim.scenes import DATA
from . import dambreak as D, drop, tank
from .core import martin_moyce
from .rest import run_rest

DEEP = {"depth": 0.6, "h": 0.12, "dt": 0.0009}     # the deeper pool: 5 h deep, h = 2.4 spacings


def stamped(message):
    return f"[{time.strftime('%H:%M:%S')}] {message}"


def timed(log, label, fn, *args, **kwargs):
    """fn(*args, **kwargs), and a line to `log` saying how long it took."""
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    log(stamped(f"{label}: {time.perf_counter() - start:.0f} s"))
    return out


# ---------------------------------------------------------------- docs/validation.md, sections 1-3

def dambreak_runs(quick, log):
    """The dam break (walls on, from its settled column) on both grids and by direct sums
    (finer particles too unless quick), the oracle check, and the front errors of every run."""
    T_end, T_short = (2.6, 2.6) if quick else (5.5, 4.5)
    runs = {
        "coarse": timed(log, "dam break, half the scene's grid", D.run_dambreak, T_end, grid=D.DAMBREAK_COARSE_GRID),
        "fine": timed(log, "dam break, scene grid", D.run_dambreak, T_end),
        "direct": timed(log, "dam break, direct sums", D.run_dambreak, T_end, method="direct"),
    }
    if not quick:
        runs["direct_fine"] = timed(log, "dam break, direct sums a/16", D.run_dambreak, T_short, method="direct",
                                    spacing_per_a=16)
    check = timed(log, "dam break, oracle check", D.oracle_check, 3 if quick else 20)
    data = martin_moyce()
    return {"runs": runs, "check": check, "data": data,
            "errors": {k: D.front_error(r, data) for k, r in runs.items()},
            "vs_direct": {k: D.front_difference(runs[k], runs["direct"]) for k in ("coarse", "fine")}}


def tank_runs(quick, log):
    """The tank scene (GPU, direct sums, walls off) and the deeper pool (GPU, direct sums)."""
    settle, average = (0.3, 0.1) if quick else (1.5, 0.5)
    return {
        "tank": timed(log, "tank", tank.run_tank, settle, average, scene="tank"),
        "tank_direct": timed(log, "tank, direct sums", tank.run_tank, settle, average, scene="tank",
                             method="direct"),
        "tank_nowalls": timed(log, "tank, walls off", tank.run_tank, settle, average, scene="tank", walls=False),
        "deep": timed(log, "deep tank", tank.run_tank, settle, average, **DEEP),
        "deep_direct": timed(log, "deep tank, direct sums", tank.run_tank, settle, average, method="direct",
                             **DEEP),
    }


def drop_runs(quick, log):
    """The drop on the GPU and by direct sums, and a short one without surface tension."""
    t_end = 0.05 if quick else 0.15
    return {"gpu": timed(log, "drop", drop.run_drop, t_end),
            "direct": timed(log, "drop, direct sums", drop.run_drop, t_end, method="direct"),
            "still": timed(log, "drop without surface tension", drop.run_drop, 0.2 * t_end, surface_tension=0.0)}


# ---------------------------------------------------------------- the walls (sections 1 and 4)

WALL_LABELS = {"gpu": "glsph, the scene (floor skin friction c_f = 0.004)", "gpu_slip": "glsph, slip floor",
               "gpu_noslip": "glsph, viscous no-slip floor",
               "direct": "direct sums, the scene", "direct_slip": "direct sums, slip floor",
               "gpu_gradient": "glsph, full wall force, Wendland gradient (before)",
               "gpu_poly6": "glsph, solid walls, poly6 density and gradient (before)",
               "direct_small": "direct sums, column a/2 wide", "gpu_visc": "glsph, viscosity 0.01 (10x)",
               "direct_own": "direct sums, from the column they settled",
               "direct_a16": "direct sums, 16 particles across (settled on the scene's grid)"}
# the model before the solid's own pressure: the whole -(p_i/rho_i^2) grad D_w, poly6 density, Wendland's gradient
PREVIOUS_WALLS = {"wall_force": "gradient", "density_kernel": "poly6", "pressure_kernel": "wendland"}
# the solid walls with poly6 for the density and its gradient: energy-consistent, but it pairs particles
POLY6_WALLS = {"density_kernel": "poly6", "pressure_kernel": "poly6"}


def shipped_state():
    """The dam break's settled column (package data) at rest, clipped into the rest box."""
    with np.load(DATA / "dambreak_settled.npz") as d:
        x = np.clip(np.asarray(d["position"], np.float64), 0.0, [0.1, 0.25, 0.075])
    return x, np.zeros_like(x)


def rest_runs(quick, log):
    """The settled column at rest: the GPU as shipped for the goal's 2 s, the wall force before
    the solid's own pressure, ten times the viscosity, poly6 for the density and its gradient,
    and the direct sums on a column half as wide (settled first)."""
    t = 0.2 if quick else 2.0
    return {"gpu": timed(log, "rest: gpu", run_rest, t, "gpu", state=shipped_state()),
            "gpu_gradient": timed(log, "rest: gpu, wall force before", run_rest, 0.25 * t, "gpu",
                                  state=shipped_state(), **PREVIOUS_WALLS),
            "gpu_visc": timed(log, "rest: gpu, viscosity 0.01", run_rest, 0.25 * t, "gpu", state=shipped_state(),
                              viscosity=0.01),
            "gpu_poly6": timed(log, "rest: gpu, poly6", run_rest, 0.25 * t, "gpu", state=shipped_state(), **POLY6_WALLS),
            "direct_small": timed(log, "rest: direct sums", run_rest, 0.2 * t, "direct", width=0.05,
                                  t_settle=0.15)}


# the dam break's other floors: slip, and the viscous no-slip floor without the skin-friction law
SLIP_FLOOR = {"no_slip": "none", "skin_friction": 0.0}
VISCOUS_FLOOR = {"no_slip": "floor", "skin_friction": 0.0}


def walls_dambreak_runs(quick, log):
    """The settled dam break on the GPU: the scene (its floor's skin friction), slip and the
    viscous no-slip floor; by the direct sums, the scene and slip."""
    T_gpu, T_direct = (2.6, 2.6) if quick else (9.3, 5.5)
    return {"gpu": timed(log, "dam break: gpu", D.run_dambreak, T_gpu),
            "gpu_slip": timed(log, "dam break: gpu slip", D.run_dambreak, T_gpu, **SLIP_FLOOR),
            "gpu_noslip": timed(log, "dam break: gpu viscous no-slip", D.run_dambreak, T_gpu, **VISCOUS_FLOOR),
            "direct": timed(log, "dam break: direct sums", D.run_dambreak, T_direct, method="direct"),
            "direct_slip": timed(log, "dam break: direct sums slip", D.run_dambreak, T_direct, method="direct",
                                 **SLIP_FLOOR)}
# the GPU runs of walls_dambreak_runs and starts_runs, each with the direct-sum runs of the same model
# that the report compares it with, where the set has them
SAME_MODEL = (("gpu", "direct"), ("gpu_slip", "direct_slip"), ("gpu", "direct_own"))


def starts_runs(quick, log):
    """The dam break's start and resolution: the scene on the GPU and by the direct sums from
    the shipped column (which the GPU settled: the sums read it under rest density), the
    direct sums from the column they settle themselves (as scripts/settle_dambreak.py
    does), and with 16 particles across the column, settled on the scene's grid."""
    T, t_own, t_fine = (2.6, 0.1, 0.05) if quick else (5.5, 1.0, 0.5)
    own = timed(log, "starts: settling by the direct sums", D.settle_dambreak, D.dambreak_spec(), "direct",
                t_settle=t_own, tau=0.03)
    fine = timed(log, "starts: settling a/16 on the scene's grid", D.settle_dambreak, D.dambreak_spec(16), "gpu",
                 t_settle=t_fine, tau=0.02, grid=D.DAMBREAK_GRID)
    return {"gpu": timed(log, "starts: gpu", D.run_dambreak, T),
            "direct": timed(log, "starts: direct sums", D.run_dambreak, T, method="direct"),
            "direct_own": timed(log, "starts: direct sums, own column", D.run_dambreak, T, method="direct",
                                start=own),
            "direct_a16": timed(log, "starts: direct sums a/16", D.run_dambreak, T, method="direct",
                                spacing_per_a=16, start=fine)}


# ---------------------------------------------------------------- names and numbers as the reports write them

DB_LABELS = {"coarse": "glsph, grid {grid} (h = {hdx:.1f} dx)", "fine": "glsph, grid {grid} (h = {hdx:.1f} dx)",
             "direct": "direct sums (no grid)", "direct_fine": "direct sums, a/16 particles",
             "walls": "glsph {grid}, walls on", "walls_direct": "direct sums, walls on"}


def grid_name(r):
    return "x".join(str(c) for c in r["grid"])


def db_label(key, r):
    return DB_LABELS[key].format(grid=grid_name(r), hdx=r["h_over_dx"])


def tank_label(name, r):
    if name.endswith("_direct"):
        return "direct sums"
    return f"glsph {grid_name(r)}" + (", walls off" if not r["walls"] else "")


def ms(p):
    return "-" if p is None else f"{p * 1e3:.1f} ms"


def num(v, digits=2, signed=False):
    if v is None:
        return "-"
    return f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def pct(v, signed=False):
    return "-" if v is None else (f"{100 * v:+.0f}%" if signed else f"{100 * v:.0f}%")
