"""`wall_layers`: the box's solid as layers of the particles' spacing.

A lattice standing half a spacing off the faces, walls on, read by the direct
sums (no grid): with the continuum wall the layer next to a face reads 3.2% over
the interior (the solid's integral is exact, the liquid's own sum through the
depth is a midpoint rule); with the layers it reads what the interior reads,
to the in-plane lattice's error (measured +0.7% and -0.7% for the first two
layers). The correction is the layers' density less the continuum's along each
face's normal, G takes its gradient (half of it with the solid walls, as the
box's G), and it vanishes a kernel radius from every face.
"""
import numpy as np
import pytest

from glsph import ParameterError, Params
from glsph.model.wall_layers import layer_profile
from glsph.model import obstacles
from glsph.model.walls import cell_centres, wall_field
from glsph.reference import baseline

S = 0.1 / 12                      # 12 particles across a box 0.1 wide, h = 2.4 spacings = 3.2 cells


def params(**more):
    return Params(grid=(16, 16, 16), domain=(0.1, 0.1, 0.1), h=2.4 * S, mass=S ** 3, rest_density=1.0,
                  walls=True, wall_force="solid", density_kernel="wendland", pressure_kernel="wendland", **more)


def lattice_layers(p):
    """rho_i by the direct sums on the 12^3 lattice: the mean over the particles one face
    away (index 0 along x, 4-7 along y and z), the second layer, and the interior (4-7)."""
    i = np.arange(12)
    x = np.stack(np.meshgrid(i, i, i, indexing="ij"), -1).reshape(-1, 3)
    rho = baseline.evaluate((x + 0.5) * S, np.zeros((len(x), 3)), p, walls=wall_field(p))["density"]
    mid = lambda a: (x[:, a] >= 4) & (x[:, a] <= 7)                  # noqa: E731
    inner = mid(0) & mid(1) & mid(2)
    return [rho[(x[:, 0] == k) & mid(1) & mid(2)].mean() for k in (0, 1)] + [rho[inner].mean()]


def test_the_layers_make_a_lattice_read_at_a_face_what_it_reads_inside():
    first, second, inner = lattice_layers(params(wall_layers=False))
    assert first / inner - 1 > 0.02                  # the continuum: 3.2% over
    first, second, inner = lattice_layers(params())
    assert abs(first / inner - 1) < 0.01 and abs(second / inner - 1) < 0.01


def test_the_correction_is_the_layers_less_the_continuum_and_g_its_gradient():
    p, q = params(wall_layers=False), params()
    d = wall_field(q) - wall_field(p)
    c = cell_centres(p).reshape(d.shape[:3] + (3,))
    L = np.asarray(p.domain)
    far = (np.minimum(c, L - c) > p.h).all(axis=-1)
    assert far.any() and np.abs(d[far][:, :4]).max() < 1e-12
    # a row along x through the middle of the box: only the x faces are within h
    row = d[d.shape[0] // 2, d.shape[1] // 2]
    xs = c[d.shape[0] // 2, d.shape[1] // 2, :, 0]
    near = xs < p.h
    expect = layer_profile(p, xs[near]) + layer_profile(p, L[0] - xs[near])
    np.testing.assert_allclose(row[near, 3], expect, atol=1e-5 * p.rest_density)   # tabulated, interpolated
    eps = 1e-6
    slope = (layer_profile(p, xs[near] + eps) - layer_profile(p, xs[near] - eps)) / (2 * eps)
    np.testing.assert_allclose(row[near, 0], 0.5 * slope, rtol=0.02, atol=1e-3 * np.abs(slope).max())
    assert np.abs(row[:, 4:]).max() == 0.0           # the viscosity's and the solid's channels are not touched
    assert layer_profile(p, np.array([0.5 * S]))[0] < 0   # the continuum overcounts the first layer


def test_wall_layers_follow_the_walls_unless_given_and_need_them():
    assert Params().wall_layers and not Params(walls=False).wall_layers
    assert not Params(wall_layers=False).wall_layers
    assert not Params().replace(walls=False).wall_layers
    with pytest.raises(ParameterError, match="wall_layers"):
        Params(walls=False, wall_layers=True)


def test_an_obstacles_face_reads_as_layers_too():
    """A lattice standing half a spacing over a cup's base, no box face within h of it, by
    the direct sums: with the continuum its first layer reads 3% over its third, as at a
    box face; with the layers within 1%. The columns read are further than h from the cup's
    wall."""
    base = dict(grid=(24, 16, 24), domain=(0.15, 0.1, 0.15), h=2.4 * S, mass=S ** 3, rest_density=1.0, walls=True,
                wall_force="solid", density_kernel="wendland", pressure_kernel="wendland")
    cup = obstacles.cup(center=(0.075, 0.075), r_in=0.072, r_out=0.074, height=0.09, base=0.03)
    i, j = np.arange(12), np.arange(5)
    g = np.stack(np.meshgrid(i, j, i, indexing="ij"), -1).reshape(-1, 3)
    x = np.column_stack([0.075 + (g[:, 0] - 5.5) * S, 0.03 + (g[:, 1] + 0.5) * S, 0.075 + (g[:, 2] - 5.5) * S])
    mid = (g[:, 0] >= 4) & (g[:, 0] <= 7) & (g[:, 2] >= 4) & (g[:, 2] <= 7)
    for more, near in (({"wall_layers": False}, lambda r: r > 0.02), ({}, lambda r: abs(r) < 0.01)):
        p = Params(**base, **more)
        rho = baseline.evaluate(x, np.zeros_like(x), p, walls=wall_field(p, cup))["density"]
        assert near(rho[mid & (g[:, 1] == 0)].mean() / rho[mid & (g[:, 1] == 2)].mean() - 1)
