"""The grid twin, float64: the GPU passes of Kolb & Cuntz (2005) one for one and
under the same names.

`density`, `color`, `force` (and `pressure_weights`) splat particles into
(nz, ny, nx[, 4]) fields, `particle_density`, `particle_color` and
`particle_forces` read them back at particles, and `evaluate_grid` combines them
into per-particle forces exactly as the integrate shader does. A GPU field should
equal its twin here up to float32 (or float16) rounding.

The pressure form is the `scheme`: "glsph" (the default) applies p_i at the
particle, so the force field holds no p(x_c) and the same pass writes the
pressure weights A; "paper" is Kolb & Cuntz's p(x_c) + p_j in the force field.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from ..model.params import scheme_name
from ..model.splat_filter import w_splat
from .pairs import accumulate, grid_pairs
from .sampling import gather, own_splat, sample
from .solid import solid_force
from .sph import (alive_mask, along, density_kernel, grad_poly6, grad_pressure, lapl_poly6, lapl_visc, pack,
                  pair_pressure, pressure, short_range, surface, wall_forces, xyz)

def _split(scheme):
    """True for the split form (p_i at the particle, through A)."""
    return scheme_name(scheme) == "glsph"


def _shape(params):
    nx, ny, nz = params.field_grid
    return nz, ny, nx


def density(positions, alive, params):
    """Density pass: D[c] = sum over alive j of m W(|x_c - P_j|), W the density kernel
    (W_poly6 unless Params.density_kernel says otherwise; with splat_filter the
    compensated K of glsph.model.splat_filter), shape (nz, ny, nx)."""
    x = xyz(positions)[alive_mask(alive, positions)]
    shape = _shape(params)
    out = np.zeros((int(np.prod(shape)), 1))
    for _, flat, _, r2 in grid_pairs(x, params):
        accumulate(flat, (params.mass * w_splat(params, r2))[:, None], len(out), out)
    return out.reshape(shape)


def particle_density(D, positions, params):
    """rho_j = S_D(P_j), plus with self_correction m W(0) minus the particle's
    own splat as the sampling interpolates it (its stencil, its own position)."""
    x = xyz(positions)
    rho = sample(D, x, params)
    if params.self_correction:
        kc, _, w, _, r2 = own_splat(x, params)
        own = (w * w_splat(params, r2).reshape(w.shape)).sum(axis=1)
        rho = rho + params.mass * (density_kernel(params)[0](kc, 0.0) - own)
    return rho


def color(positions, alive, D, params):
    """Colour pass: C[c] = sum_j m/rho_j (grad W_poly6(x_c - P_j), lapl W_poly6), (nz, ny, nx, 4)."""
    x = xyz(positions)[alive_mask(alive, positions)]
    rho = particle_density(D, x, params)
    kc, shape = kernel_constants(params.h), _shape(params)
    out = np.zeros((int(np.prod(shape)), 4))
    for p, flat, rvec, r2 in grid_pairs(x, params):
        mr = params.mass / rho[p]
        vals = np.concatenate([mr[:, None] * along(grad_poly6(kc, r2), rvec),
                               (mr * lapl_poly6(kc, r2))[:, None]], axis=1)
        accumulate(flat, vals, len(out), out)
    return out.reshape(shape + (4,))


def _force_parts(positions, velocities, alive, D, params, scheme):
    """The force pass split in its parts: (nz, ny, nx, 10) = pressure xyz, viscosity xyz,
    the visc-Laplacian weight sum w, and the pressure weights A xyz (scheme "glsph";
    zero with "paper"). Kept apart so that f_p and f_v can be reported."""
    split = _split(scheme)
    alive = alive_mask(alive, positions)
    x, v = xyz(positions)[alive], xyz(velocities)[alive]
    rho = particle_density(D, x, params)
    p_part = pressure(rho, params)
    p_cell = pressure(np.asarray(D).reshape(-1), params)     # raw cell value, never corrected
    kc, shape, m = kernel_constants(params.h), _shape(params), params.mass
    out = np.zeros((int(np.prod(shape)), 10))
    grad_p, rep = grad_pressure(params), short_range(params)
    for p, flat, rvec, r2 in grid_pairs(x, params):
        r = np.sqrt(r2)
        grad = along(grad_p(kc, r), rvec)
        half = m / (2 * rho[p])
        # the split form applies p_i at the particle, through A: p(c) is 0 here
        coef = -(m / rho[p]) * pair_pressure(0.0 if split else p_cell[flat], p_part[p], rep, kc, r2)
        lv = m / rho[p] * lapl_visc(kc, r)
        weights = half[:, None] * grad if split else np.zeros_like(grad)
        vals = np.concatenate([coef[:, None] * grad, params.viscosity * lv[:, None] * v[p], lv[:, None],
                               weights], axis=1)
        accumulate(flat, vals, len(out), out)
    return out.reshape(shape + (10,))


def force(positions, velocities, alive, D, params, part="all", scheme="glsph"):
    """Force pass, (nz, ny, nx, 4): xyz = -sum m (p(c)+p_j)/(2 rho_j) grad W_p
    + mu sum m v_j/rho_j lapl W_visc, w = sum m/rho_j lapl W_visc; with scheme
    "glsph" p(c) is left out of xyz (see pressure_weights). part = "pressure" or
    "viscosity" keeps only that term in xyz (w unchanged)."""
    parts = _force_parts(positions, velocities, alive, D, params, scheme)
    return _select(parts, part)


def pressure_weights(positions, alive, D, params):
    """The force pass's second atlas in the split form (scheme "glsph"), (nz, ny, nx, 4):
    A.xyz = sum m/(2 rho_j) grad W_p, w = 0; f_p = S_F.xyz - p_i S_A(P_i)."""
    parts = _force_parts(positions, np.zeros_like(xyz(positions)), alive, D, params, "glsph")
    return np.concatenate([parts[..., 7:10], np.zeros(parts.shape[:-1] + (1,))], axis=-1)


def _select(parts, part):
    if part == "all":
        xyz_ = parts[..., 0:3] + parts[..., 3:6]
    elif part == "pressure":
        xyz_ = parts[..., 0:3]
    elif part == "viscosity":
        xyz_ = parts[..., 3:6]
    else:
        raise ValueError(f"part must be 'all', 'pressure' or 'viscosity', got {part!r}")
    return np.concatenate([xyz_, parts[..., 6:7]], axis=-1)


def particle_color(C, D, positions, rho, params):
    """Cs = S_C(P_i), (N, 4), with self_correction minus the particle's own
    interpolated gradient splat and with its Laplacian self term made exact."""
    x = xyz(positions)
    cs = sample(C, x, params)
    if params.self_correction:
        kc, _, w, rvec, r2 = own_splat(x, params)
        mr = params.mass / np.asarray(rho, dtype=np.float64)
        grad = (w[..., None] * along(grad_poly6(kc, r2), rvec).reshape(w.shape + (3,))).sum(axis=1)
        lapl = (w * lapl_poly6(kc, r2).reshape(w.shape)).sum(axis=1)
        cs[:, :3] -= mr[:, None] * grad
        cs[:, 3] += mr * (lapl_poly6(kc, np.zeros(1))[0] - lapl)
    return cs


def particle_forces(parts, D, positions, velocities, rho, params, scheme="glsph"):
    """Per-particle (f_p, f_v) from the split force field as the integrate pass
    computes them: f_p = pressure part of S_F (minus p_i S_A in scheme "glsph";
    self-corrected if asked), f_v = viscosity part of S_F - mu v_i S_F.w."""
    split = _split(scheme)
    x, v = xyz(positions), xyz(velocities)
    rho = np.asarray(rho, dtype=np.float64)
    p_i = pressure(rho, params)
    fs = sample(parts, x, params)                 # (N, 10)
    fp = fs[:, 0:3] - p_i[:, None] * fs[:, 7:10]
    if params.self_correction:
        kc, idx, w, rvec, r2 = own_splat(x, params)
        if split:
            p_cell = p_i[:, None]                 # the own splat, as F and A hold it
        else:
            p_cell = pressure(gather(np.asarray(D, dtype=np.float64), idx), params)   # (N, S^3), raw
        coef = -params.mass * pair_pressure(p_cell, p_i[:, None], short_range(params), kc,
                                            r2.reshape(w.shape)) / rho[:, None]
        grad = along(grad_pressure(params)(kc, np.sqrt(r2)), rvec).reshape(w.shape + (3,))
        fp -= ((w * coef)[..., None] * grad).sum(axis=1)
    fv = fs[:, 3:6] - params.viscosity * v * fs[:, 6:7]
    return fp, fv


def evaluate_grid(positions, velocities, params, alive=None, walls=None, scheme="glsph"):
    """The grid path of one step's force evaluation, same keys as `evaluate`:
    density pass -> [colour pass if sigma > 0] -> force pass -> per-particle terms.
    With `walls` the static wall density joins the density field everywhere it is
    read, and each particle feels `wall_forces` (glsph/model/walls.py) and, with
    wall_force = "solid", the solid field sampled (glsph.reference.solid)."""
    alive = alive_mask(alive, positions)
    x, v = xyz(positions)[alive], xyz(velocities)[alive]
    D = density(x, None, params)
    if walls is not None:
        D = D + walls[..., 3]
    rho = particle_density(D, x, params)
    parts = _force_parts(x, v, None, D, params, scheme)
    fp, fv = particle_forces(parts, D, x, v, rho, params, scheme)
    if walls is not None:
        wf, wv = wall_forces(walls, x, v, rho, params)
        fp, fv = fp + wf, fv + wv
        if params.wall_force == "solid":
            fp = fp + solid_force(D, walls, x, rho, params, exact=False)
    if params.surface_tension > 0:
        cs = particle_color(color(x, None, D, params), D, x, rho, params)
        fs = surface(cs[:, :3], cs[:, 3], params)
    else:
        fs = np.zeros_like(fp)
    return pack(alive, rho, fp, fv, fs, params)
