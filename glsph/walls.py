"""A static boundary field: the solid walls as if filled with liquid at rest.

Without boundary particles a kernel near a wall is partly empty, the density
there reads low and the liquid piles up against floors and walls (the cup
scene's rest density 0.5 worked around it). With `walls` on, everything that
is not liquid space (outside the domain box, inside obstacles) counts as
liquid at rest density rho_0 that neither moves nor splats:

    wall density   D_w(x) = rho_0 integral_solid W_poly6(|x - y|) dy
    wall gradient  G(x)   = grad D_w = rho_0 integral_solid grad W_poly6(x - y) dy
    wall viscosity L_w(x) = integral_solid lapl W_visc(|x - y|) dy

D_w is added to the density field (at every cell and at every particle), and
each particle feels the wall's pressure as f_w = -(p_i / rho_i) G(x_i), i.e.
the acceleration -(p_i / rho_i^2) grad D_w: the derivative of the particle's
internal energy through the wall part of its own density. The wall force is
then conservative with the density it acts through (`wall_force =
"gradient"`). The older Müller-style mirror (`wall_force = "mirror"`, the
wall's pressure mirrored from the particle) takes G = rho_0 integral_solid
grad W_p dy with W_p the pressure kernel instead; it is not the gradient of
anything that enters rho_i and, measured, feeds energy into a liquid at rest
(docs/validation.md). With no-slip walls (`wall_slip = False`) the wall is
liquid at rest for the viscosity too: f_v += -mu v_i L_w(x_i) (Müller's
viscosity term with v_w = 0 and m_w / rho_w = dy).
All are fixed once the domain and the obstacles are, so they are computed
here once, in float64 on the CPU, and sampled on the GPU like the other
fields (CONVENTIONS.md).

Outside the domain box the solid is really there, so its integrals are
convolutions of the solid's indicator with the kernels on fine grids of
spacing dx/2 and dx/4 (dx/2 alone when h spans 8 cells or more: its error is
then as small), done by FFT;
the box's faces fall on grid points and are weighted 1/2 (the trapezoid rule,
whose error falls as the spacing squared), and the two are combined by
Richardson extrapolation, (4 F(s/2) - F(s)) / 3, which takes the error from
2-3% at a wall to under 0.2% (tests/test_walls.py checks it against a direct
3-D quadrature) at about eight times the cost of the dx/2 grid alone. An obstacle's wall may be
thinner than h (the cup's is 0.06 against h = 0.2) with air behind it, so it
is taken as the half-space beyond its nearest face instead: D_w = f(d) and
G = g(d) n at distance d from the face with outward normal n, f and g being
the 1-D integrals of the kernels over a half-space. Contributions of several
obstacles add up (a concave corner counts its overlap twice).
"""
from __future__ import annotations

import math

import numpy as np

from .kernels import kernel_constants
from .params import FIELD_MARGIN


def _fine_axes(params, refine):
    """Fine sample points covering the field grid (margin included) plus h."""
    s = params.dx / refine
    pad = math.ceil((params.h + FIELD_MARGIN * params.dx) / s) + 1
    axes = [np.arange(-pad, refine * n + pad + 1) * s for n in params.grid]
    return s, pad, axes


def _solid(params, axes):
    """Solid fraction at the fine points: 1 outside the box, 1/2 on its faces."""
    liquid = np.ones([len(a) for a in axes])
    for axis, (coords, L) in enumerate(zip(axes, params.domain)):
        f = np.where((coords > 0) & (coords < L), 1.0, 0.0)
        f[np.isclose(coords, 0.0, atol=1e-12) | np.isclose(coords, L, atol=1e-12 * L)] = 0.5
        shape = [1, 1, 1]
        shape[axis] = len(coords)
        liquid = liquid * f.reshape(shape)
    return 1.0 - liquid          # indexed [x, y, z]


def _convolve(field, kernel):
    """Full linear convolution by FFT (no wrap-around)."""
    shape = [a + b - 1 for a, b in zip(field.shape, kernel.shape)]
    axes = (0, 1, 2)
    spectrum = np.fft.rfftn(field, shape, axes) * np.fft.rfftn(kernel, shape, axes)
    return np.fft.irfftn(spectrum, shape, axes)


def half_space_profiles(params, samples=4001):
    """f(d) = D_w, g(d) = the normal component of G and l(d) = L_w over a half-space at
    distance d, tabulated for 0 <= d <= h (1-D integrals, by the trapezoid rule)."""
    kc, h, rho0 = kernel_constants(params.h), params.h, params.rest_density
    d = np.linspace(0.0, h, samples)
    # poly6 over the plane at distance z: (pi/4) poly6 (h^2 - z^2)^4
    plane = np.pi / 4 * kc.poly6 * (h * h - d * d) ** 4
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (plane[1:] + plane[:-1]) * np.diff(d))])
    f = rho0 * (cumulative[-1] - cumulative)
    # lapl W_visc over the plane at distance z: 2 pi c (h^3/6 - h z^2/2 + z^3/3)
    vplane = 2 * np.pi * kc.visc_lapl * (h ** 3 / 6 - h * d * d / 2 + d ** 3 / 3)
    vcum = np.concatenate([[0.0], np.cumsum(0.5 * (vplane[1:] + vplane[:-1]) * np.diff(d))])
    lw = vcum[-1] - vcum
    if params.wall_force == "gradient":
        return d, f, -rho0 * plane, lw          # g = df/dd with the sign of the outward normal
    # by the divergence theorem the normal component is -int_plane W_p dA, W_p the
    # pressure kernel over the plane at distance d: 2 pi int W_p(r) rho drho
    g = np.empty_like(d)
    for i, di in enumerate(d):
        rho = np.linspace(0.0, np.sqrt(max(h * h - di * di, 0.0)), 401)
        r = np.sqrt(rho ** 2 + di * di)
        g[i] = -rho0 * np.trapezoid(2.0 * np.pi * _pressure_kernel(params, kc, r) * rho, rho)
    return d, f, g, lw


def _pressure_kernel(params, kc, r):
    """W_p(r) itself, whose gradient is the pressure force's (Params.pressure_kernel)."""
    if params.pressure_kernel == "wendland":
        q = np.clip(r / kc.h, 0.0, 1.0)
        return kc.wendland * (1 - q) ** 4 * (1 + 4 * q)
    return 15.0 / (np.pi * kc.h ** 6) * np.clip(kc.h - r, 0.0, None) ** 3


def _gradient_stencil(params, kc, r):
    """grad W(r_vec) / r_vec component-wise factor of G's kernel (poly6 for the gradient
    wall force, else the pressure kernel; 0 at r = 0 for spiky)."""
    h = params.h
    with np.errstate(invalid="ignore", divide="ignore"):
        if params.wall_force == "gradient":
            return np.where(r < h, kc.poly6_grad * (h * h - r * r) ** 2, 0.0)
        if params.pressure_kernel == "wendland":
            return np.where(r < h, kc.wendland_grad * (1 - r / h) ** 3, 0.0)
        return np.where((r < h) & (r > 0), kc.spiky_grad * (h - r) ** 2 / r, 0.0)


def obstacle_field(params, obstacles, centres) -> np.ndarray:
    """(N, 5) half-space wall terms (G, D_w, L_w) of the obstacles at points (N, 3)."""
    d_tab, f_tab, g_tab, l_tab = half_space_profiles(params)
    out = np.zeros((len(centres), 5))
    for o in obstacles:
        ox, oz = centres[:, 0] - o.center[0], centres[:, 2] - o.center[1]
        rho = np.hypot(ox, oz)
        # nearest point of the solid in the (rho, y) half-plane: clamp to its rectangle
        dr = rho - np.clip(rho, o.r_in, o.r_out)
        dy = centres[:, 1] - np.clip(centres[:, 1], o.y0, o.y1)
        dist = np.hypot(dr, dy)
        near = dist < params.h
        radial = np.where(rho[:, None] > 0, np.column_stack([ox, oz]) / np.maximum(rho, 1e-300)[:, None], [1.0, 0.0])
        with np.errstate(invalid="ignore", divide="ignore"):
            nr, ny = np.where(dist > 0, dr / dist, 0.0), np.where(dist > 0, dy / dist, 1.0)
        normal = np.column_stack([nr * radial[:, 0], ny, nr * radial[:, 1]])
        g = np.interp(dist, d_tab, g_tab)
        out[near, :3] += g[near, None] * normal[near]
        out[near, 3] += np.interp(dist, d_tab, f_tab)[near]
        out[near, 4] += np.interp(dist, d_tab, l_tab)[near]
    return out


def _box_field(params, refine):
    """(nx, ny, nz, 5) box-wall terms at the field grid's cell centres by the trapezoid
    rule on a fine grid of spacing dx / refine (refine even: cell centres are fine points)."""
    s, pad, axes = _fine_axes(params, refine)
    solid = _solid(params, axes)
    kc, h = kernel_constants(params.h), params.h
    R = math.ceil(h / s)
    d = np.arange(-R, R + 1) * s
    DX, DY, DZ = np.meshgrid(d, d, d, indexing="ij")
    r = np.sqrt(DX ** 2 + DY ** 2 + DZ ** 2)
    dV = s ** 3
    poly6 = np.where(r < h, kc.poly6 * (h * h - r * r) ** 3, 0.0) * params.rest_density * dV
    lapl = np.where(r < h, kc.visc_lapl * (h - r), 0.0) * dV
    grad = _gradient_stencil(params, kc, r) * params.rest_density * dV
    # field cell centre (i - M + 1/2) dx is fine point refine (i - M) + refine/2
    # (+ pad); the full convolution is offset by R
    picks = [R + pad + refine * (np.arange(n) - FIELD_MARGIN) + refine // 2 for n in params.field_grid]
    sel = np.ix_(*picks)
    out = np.empty(tuple(params.field_grid) + (5,))
    out[..., 3] = _convolve(solid, poly6)[sel]
    out[..., 4] = _convolve(solid, lapl)[sel]
    for c, D in enumerate((DX, DY, DZ)):
        out[..., c] = _convolve(solid, grad * D)[sel]
    return out


def wall_field(params, obstacles=()) -> np.ndarray:
    """(nz, ny, nx, 5) at the field grid's cell centres (margin included):
    [0:3] = G, [3] = D_w, [4] = L_w."""
    out = _box_field(params, 2)
    if params.h / params.dx < 8:                    # Richardson: the trapezoid error ~ s^2
        out = (4.0 * _box_field(params, 4) - out) / 3.0
    out = np.ascontiguousarray(out.transpose(2, 1, 0, 3))   # [x, y, z] -> [z, y, x]
    if obstacles:
        nx, ny, nz = params.field_grid
        k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
        centres = (np.column_stack([i.ravel(), j.ravel(), k.ravel()]) - FIELD_MARGIN + 0.5) * params.dx
        out += obstacle_field(params, obstacles, centres).reshape(out.shape)
    return out
