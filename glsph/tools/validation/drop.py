"""3. Drop: a cube of liquid rounded by surface tension, against Rayleigh."""
from __future__ import annotations

import math

import numpy as np

from ...sim.scenes import load_scene
from .core import Run, _info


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
