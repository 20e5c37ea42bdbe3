"""A static boundary field: the solid walls as if filled with liquid at rest.

Without boundary particles a kernel near a wall is partly empty, the density
there reads low and the liquid piles up against floors and walls (the cup
scene's rest density 0.5 worked around it). With `walls` on, everything that
is not liquid space (outside the domain box, inside obstacles) counts as
liquid at rest density rho_0 that neither moves nor splats:

    wall density   D_w(x) = rho_0 integral_solid W(|x - y|) dy
    wall gradient  G(x)   = grad D_w = rho_0 integral_solid grad W(x - y) dy
    wall viscosity L_w(x) = integral_solid lapl W_visc(|x - y|) dy

with W the density kernel (W_poly6, or Wendland C2 with `density_kernel = "wendland"`).

D_w is added to the density field (at every cell and at every particle), and
each particle feels the wall's pressure as f_w = -(p_i / rho_i) G(x_i), i.e.
the acceleration -(p_i / rho_i^2) grad D_w: the derivative of the particle's
internal energy through the wall part of its own density (`wall_force =
"gradient"`). The Müller-style mirror of the wall's pressure (G from the
pressure kernel's integral instead) is not the gradient of anything that
enters rho_i; measured on the column at rest it fed energy into the liquid,
and it is retired. With no-slip walls (`no_slip = "all"`) the wall is
liquid at rest for the viscosity too: f_v += -mu v_i L_w(x_i) (Müller's
viscosity term with v_w = 0 and m_w / rho_w = dy); with `no_slip = "floor"`
L_w is the floor's alone (y < 0), so that a thin slice of a wide tank has
friction on its floor but not on the side walls that only bound the slice.
With `skin_friction` c_f > 0 the channel of L_w holds instead the no-slip walls'
area per unit volume as the kernel spreads it, A_w = 2 (|G_x| + |G_y| + |G_z|) /
rho_0 (over a plane |G_n| / rho_0 is the kernel's integral over the plane, whose
integral through the depth is 1/2), and each particle feels -rho_i c_f A_w |v_i| v_i:
summed over the liquid, the stress rho c_f |v| v per unit of wall, the friction
of a boundary layer much thinner than h, which the viscous term cannot resolve
at a scene's spacing and viscosity.

The wall force above is the derivative of the whole of sum_i m u(rho_i) through
D_w, but Müller's pair force conserves only half of it (to second order it is
the gradient of (1/2) sum_i m u(rho_i)): half of -(p_i / rho_i^2) grad D_w then
has no potential behind it and, through p_i, does work on a liquid at rest
(docs/validation.md measures it). `wall_force = "solid"` keeps the energy at
the box's walls: the particle feels half of their force, -(1/2)(p_i / rho_i^2)
grad D_w (G holds the box's half), and the field margin's cells beyond the box
(solid_cells) become frozen liquid at rest density, of mass M = rho_0 dx^3 each, with
a pressure energy M u(D[c]) of their own, D[c] the density field at the cell
(D_w and the liquid's splat); its exact gradient pushes the liquid off the
wall, a_i = -sum_c M p(D[c]) / D[c]^2 grad W(x_i - x_c)
(glsph/passes/solid.py). With the density kernel's own pressure gradient
(`pressure_kernel` = `density_kernel`) the whole force then conserves KE + PE +
(1/2) sum_i m u(rho_i) + sum_c M u(D[c]) to the pair form's second order (the GPU
samples the solid's field, like every field). The dam break takes Wendland C2 for
both: poly6's gradient peaks at h / sqrt(5), beyond its spacing of h / 2.4, so the
poly6 pair force pulls particles that come closer than that onto each other (76-99%
of them paired within 0.3 s, GPU and direct sums alike; docs/validation.md), while
Wendland's peaks at h / 4. The field margin is then at least h deep
(Params.field_margin), so the solid reaches as far as any kernel does, and
each of its cells holds rho_0 dx^3 of liquid at rest; with the margin's two cells
of before, a kernel 6.4 cells wide lost its floor layer onto the floor
(docs/validation.md). An obstacle takes the same half of its G, and the cells
inside it are solid cells too: a wall thinner than h holds fewer of them than a
box face's margin, but any fixed set of cells keeps the energy. With only the
half and no cells of its own the cup's liquid stood 0.11 spacings off its inner
wall and 0.05 off its base; with the cells, 0.27 and 0.24 (docs/walls.md).

All are fixed once the domain and the obstacles are, so they are computed
here once, in float64 on the CPU, and sampled on the GPU like the other
fields (CONVENTIONS.md).

Outside the domain box the solid is really there: its integral is that over
all space less that over the box, and the box's, by inclusion-exclusion over
its eight corners, is read from cumulative tables of each kernel,
C(a, b, c) = integral over u_x < a, u_y < b, u_z < c, whose edges are the
half-integer multiples of dx at which the faces lie from every cell centre
(midpoint rule on sub-cells of at most h/50). It agrees with a direct 3-D
quadrature to 0.1% at floors, edges, corners and in the margin
(tests/model/test_walls.py) and takes about a second. An obstacle's wall may be
thinner than h (the cup's is 0.06 against h = 0.2) with air behind it, so it
is taken as the half-space beyond its nearest face instead: D_w = f(d) and
G = g(d) n at distance d from the face with outward normal n, f and g being
the 1-D integrals of the kernels over a half-space; where that half-space
reaches through the box's floor or ceiling (a base standing on the floor),
the part the box already counts is taken out. A radial face is taken as the
whole cylinder it lies on (cylinder_profiles, a 3-D quadrature per face).
A cell inside an obstacle's solid is sampled by the particles next to it (a
stencil reaches two or three cells into a wall), so it takes its nearest open
face's field continued into the solid, D_w = 2 f(0) - f(e) and G = g(e) n at
depth e, once where two solids overlap: in the tank with a ring standing in it
the liquid's kinetic energy then fell from 0.08 to 0.04 J/kg over 1.5 s, where
with such cells at distance 0 (D_w = rho_0 / 2, the full push straight up,
whatever the face) it rose from 0.3 to 0.97 J/kg and the pool climbed the ring
(docs/validation.md, "Is it a liquid").
Contributions of several obstacles add up; where two of them meet in a concave
corner (the cup's wall standing on its base) the solid behind both faces would
count twice, so that overlap, the ring {rho > r_in, y < the base's top}, is
taken out once (corner_profiles: a 3-D quadrature per table point, in the
corner's (rho, y) half-plane).
"""
from __future__ import annotations

import math

import numpy as np

from .kernels import (cumulative_trapezoid, grad_poly6, grad_wendland, kernel_constants, lapl_visc, plane_integral,
                      w_of)
from .wall_layers import layer_correction, obstacle_layers


def half_space_profiles(params, samples=4001):
    """f(d) = D_w, g(d) = the normal component of G and l(d) = L_w over a half-space at
    distance d, tabulated for 0 <= d <= h (1-D integrals, by the trapezoid rule)."""
    kc, h, rho0 = kernel_constants(params.h), params.h, params.rest_density
    d = np.linspace(0.0, h, samples)
    plane = plane_integral(params.density_kernel, kc, h, d)
    cumulative = cumulative_trapezoid(plane, d)
    f = rho0 * (cumulative[-1] - cumulative)
    # lapl W_visc over the plane at distance z: 2 pi c (h^3/6 - h z^2/2 + z^3/3)
    vplane = 2 * np.pi * kc.visc_lapl * (h ** 3 / 6 - h * d * d / 2 + d ** 3 / 3)
    vcum = cumulative_trapezoid(vplane, d)
    lw = vcum[-1] - vcum
    return d, f, -rho0 * plane, lw              # g = df/dd with the sign of the outward normal


def _gradient_stencil(params, kc, r):
    """grad W(r_vec) / r_vec component-wise factor of G's kernel: the density kernel's, so
    that G = grad D_w."""
    if params.density_kernel == "poly6":
        return grad_poly6(kc, r * r)
    return grad_wendland(kc, r)


def cylinder_profiles(params, R, concave, samples=65, Q=64):
    """Like half_space_profiles for a curved face: the solid rho > R seen from rho = R - d
    (concave, inside a cup's wall) or rho < R from rho = R + d (convex), by the midpoint
    rule on Q^3 points over the kernel's cube; g is G's component along the outward normal."""
    h = params.h
    s = 2 * h / Q
    axis = -h + (np.arange(Q) + 0.5) * s
    u = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    k = _kernels(params, u)
    d = np.linspace(0.0, h, samples)
    out = np.zeros((4, samples))
    for n, di in enumerate(d):
        x = R - di if concave else R + di
        rho = np.hypot(x + u[:, 0], u[:, 2])
        solid = rho > R if concave else rho < R
        out[:, n] = [k[3][solid].sum(), (-1.0 if concave else 1.0) * k[0][solid].sum(), k[4][solid].sum(), 0.0]
    out *= s ** 3
    return d, out[0], out[1], out[2]


def obstacle_field(params, obstacles, centres, owner=None) -> np.ndarray:
    """(N, 5) wall terms (G, D_w, L_w) of the obstacles at points (N, 3): each face as a
    half-space, a radial face as the cylinder it is (cylinder_profiles); `owner` is
    inside_owner's for the points, if the caller has it already."""
    d_tab, f_tab, g_tab, l_tab = half_space_profiles(params)
    out = np.zeros((len(centres), 5))
    owner = inside_owner(params, obstacles, centres) if owner is None else owner
    for n_ob, o in enumerate(obstacles):
        ox, oz = centres[:, 0] - o.center[0], centres[:, 2] - o.center[1]
        rho = np.hypot(ox, oz)
        # nearest point of the solid in the (rho, y) half-plane: clamp to its rectangle
        dr = rho - np.clip(rho, o.r_in, o.r_out)
        dy = centres[:, 1] - np.clip(centres[:, 1], o.y0, o.y1)
        dist = np.hypot(dr, dy)
        radial = np.where(rho[:, None] > 0, np.column_stack([ox, oz]) / np.maximum(rho, 1e-300)[:, None], [1.0, 0.0])
        with np.errstate(invalid="ignore", divide="ignore"):
            nr, ny = np.where(dist > 0, dr / dist, 0.0), np.where(dist > 0, dy / dist, 1.0)
        # A point inside the solid takes its nearest open face's field continued into the
        # solid (D_w = 2 f(0) - f(depth), G = g(depth) n): the cells a particle's cubic
        # stencil reaches inside a thin wall then carry that face's push. Left at distance 0
        # they gave every such cell the full push straight up, which drove liquid up the
        # walls and over a cup's rim. A point inside several obstacles takes it once.
        depth, face_of = _open_faces(params, o, rho, centres[:, 1])
        inside = (dist == 0.0) & (owner == n_ob)
        dist = np.where(inside, depth, dist)
        nr = np.where(inside, np.select([face_of == 2, face_of == 3], [1.0, -1.0], 0.0), nr)
        ny = np.where(inside, np.select([face_of == 0, face_of == 1], [1.0, -1.0], 0.0), ny)
        near = (dist < params.h) & ((owner == n_ob) | ~((dr == 0.0) & (dy == 0.0)))
        normal = np.column_stack([nr * radial[:, 0], ny, nr * radial[:, 1]])
        g, f, lw = (np.interp(dist, d_tab, t) for t in (g_tab, f_tab, l_tab))
        f0, l0 = f_tab[0], l_tab[0]
        f, lw = np.where(inside, 2 * f0 - f, f), np.where(inside, 2 * l0 - lw, lw)
        for concave, R, face in ((True, o.r_in, ((dr < 0) & (dy == 0)) | (inside & (face_of == 3))),
                                 (False, o.r_out, ((dr > 0) & (dy == 0)) | (inside & (face_of == 2)))):
            face &= near
            if R > 0 and face.any():
                dc, fc, gc, lc = cylinder_profiles(params, R, concave)
                g[face], f[face], lw[face] = (np.interp(dist[face], dc, t) for t in (gc, fc, lc))
                within = face & inside
                f[within], lw[within] = 2 * fc[0] - f[within], 2 * lc[0] - lw[within]
        out[near, :3] += g[near, None] * normal[near]
        out[near, 3] += f[near]
        out[near, 4] += lw[near]
        if params.wall_layers:                      # the face as the liquid's own layers too
            out[near] += obstacle_layers(params, np.where(inside, -dist, dist)[near], normal[near])
        # a top face's half-space reaches below the floor, a bottom face's above the
        # ceiling: the box's own field counts those already
        y, Ly = centres[:, 1], params.domain[1]
        for face, depth, sign in ((ny > 0.999, y, 1.0), (ny < -0.999, Ly - y, -1.0)):
            both = near & face & (depth >= 0) & (depth < params.h)
            out[both, 1] -= sign * np.interp(depth[both], d_tab, g_tab)
            out[both, 3] -= np.interp(depth[both], d_tab, f_tab)
            out[both, 4] -= np.interp(depth[both], d_tab, l_tab)
    for wall, base in _corners(obstacles):
        out -= _corner_correction(params, wall, base, centres)
    return out


def _open_faces(params, o, rho, y):
    """Depth below each of an obstacle's faces that liquid can touch (a face on the box's
    floor or ceiling cannot), and which is nearest: 0 top, 1 bottom, 2 outer, 3 inner."""
    inf = np.full_like(rho, np.inf)
    depths = np.stack([o.y1 - y if o.y1 < params.domain[1] else inf, y - o.y0 if o.y0 > 0 else inf,
                       o.r_out - rho, rho - o.r_in if o.r_in > 0 else inf])
    face = np.argmin(depths, axis=0)
    return np.take_along_axis(depths, face[None], 0)[0], face


def inside_owner(params, obstacles, centres):
    """For each point, the obstacle whose solid holds it with the nearest open face (-1: in
    none), so that a point where two solids overlap (a cup's wall on its base) counts once."""
    best, owner = np.full(len(centres), np.inf), np.full(len(centres), -1)
    for n_ob, o in enumerate(obstacles):
        rho = np.hypot(centres[:, 0] - o.center[0], centres[:, 2] - o.center[1])
        y = centres[:, 1]
        held = (rho >= o.r_in) & (rho <= o.r_out) & (y >= o.y0) & (y <= o.y1)
        depth, _ = _open_faces(params, o, rho, y)
        better = held & (depth < best)
        best[better], owner[better] = depth[better], n_ob
    return owner


def corner_profiles(params, R, samples=17, Q=64):
    """The kernels' integrals over the ring {rho > R, y < 0} seen from a point at rho =
    R - a, y = b (a, b in [0, h]: inside a cup's wall, above its base), tabulated on a
    samples x samples grid of (a, b): (5, samples, samples) with G's radial (outward from
    the axis), vertical and tangential components first, then D_w and L_w. The midpoint
    rule on Q^3 points over the kernel's cube; the ring's side depends on (x, z) only, so
    each a sums the cube's y planes once and each b takes the planes below -b."""
    h = params.h
    s = 2 * h / Q
    axis = -h + (np.arange(Q) + 0.5) * s
    u = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1)       # [x, y, z]
    k = np.stack(_kernels(params, u), axis=-1) * s ** 3                       # (Q, Q, Q, 5)
    d = np.linspace(0.0, h, samples)
    out = np.zeros((5, samples, samples))
    for n, a in enumerate(d):                                      # the point at x = R - a, z = 0
        beyond = np.hypot(R - a + axis[:, None], axis[None, :]) > R            # [x, z]
        planes = np.einsum("xz,xyzc->yc", beyond.astype(float), k)            # per y plane
        for m, b in enumerate(d):
            out[:, n, m] = planes[axis < -b].sum(axis=0)
    return d, out


def _corner_correction(params, walls_of, base, centres):
    """(N, 5) to subtract where `walls_of`'s inner face meets `base`'s top face."""
    d, table = corner_profiles(params, walls_of.r_in)
    ox, oz = centres[:, 0] - walls_of.center[0], centres[:, 2] - walls_of.center[1]
    rho = np.hypot(ox, oz)
    a, b = walls_of.r_in - rho, centres[:, 1] - base.y1
    near = (a >= 0) & (b >= 0) & (a <= params.h) & (b <= params.h) & (centres[:, 1] <= walls_of.y1)
    out = np.zeros((len(centres), 5))
    if not near.any():
        return out
    # bilinear in the table's (a, b) grid
    step = d[1] - d[0]
    fa, fb = a[near] / step, b[near] / step
    ia, ib = np.minimum(fa.astype(int), len(d) - 2), np.minimum(fb.astype(int), len(d) - 2)
    ta, tb = fa - ia, fb - ib
    vals = ((1 - ta) * (1 - tb) * table[:, ia, ib] + ta * (1 - tb) * table[:, ia + 1, ib]
            + (1 - ta) * tb * table[:, ia, ib + 1] + ta * tb * table[:, ia + 1, ib + 1]).T
    radial = np.column_stack([ox[near], oz[near]]) / np.maximum(rho[near], 1e-300)[:, None]
    out[near, 0] = vals[:, 0] * radial[:, 0] - vals[:, 2] * radial[:, 1]
    out[near, 2] = vals[:, 0] * radial[:, 1] + vals[:, 2] * radial[:, 0]
    out[near, 1], out[near, 3], out[near, 4] = vals[:, 1], vals[:, 3], vals[:, 4]
    return out


def _corners(obstacles):
    """(wall, base) pairs that meet in a concave ring: the same axis, the base's top inside
    the wall's height and the base reaching under the wall's inner face."""
    return [(w, b) for w in obstacles for b in obstacles
            if w is not b and w.r_in > 0 and tuple(w.center) == tuple(b.center)
            and w.y0 <= b.y1 < w.y1 and b.r_in < w.r_in <= b.r_out]


def _kernels(params, u):
    """The five kernels of the field's channels at offsets u = y - x (..., 3) from the
    point x to a solid point y: G's grad W(x - y) (xyz, times rho_0), rho_0 W (the density
    kernel) and lapl W_visc."""
    kc, rho0 = kernel_constants(params.h), params.rest_density
    r = np.sqrt(np.sum(u * u, axis=-1))
    grad = _gradient_stencil(params, kc, r) * rho0
    return [-grad * u[..., 0], -grad * u[..., 1], -grad * u[..., 2],
            w_of(params.density_kernel, kc, r) * rho0,
            lapl_visc(kc, r)]


def _cumulative_tables(params, sub):
    """C[a, b, c] = integral of each kernel over u_x < e_a, u_y < e_b, u_z < e_c, with the
    edges e_j = (j - m - 1/2) dx half-integer multiples of dx covering [-h, h]: by the
    midpoint rule on sub^3 points per dx^3 cell, then cumulative sums. Returns m, C (5, K, K, K)."""
    dx = params.dx
    m = math.ceil(params.h / dx - 0.5)
    K = 2 * m + 1                                   # cells of dx between the edges
    s = dx / sub
    mid = -(m + 0.5) * dx + (np.arange(K * sub) + 0.5) * s
    tables = np.zeros((5, K + 1, K + 1, K + 1))
    for a in range(K):                              # one slab of x at a time: bounded memory
        ux = mid[a * sub:(a + 1) * sub]
        U = np.stack(np.meshgrid(ux, mid, mid, indexing="ij"), axis=-1)
        for c, k in enumerate(_kernels(params, U)):
            cells = k.reshape(sub, K, sub, K, sub).sum(axis=(0, 2, 4)) * s ** 3
            tables[c, a + 1, 1:, 1:] = cells.cumsum(axis=0).cumsum(axis=1)
    return m, tables.cumsum(axis=1)


def _box_field(params, sub=None, floor_only=False):
    """(5, nz, ny, nx) integrals of the kernels over the solid outside the box at the field
    grid's cell centres: the whole space less the box, the box's integral by inclusion-
    exclusion of the cumulative tables (its faces fall on the tables' edges exactly)."""
    sub = sub or max(2, math.ceil(50 * params.dx / params.h))    # fine spacing under h / 50
    m, C = _cumulative_tables(params, sub)
    K = C.shape[1] - 1
    idx = []
    margin = params.field_margin
    for n in params.field_grid:                     # lo and hi offsets of the box per cell
        i = np.arange(n) - margin                   # centre (i + 1/2) dx; faces at 0 and n_dom dx
        n_dom = n - 2 * margin
        lo = np.clip(-i - 1 + m + 1, 0, K)          # offset -(i + 1/2) dx = e_j for j = m - i
        hi = np.clip(n_dom - i - 1 + m + 1, 0, K)   # offset (n_dom - i - 1/2) dx
        idx.append((lo, hi))
    (xl, xh), (yl, yh), (zl, zh) = idx
    if floor_only:                                  # the liquid is all of y > 0: solid y < 0 only
        xl, zl, yh = 0 * xl, 0 * zl, np.full_like(yh, K)
        xh, zh = np.full_like(xh, K), np.full_like(zh, K)
    full = C[:, K, K, K]
    box = np.zeros((5, len(zl), len(yl), len(xl)))
    for bits in range(8):
        ix = xh if bits & 1 else xl
        iy = yh if bits & 2 else yl
        iz = zh if bits & 4 else zl
        sign = (-1) ** (3 - bin(bits).count("1"))
        box += sign * C[:, ix[None, None, :], iy[None, :, None], iz[:, None, None]]
    return full[:, None, None, None] - box


def _wall_area(params, field):
    """A_w = 2 (|G_x| + |G_y| + |G_z|) / rho_0: the area of the walls per unit volume as
    the kernel spreads it, for the skin friction. Over a plane face |G_n| = rho_0 integral
    of W over the plane, which integrates to 1/2 through the liquid's depth, so A_w
    integrates to 1 and sum_i (m / rho_i) A_w(x_i) is the wall's area. Each face of the
    box adds to one component; the faces of an edge or a corner add up."""
    return 2.0 * np.abs(field[..., 0:3]).sum(axis=-1) / params.rest_density


def cell_centres(params) -> np.ndarray:
    """(nz ny nx, 3) centres of the field grid's cells, in [k, j, i] order."""
    nx, ny, nz = params.field_grid
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return (np.column_stack([i.ravel(), j.ravel(), k.ravel()]) - params.field_margin + 0.5) * params.dx


def solid_cells(params, centres=None) -> np.ndarray:
    """(nz, ny, nx) bool: the field margin's cells beyond the box's faces, the box's frozen
    liquid with `wall_force = "solid"` (wall_field adds the cells inside obstacles)."""
    c = cell_centres(params) if centres is None else centres
    nx, ny, nz = params.field_grid
    return ((c < 0) | (c > np.asarray(params.domain))).any(axis=1).reshape(nz, ny, nx)


def wall_field(params, obstacles=()) -> np.ndarray:
    """(nz, ny, nx, 6) at the field grid's cell centres (margin included):
    [0:3] = G (the box's half of it with wall_force = "solid"), [3] = D_w, [4] = L_w,
    [5] = 1 in a solid cell (solid_cells less those an obstacle's field reaches, and the cells
    inside an obstacle), else 0."""
    box = np.moveaxis(_box_field(params), 0, -1)                       # [z, y, x, channel]
    out = np.zeros(box.shape[:3] + (6,))
    out[..., :5] = box
    no_slip = np.moveaxis(_box_field(params, floor_only=True), 0, -1) if params.no_slip == "floor" else box
    out[..., 4] = _wall_area(params, no_slip) if params.skin_friction > 0 else no_slip[..., 4]
    centres = cell_centres(params)
    if params.wall_layers:
        layer_correction(params, out, centres)
    if params.wall_force == "solid":
        out[..., 0:3] *= 0.5                        # the box's energy-consistent half
    out[..., 5] = solid_cells(params, centres)
    if obstacles:
        owner = inside_owner(params, obstacles, centres)
        extra = obstacle_field(params, obstacles, centres, owner).reshape(box.shape)
        if params.wall_force == "solid":
            extra[..., 0:3] *= 0.5                  # the obstacles' too: their cells make up the rest
        if params.no_slip == "floor":
            extra[..., 4] = 0.0                     # friction on the box's floor alone
        elif params.skin_friction > 0:
            extra[..., 4] = _wall_area(params, extra)
        out[..., :5] += extra
        # a margin cell an obstacle's half-space reaches (under a cup's base) would count solid
        # there that is not: it is left out; the cells inside an obstacle are solid cells
        out[..., 5] = np.maximum(out[..., 5] * (extra[..., 3] == 0.0), (owner >= 0).reshape(box.shape[:3]))
    return out
