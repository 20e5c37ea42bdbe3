"""2. Hydrostatic tank: pressure and density against height after settling."""
from __future__ import annotations

import math

import numpy as np

from ...sim.builtin import SCENES
from ...sim.scenes import build_scene, load_scene
from .core import Run, _info


def tank_spec(depth=None, **params):
    """The `tank` scene's description, with the pool `depth` (m) and [params] entries changed."""
    spec = SCENES["tank"]()
    if depth is not None:
        spec["block"][0]["hi"][1] = float(depth)
        spec["name"] = f"tank-{depth:g}"
        spec["description"] = f"the tank scene with a pool {depth:g} m deep"
    spec["params"].update(params)
    return spec


def hydrostatic_profile(states, params, bin_width=None, wall_clear=None):
    """Time-averaged profiles over several states of a pool at rest.

    Only particles at least `wall_clear` (default h) from the side walls count.
    Per height bin (default width dx): the SPH pressure p_i = k (rho_i - rho_0)
    (cut at 0 with clamp_pressure, as the model uses it) and the SPH density rho_i
    averaged over the particles in the bin. At the bin centres: the actual
    density, the particles' mass per volume smoothed by a Gaussian of width one
    particle spacing (m / rho_0)^(1/3), mirrored at the floor (plain bins alias
    with the liquid's layers); and the weight of the liquid above per unit area,
    g m N(y_i > y) / A, which a static column must carry whatever its density."""
    L = np.asarray(params.domain)
    clear = params.h if wall_clear is None else wall_clear
    bw = params.dx if bin_width is None else bin_width
    g = float(np.linalg.norm(params.gravity))
    area = (L[0] - 2 * clear) * (L[2] - 2 * clear)
    edges = np.arange(0.0, L[1] + 0.5 * bw, bw)
    centres = 0.5 * (edges[:-1] + edges[1:])
    nb = len(centres)
    sigma = (params.mass / params.rest_density) ** (1.0 / 3.0)
    sums = {k: np.zeros(nb) for k in ("p", "rho", "count", "mass", "weight")}
    tops = []
    for st in states:
        x, rho = st["position"][st["alive"]], st["density"][st["alive"]]
        inner = ((x[:, 0] > clear) & (x[:, 0] < L[0] - clear) & (x[:, 2] > clear) & (x[:, 2] < L[2] - clear))
        y, rho = x[inner, 1], rho[inner]
        p = params.gas_constant * (rho - params.rest_density)
        if params.clamp_pressure:
            p = np.maximum(p, 0.0)
        b = np.clip(np.digitize(y, edges) - 1, 0, nb - 1)
        sums["p"] += np.bincount(b, weights=p, minlength=nb)
        sums["rho"] += np.bincount(b, weights=rho, minlength=nb)
        sums["count"] += np.bincount(b, minlength=nb)
        gauss = lambda d: np.exp(-0.5 * (d / sigma) ** 2) / (math.sqrt(2 * math.pi) * sigma)  # noqa: E731
        dy = centres[:, None] - y[None, :]
        sums["mass"] += params.mass * (gauss(dy) + gauss(centres[:, None] + y[None, :])).sum(axis=1) / area
        ys = np.sort(y)
        sums["weight"] += g * params.mass * (len(ys) - np.searchsorted(ys, centres)) / area
        tops.append(np.percentile(y, 99.5) if len(y) else 0.0)
    n = len(states)
    count = sums["count"]
    with np.errstate(invalid="ignore", divide="ignore"):
        p_mean = np.where(count > 0, sums["p"] / count, np.nan)
        rho_mean = np.where(count > 0, sums["rho"] / count, np.nan)
    return {"y": centres, "p_sph": p_mean, "rho_sph": rho_mean, "rho_actual": sums["mass"] / n,
            "p_weight": sums["weight"] / n, "bin_count": count / n, "top": float(np.mean(tops))}


def run_tank(t_settle=1.5, t_average=0.5, samples=10, method="gpu", depth=None, scene=None, **overrides):
    """Let a pool settle for t_settle seconds, then average its profiles over
    `samples` states spread over t_average seconds.

    `scene` names a scene (the `tank`); otherwise `depth` (m) makes the deeper
    variant of it (tank_spec). H is the pool's nominal depth: the liquid's volume
    at rest density over the floor's area (the block's height for a lattice at
    rest density). Returns the profiles (hydrostatic_profile), H, the line
    rho_0 g (H - y), the errors (hydrostatic_errors), the mean speed history
    (t, v_rms), the share of particles lying on the floor and the run's info."""
    if isinstance(scene, dict):             # a scene description (glsph.sim.builtin's form)
        sc = build_scene(scene, **overrides)
    elif scene is not None:
        sc = load_scene(scene, **overrides)
    else:
        sc = build_scene(tank_spec(depth), **overrides)
    p = sc.params
    run = Run(sc, method)
    dt = p.dt
    chunk = max(1, int(round(0.02 / dt)))
    hist_t, hist_v, states = [], [], []

    def record(st):
        hist_t.append(run.time)
        hist_v.append(float(np.sqrt(np.mean(np.sum(st["velocity"][st["alive"]] ** 2, axis=1)))))

    try:
        settle_steps = int(round(t_settle / dt))
        while run.steps < settle_steps:
            run.advance(min(chunk, settle_steps - run.steps))
            record(run.state())
        gap = max(1, int(round(t_average / max(samples, 1) / dt)))
        for _ in range(samples):
            run.advance(gap)
            states.append(run.state())
            record(states[-1])
    finally:
        run.release()
    prof = hydrostatic_profile(states, p)
    L = p.domain
    H = int(sc.alive.sum()) * p.mass / (p.rest_density * L[0] * L[2])
    g = float(np.linalg.norm(p.gravity))
    prof["p_line"] = np.where(prof["y"] < H, p.rest_density * g * (H - prof["y"]), 0.0)
    floor = np.mean([np.mean(s["position"][s["alive"], 1] < 1e-3 * p.h) for s in states])
    out = {**prof, "H": H, "g": g, "rest_density": p.rest_density, "t": np.array(hist_t),
           "v_rms": np.array(hist_v), "floor_sheet": float(floor), "scene": sc.name,
           "walls": bool(getattr(p, "walls", False)), **_info(run, sc)}
    out.update(hydrostatic_errors(out, p))
    return out


def hydrostatic_errors(prof, params):
    """Errors of the pressure, as fractions of rho_0 g H (the floor's pressure), over
    the "bulk": the bins with particles at least h above the floor and h below the
    measured top (the layers in between are within a kernel of a boundary):

    - p_bulk: rms (p_sph - rho_0 g (H - y)) / (rho_0 g H), the model's pressure
      variable p_i = k (rho_i - rho_0) against the textbook line;
    - p_half_bulk: the same for p_sph / 2. Müller's force -sum m (p_i + p_j) /
      (2 rho_j) grad W is -grad p / 2 in the bulk (p_i sum m / rho_j grad W
      vanishes there; the rest is half the usual SPH gradient), so a column at
      rest carries its weight at p_i = 2 rho_0 g (H - y): p_i / 2 is the
      mechanical pressure;
    - p_half_weight: rms (p_sph / 2 - the weight above) / (rho_0 g H) over the bulk;
    - p_all, p_half_all: p_bulk and p_half_bulk over every bin with particles;
    - p_floor: (p_sph / 2 - rho_0 g H) / (rho_0 g H) in the lowest bin with particles;
    - rho_sph_bulk, rho_actual_bulk: the mean SPH and actual density in the bulk / rho_0;
    - rho_sph_floor, rho_actual_floor: the same within h of the floor;
    - top_over_H: the measured liquid top (99.5th percentile of y) over H.
    The bulk values are None when the pool is too shallow to have a bulk."""
    y, H, h = prof["y"], prof["H"], params.h
    scale = params.rest_density * prof["g"] * H
    have = np.isfinite(prof["p_sph"]) & (prof["bin_count"] > 0)
    bulk = have & (y > h) & (y < prof["top"] - h)
    near_floor = have & (y < h)
    lowest = int(np.flatnonzero(have)[0])
    rho0 = params.rest_density
    out = {"p_floor": float((0.5 * prof["p_sph"][lowest] - scale) / scale),
           "rho_sph_floor": float(np.mean(prof["rho_sph"][near_floor]) / rho0),
           "rho_actual_floor": float(np.mean(prof["rho_actual"][near_floor]) / rho0),
           "top_over_H": float(prof["top"] / H), "bulk_bins": int(bulk.sum())}
    rms = lambda d: float(np.sqrt(np.mean(d ** 2)))  # noqa: E731
    out["p_all"] = rms((prof["p_sph"] - prof["p_line"])[have] / scale)
    out["p_half_all"] = rms((0.5 * prof["p_sph"] - prof["p_line"])[have] / scale)
    for key in ("p_bulk", "p_half_bulk", "p_half_weight", "rho_sph_bulk", "rho_actual_bulk"):
        out[key] = None
    if bulk.any():
        out["p_bulk"] = rms((prof["p_sph"] - prof["p_line"])[bulk] / scale)
        out["p_half_bulk"] = rms((0.5 * prof["p_sph"] - prof["p_line"])[bulk] / scale)
        out["p_half_weight"] = rms((0.5 * prof["p_sph"] - prof["p_weight"])[bulk] / scale)
        out["rho_sph_bulk"] = float(np.mean(prof["rho_sph"][bulk]) / rho0)
        out["rho_actual_bulk"] = float(np.mean(prof["rho_actual"][bulk]) / rho0)
    return out
