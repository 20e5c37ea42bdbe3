"""The float64 numpy oracle: the reference every GPU result is tested against.

Two paths, both in float64, both following CONVENTIONS.md to the letter:

- `evaluate` is Müller, Charypar & Gross (2003) by direct summation over all
  pairs (CONVENTIONS.md's kernels): the physics the grid only approximates.
- The grid twin mirrors the GPU passes of Kolb & Cuntz (2005) one for one and
  under the same names: `density`, `color`, `force` splat particles into
  (nz, ny, nx[, 4]) fields, `sample` and `particle_density` read them back at
  particles, and `evaluate_grid` combines them into per-particle forces exactly
  as the integrate shader does. A GPU field should equal its twin here up to
  float32 (or float16) rounding; the grid twin in turn approaches `evaluate` as
  the grid is refined.

`collide`, `integrate` and `step` complete one simulation step. The oracle
samples with the stencil `sampling` names (trilinear for "exact" and
"hardware", Catmull-Rom for "cubic"); "hardware" and `precision` only change
the GPU's rounding, not the mathematics.

Arrays: positions and velocities are (N, 3) (a 4th column is accepted and
ignored, except that `alive=None` then reads it as the alive flag, as in the
GPU's position texture); `alive` is an (N,) bool mask. Float32 input is
converted to float64 on entry.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from ..model.params import FIELD_MARGIN

# Elements per temporary array in the chunked loops: about 16-50 MB per float64
# array, so that 10 000 particles fit in well under 2 GB.
_PAIR_BUDGET = 2_000_000


# ---------------------------------------------------------------- helpers

def _xyz(a):
    return np.asarray(a, dtype=np.float64)[:, :3]


def _alive(alive, positions):
    positions = np.asarray(positions)
    if alive is None:
        if positions.ndim == 2 and positions.shape[1] == 4:
            return positions[:, 3] > 0.5     # the GPU's position.w flag
        return np.ones(len(positions), dtype=bool)
    alive = np.asarray(alive)
    if alive.dtype != bool:
        alive = alive > 0.5
    return alive


def _pressure(rho, params):
    """p = k (rho - rho_0); with params.clamp_pressure (where Params has it) cut at 0,
    as the shaders' pressure_of(), for p_i, p_j and the cell value p(c) alike."""
    p = params.gas_constant * (np.asarray(rho, dtype=np.float64) - params.rest_density)
    return np.maximum(p, 0.0) if getattr(params, "clamp_pressure", False) else p


def _shape(params):
    nx, ny, nz = params.field_grid
    return nz, ny, nx


# The five kernels, on r_vec (M, 3) and r2 = |r_vec|^2 (M,). Each is zero for
# r >= h, so callers may pass pairs beyond h (the clamped sampling corners).

def _w_poly6(kc, r2):
    return kc.poly6 * np.clip(kc.h ** 2 - r2, 0.0, None) ** 3


def _grad_poly6(kc, rvec, r2):
    return (kc.poly6_grad * np.clip(kc.h ** 2 - r2, 0.0, None) ** 2)[:, None] * rvec


def _lapl_poly6(kc, r2):
    h2 = kc.h ** 2
    return np.where(r2 < h2, kc.poly6_lapl * (h2 - r2) * (3 * h2 - 7 * r2), 0.0)


def _grad_spiky(kc, rvec, r2):
    r = np.sqrt(r2)
    # grad W_spiky(0) = 0: the direction is undefined there (CONVENTIONS.md)
    scale = np.divide(kc.spiky_grad * np.clip(kc.h - r, 0.0, None) ** 2, r,
                      out=np.zeros_like(r), where=r > 0)
    return scale[:, None] * rvec


def _grad_wendland(kc, rvec, r2):
    return (kc.wendland_grad * np.clip(1.0 - np.sqrt(r2) / kc.h, 0.0, None) ** 3)[:, None] * rvec


def _grad_pressure(params):
    """grad W of the pressure force, as Params.pressure_kernel chooses."""
    return _grad_wendland if params.pressure_kernel == "wendland" else _grad_spiky


def _lapl_visc(kc, r2):
    return kc.visc_lapl * np.clip(kc.h - np.sqrt(r2), 0.0, None)


def _direct_pairs(x, h):
    """Yield (i, j, r_vec = x_i - x_j, r2) for every pair with r < h, self included.
    Pairs at r = h are skipped: every kernel is zero there."""
    n = len(x)
    rows = max(1, _PAIR_BUDGET // max(n, 1))
    for s in range(0, n, rows):
        d = x[s:s + rows, None, :] - x[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d)
        i, j = np.nonzero(r2 < h * h)
        yield s + i, j, d[i, j], r2[i, j]


def _grid_pairs(x, params):
    """Yield (p, flat, r_vec = x_c - x_p, r2) for every particle p and grid cell c
    with |x_c - x_p| < h; flat is the cell's index into field.reshape(-1).

    Per particle only a cube of K^3 cells around it is examined: K = ceil(2h/dx)
    is the most cell centres strictly inside an interval of length 2h; one more,
    starting one lower, so that rounding in floor() can never drop a cell."""
    dx, h, m = params.dx, params.h, FIELD_MARGIN
    n = np.array(params.field_grid)               # (nx, ny, nz) of the field
    nx, ny = n[0], n[1]
    k = int(np.ceil(2 * h / dx)) + 1
    offs = np.arange(k)
    start = np.floor(x / dx - 0.5 - h / dx).astype(np.int64) + m  # last cell centre below x - h
    rows = max(1, _PAIR_BUDGET // k ** 3)
    for s in range(0, len(x), rows):
        idx = start[s:s + rows, :, None] + offs                    # (b, 3, K)
        d = (idx - m + 0.5) * dx - x[s:s + rows, :, None]         # x_c - x_p per axis
        d2 = np.where((idx >= 0) & (idx < n[None, :, None]), d * d, np.inf)
        r2 = d2[:, 2, :, None, None] + d2[:, 1, None, :, None] + d2[:, 0, None, None, :]
        inside = r2 < h * h                                       # (b, K, K, K) as [k, j, i]
        b, kk, jj, ii = np.nonzero(inside)
        flat = (idx[b, 2, kk] * ny + idx[b, 1, jj]) * nx + idx[b, 0, ii]
        rvec = np.stack([d[b, 0, ii], d[b, 1, jj], d[b, 2, kk]], axis=1)
        yield s + b, flat, rvec, r2[inside]


def _accumulate(flat, values, ncell, out):
    """out[:, ch] += values[:, ch] summed per cell (np.bincount: faster than add.at)."""
    for ch in range(values.shape[1]):
        out[:, ch] += np.bincount(flat, weights=values[:, ch], minlength=ncell)


def _axis_weights(f, params):
    """Per-axis weights (N, 3, S) of the sampling stencil at fractions f (N, 3)."""
    if params.sampling != "cubic":
        return np.stack([1.0 - f, f], axis=-1)
    f2, f3 = f * f, f * f * f
    return 0.5 * np.stack([2 * f2 - f - f3, 2 - 5 * f2 + 3 * f3, f + 4 * f2 - 3 * f3, f3 - f2], axis=-1)


def _corners(points, params):
    """The sampling stencil of each point: field cell indices (N, S^3, 3) as (i, j, k),
    kept on the field grid, and weights (N, S^3), exactly as CONVENTIONS.md
    'Sampling' (S = 2 trilinear, 4 Catmull-Rom); corner c has offsets
    (c % S, (c // S) % S, c // S^2) from the stencil's lowest cell."""
    n = np.array(params.field_grid)
    u = points / params.dx - 0.5 + FIELD_MARGIN
    i0 = np.floor(u)
    f = u - i0
    wa = _axis_weights(f, params)                 # (N, 3, S)
    S = wa.shape[-1]
    base = i0.astype(np.int64) - (S // 2 - 1)
    if S == 4:                                    # the cubic stencil moves as a whole
        base = np.clip(base, 0, n - 4)
    c = np.arange(S ** 3)
    offs = np.stack([c % S, (c // S) % S, c // (S * S)], axis=1)          # (S^3, 3)
    idx = np.clip(base[:, None, :] + offs[None], 0, n - 1)
    w = wa[:, 0, offs[:, 0]] * wa[:, 1, offs[:, 1]] * wa[:, 2, offs[:, 2]]
    return idx, w


def _corner_offsets(points, idx, params):
    """r_vec = x_c - P for the stencil's cells, flattened to (N*S^3, 3), and r2."""
    rvec = ((idx - FIELD_MARGIN + 0.5) * params.dx - points[:, None, :]).reshape(-1, 3)
    return rvec, np.einsum("ij,ij->i", rvec, rvec)


def _own_splat(points, params):
    """What the self correction needs of each particle's own splat: the kernel
    constants, its stencil's cells and weights, and r_vec, r2 to those cells."""
    idx, w = _corners(points, params)
    rvec, r2 = _corner_offsets(points, idx, params)
    return kernel_constants(params.h), idx, w, rvec, r2


def _gather(field, idx):
    return field[idx[..., 2], idx[..., 1], idx[..., 0]]


# ---------------------------------------------------------------- direct sums

def evaluate(positions, velocities, params, alive=None, walls=None):
    """Müller 2003 by direct summation over all pairs (self included).

    Returns 'density' (N,), 'pressure_force', 'viscosity_force', 'surface_force',
    'acceleration' (N, 3); rows of particles not alive are zeros. `walls` (the
    static field of glsph.model.walls, (nz, ny, nx, 4)) adds the walls' density and
    pressure, sampled at the particles: it is a grid field on both paths."""
    alive = _alive(alive, positions)
    x, v = _xyz(positions)[alive], _xyz(velocities)[alive]
    kc, m, n = kernel_constants(params.h), params.mass, len(x)

    rho = np.zeros(n)
    for i, j, _, r2 in _direct_pairs(x, params.h):
        rho += np.bincount(i, weights=m * _w_poly6(kc, r2), minlength=n)
    if walls is not None:
        rho += sample(walls[..., 3], x, params)
    p = _pressure(rho, params)
    grad_p = _grad_pressure(params)

    fp, fv, cn, cl = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n))
    for i, j, rvec, r2 in _direct_pairs(x, params.h):
        coef = -m * (p[i] + p[j]) / (2 * rho[j])
        _accumulate(i, coef[:, None] * grad_p(kc, rvec, r2), n, fp)
        coef = params.viscosity * m * _lapl_visc(kc, r2) / rho[j]
        _accumulate(i, coef[:, None] * (v[j] - v[i]), n, fv)
        if params.surface_tension > 0:
            _accumulate(i, (m / rho[j])[:, None] * _grad_poly6(kc, rvec, r2), n, cn)
            cl += np.bincount(i, weights=m / rho[j] * _lapl_poly6(kc, r2), minlength=n)
    if walls is not None:
        wf, wv = wall_forces(walls, x, v, rho, params)
        fp, fv = fp + wf, fv + wv
    fs = _surface(cn, cl, params)
    return _pack(alive, rho, fp, fv, fs, params)


def wall_forces(walls, x, v, rho, params):
    """The walls' pressure and viscosity forces at particles x (N, 3) of density rho:
    -(p_i / rho_i) G(x_i), and with no-slip walls -mu v_i L_w(x_i) (else 0); G and L_w
    are sampled from the static wall field (glsph.model.walls) like every field."""
    s = sample(walls, x, params)
    fp = -(_pressure(rho, params) / rho)[:, None] * s[:, 0:3]
    fv = np.zeros_like(fp)
    if params.no_slip != "none":
        fv = -params.viscosity * _xyz(v) * s[:, 4:5]
    return fp, fv


def _surface(n_vec, lapl, params):
    """f_s = -sigma lapl_c n/|n| where |n| > eps, else 0."""
    if params.surface_tension == 0:
        return np.zeros_like(n_vec)
    norm = np.linalg.norm(n_vec, axis=1)
    on = norm > params.surface_threshold
    fs = np.zeros_like(n_vec)
    fs[on] = -params.surface_tension * lapl[on, None] * n_vec[on] / norm[on, None]
    return fs


def _pack(alive, rho, fp, fv, fs, params):
    """Full-length per-particle outputs: the alive rows filled, the others zero."""
    out = {}
    acc = (fp + fv + fs) / rho[:, None] + np.asarray(params.gravity)
    for key, val in (("density", rho), ("pressure_force", fp), ("viscosity_force", fv),
                     ("surface_force", fs), ("acceleration", acc)):
        full = np.zeros((len(alive),) + val.shape[1:])
        full[alive] = val
        out[key] = full
    return out


# ---------------------------------------------------------------- grid twin

def density(positions, alive, params):
    """Density pass: D[c] = sum over alive j of m W_poly6(|x_c - P_j|), shape (nz, ny, nx)."""
    x = _xyz(positions)[_alive(alive, positions)]
    kc, shape = kernel_constants(params.h), _shape(params)
    out = np.zeros((int(np.prod(shape)), 1))
    for _, flat, _, r2 in _grid_pairs(x, params):
        _accumulate(flat, (params.mass * _w_poly6(kc, r2))[:, None], len(out), out)
    return out.reshape(shape)


def sample(field, points, params):
    """Trilinear S(P) with clamped indices; field (nz, ny, nx) -> (N,), (nz, ny, nx, C) -> (N, C)."""
    field = np.asarray(field, dtype=np.float64)
    idx, w = _corners(_xyz(points), params)
    vals = _gather(field, idx)                    # (N, 8) or (N, 8, C)
    return np.einsum("nc,nc...->n...", w, vals)


def particle_density(D, positions, params):
    """rho_j = S_D(P_j), plus with self_correction m W_poly6(0) minus the particle's
    own splat as the sampling interpolates it (its 8 corners, its own position)."""
    x = _xyz(positions)
    rho = sample(D, x, params)
    if params.self_correction:
        kc, _, w, _, r2 = _own_splat(x, params)
        own = (w * _w_poly6(kc, r2).reshape(w.shape)).sum(axis=1)
        rho = rho + params.mass * (kc.poly6 * params.h ** 6 - own)
    return rho


def color(positions, alive, D, params):
    """Colour pass: C[c] = sum_j m/rho_j (grad W_poly6(x_c - P_j), lapl W_poly6), (nz, ny, nx, 4)."""
    x = _xyz(positions)[_alive(alive, positions)]
    rho = particle_density(D, x, params)
    kc, shape = kernel_constants(params.h), _shape(params)
    out = np.zeros((int(np.prod(shape)), 4))
    for p, flat, rvec, r2 in _grid_pairs(x, params):
        mr = params.mass / rho[p]
        vals = np.concatenate([mr[:, None] * _grad_poly6(kc, rvec, r2),
                               (mr * _lapl_poly6(kc, r2))[:, None]], axis=1)
        _accumulate(flat, vals, len(out), out)
    return out.reshape(shape + (4,))


def _force_parts(positions, velocities, alive, D, params):
    """The force pass split in its parts: (nz, ny, nx, 10) = pressure xyz, viscosity xyz,
    the visc-Laplacian weight sum w, and the pressure weights A xyz (split_pressure;
    zero otherwise). Kept apart so that f_p and f_v can be reported."""
    alive = _alive(alive, positions)
    x, v = _xyz(positions)[alive], _xyz(velocities)[alive]
    rho = particle_density(D, x, params)
    p_part = _pressure(rho, params)
    p_cell = _pressure(np.asarray(D).reshape(-1), params)    # raw cell value, never corrected
    kc, shape, m = kernel_constants(params.h), _shape(params), params.mass
    out = np.zeros((int(np.prod(shape)), 10))
    grad_p = _grad_pressure(params)
    for p, flat, rvec, r2 in _grid_pairs(x, params):
        grad = grad_p(kc, rvec, r2)
        half = m / (2 * rho[p])
        # split_pressure: p_i is applied at the particle, through A
        coef = -half * (p_part[p] if params.split_pressure else p_cell[flat] + p_part[p])
        lv = m / rho[p] * _lapl_visc(kc, r2)
        weights = half[:, None] * grad if params.split_pressure else np.zeros_like(grad)
        vals = np.concatenate([coef[:, None] * grad, params.viscosity * lv[:, None] * v[p], lv[:, None],
                               weights], axis=1)
        _accumulate(flat, vals, len(out), out)
    return out.reshape(shape + (10,))


def force(positions, velocities, alive, D, params, part="all"):
    """Force pass, (nz, ny, nx, 4): xyz = -sum m (p(c)+p_j)/(2 rho_j) grad W_spiky
    + mu sum m v_j/rho_j lapl W_visc, w = sum m/rho_j lapl W_visc; with split_pressure
    p(c) is left out of xyz (see pressure_weights). part = "pressure" or "viscosity"
    keeps only that term in xyz (w unchanged)."""
    parts = _force_parts(positions, velocities, alive, D, params)
    return _select(parts, part)


def pressure_weights(positions, alive, D, params):
    """The force pass's second atlas with split_pressure, (nz, ny, nx, 4):
    A.xyz = sum m/(2 rho_j) grad W_spiky, w = 0; f_p = S_F.xyz - p_i S_A(P_i)."""
    parts = _force_parts(positions, np.zeros_like(_xyz(positions)), alive, D, params)
    return np.concatenate([parts[..., 7:10], np.zeros(parts.shape[:-1] + (1,))], axis=-1)


def _select(parts, part):
    if part == "all":
        xyz = parts[..., 0:3] + parts[..., 3:6]
    elif part == "pressure":
        xyz = parts[..., 0:3]
    elif part == "viscosity":
        xyz = parts[..., 3:6]
    else:
        raise ValueError(f"part must be 'all', 'pressure' or 'viscosity', got {part!r}")
    return np.concatenate([xyz, parts[..., 6:7]], axis=-1)


def particle_color(C, D, positions, rho, params):
    """Cs = S_C(P_i), (N, 4), with self_correction minus the particle's own
    interpolated gradient splat and with its Laplacian self term made exact."""
    x = _xyz(positions)
    cs = sample(C, x, params)
    if params.self_correction:
        kc, _, w, rvec, r2 = _own_splat(x, params)
        mr = params.mass / np.asarray(rho, dtype=np.float64)
        grad = (w[..., None] * _grad_poly6(kc, rvec, r2).reshape(w.shape + (3,))).sum(axis=1)
        lapl = (w * _lapl_poly6(kc, r2).reshape(w.shape)).sum(axis=1)
        cs[:, :3] -= mr[:, None] * grad
        cs[:, 3] += mr * (_lapl_poly6(kc, np.zeros(1))[0] - lapl)
    return cs


def particle_forces(parts, D, positions, velocities, rho, params):
    """Per-particle (f_p, f_v) from the split force field as the integrate pass
    computes them: f_p = pressure part of S_F (minus p_i S_A with split_pressure;
    self-corrected if asked), f_v = viscosity part of S_F - mu v_i S_F.w."""
    x, v = _xyz(positions), _xyz(velocities)
    rho = np.asarray(rho, dtype=np.float64)
    p_i = _pressure(rho, params)
    fs = sample(parts, x, params)                 # (N, 10)
    fp = fs[:, 0:3] - p_i[:, None] * fs[:, 7:10]
    if params.self_correction:
        kc, idx, w, rvec, r2 = _own_splat(x, params)
        if params.split_pressure:
            p_cell = p_i[:, None]                 # the own splat, as F and A hold it
        else:
            p_cell = _pressure(_gather(np.asarray(D, dtype=np.float64), idx), params)   # (N, 8), raw
        coef = -params.mass * (p_cell + p_i[:, None]) / (2 * rho[:, None])
        grad = _grad_pressure(params)(kc, rvec, r2).reshape(w.shape + (3,))
        fp -= ((w * coef)[..., None] * grad).sum(axis=1)
    fv = fs[:, 3:6] - params.viscosity * v * fs[:, 6:7]
    return fp, fv


def evaluate_grid(positions, velocities, params, alive=None, walls=None):
    """The grid path of one step's force evaluation, same keys as `evaluate`:
    density pass -> [colour pass if sigma > 0] -> force pass -> per-particle terms.
    With `walls` the static wall density joins the density field everywhere it is
    read, and each particle feels `wall_forces` (glsph/model/walls.py)."""
    alive = _alive(alive, positions)
    x, v = _xyz(positions)[alive], _xyz(velocities)[alive]
    D = density(x, None, params)
    if walls is not None:
        D = D + walls[..., 3]
    rho = particle_density(D, x, params)
    parts = _force_parts(x, v, None, D, params)
    fp, fv = particle_forces(parts, D, x, v, rho, params)
    if walls is not None:
        wf, wv = wall_forces(walls, x, v, rho, params)
        fp, fv = fp + wf, fv + wv
    if params.surface_tension > 0:
        cs = particle_color(color(x, None, D, params), D, x, rho, params)
        fs = _surface(cs[:, :3], cs[:, 3], params)
    else:
        fs = np.zeros_like(fp)
    return _pack(alive, rho, fp, fv, fs, params)


# ---------------------------------------------------------------- integration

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
    x, v = _xyz(x).copy(), _xyz(v).copy()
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
    alive = _alive(alive, positions)
    x, v = _xyz(positions).copy(), _xyz(velocities).copy()
    a, dt = _xyz(accel)[alive], params.dt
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
         emit_times=None, direct=False, walls=None):
    """One full step: forces through the grid path (or the direct sums), then integrate.

    Returns dict(position, velocity, alive, density); density is rho_i used in this
    step, i.e. the GPU's velocity.w, and 0 for particles not alive before the step
    (including those emitted in it: they were not part of the fields)."""
    alive = _alive(alive, positions)
    ev = (evaluate if direct else evaluate_grid)(positions, velocities, params, alive=alive, walls=walls)
    x, v, new_alive = integrate(positions, velocities, alive, ev["acceleration"], params,
                                obstacles, prev_positions, time, emit_times)
    return dict(position=x, velocity=v, alive=new_alive, density=ev["density"])
