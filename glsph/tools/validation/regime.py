"""Where particles pair: the kernel radius in particle spacings and in cells.

The liquid regime puts h at about 2.4 particle spacings (the paper's cup has 6.25). Two
measures decide the defaults, both on the dam break's model (Wendland C2 for density and
pressure, the solid walls of the spacing's layers, the splat filter, clamped pressure,
gas_constant 400, Monaghan's alpha = 0.02):

- `run_pairing`: a small column at rest in a closed box its own width and depth, at
  h = H_OVER_S spacings and about PAIRING_CELLS cells per h, started from the lattice,
  settled briefly (core.settle), then free: the fraction of particles paired (another
  within half a spacing, rest.paired), the kinetic energy, the top's drift and the
  stand-off from the walls; on the GPU and by the direct sums, whose pairing is the
  model's own and not the grid's.
- `run_accuracy`: at h = ACCURACY_H spacings, the GPU's per-particle force and density
  error against the direct sums (glsph.tools.accuracy's metrics, in |g| and rho_0) on one
  state settled by the direct sums, at the grids of ACCURACY_CELLS, walls included.
"""
from __future__ import annotations

import math
import time as _time

import numpy as np

from ...sim import timestep
from ...sim.scenes import build_scene
from .. import accuracy
from .core import Run, settle
from .dambreak import dambreak_spec
from .rest import kinetic_energy, paired, stand_off

SPACING = 0.1 / 12                      # the dam break's lattice spacing, a / 12
ALPHA = 0.02                            # Monaghan's alpha: viscosity = alpha h c / 8
H_OVER_S = (2.0, 2.4, 3.0, 3.5, 4.0)
PAIRING_CELLS = 4.8                     # study 1's target cells per h (the box fixes it to 4-5.25)
# 8 wide and deep: h <= half the box's smallest side (Params) needs 8 spacings at h = 4 s
COLUMN = (8, 16, 8)
PAIRED_ONSET = 0.03                     # "pairing has begun" above this fraction
ACCURACY_H = 2.4
# 12 spacings across are 4 m cells for m = 4, 5, 6, 8, 10: 3.2, 4, 4.8, 6.4 and 8 cells per h
ACCURACY_COLUMN = (12, 12, 12)
ACCURACY_CELLS = (3.2, 4.0, 4.8, 6.4, 8.0)
ACCURACY_SETTLE_CELLS = 4.8             # the grid of the direct sums' wall field while settling
DT_FRACTION = 0.95                      # of the acoustic bound (the dam break runs at 0.955)


def regime_spec(h_over_s, cells_per_h=PAIRING_CELLS, column=COLUMN, box_height=3.0, spacing=SPACING,
                repulsion=0.0):
    """The dam break's model for a column `column` = (nx, ny, nz) spacings in a closed box of
    its own width and depth, `box_height` widths high, at h = h_over_s spacings; the grid has
    the multiple of 4 cells across the width that comes nearest `cells_per_h` per h (the depth
    must then be a multiple of 4 cells too), the viscosity is alpha h c / 8, the pair force
    Müller's unless `repulsion` (Params.repulsion) is given, and dt
    DT_FRACTION of the acoustic bound (glsph.sim.timestep.scene_bound)."""
    spec = dambreak_spec()
    block = spec["block"][0]
    block.pop("settled", None)
    p = spec["params"]
    h = h_over_s * spacing
    width, depth = column[0] * spacing, column[2] * spacing
    nx = 4 * max(1, round(cells_per_h * width / h / 4))
    dx = width / nx
    nz = depth / dx
    if abs(nz - round(nz)) > 1e-6 or round(nz) % 4:
        raise ValueError(f"column {column}: the depth is {nz:g} cells of {dx:g}, not a multiple of 4")
    ny = 4 * math.ceil(box_height * width / dx / 4 - 1e-9)
    c = math.sqrt(p["gas_constant"])
    # Müller's pair force by default, without the short-range part: where his model pairs is the question
    p.update(grid=[nx, ny, round(nz)], domain=[width, ny * dx, depth], h=h, viscosity=ALPHA * h * c / 8,
             repulsion=repulsion)
    block.update(lo=[0.0, 0.0, 0.0], hi=[width, column[1] * spacing, depth], spacing=spacing)
    probe = build_scene(spec)
    bound, _ = timestep.scene_bound(probe.params, probe.velocity[:, :3])
    p["dt"] = math.floor(DT_FRACTION * bound * 1e7) / 1e7
    spec["name"] = f"regime-h{h_over_s:g}s-{nx}"
    spec["description"] = f"a {column} column at rest, h = {h_over_s:g} spacings = {h / dx:.2f} cells"
    return spec


def top(position, alive):
    """The column's top: the 99th percentile of y over the alive particles."""
    return float(np.percentile(np.asarray(position)[np.asarray(alive, bool), 1], 99))


def measured_onset(h_over_s, fractions, threshold=PAIRED_ONSET):
    """The smallest h / s of a run whose paired fraction exceeds `threshold`; None if none does
    (glsph.model.resolution.pairing_onset is the onset the model is known by)."""
    over = [h for h, f in sorted(zip(h_over_s, fractions)) if f > threshold]
    return over[0] if over else None


def run_pairing(h_over_s, method="gpu", cells_per_h=PAIRING_CELLS, t_settle=0.05, t_free=0.3, every=0.01,
                column=COLUMN, tau=0.01, repulsion=0.0):
    """The column at rest at h = h_over_s spacings: settled for t_settle (core.settle, damping
    time tau) from the lattice, then free for t_free, sampled every `every` s. Returns the
    curves t, kinetic (0.5 <v^2> over g a, a the column's width), paired and top (its drift
    from the free run's start, in spacings), the end's paired fraction, kinetic energy (mean
    over the last fifth), top drift, stand-off (rest.stand_off, in spacings), the settled
    start's paired fraction, and the median ms per step of the free run."""
    sc = build_scene(regime_spec(h_over_s, cells_per_h, column, repulsion=repulsion))
    p, s = sc.params, SPACING
    g, a = float(np.linalg.norm(p.gravity)), column[0] * SPACING
    pre = Run(sc, method)
    try:
        sc.position[:, :3], sc.velocity[:, :3] = settle(pre, t_settle, tau)
    finally:
        pre.release()
    alive = np.asarray(sc.alive, bool)
    top0 = top(sc.position, alive)
    start_paired = paired(sc.position, alive, s)
    run = Run(sc, method)
    chunk = max(1, int(round(every / p.dt)))
    steps = int(round(t_free / p.dt))
    rows, ms = [], []
    try:
        while run.steps < steps:
            n = min(chunk, steps - run.steps)
            t0 = _time.perf_counter()
            run.advance(n)
            ms.append(1e3 * (_time.perf_counter() - t0) / n)
            st = run.state()
            rows.append((run.time, kinetic_energy(st["velocity"], st["alive"]) / (g * a),
                         paired(st["position"], st["alive"], s), (top(st["position"], st["alive"]) - top0) / s))
        final = run.state()
    finally:
        run.release()
    t, kinetic, pair, drift = np.array(rows).T
    last = t >= t[-1] - 0.2 * t_free - 1e-12
    return {"h_over_s": h_over_s, "method": method, "cells_per_h": p.h / p.dx, "grid": tuple(p.grid),
            "count": int(alive.sum()), "dt": p.dt, "steps": int(run.steps), "t": t, "kinetic": kinetic,
            "paired_curve": pair, "top_curve": drift,
            "paired": float(pair[-1]), "paired_start": start_paired, "kinetic_end": float(kinetic[last].mean()),
            "top_drift": float(drift[-1]), "stand_off": stand_off(final["position"], final["alive"], p, s),
            "ms_per_step": float(np.median(ms[1:] if len(ms) > 1 else ms)), "final": final}


def accuracy_spec(cells_per_h):
    """Study 2's scene: the ACCURACY_COLUMN cube in a box its width and depth, two widths
    high, at h = ACCURACY_H spacings and `cells_per_h` (one of ACCURACY_CELLS: the box's
    walls fall on cell faces at each)."""
    return regime_spec(ACCURACY_H, cells_per_h, ACCURACY_COLUMN, box_height=2.0)


def accuracy_state(t_settle=0.05, tau=0.01, free_steps=0, column_cells=ACCURACY_SETTLE_CELLS):
    """The state study 2 measures: the lattice settled by the direct sums for t_settle
    (core.settle; their wall field on the grid of `column_cells` per h), then `free_steps`
    undamped steps, so that it carries the settling's last motions. No GPU grid settled it."""
    sc = build_scene(accuracy_spec(column_cells))
    run = Run(sc, "direct")
    try:
        x, v = settle(run, t_settle, tau)
        if free_steps:
            run.advance(free_steps)
            st = run.state()
            x, v = np.clip(st["position"], 0.0, np.asarray(sc.params.domain)), st["velocity"]
    finally:
        run.release()
    return accuracy.State("regime", sc.params, x, v, np.asarray(sc.alive, bool), sc.obstacles,
                          f"{ACCURACY_COLUMN} column settled {t_settle:g} s by the direct sums")


def run_accuracy(state, cells=ACCURACY_CELLS, steps=8, log=None):
    """The GPU's errors against the direct sums on `state` (accuracy.measure: force per mass
    in |g|, density in rho_0, wall particles within accuracy.WALL_BAND h of a face) at each
    cells per h of `cells`, and the median ms per step of `steps` GPU steps from it."""
    rows = []
    for c in cells:
        sc = build_scene(accuracy_spec(c))
        p = sc.params
        if tuple(p.domain) != tuple(state.params.domain):
            raise ValueError(f"{c} cells per h: box {p.domain}, the state's is {state.params.domain}")
        m = accuracy.measure(state, p)
        sc.position[:, :3], sc.velocity[:, :3] = state.position, state.velocity
        run = Run(sc, "gpu")
        ms = []
        try:
            run.advance(1)          # the first step compiles and uploads
            for _ in range(steps):
                t0 = _time.perf_counter()
                run.advance(1)
                ms.append(1e3 * (_time.perf_counter() - t0))
        finally:
            run.release()
        rows.append({"cells_per_h": p.h / p.dx, "grid": tuple(p.grid), "count": int(state.alive.sum()),
                     "ms_per_step": float(np.median(ms)), **m})
        if log:
            log(f"  {c:g} cells per h: force {m['total_g_rms']:.3f} g rms")
    return rows


def plot_regime(pairing, errors, path):
    """Two panels: the paired fraction at the end against h / s (run_pairing's rows, GPU and
    direct sums), and the GPU's force error against cells per h (run_accuracy's rows)."""
    from ..plot import Axes, limits
    from .plots import WALL_COLORS, image, legend
    img = image(1100, 460)
    colors = {"gpu": WALL_COLORS["gpu"], "direct": WALL_COLORS["direct"]}
    hs = [r["h_over_s"] for r in pairing]
    top_ = max([r["paired"] for r in pairing] + [2 * PAIRED_ONSET])
    ax = Axes(img, (90, 60, 520, 400), limits(hs, False), (0.0, 1.08 * top_), xlog=False, ylog=False,
              title="particles paired after the free run", xlabel="h / particle spacing",
              ylabel="fraction paired (another within s / 2)")
    ax.line([(min(hs), PAIRED_ONSET), (max(hs), PAIRED_ONSET)], (170, 170, 170), 1)
    entries = []
    for method, shape in (("gpu", "o"), ("direct", "s")):
        rows = sorted((r for r in pairing if r["method"] == method), key=lambda r: r["h_over_s"])
        if not rows:
            continue
        pts = [(r["h_over_s"], r["paired"]) for r in rows]
        ax.line(pts, colors[method], 2)
        for x, y in pts:
            ax.marker(x, y, colors[method], shape)
        entries.append(("GPU" if method == "gpu" else "direct sums", colors[method],
                        "o" if method == "gpu" else "square"))
    entries.append((f"{100 * PAIRED_ONSET:g}%: pairing has begun", (170, 170, 170), "line"))
    legend(ax, 110, 80, entries)
    cs = [r["cells_per_h"] for r in errors]
    series = (("total_g_rms", "rms, all", WALL_COLORS["gpu"]), ("total_g_p99", "99th percentile", WALL_COLORS["gpu_noslip"]),
              ("total_g_rms_wall", "rms, within h/4 of a wall", WALL_COLORS["gpu_slip"]),
              ("total_g_rms_inside", "rms, inside", WALL_COLORS["direct"]))
    vals = [r[k] for r in errors for k, _, _ in series if np.isfinite(r[k]) and r[k] > 0]
    ax = Axes(img, (630, 60, 1060, 400), limits(cs, True), limits(vals, True), xlog=True, ylog=True,
              title=f"GPU force error against the direct sums, h = {ACCURACY_H:g} s",
              xlabel="cells per h", ylabel="|a_gpu - a_direct| / g")
    for key, label, color in series:
        pts = [(r["cells_per_h"], r[key]) for r in errors]
        ax.line(pts, color, 2)
        for x, y in pts:
            ax.marker(x, y, color, "o")
    legend(ax, 650 + 200, 80, [(label, color, "o") for _, label, color in series])
    img.save(path)
