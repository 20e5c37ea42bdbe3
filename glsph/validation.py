"""Validation against experiment and physics (issue 8): the cases as functions.

The oracle shows that the GPU computes Müller's sums; these cases show how the
liquid behaves. Each `run_*` function runs a built-in scene and returns plain
numbers and curves (a dict of floats and numpy arrays); `scripts/validate.py`
plots and tabulates them, `tests/test_validation.py` runs short versions.

1. Dam break (`dambreak`): the surge front z/a of a collapsing column against
   T = t sqrt(2 g / a), compared with Martin & Moyce (1952), n^2 = 2.
2. Hydrostatic tank (`tank`, and a deeper variant `tank_spec(depth=...)`):
   pressure and density against height after settling, compared with
   rho_0 g (H - y) and with the weight of the liquid above each height.
3. Drop (`drop`): a cube of liquid in zero gravity; its sphericity over time
   and the period of its l = 4 oscillation against Rayleigh's.

Every case runs on the GPU (`method="gpu"`, glsph.Simulation) or, to separate
the grid's (the method's) error from the model's, on the CPU by Müller's
float64 direct sums without any grid: `"direct"` uses glsph.baseline, whose
cell list visits exactly the pairs of glsph.oracle.evaluate (tested equal),
and `"oracle"` glsph.oracle.step(direct=True) itself, all N^2 pairs, which is
too slow for more than a short run.

Units are those of the scenes: metres, seconds, density in 1000 kg/m^3 (so a
pressure of 1 is 1 kPa and a surface tension of 1e-3 is 1 N/m).
"""
from __future__ import annotations

import math
import time as _time
from pathlib import Path

import numpy as np

from . import baseline, oracle
from .scenes import SCENES, build_scene, load_scene

# Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, Figure 3, n^2 = 2
# (column of base a = 2.25 in and height 2a), as tabulated in PySPH
# (pysph/examples/db_exp_data.py) and in ../shared/validation/martin_moyce_1952.csv:
# T = t sqrt(2 g / a), Z = z / a (surge front from the back wall).
MARTIN_MOYCE = np.array([
    (0.832, 1.217), (1.219, 1.474), (1.997, 2.292), (2.547, 2.995), (3.345, 4.134),
    (4.034, 4.944), (4.418, 5.881), (5.091, 6.980), (5.685, 7.945), (6.306, 8.966),
    (6.822, 9.986), (7.439, 10.963), (8.031, 11.977), (8.633, 13.005), (9.237, 13.970)])

METHODS = ("gpu", "direct", "oracle")


def martin_moyce(path=None):
    """(T, Z) of the n^2 = 2 surge front: the CSV at `path` (comment lines start
    with #, then a header row T,Z) when given, else the table above."""
    if path is None:
        data = MARTIN_MOYCE
    else:
        rows = [line.split(",") for line in Path(path).read_text().splitlines()
                if line.strip() and not line.startswith("#")]
        data = np.array([[float(c) for c in row[:2]] for row in rows[1:]])
    return data[:, 0].copy(), data[:, 1].copy()


# ---------------------------------------------------------------- running

class Run:
    """One scene stepped by the GPU or by float64 direct sums, behind one interface."""

    def __init__(self, scene, method="gpu"):
        if method not in METHODS:
            raise ValueError(f"method = {method!r} must be one of {METHODS}")
        if scene.emit_time is not None:
            raise ValueError("validation runs take scenes without an emitter")
        self.scene, self.method, self.params = scene, method, scene.params
        self.sim = None
        if method == "gpu":
            from .simulation import Simulation
            self.sim = Simulation(scene.params, scene.position, scene.velocity, scene.alive,
                                  scene.obstacles, scene=scene)
        else:
            self.x = np.array(scene.position, np.float64)
            self.v = np.array(scene.velocity, np.float64)
            self.alive = np.array(scene.alive, bool)
            self.rho = np.zeros(len(self.x))
            self._time, self._steps = 0.0, 0
            # the static wall field (glsph.walls) is a field on the grid for the
            # direct sums too: sampled at the particles, as on the GPU
            self.walls = None
            if getattr(scene.params, "walls", False):
                from .walls import wall_field
                self.walls = wall_field(scene.params, scene.obstacles)
        self.seconds = 0.0          # wall-clock time spent stepping

    @property
    def time(self):
        return self.sim.time if self.sim is not None else self._time

    @property
    def steps(self):
        return self.sim.steps_done if self.sim is not None else self._steps

    def advance(self, steps):
        start = _time.perf_counter()
        if self.sim is not None:
            self.sim.step(steps)
        else:
            for _ in range(steps):
                if self.method == "direct":
                    out = baseline.step(self.x, self.v, self.alive, self.params, self.scene.obstacles,
                                        walls=self.walls)
                else:
                    out = oracle.step(self.x, self.v, self.alive, self.params, self.scene.obstacles,
                                      direct=True, walls=self.walls)
                self.x, self.v, self.rho = out["position"], out["velocity"], out["density"]
                self._time += self.params.dt
                self._steps += 1
        self.seconds += _time.perf_counter() - start

    def state(self):
        """position (N, 3), velocity (N, 3), density (N,): rho_i of the last step (the
        density at the positions before it, as the GPU's velocity.w), alive (N,)."""
        if self.sim is not None:
            out = self.sim.read_particles()
            return {k: np.asarray(v, np.float64) if k != "alive" else v for k, v in out.items()}
        return {"position": self.x.copy(), "velocity": self.v.copy(), "density": self.rho.copy(),
                "alive": self.alive.copy()}

    def release(self):
        if self.sim is not None:
            self._time, self._steps = self.sim.time, self.sim.steps_done
            self.sim.release()
            self.sim = None


def _info(run, scene):
    p = scene.params
    return {"method": run.method, "count": int(scene.alive.sum()), "grid": tuple(p.grid), "dx": p.dx,
            "h": p.h, "h_over_dx": p.h / p.dx, "dt": p.dt, "gas_constant": p.gas_constant,
            "viscosity": p.viscosity, "walls": bool(getattr(p, "walls", False)),
            "self_correction": p.self_correction, "sampling": p.sampling, "precision": p.precision,
            "steps": run.steps, "seconds": run.seconds,
            "ms_per_step": 1e3 * run.seconds / max(run.steps, 1)}


# ---------------------------------------------------------------- 1. dam break

def dambreak_geometry(scene):
    """Column width a, lattice spacing s and tank length L of a dam-break scene (first block)."""
    block = scene.spec["block"][0]
    a = float(block["hi"][0]) - float(block["lo"][0])
    return a, float(block["spacing"]), scene.params.domain[0]


DAMBREAK_FINE_GRID = (256, 80, 24)     # the dambreak scene's grid (128, 40, 12) refined twice


def dambreak_spec(spacing_per_a=None, **params):
    """The `dambreak` scene's description, optionally with `spacing_per_a` particles
    across the column (12 in the scene) at the same h / spacing (2.4), a dt scaled
    with h, and [params] entries changed."""
    spec = SCENES["dambreak"]()
    if spacing_per_a is not None:
        block = spec["block"][0]
        a = float(block["hi"][0]) - float(block["lo"][0])
        old = float(block["spacing"])
        s = a / spacing_per_a
        block["spacing"] = s
        spec["params"]["h"] = spec["params"]["h"] * s / old
        spec["params"]["dt"] = spec["params"]["dt"] * s / old
        spec["name"] = f"dambreak-a/{spacing_per_a}"
    spec["params"].update(params)
    return spec


def dambreak_front(position, alive, a, spacing):
    """Z = z / a: the front is the foremost particle plus half a spacing (the lattice
    column's edge), so that Z = 1 at T = 0."""
    return float((np.asarray(position)[alive, 0].max() + 0.5 * spacing) / a)


def run_dambreak(T_end=5.5, method="gpu", dT=0.05, spacing_per_a=None, **overrides):
    """Run the dam break to T = T_end; sample the front every dT (dimensionless).

    `spacing_per_a` refines the particles (dambreak_spec); `overrides` are Params
    fields (grid=DAMBREAK_FINE_GRID for the finer grid). Returns T, Z (front),
    rho_p99 and rho_max (99th percentile and maximum of rho_i / rho_0 over the
    particles), a, spacing, tank length L, the final state and the run's info."""
    sc = build_scene(dambreak_spec(spacing_per_a), **overrides)
    a, s, L = dambreak_geometry(sc)
    g = float(np.linalg.norm(sc.params.gravity))
    t_scale = math.sqrt(2 * g / a)                  # T = t * t_scale
    run = Run(sc, method)
    every = max(1, int(round(dT / t_scale / sc.params.dt)))
    T, Z, p99, pmax = [0.0], [dambreak_front(sc.position, sc.alive, a, s)], [np.nan], [np.nan]
    try:
        while run.time * t_scale < T_end - 1e-9:
            run.advance(every)
            st = run.state()
            rho = st["density"][st["alive"]] / sc.params.rest_density
            T.append(run.time * t_scale)
            Z.append(dambreak_front(st["position"], st["alive"], a, s))
            p99.append(float(np.percentile(rho, 99)))
            pmax.append(float(rho.max()))
        final = run.state()
    finally:
        run.release()
    return {"T": np.array(T), "Z": np.array(Z), "rho_p99": np.array(p99), "rho_max": np.array(pmax),
            "a": a, "spacing": s, "L": L, "g": g, "final": final, **_info(run, sc)}


def front_error(result, data=None, wall_margin=0.5):
    """The simulated front against the data at the data's times.

    Only data points before the simulated front comes within `wall_margin` (in a)
    of the far wall count, and only those within the run's time. Returns the
    points (T, Z_data, Z_sim), err = Z_sim - Z_data, and rms, mean (bias),
    max_abs of err and rel_rms of err / Z_data (None where no point counts)."""
    T_data, Z_data = data if data is not None else martin_moyce()
    T, Z = result["T"], result["Z"]
    z_wall = result["L"] / result["a"] - wall_margin
    reach = T[np.argmax(Z >= z_wall)] if (Z >= z_wall).any() else T[-1]
    use = (T_data <= min(reach, T[-1])) & (T_data >= T[0])
    Zs = np.interp(T_data[use], T, Z)
    err = Zs - Z_data[use]
    out = {"T": T_data[use], "Z_data": Z_data[use], "Z_sim": Zs, "err": err, "points": int(use.sum()),
           "T_wall": float(reach)}
    if use.any():
        out.update(rms=float(np.sqrt(np.mean(err ** 2))), mean=float(err.mean()),
                   max_abs=float(np.abs(err).max()),
                   rel_rms=float(np.sqrt(np.mean((err / Z_data[use]) ** 2))))
    else:
        out.update(rms=None, mean=None, max_abs=None, rel_rms=None)
    return out


def front_difference(a, b, T_max=None):
    """rms and max |Z_a - Z_b| over the common times up to T_max (or the wall)."""
    T_end = min(a["T"][-1], b["T"][-1], T_max if T_max is not None else np.inf,
                front_error(a)["T_wall"], front_error(b)["T_wall"])
    T = a["T"][a["T"] <= T_end + 1e-9]
    d = np.interp(T, a["T"], a["Z"]) - np.interp(T, b["T"], b["Z"])
    return {"T_max": float(T[-1]), "rms": float(np.sqrt(np.mean(d ** 2))), "max_abs": float(np.abs(d).max()),
            "mean": float(d.mean())}


def oracle_check(steps=20, **overrides):
    """The "direct" reference against glsph.oracle.step(direct=True) itself: both
    run `steps` steps of the dambreak scene from its start. Returns the largest
    position difference over a and the largest relative density difference
    (float64 rounding of the sums' order: about 1e-15 to 1e-12), and the
    seconds the oracle took."""
    sc = build_scene(dambreak_spec(), **overrides)
    a, _, _ = dambreak_geometry(sc)
    direct, ref = Run(sc, "direct"), Run(sc, "oracle")
    direct.advance(steps)
    ref.advance(steps)
    x, y = direct.state(), ref.state()
    alive = y["alive"]
    return {"steps": steps, "T": ref.time * math.sqrt(2 * float(np.linalg.norm(sc.params.gravity)) / a),
            "position": float(np.abs(x["position"] - y["position"])[alive].max() / a),
            "density": float(np.abs(x["density"] / y["density"] - 1.0)[alive].max()),
            "seconds": ref.seconds, "direct_seconds": direct.seconds, "count": int(alive.sum())}


def initial_density(method="direct", **overrides):
    """rho_i / rho_0 of the dambreak scene's lattice at t = 0 (walls included when on):
    the maximum, and the pressure k (rho_i - rho_0) it gives."""
    sc = build_scene(dambreak_spec(), **overrides)
    run = Run(sc, method)
    try:
        run.advance(1)                          # rho_i of the first step is the lattice's
        rho = run.state()["density"][sc.alive] / sc.params.rest_density
    finally:
        run.release()
    return {"max": float(rho.max()), "p_max": float(sc.params.gas_constant * (rho.max() - 1) * sc.params.rest_density)}


def column_at_rest(t_end=0.125, method="direct", every=0.005, **overrides):
    """The dambreak column held by a gate: the scene in a box exactly a wide (the
    gate at x = a is a wall like the others), as a check that the column can stand.
    Returns t, v_rms (m/s) and the column's top (the 99.5th percentile of y, in a)."""
    spec = dambreak_spec()
    a = float(spec["block"][0]["hi"][0])
    nx = round(spec["params"]["grid"][0] * a / spec["params"]["domain"][0])
    spec["params"]["grid"] = [nx] + list(spec["params"]["grid"][1:])
    spec["params"]["domain"] = [a] + list(spec["params"]["domain"][1:])
    sc = build_scene(spec, **overrides)
    run = Run(sc, method)
    chunk = max(1, int(round(every / sc.params.dt)))
    t, v, top = [0.0], [0.0], [float(np.percentile(sc.position[:, 1], 99.5) / a)]
    try:
        while run.time < t_end - 1e-12:
            run.advance(chunk)
            st = run.state()
            t.append(run.time)
            v.append(float(np.sqrt(np.mean(np.sum(st["velocity"] ** 2, axis=1)))))
            top.append(float(np.percentile(st["position"][:, 1], 99.5) / a))
    finally:
        run.release()
    return {"t": np.array(t), "v_rms": np.array(v), "top": np.array(top), **_info(run, sc)}


# ---------------------------------------------------------------- 2. hydrostatic tank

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
    if scene is not None:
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


# ---------------------------------------------------------------- 3. drop

def fibonacci_directions(count=64):
    """`count` nearly uniform unit vectors (a Fibonacci lattice on the sphere)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def cubic_harmonic(u):
    """K4(u) = ux^4 + uy^4 + uz^4 - 3/5: the l = 4 surface harmonic of cubic symmetry,
    +2/5 towards a face of an axis-aligned cube, -4/15 towards a corner, mean 0."""
    return np.sum(np.asarray(u) ** 4, axis=-1) - 0.6


K4_MEAN_SQUARE = 16.0 / 525.0      # the mean of K4^2 over the sphere


def drop_shape(position, density, alive, rest_density, directions=None, attached=0.5):
    """Shape of a drop from its particles.

    Particles with rho_i >= attached * rho_0 form the drop (the rest is spray).
    About the drop's centroid:

    - sphericity = 1 - std(r_k) / mean(r_k), where r_k is the radius of the drop
      in direction u_k (64 directions): the 90th percentile of the distances of
      the particles whose direction is nearest u_k. 1 for a sphere (0.99 for a
      lattice ball of 1700 particles), 0.86 for a lattice cube of 12^3;
    - a4 = the relative amplitude eps of the cubic harmonic K4 in the surface
      r(u) = R (1 + eps K4(u)), from the volume moment sum r_i^4 K4(u_i) / sum
      r_i^4 = 7 eps <K4^2> (to first order in eps; every particle counts, so it is
      far less noisy than r_k): negative for a cube (its corners stick out), 0 for
      a sphere, and its sign flips each half period as the drop rings in l = 4.

    Also returns the mean radius and the spray count."""
    u = fibonacci_directions() if directions is None else directions
    drop = np.asarray(alive, bool) & (np.asarray(density) >= attached * rest_density)
    x = np.asarray(position, np.float64)[drop]
    d = x - x.mean(axis=0)
    r = np.linalg.norm(d, axis=1)
    cone = np.argmax(d @ u.T, axis=1)
    order = np.lexsort((r, cone))                   # by cone, then by radius
    counts = np.bincount(cone, minlength=len(u))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    seen = counts > 0
    pick = starts[seen] + np.floor(0.9 * (counts[seen] - 1)).astype(int)
    rk = r[order][pick]
    mean = rk.mean()
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(r[:, None] > 0, d / np.maximum(r, 1e-300)[:, None], 0.0)
    w = r ** 4
    a4 = float(np.sum(w * cubic_harmonic(unit)) / np.sum(w) / (7.0 * K4_MEAN_SQUARE))
    return {"sphericity": float(1.0 - rk.std() / mean), "a4": a4,
            "radius": float(mean), "spray": int(np.asarray(alive, bool).sum() - drop.sum())}


def rayleigh(l, sigma, rho, R, nu=0.0):
    """Rayleigh's (1879) mode-l oscillation of a free drop, omega^2 = l (l-1) (l+2) sigma / (rho R^3),
    with Lamb's (1932) small-viscosity decay rate gamma = (l-1) (2l+1) nu / R^2.
    Returns period (inviscid), damped_period (2 pi / sqrt(omega^2 - gamma^2), None when
    overdamped) and decay_time 1 / gamma (None without viscosity)."""
    omega2 = l * (l - 1) * (l + 2) * sigma / (rho * R ** 3)
    gamma = (l - 1) * (2 * l + 1) * nu / R ** 2
    damped = omega2 - gamma ** 2
    return {"period": 2 * math.pi / math.sqrt(omega2),
            "damped_period": 2 * math.pi / math.sqrt(damped) if damped > 0 else None,
            "decay_time": 1.0 / gamma if gamma > 0 else None}


def fit_oscillation(t, y, t_min=0.0, period_guess=None):
    """Least-squares fit of y = A exp(-(t - t_min) / tau) cos(omega (t - t_min) + phi) + c
    over t >= t_min: omega and 1/tau on a grid (omega from 0.25 to 4 times the guess,
    or from the span of the data), A, phi, c linear for each. Returns period,
    decay_time (None when undamped), amplitude, phase, offset and r2 (the fraction of the
    variance of y the fit explains; a clear oscillation has r2 near 1)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    keep = t >= t_min
    t, y = t[keep] - t_min, y[keep]
    if len(t) < 8:
        return {"period": None, "decay_time": None, "amplitude": None, "phase": None, "offset": None, "r2": 0.0}
    span = t[-1] - t[0]
    w0 = 2 * math.pi / period_guess if period_guess else 2 * math.pi / span * 3
    omegas = w0 * np.geomspace(0.25, 4.0, 400)
    omegas = omegas[omegas > 2 * math.pi / (2 * span)]          # at least half a period in the data
    rates = np.concatenate([[0.0], np.geomspace(0.05, 5.0, 40) / span])
    total = float(np.sum((y - y.mean()) ** 2)) or 1e-300
    best = (np.inf, None)
    for g in rates:
        env = np.exp(-g * t)
        for w in omegas:
            A = np.column_stack([env * np.cos(w * t), env * np.sin(w * t), np.ones_like(t)])
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            res = float(np.sum((A @ coef - y) ** 2))
            if res < best[0]:
                best = (res, (w, g, coef))
    res, (w, g, coef) = best
    return {"period": float(2 * math.pi / w), "decay_time": float(1 / g) if g > 0 else None,
            "amplitude": float(math.hypot(coef[0], coef[1])), "phase": float(math.atan2(-coef[1], coef[0])),
            "offset": float(coef[2]), "r2": float(1.0 - res / total)}


def run_drop(t_end=0.15, method="gpu", every=10, scene="drop", t_skip=None, **overrides):
    """Run the drop to t_end, measuring its shape every `every` steps.

    Returns t, sphericity, a4, radius, spray (drop_shape), the period of a4 from a
    damped-cosine fit after t_skip (fit_oscillation; default t_skip a quarter of
    Rayleigh's l = 4 period, so the cube's first, faster, higher-mode collapse is
    left out), Rayleigh's l = 2
    and l = 4 estimates for the scene's sigma, rho_0, nu = mu / rho_0 and R, the
    radius of the sphere of the cube's volume, `fit_late`: the same fit from 1.2
    Rayleigh periods on (the ringing after the first swing; when the run is long
    enough), and the run's info."""
    sc = load_scene(scene, **overrides)
    p = sc.params
    block = sc.spec["block"][0]
    edge = np.asarray(block["hi"], float) - np.asarray(block["lo"], float)
    R = (3.0 * np.prod(edge) / (4.0 * math.pi)) ** (1.0 / 3.0)
    nu = p.viscosity / p.rest_density
    ray = ({l: rayleigh(l, p.surface_tension, p.rest_density, R, nu) for l in (2, 4)}
           if p.surface_tension > 0 else {})
    run = Run(sc, method)
    rows = [(0.0, drop_shape(sc.position, np.full(len(sc.position), p.rest_density), sc.alive,
                             p.rest_density))]
    try:
        steps = int(round(t_end / p.dt))
        while run.steps < steps:
            run.advance(min(every, steps - run.steps))
            st = run.state()
            rows.append((run.time, drop_shape(st["position"], st["density"], st["alive"], p.rest_density)))
    finally:
        run.release()
    t = np.array([r[0] for r in rows])
    out = {"t": t, **{k: np.array([r[1][k] for r in rows]) for k in ("sphericity", "a4", "radius", "spray")}}
    skip = (0.25 * ray[4]["period"] if ray else 0.0) if t_skip is None else t_skip
    fit = fit_oscillation(t, out["a4"], skip, ray[4]["period"]) if ray else {}
    late = 1.2 * ray[4]["period"] if ray else 0.0
    fit_late = fit_oscillation(t, out["a4"], late, ray[4]["period"]) if ray and t[-1] > 2.2 * late else {}
    out.update(R=R, nu=nu, sigma=p.surface_tension, rayleigh=ray, fit=fit, period=fit.get("period"),
               t_skip=skip, fit_late=fit_late, t_late=late, **_info(run, sc))
    return out
