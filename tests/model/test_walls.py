"""The static wall field against a brute-force quadrature written here.

D_w, G and L_w at field cells next to a floor, an edge, a corner (three planes),
in the field's margin, and by the cup's floor and its annular wall, against the
kernels summed by the midpoint rule over the solid within h of the cell: a cube
of Q^3 points around it, the solid tested point by point. Nothing of
glsph.model.walls is used but the field itself. Field cell (i, j, k) has its centre at
((i, j, k) - M + 0.5) dx, M = FIELD_MARGIN of the default sampling (walls without the solid:
the least margin).
The solid is the continuum here (wall_layers = False); tests/model/test_wall_layers.py
checks the layers' correction on top of it.
"""
import numpy as np
import pytest

from glsph import ParameterError, Params
from glsph.model.kernels import kernel_constants
from glsph.model.obstacles import cup
from glsph.model.params import FIELD_MARGIN
from glsph.model.walls import wall_field

Q = 128          # quadrature points per axis across 2h
M = FIELD_MARGIN[Params().sampling]


def kernels(p, u):
    """grad W(x - y) (times rho_0), rho_0 W and lapl W_visc at u = y - x, W the density kernel
    (poly6, or Wendland C2: 21/(2 pi h^3) (1 - q)^4 (1 + 4q), q = r/h)."""
    kc, h = kernel_constants(p.h), p.h
    r = np.sqrt(np.sum(u * u, axis=-1))
    inside = r < h
    q = r / h
    wendland = 21 / (2 * np.pi * h ** 3) * (1 - q) ** 4 * (1 + 4 * q)
    if p.density_kernel == "poly6":
        factor = kc.poly6_grad * (h * h - r * r) ** 2
    else:       # Wendland's gradient, dW/dr / r = 21/(2 pi h^3) (-20 q (1 - q)^3 / h) / r
        factor = -210 / (np.pi * h ** 5) * (1 - q) ** 3
    grad = -np.where(inside, factor, 0.0)[..., None] * u * p.rest_density
    poly6 = kc.poly6 * (h * h - r * r) ** 3
    density = np.where(inside, wendland if p.density_kernel == "wendland" else poly6, 0.0) * p.rest_density
    lapl = np.where(inside, kc.visc_lapl * (h - r), 0.0)
    return grad, density, lapl


def quadrature(p, x, solid):
    """(G, D_w, L_w) at x: the midpoint rule on Q^3 points over [x - h, x + h]^3."""
    s = 2 * p.h / Q
    axis = -p.h + (np.arange(Q) + 0.5) * s
    G, D, L = np.zeros(3), 0.0, 0.0
    for ux in axis:                               # slab by slab: bounded memory
        u = np.stack(np.meshgrid([ux], axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        keep = solid(x + u)
        grad, density, lapl = kernels(p, u[keep])
        G += grad.sum(axis=0)
        D += density.sum()
        L += lapl.sum()
    return G * s ** 3, D * s ** 3, L * s ** 3


def outside_box(p):
    L = np.asarray(p.domain)
    return lambda y: ((y < 0) | (y > L)).any(axis=1)


def centre(p, cell):
    return (np.asarray(cell, float) - M + 0.5) * p.dx


def check(p, W, cell, solid, scale):
    """The field at `cell` (i, j, k) against the quadrature: within 2% of the value, or of
    2% of the value at the wall (`scale`, per channel) where the value itself is small."""
    G, D, L = quadrature(p, centre(p, cell), solid)
    i, j, k = cell
    got = W[k, j, i]
    for name, want, have, ref in (("D_w", D, got[3], scale[0]), ("L_w", L, got[4], scale[2])):
        assert abs(have - want) <= 0.02 * max(abs(want), 0.1 * ref), (name, cell, have, want)
    err = np.linalg.norm(got[:3] - G)
    assert err <= 0.02 * max(np.linalg.norm(G), 0.1 * scale[1]), ("G", cell, got[:3], G)


def wall_scale(p):
    """D_w, |G| and L_w at the first cell above the box's floor, in the middle of it."""
    W, c = wall_field(p), p.grid[0] // 2 + M
    return W[c, M, c, 3], abs(W[c, M, c, 1]), W[c, M, c, 4]


@pytest.mark.parametrize("density", ["poly6", "wendland"])
def test_box_floor_edge_corner_and_margin_match_the_quadrature(density):
    p = Params.create(n=32, h=0.2, walls=True, wall_layers=False, wall_force="gradient", density_kernel=density)
    W = wall_field(p)
    scale = wall_scale(p)
    solid = outside_box(p)
    c = 16 + M
    cells = [(c, M + j, c) for j in (-1, 0, 1, 3)]                    # floor, one cell in the margin
    cells += [(M, M + 1, c), (M - 1, M, c)]                           # the edge x = y = 0
    cells += [(M, M, M), (M + 1, M, M + 2), (M - 1, M - 1, M + 1)]    # the corner x = y = z = 0
    cells += [(M + 33 - 1, M + 32 - 2, M + 32 - 1)]                   # the far corner
    for cell in cells:
        check(p, W, cell, solid, scale)
    assert np.abs(W[c, c, c]).max() < 1e-9, "no wall within h of the centre"


@pytest.mark.parametrize("density", ["poly6", "wendland"])
def test_cup_floor_and_wall_match_the_quadrature(density):
    """The cup (wall 0.06 thick, h = 0.2): a wall thinner than h counts as solid all the
    way behind its face (a liquid inside the cup sees no air through it), so the
    solid for a cell inside is the box's outside, the base and everything beyond
    the inner face up to the rim."""
    p = Params.create(n=32, h=0.2, walls=True, wall_layers=False, wall_force="gradient", density_kernel=density)
    wall, base = cup()
    W = wall_field(p, (wall, base))
    scale = wall_scale(p)
    box = outside_box(p)
    cx, cz = wall.center

    def solid(y):
        rho = np.hypot(y[:, 0] - cx, y[:, 2] - cz)
        beyond_wall = (rho > wall.r_in) & (y[:, 1] < wall.y1)
        return box(y) | beyond_wall | ((rho < base.r_out) & (y[:, 1] < base.y1))

    c = 16 + M                                   # x = z = 0.516, 0.016 off the axis
    j_base = M + int(round(base.y1 / p.dx))      # first cell above the base's top
    cells = [(c, j_base, c), (c, j_base + 2, c)]                      # the cup's floor
    i_wall = M + int((cx + wall.r_in) / p.dx) - 1                     # last cell inside the wall
    j_mid = M + int(0.3 / p.dx)                                       # more than h from base and rim
    cells += [(i_wall, j_mid, c), (i_wall - 2, j_mid, c)]             # the annular wall
    # the inner corner, wall on base: the solid behind both faces must count once (it
    # counted twice before: +13% to +22% in D_w, 37-59% in G); one ring of cells off the
    # x axis as well, where G's radial part has both x and z components
    cells += [(i_wall, j_base, c), (i_wall - 1, j_base + 1, c), (i_wall - 3, j_base, c), (i_wall, j_base + 3, c)]
    r45 = (wall.r_in - 0.6 * p.dx) / np.sqrt(2)
    cells += [(M + int((cx + r45) / p.dx), j_base, M + int((cz + r45) / p.dx))]
    for cell in cells:
        check(p, W, cell, solid, scale)


@pytest.mark.parametrize("h_cells, sampling, margin", [(2.0, "cubic", 2), (2.0, "cubic6", 4), (3.2, "cubic", 4),
                                                       (4.0, "cubic6", 4), (6.4, "cubic6", 8)])
def test_the_frozen_solid_is_as_deep_as_a_kernel_reaches(h_cells, sampling, margin):
    """With wall_force = "solid" every cell within h of a point in the box that lies
    beyond a face is a solid cell of the field grid: the margin is the smallest even
    number of cells >= h / dx, and at least the sampling's own (FIELD_MARGIN: 2 for Catmull-Rom,
    4 for the six-point stencil); without the solid it stays FIELD_MARGIN."""
    p = Params.create(grid=(16, 16, 16), domain=(1.0, 1.0, 1.0), h=h_cells / 16, walls=True,
                      wall_force="solid", sampling=sampling)
    assert p.field_margin == margin
    assert p.replace(wall_force="gradient").field_margin == FIELD_MARGIN[sampling]
    W = wall_field(p)
    centres = (np.indices(p.field_grid[::-1]).reshape(3, -1)[::-1].T - margin + 0.5) * p.dx
    outside = ((centres < 0) | (centres > 1.0)).any(axis=1)
    assert np.array_equal(W[..., 5].reshape(-1) > 0, outside)
    # the solid below the floor's middle reaches h down
    depth = np.sum(W[8 + margin, :margin, 8 + margin, 5] > 0) * p.dx
    assert depth >= p.h


def test_solid_walls_push_with_half_of_every_walls_gradient():
    """With wall_force = "solid" the box's and the obstacles' G are both half of grad D_w,
    the energy-consistent half of Müller's pair form; D_w and L_w are the gradient walls'."""
    p = Params.create(n=32, h=0.2, walls=True, wall_layers=False, wall_force="gradient", density_kernel="wendland")
    full = wall_field(p, cup())
    q = p.replace(wall_force="solid")
    half = wall_field(q, cup())
    o = q.field_margin - p.field_margin                    # the same cell centres on both grids
    inner = half[o:-o, o:-o, o:-o]
    np.testing.assert_allclose(inner[..., 3:5], full[..., 3:5], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(inner[..., 0:3], 0.5 * full[..., 0:3], rtol=1e-12, atol=1e-12)
    assert np.abs(full[..., 0:3]).max() > 0


def test_the_retired_wall_choices_are_refused_by_name():
    """The mirror wall force (it fed energy into a liquid at rest) and the solid cell's mass
    (the frozen solid is liquid at rest density, M = rho_0 dx^3) are gone: asking for either
    names the parameter, not a crash further on."""
    with pytest.raises(ParameterError, match=r"^wall_force = 'mirror': expected one of 'gradient', 'solid'$"):
        Params(wall_force="mirror")
    with pytest.raises(ParameterError, match=r"unknown parameter\(s\) \['solid_mass'\]"):
        Params.create(solid_mass=1.0)
    p = Params.create(n=32, rest_density=2.0)
    assert p.solid_cell_mass == pytest.approx(2.0 * p.dx ** 3, rel=1e-15)


@pytest.mark.parametrize("density", ["poly6", "wendland"])
def test_inside_a_thin_wall_each_cell_carries_its_nearest_faces_push(density):
    """A particle's cubic stencil by the cup's inner face reaches two cells into its wall (0.06
    thick, 3.8 cells here), so those cells hold the nearest open face's field continued into
    the solid: G along that face's normal, no vertical part at mid height (the full push
    straight up that such cells held drove the liquid up the wall and over the rim), and D_w
    and G continuous across the face (within what one cell of the profile's slope allows)."""
    p = Params.create(n=64, h=0.1, walls=True, wall_layers=False, wall_force="gradient", density_kernel=density)
    wall, base = cup()
    W = wall_field(p, (wall, base))
    c = 32 + M                                                     # z = 0.508, by the x axis
    j = M + int(0.3 / p.dx)                                        # mid height, h from base and rim
    x = (np.arange(p.field_grid[0]) - M + 0.5) * p.dx
    r = np.abs(x - wall.center[0])
    row = W[c, j]
    inner = (x < wall.center[0]) & (r > wall.r_in) & (r < wall.r_out)      # inside the wall, x < 0.5
    assert inner.sum() >= 3
    nearer_inner = inner & (r - wall.r_in < wall.r_out - r)
    nearer_outer = inner & ~nearer_inner
    # G = grad D_w points into the solid from its face: at x < 0.5, -x from the inner face
    # (the solid lies away from the axis) and +x from the outer one
    assert (row[nearer_inner, 0] < 0).all() and (row[nearer_outer, 0] > 0).all()
    assert np.abs(row[inner, 1]).max() < 1e-6 * np.abs(row[inner, 0]).max()
    # D_w inside is more than half (solid beyond the face) and less than the whole
    assert ((row[inner, 3] > 0.5 * p.rest_density) & (row[inner, 3] < p.rest_density)).all()
    # continuity across the inner face: the last liquid cell and the first solid cell differ
    # by about one cell's slope of the profile, not by a jump
    liquid = np.flatnonzero((x < wall.center[0]) & (r < wall.r_in))[0]        # the first in the cup
    solid = liquid - 1
    slope = np.abs(row[liquid, 3] - row[liquid + 1, 3])
    assert abs(row[solid, 3] - row[liquid, 3]) < 3 * slope
    assert abs(row[solid, 0] - row[liquid, 0]) < 0.35 * abs(row[liquid, 0])
