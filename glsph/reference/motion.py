"""Moving particles, float64: collisions with the obstacles and the box, the
integrate pass (symplectic Euler or Verlet, then emission) and one whole step."""
from __future__ import annotations

import numpy as np

from .direct import evaluate
from .grid import evaluate_grid
from .sph import alive_mask, xyz

def _collide_annulus(x, v, ob, e):
    """The Annulus rule of glsph/model/obstacles.py, applied in place to points strictly inside.

    With r_in = 0 (a disc) the axis rho = 0 counts as inside: there is no inner face,
    and the docstring's 'at rho = 0 the radial direction is +x' only matters there."""
    cx, cz = ob.center
    ox, oz = x[:, 0] - cx, x[:, 2] - cz
    rho = np.hypot(ox, oz)
    radial = (rho < ob.r_out) & ((rho > ob.r_in) if ob.r_in > 0 else True)
    inside = radial & (x[:, 1] > ob.y0) & (x[:, 1] < ob.y1)
    if not inside.any():
        return
    xi, vi, rh = x[inside], v[inside], rho[inside]
    ux = np.divide(ox[inside], rh, out=np.ones_like(rh), where=rh > 0)
    uz = np.divide(oz[inside], rh, out=np.zeros_like(rh), where=rh > 0)
    depths = [ob.y1 - xi[:, 1], xi[:, 1] - ob.y0, ob.r_out - rh,
              rh - ob.r_in if ob.r_in > 0 else np.full_like(rh, np.inf)]
    face = np.zeros(len(rh), dtype=np.int64)
    best = depths[0]
    for f in (1, 2, 3):                           # strict <: the first smallest wins
        better = depths[f] < best
        face[better], best = f, np.where(better, depths[f], best)
    zero = np.zeros_like(rh)
    normal = np.select([face[:, None] == f for f in range(4)],
                       [np.stack([zero, zero + 1, zero], 1), np.stack([zero, zero - 1, zero], 1),
                        np.stack([ux, zero, uz], 1), np.stack([-ux, zero, -uz], 1)])
    radius = np.where(face == 2, ob.r_out, ob.r_in)
    on_side = face >= 2
    xi[face == 0, 1] = ob.y1
    xi[face == 1, 1] = ob.y0
    xi[on_side, 0] = cx + radius[on_side] * ux[on_side]
    xi[on_side, 2] = cz + radius[on_side] * uz[on_side]
    vn = np.einsum("ij,ij->i", vi, normal)
    into = vn < 0
    vi[into] -= (1 + e) * vn[into, None] * normal[into]
    x[inside], v[inside] = xi, vi


def collide(x, v, params, obstacles=()):
    """Each obstacle in list order, then the domain box; returns new (x, v)."""
    x, v = xyz(x).copy(), xyz(v).copy()
    e = params.restitution
    for ob in obstacles:
        _collide_annulus(x, v, ob, e)
    for a, L in enumerate(params.domain):
        lo, hi = x[:, a] < 0, x[:, a] > L
        x[lo, a], x[hi, a] = 0.0, L
        flip = (lo & (v[:, a] < 0)) | (hi & (v[:, a] > 0))
        v[flip, a] *= -e
    return x, v


def integrate(positions, velocities, alive, accel, params, obstacles=(), prev_positions=None,
              time=0.0, emit_times=None):
    """The integrate pass: move alive particles, then emit. Returns (positions, velocities, alive).

    verlet: x' = 2x - x_prev + dt^2 a, v' = (x' - x)/dt; x_prev = x - dt v where
    prev_positions is None, or (an (N, 4) array) where its w says the particle
    was not alive in the previous state, i.e. this is that particle's first step.
    Emission: a particle not alive with emit_times <= time + dt becomes alive as
    it is stored and is not integrated in this step; np.inf means never."""
    alive = alive_mask(alive, positions)
    x, v = xyz(positions).copy(), xyz(velocities).copy()
    a, dt = xyz(accel)[alive], params.dt
    xa, va = x[alive], v[alive]
    if params.integrator == "symplectic_euler":
        vn = va + dt * a
        xn = xa + dt * vn
    else:
        if prev_positions is None:
            prev = xa - dt * va
        else:
            prev_all = np.asarray(prev_positions, dtype=np.float64)
            prev = prev_all[alive, :3].copy()
            if prev_all.shape[1] == 4:
                first = prev_all[alive, 3] <= 0.5
                prev[first] = xa[first] - dt * va[first]
        xn = 2 * xa - prev + dt * dt * a
        vn = (xn - xa) / dt
    x[alive], v[alive] = collide(xn, vn, params, obstacles)
    new_alive = alive.copy()
    if emit_times is not None:
        new_alive |= ~alive & (np.asarray(emit_times, dtype=np.float64) <= time + dt)
    return x, v, new_alive


def step(positions, velocities, alive, params, obstacles=(), prev_positions=None, time=0.0,
         emit_times=None, direct=False, walls=None, scheme="glsph"):
    """One full step: forces through the grid path in the pressure form `scheme`
    (or the direct sums, which have no such choice), then integrate.

    Returns dict(position, velocity, alive, density); density is rho_i used in this
    step, i.e. the GPU's velocity.w, and 0 for particles not alive before the step
    (including those emitted in it: they were not part of the fields)."""
    alive = alive_mask(alive, positions)
    if direct:
        ev = evaluate(positions, velocities, params, alive=alive, walls=walls)
    else:
        ev = evaluate_grid(positions, velocities, params, alive=alive, walls=walls, scheme=scheme)
    x, v, new_alive = integrate(positions, velocities, alive, ev["acceleration"], params,
                                obstacles, prev_positions, time, emit_times)
    return dict(position=x, velocity=v, alive=new_alive, density=ev["density"])
