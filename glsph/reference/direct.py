"""Müller, Charypar & Gross (2003) by direct summation over all pairs, float64:
the physics the grid only approximates (CONVENTIONS.md's kernels)."""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from .pairs import accumulate, direct_pairs
from .sampling import sample
from .solid import solid_force
from .sph import (alive_mask, along, density_kernel, grad_poly6, grad_pressure, lapl_poly6, lapl_visc, pack,
                  pair_pressure, pressure, short_range, surface, wall_forces, xyz)


def evaluate(positions, velocities, params, alive=None, walls=None):
    """Müller 2003 by direct summation over all pairs (self included).

    Returns 'density' (N,), 'pressure_force', 'viscosity_force', 'surface_force',
    'acceleration' (N, 3); rows of particles not alive are zeros. `walls` (the
    static field of glsph.model.walls, (nz, ny, nx, 6)) adds the walls' density and
    pressure, sampled at the particles: it is a grid field on both paths; the solid's
    own pressure (wall_force = "solid") is summed over its cells exactly."""
    alive = alive_mask(alive, positions)
    x, v = xyz(positions)[alive], xyz(velocities)[alive]
    kc, m, n = kernel_constants(params.h), params.mass, len(x)

    rho, w_rho = np.zeros(n), density_kernel(params)[0]
    for i, j, _, r2 in direct_pairs(x, params.h):
        rho += np.bincount(i, weights=m * w_rho(kc, r2), minlength=n)
    if walls is not None:
        rho += sample(walls[..., 3], x, params)
    p = pressure(rho, params)
    grad_p, rep = grad_pressure(params), short_range(params)

    fp, fv, cn, cl = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n))
    for i, j, rvec, r2 in direct_pairs(x, params.h):
        r = np.sqrt(r2)
        coef = -m * pair_pressure(p[i], p[j], rep, kc, r2) / rho[j]
        accumulate(i, coef[:, None] * along(grad_p(kc, r), rvec), n, fp)
        coef = params.viscosity * m * lapl_visc(kc, r) / rho[j]
        accumulate(i, coef[:, None] * (v[j] - v[i]), n, fv)
        if params.surface_tension > 0:
            accumulate(i, (m / rho[j])[:, None] * along(grad_poly6(kc, r2), rvec), n, cn)
            cl += np.bincount(i, weights=m / rho[j] * lapl_poly6(kc, r2), minlength=n)
    if walls is not None:
        wf, wv = wall_forces(walls, x, v, rho, params)
        fp, fv = fp + wf, fv + wv
        if params.wall_force == "solid":     # the cells' density: exact sums at their centres
            fp = fp + solid_force(None, walls, x, rho, params)
    fs = surface(cn, cl, params)
    return pack(alive, rho, fp, fv, fs, params)
