"""4. A column at rest in a closed box: does the wall field hold it still?

The dam break's column (a / 12 spacing, h = 2.4 spacings) in a box exactly its
own width and depth, walls on, nothing to drive it but gravity. An inviscid
model that conserves energy keeps a settled column still; one whose walls do
work on it does not. The measures are the kinetic energy per unit mass, in
units of g a (a the column's width), and rho_i / rho_0 of the particles next
to a wall (within one spacing of a side wall or the floor).
"""
from __future__ import annotations

import numpy as np

from ...reference.baseline import neighbour_counts
from ...sim.scenes import build_scene
from ...sim.simulation import ON_FACE
from .core import Run, _info, first_density, settle
from .dambreak import DAMBREAK_COARSE_GRID, dambreak_spec

# The column at rest stands on the dam break's grid before, 3.2 cells per h, where its studies and
# bounds were measured: that scene's h, mass and dt, its splat filter and its settled column, and
# Müller's pair force: that grid does not resolve the short-range part, which at 1e-4 took the
# column from 2.3e-4 g a of kinetic energy after 0.1 s (at 1e-5) to 7.5e-3. It is read back by
# Catmull-Rom, as it was settled: by the six-point stencil the settled column is off balance on
# that grid (7.5e-4 g a after 0.1 s)
COLUMN_PARAMS = {"h": 0.02, "mass": (0.1 / 12) ** 3, "dt": 1.5e-4, "splat_filter": True, "repulsion": 0.0,
                 "sampling": "cubic"}


def rest_column_spec(width=0.1, **params):
    """The dam break's column, `width` wide (a multiple of a / 6 = 0.0167) and twice as
    high, in a closed box `width` x 2.5 `width` x 0.75 a (0.75 a deep as the tank is), on
    the dam break's grid before (COLUMN_PARAMS); it starts from that scene's settled column
    at width 0.1, else from the lattice."""
    spec = dambreak_spec()
    block = spec["block"][0]
    block["settled"] = "column_settled.npz"
    s = float(block["spacing"])
    dx = spec["params"]["domain"][0] / DAMBREAK_COARSE_GRID[0]
    depth = float(block["hi"][2])
    if width > 0.1 + 1e-12:
        depth = round(0.75 * width / s) * s
    domain = [width, 2.5 * width, depth]
    grid = [round(L / dx) for L in domain]
    if any(abs(g * dx - L) > 1e-9 or g % 4 for g, L in zip(grid, domain)):
        raise ValueError(f"width {width}: the box {domain} must be a multiple of 4 cells of {dx:g}")
    spec["params"].update(grid=grid, domain=domain, **{**COLUMN_PARAMS, **params})
    block["hi"] = [width, 2 * width, depth]
    if abs(width - 0.1) > 1e-12:
        block.pop("settled", None)      # the shipped settled state is the 0.1 m column's: a lattice
    spec["name"] = f"column-{width:g}"
    spec["description"] = f"the dam break's column {width:g} m wide at rest in a closed box"
    return spec


def near_wall(position, params, spacing):
    """Particles within one spacing of a side wall or the floor (not the open top)."""
    x = np.asarray(position)[:, :3]
    L = np.asarray(params.domain)
    side = (x[:, [0, 2]] < spacing).any(axis=1) | (x[:, [0, 2]] > L[[0, 2]] - spacing).any(axis=1)
    return side | (x[:, 1] < spacing)


def stand_off(position, alive, params, spacing, layer=0.75):
    """How far the liquid stands off the walls: per wall pair (x, z) and the floor, the
    median distance from the face over the spacing of the particles within `layer`
    spacings of it (about 0.5 for a lattice held by the wall's pressure), and the
    particles on a face (within float32 rounding of it: held there by the collision)."""
    x = np.asarray(position)[np.asarray(alive, bool), :3]
    L = np.asarray(params.domain)
    out = {}
    for name, axis, faces in (("x", 0, (0, 1)), ("z", 2, (0, 1)), ("floor", 1, (0,))):
        d = np.concatenate([x[:, axis] if f == 0 else L[axis] - x[:, axis] for f in faces])
        near = d < layer * spacing
        out[name] = float(np.median(d[near]) / spacing) if near.any() else float("nan")
    tol = ON_FACE * L
    on = (x <= tol) | (x >= L - tol)
    on[:, 1] = x[:, 1] <= tol[1]                    # the top is open
    out["on_face"] = int(on.any(axis=1).sum())
    return out


def cup_stand_off(position, alive, density, rest_density, wall, base, spacing, layer=0.75):
    """How the liquid inside a cup (obstacles.cup's `wall` and `base` annuli) stands off
    them: the median distance over the spacing of the particles within `layer` spacings
    of the inner wall and of the base, the particles on the wall (within float32
    rounding of it), and rho_i / rho_0 on the wall (within 0.05 spacings) against 1-3
    spacings in, over the same heights."""
    alive = np.asarray(alive, bool)
    x, rho = np.asarray(position)[alive, :3], np.asarray(density)[alive] / rest_density
    r = np.hypot(x[:, 0] - wall.center[0], x[:, 2] - wall.center[1])
    inside = (r <= wall.r_in * (1 + ON_FACE)) & (x[:, 1] > base.y1) & (x[:, 1] < wall.y1)
    d = np.maximum(wall.r_in - r[inside], 0.0) / spacing    # the collision rounds onto the face
    up = (x[inside, 1] - base.y1) / spacing
    on = d * spacing <= ON_FACE * wall.r_in
    at, inner = d < 0.05, (d >= 1) & (d < 3)
    return {"wall": float(np.median(d[d < layer])) if (d < layer).any() else float("nan"),
            "base": float(np.median(up[up < layer])) if (up < layer).any() else float("nan"),
            "on_wall": int(on.sum()),
            "rho_at_wall": float(rho[inside][at].mean()) if at.any() else float("nan"),
            "rho_inner": float(rho[inside][inner].mean()) if inner.any() else float("nan")}


def paired(position, alive, spacing, within=0.5):
    """The fraction of the alive particles with another closer than `within` spacings:
    0 for a lattice, a liquid's pressure keeps it near 0; particles that pair up (the
    tensile instability of a pressure gradient that vanishes at short range) stack
    there, each pair one particle's worth of resolution lost."""
    alive = np.asarray(alive, bool)
    if not alive.any():
        return 0.0
    return float(np.mean(neighbour_counts(np.asarray(position)[:, :3], within * spacing, alive) > 0))


def pairing_cause(position, alive, density, params, spacing, within=0.5):
    """What the paired particles (another within `within` spacings, as `paired`) have that the
    others do not: the fraction of each under rho_0, where a clamped pressure is 0 and nothing
    holds two particles apart; their median rho_i / rho_0; their median count of neighbours
    within h (56 inside a lattice at 2.4 spacings per h, fewer in a thin sheet or a drop); and
    the fraction of the paired with a partner within a quarter spacing (stacked, not only
    close). Rows "paired" and "others" of NaN where there are none."""
    alive = np.asarray(alive, bool)
    x = np.asarray(position)[alive, :3]
    rho = np.asarray(density, np.float64)[alive] / params.rest_density
    close = neighbour_counts(x, within * spacing) > 0
    tight = neighbour_counts(x, 0.25 * spacing) > 0
    nb = neighbour_counts(x, params.h)

    def row(sel):
        if not sel.any():
            return {"under_rest": float("nan"), "rho": float("nan"), "neighbours": float("nan")}
        return {"under_rest": float(np.mean(rho[sel] < 1.0)), "rho": float(np.median(rho[sel])),
                "neighbours": float(np.median(nb[sel]))}
    return {"paired": float(close.mean()) if len(x) else 0.0,
            "stacked": float(tight[close].mean()) if close.any() else float("nan"),
            "of_paired": row(close), "of_others": row(~close)}


def kinetic_energy(velocity, alive):
    """Kinetic energy per unit mass, 0.5 <|v|^2> over the alive particles."""
    v = np.asarray(velocity)[np.asarray(alive, bool), :3]
    return float(0.5 * np.mean(np.sum(v * v, axis=1)))


def run_rest(t_end=2.0, method="gpu", every=0.02, width=0.1, state=None, t_settle=0.0, tau=0.01,
             **overrides):
    """Run the column at rest to t_end, sampling every `every` s. `state` (position,
    velocity) replaces the scene's lattice; t_settle > 0 first settles the lattice
    (`settle`) and starts from there at t = 0 with zero velocity. Returns t, kinetic
    (0.5 <v^2> / (g a)), rho_wall and rho_wall_max (mean and maximum rho_i / rho_0 next
    to a wall), rho_mean, top (the 99.5th percentile of y over a), the end state's
    rho next to the walls and mean by the direct sums, and the run's info."""
    sc = build_scene(rest_column_spec(width), **overrides)
    if state is not None:
        # float32 states may lie a rounding beyond a face
        sc.position[:, :3] = np.clip(state[0], 0.0, np.asarray(sc.params.domain))
        sc.velocity[:, :3] = state[1]
    p, a = sc.params, width
    s = float(sc.spec["block"][0]["spacing"])
    g = float(np.linalg.norm(p.gravity))
    if t_settle > 0:
        pre = Run(sc, method)
        try:
            sc.position[:, :3], sc.velocity[:, :3] = settle(pre, t_settle, tau)
        finally:
            pre.release()
    run = Run(sc, method)
    chunk = max(1, int(round(every / p.dt)))
    rows = []
    try:
        while run.time < t_end - 1e-12:
            run.advance(chunk)
            st = run.state()
            alive = st["alive"]
            rho = st["density"][alive] / p.rest_density
            wall = near_wall(st["position"][alive], p, s)
            rows.append((run.time, kinetic_energy(st["velocity"], alive) / (g * a), rho[wall].mean(),
                         rho[wall].max(), rho.mean(), np.percentile(st["position"][alive, 1], 99.5) / a))
        final = run.state()
    finally:
        run.release()
    cols = np.array(rows).T
    out = dict(zip(("t", "kinetic", "rho_wall", "rho_wall_max", "rho_mean", "top"), cols))
    # the end state as the direct sums read it: the grid's own reading is biased where h
    # spans few cells, and the walls' goal is the model's density, not the grid's
    rho = direct_density(rest_column_spec(width), final["position"], overrides)
    wall = near_wall(final["position"][final["alive"]], p, s)
    return {**out, "a": a, "spacing": s, "final": final, "stand_off": stand_off(final["position"], final["alive"], p, s),
            "paired": paired(final["position"], final["alive"], s),
            "rho_wall_direct": float(rho[wall].mean()), "rho_mean_direct": float(rho.mean()),
            **_info(run, sc)}


def direct_density(spec, position, overrides=None):
    """rho_i / rho_0 of the alive particles at `position` (in scene `spec`, Params
    `overrides`) by the direct sums, walls included: the density of their first step."""
    sc = build_scene(spec, **(overrides or {}))
    sc.position[:, :3] = np.clip(np.asarray(position)[:, :3], 0.0, np.asarray(sc.params.domain))
    return first_density(sc, "direct")


def energy_growth(result, window=0.5):
    """Kinetic energy over the last `window` seconds: its mean in the last tenth of the
    window over its mean in the first tenth (1 = flat, > 1 = growing)."""
    t, e = result["t"], result["kinetic"]
    last = t >= t[-1] - window
    tt, ee = t[last], e[last]
    tenth = max(1, len(tt) // 10)
    return float(np.mean(ee[-tenth:]) / max(np.mean(ee[:tenth]), 1e-300))
