"""Müller, Charypar & Gross (2003) in float64: the pieces both reference paths share.

The kernels of CONVENTIONS.md as functions of the distance (r2 = |r_vec|^2 for
W_poly6's polynomials in r^2, r for the others; a gradient is its radial factor
times r_vec, see `along`; W and grad W are glsph.model.kernels', which the wall
field shares), the pressure law, the alive mask, the surface force
and the packing of per-particle results. The grid twin, the direct sums and the
cell-list baseline all call these, so a kernel is written once.

Each kernel is zero for r >= h, so callers may pass pairs beyond h (the clamped
sampling corners of the grid twin).
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import (grad_poly6, grad_spiky, grad_wendland, grad_wendland_r2,  # noqa: F401
                              lapl_poly6, lapl_visc, repulsion_constants, w_poly6, w_wendland)
from .sampling import sample


# ---------------------------------------------------------------- arrays

def xyz(a):
    """(N, 3) float64 of positions or velocities; a 4th column is dropped."""
    return np.asarray(a, dtype=np.float64)[:, :3]


def alive_mask(alive, positions):
    """The (N,) bool alive mask; None means position.w > 0.5 for (N, 4) input
    (the GPU's position texture), else all alive."""
    positions = np.asarray(positions)
    if alive is None:
        if positions.ndim == 2 and positions.shape[1] == 4:
            return positions[:, 3] > 0.5     # the GPU's position.w flag
        return np.ones(len(positions), dtype=bool)
    alive = np.asarray(alive)
    if alive.dtype != bool:
        alive = alive > 0.5
    return alive


# ---------------------------------------------------------------- the model

def pressure(rho, params):
    """p = k (rho - rho_0); with params.clamp_pressure cut at 0, as the shaders'
    pressure_of(), for p_i, p_j and the cell value p(c) alike."""
    p = params.gas_constant * (np.asarray(rho, dtype=np.float64) - params.rest_density)
    return np.maximum(p, 0.0) if params.clamp_pressure else p


def short_range(params):
    """The pair pressure's short-range part p_r (W_rho(r) / W_rho(s))^4 as a function of
    (kc, r^2) (Params.repulsion; glsph.model.kernels.repulsion_constants), or None at 0."""
    p_r, inv_ws = repulsion_constants(params)
    if p_r == 0:
        return None
    w_rho = density_kernel(params)[0]
    return lambda kc, r2: p_r * (w_rho(kc, r2) * inv_ws) ** 4


def pair_pressure(p_i, p_j, rep, kc, r2):
    """The pressure of a pair at r^2: Müller's (p_i + p_j) / 2 plus the short range's (rep,
    from `short_range`; None adds nothing)."""
    mean = 0.5 * (p_i + p_j)
    return mean if rep is None else mean + rep(kc, r2)


def internal_energy(rho, params):
    """u(rho) = k (ln(rho/rho_0) + rho_0/rho - 1), the internal energy per unit mass whose
    derivative is pressure(rho) / rho^2 (0 below rho_0 where the pressure is clamped)."""
    r0, k = params.rest_density, params.gas_constant
    u = k * (np.log(rho / r0) + r0 / rho - 1.0)
    return np.where(rho > r0, u, 0.0) if params.clamp_pressure else u


def density_kernel(params):
    """W and the radial factor of grad W of the density (Params.density_kernel), both
    functions of (kc, r^2): the walls' density, the solid's and its force use them too."""
    if params.density_kernel == "wendland":
        return w_wendland, grad_wendland_r2
    return w_poly6, grad_poly6


def grad_poly6_r(kc, r):
    """grad_poly6 as a function of r, as the pressure force's kernels are called."""
    return grad_poly6(kc, r * r)


def grad_pressure(params):
    """The radial factor of the pressure force's grad W, as Params.pressure_kernel chooses."""
    return {"wendland": grad_wendland, "poly6": grad_poly6_r}.get(params.pressure_kernel, grad_spiky)


def along(radial, rvec):
    """A gradient from its radial factor (M,) and r_vec (M, 3)."""
    return radial[:, None] * rvec


# ---------------------------------------------------------------- per-particle terms

def surface(n_vec, lapl, params):
    """f_s = -sigma lapl_c n/|n| where |n| > eps, else 0."""
    if params.surface_tension == 0:
        return np.zeros_like(n_vec)
    norm = np.linalg.norm(n_vec, axis=1)
    on = norm > params.surface_threshold
    fs = np.zeros_like(n_vec)
    fs[on] = -params.surface_tension * lapl[on, None] * n_vec[on] / norm[on, None]
    return fs


def wall_forces(walls, x, v, rho, params):
    """The walls' pressure and viscosity forces at particles x (N, 3) of density rho:
    -(p_i / rho_i) G(x_i), and with no-slip walls -mu v_i L_w(x_i) or, with a skin
    friction, -rho_i c_f A_w(x_i) |v_i| v_i (else 0); G, L_w and A_w are sampled from the
    static wall field (glsph.model.walls) like every field. The solid's own pressure
    (wall_force = "solid") is glsph.reference.solid's."""
    s = sample(walls, x, params)
    fp = -(pressure(rho, params) / rho)[:, None] * s[:, 0:3]
    fv = np.zeros_like(fp)
    if params.skin_friction > 0:
        vel = xyz(v)
        area = np.maximum(s[:, 4], 0.0)             # the cubic sampling's overshoot is no push
        fv = -(params.skin_friction * rho * area)[:, None] * np.linalg.norm(vel, axis=1)[:, None] * vel
    elif params.no_slip != "none":
        fv = -params.viscosity * xyz(v) * s[:, 4:5]
    return fp, fv


def pack(alive, rho, fp, fv, fs, params):
    """Full-length per-particle outputs with a = (f_p + f_v + f_s)/rho + g: the alive
    rows filled (in the order of the alive particles), the others zero."""
    out = {}
    acc = (fp + fv + fs) / rho[:, None] + np.asarray(params.gravity)
    for key, val in (("density", rho), ("pressure_force", fp), ("viscosity_force", fv),
                     ("surface_force", fs), ("acceleration", acc)):
        full = np.zeros((len(alive),) + val.shape[1:])
        full[alive] = val
        out[key] = full
    return out
