"""1. Dam break: the surge front of a collapsing column against Martin & Moyce (1952)."""
from __future__ import annotations

import copy
import math

import numpy as np

from ...model import resolution
from ...model.errors import ParameterError
from ...sim.builtin import SCENES
from ...sim.scenes import build_scene
from .core import Run, _info, first_density, martin_moyce, settle


def dambreak_geometry(scene):
    """Column width a, lattice spacing s and tank length L of a dam-break scene (first block)."""
    block = scene.spec["block"][0]
    a = float(block["hi"][0]) - float(block["lo"][0])
    return a, float(block["spacing"]), scene.params.domain[0]


def dambreak_spec(spacing_per_a=None, **params):
    """The `dambreak` scene's description, optionally with `spacing_per_a` particles
    across the column (12 in the scene) at the same h / spacing (2.4; h and dt scaled
    where the scene gives them), and [params] entries changed."""
    spec = SCENES["dambreak"]()
    if spacing_per_a is not None:
        block = spec["block"][0]
        block.pop("settled", None)              # the shipped state is for a / 12
        a = float(block["hi"][0]) - float(block["lo"][0])
        old = float(block["spacing"])
        s = a / spacing_per_a
        block["spacing"] = s
        for key in ("h", "dt"):                 # where given; else they follow the spacing
            if key in spec["params"]:
                spec["params"][key] = spec["params"][key] * s / old
        spec["name"] = f"dambreak-a/{spacing_per_a}"
    spec["params"].update(params)
    return spec


def _scene_grid() -> tuple:
    spec = dambreak_spec()
    h = resolution.h_from_spacing(float(spec["block"][0]["spacing"]))
    return tuple(resolution.grid_from_h(spec["params"]["domain"], h))


DAMBREAK_GRID = _scene_grid()           # the dambreak scene's grid from its spacing: 480x80x24, 6.4 cells per h
DAMBREAK_COARSE_GRID = tuple(n // 2 for n in DAMBREAK_GRID)   # 3.2 cells per h: the scene's own grid before


def time_scale(g, a):
    """T per second, sqrt(2 g / a): Martin & Moyce's dimensionless time T = t sqrt(2 g / a)
    for a column a wide under gravity g."""
    return math.sqrt(2.0 * g / a)


def dambreak_front(position, alive, a, spacing):
    """Z = z / a: the front is the foremost particle plus half a spacing (the lattice
    column's edge), so that Z = 1 at T = 0."""
    return float((np.asarray(position)[alive, 0].max() + 0.5 * spacing) / a)


def gate_spec(spec, **params):
    """A dam-break description cut at the gate: the tank exactly a long, so that the
    gate at x = a is a wall like the others; the lattice start (no settled state).
    `params` change [params] first (a grid or domain of the whole tank)."""
    spec = copy.deepcopy(spec)
    spec["params"].update(params)
    spec["block"][0].pop("settled", None)
    if "grid" not in spec["params"]:        # the whole tank's grid, from its h (glsph.model.resolution)
        spec["params"]["grid"] = list(build_scene(spec).params.grid)
    a = float(spec["block"][0]["hi"][0])
    cells = spec["params"]["grid"][0] * a / spec["params"]["domain"][0]
    nx = round(cells)
    if abs(cells - nx) > 1e-6 or nx % 4:
        raise ParameterError(f"grid nx = {spec['params']['grid'][0]} over the tank's {spec['params']['domain'][0]:g} "
                             f"gives {cells:g} cells behind the gate at x = a = {a:g}: it must be a whole "
                             f"multiple of 4 for the gate's box")
    spec["params"]["grid"] = [nx] + list(spec["params"]["grid"][1:])
    spec["params"]["domain"] = [a] + list(spec["params"]["domain"][1:])
    spec["name"] = spec.get("name", "dambreak") + "-gate"
    return spec


def settle_dambreak(spec=None, method="gpu", t_settle=0.2, tau=0.01, log=None, **overrides):
    """The column settled behind the gate, as the experimenters started: the lattice in
    gate_spec(spec), walls as the spec and overrides say, damped for t_settle (glsph.
    validation.core.settle; `log` takes its progress). A grid or domain among the overrides
    is the whole tank's, as run_dambreak takes them. Returns the positions (N, 3)."""
    tank = {k: overrides.pop(k) for k in ("grid", "domain") if k in overrides}
    sc = build_scene(gate_spec(spec or dambreak_spec(), **tank), **overrides)
    run = Run(sc, method)
    try:
        position, _ = settle(run, t_settle, tau, log=log)
    finally:
        run.release()
    return position


def run_dambreak(T_end=5.5, method="gpu", dT=0.05, spacing_per_a=None, start=None, **overrides):
    """Run the dam break to T = T_end; sample the front every dT (dimensionless).

    `spacing_per_a` refines the particles (dambreak_spec); `overrides` are Params
    fields (grid=DAMBREAK_COARSE_GRID for the coarser grid). `start`: "shipped" (the
    scene's settled state, the default at a / 12), "settle" (settled now behind the
    gate with this method and overrides, the default otherwise), "lattice", or the
    positions (N, 3) of a column settled elsewhere (settle_dambreak), at rest.
    Returns T, Z (front), rho_p99 and rho_max (99th percentile and maximum of
    rho_i / rho_0 over the particles), a, spacing, tank length L, the final state
    and the run's info."""
    spec = dambreak_spec(spacing_per_a)
    given = None if start is None or isinstance(start, str) else np.asarray(start, np.float64)
    start = "given" if given is not None else start or ("shipped" if "settled" in spec["block"][0] else "settle")
    if start != "shipped":
        spec["block"][0].pop("settled", None)
    sc = build_scene(spec, **overrides)
    if start == "settle":
        given = settle_dambreak(spec, method, **overrides)
    if given is not None:
        if given.shape != sc.position[:, :3].shape:
            raise ParameterError(f"start: {given.shape} positions for a column of {sc.position.shape[0]} particles: "
                                 f"it must be ({sc.position.shape[0]}, 3)")
        sc.position[:, :3] = given
    a, s, L = dambreak_geometry(sc)
    g = float(np.linalg.norm(sc.params.gravity))
    t_scale = time_scale(g, a)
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
            "a": a, "spacing": s, "L": L, "g": g, "final": final, "start": start, **_info(run, sc)}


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


def release_delay(result, T_max=5.0, delays=np.arange(0.0, 0.6001, 0.01)):
    """The delay dT of the simulated release that fits the data best up to T_max: the rms
    of Z_sim(T - dT) - Z_data over the data's points with T - dT >= 0, for each dT, and
    the best. A front that is right but released early has a best dT > 0 and a small rms
    there; a front that is too fast or too slow fits no delay."""
    T_data, Z_data = martin_moyce()
    keep = (T_data <= T_max + 1e-9) & (T_data <= front_error(result)["T_wall"])
    rms = []
    for dT in delays:
        use = keep & (T_data - dT >= result["T"][0])
        err = np.interp(T_data[use] - dT, result["T"], result["Z"]) - Z_data[use]
        rms.append(float(np.sqrt(np.mean(err ** 2))))
    best = int(np.argmin(rms))
    return {"delay": float(delays[best]), "rms": rms[best], "delays": np.asarray(delays), "rms_of": np.array(rms)}


def oracle_check(steps=20, **overrides):
    """The "direct" reference against glsph.reference.oracle.step(direct=True) itself: both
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
    return {"steps": steps, "T": ref.time * time_scale(float(np.linalg.norm(sc.params.gravity)), a),
            "position": float(np.abs(x["position"] - y["position"])[alive].max() / a),
            "density": float(np.abs(x["density"] / y["density"] - 1.0)[alive].max()),
            "seconds": ref.seconds, "direct_seconds": direct.seconds, "count": int(alive.sum())}


def initial_density(method="direct", start="lattice", **overrides):
    """rho_i / rho_0 of the dambreak scene at t = 0 (walls included when on), from its
    lattice or (start="shipped") its settled state: the maximum, and the pressure
    k (rho_i - rho_0) it gives."""
    spec = dambreak_spec()
    if start == "lattice":
        spec["block"][0].pop("settled", None)
    sc = build_scene(spec, **overrides)
    rho = first_density(sc, method)             # rho_i of the first step is the lattice's
    return {"max": float(rho.max()), "p_max": float(sc.params.gas_constant * (rho.max() - 1) * sc.params.rest_density)}


def column_at_rest(t_end=0.125, method="direct", every=0.005, **overrides):
    """The dambreak column held by a gate: the scene in a box exactly a wide (the
    gate at x = a is a wall like the others), as a check that the column can stand.
    Returns t, v_rms (m/s) and the column's top (the 99.5th percentile of y, in a)."""
    spec = gate_spec(dambreak_spec())
    a = float(spec["block"][0]["hi"][0])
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
