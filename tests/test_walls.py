"""The static wall field against integrals worked out by hand.

Above an infinite floor at height y the solid's density is
rho_0 int_y^h (pi/4) poly6 (h^2 - z^2)^4 dz (poly6 integrated over a plane at
distance z), and by the divergence theorem G_y = -int_plane W_spiky dA with
W_spiky = 15/(pi h^6) (h - r)^3; both are 1-D integrals done here by the
trapezoid rule, independent of the FFT in glsph.walls.
"""
import numpy as np
import pytest

from glsph import Params
from glsph.kernels import kernel_constants
from glsph.obstacles import Annulus
from glsph.walls import wall_field


def floor_values(p, y):
    kc, h = kernel_constants(p.h), p.h
    z = np.linspace(y, h, 20001)
    density = p.rest_density * np.trapezoid(np.pi / 4 * kc.poly6 * (h * h - z * z) ** 4, z)
    rho = np.linspace(0, np.sqrt(h * h - y * y), 20001)
    r = np.sqrt(rho ** 2 + y * y)
    gy = -np.trapezoid(15 / (np.pi * h ** 6) * (h - r) ** 3 * 2 * np.pi * rho, rho)
    return density, gy


@pytest.mark.parametrize("n", [32, 64])
def test_floor_matches_the_half_space_integrals(n):
    p = Params.create(n=n, h=0.2, rest_density=1.0)
    W = wall_field(p)
    c = n // 2
    for j in (0, 1, 3):
        density, gy = floor_values(p, (j + 0.5) * p.dx)
        assert W[c, j, c, 3] == pytest.approx(density, rel=0.02, abs=1e-3)
        assert W[c, j, c, 1] == pytest.approx(gy, rel=0.02, abs=1e-2)
        assert abs(W[c, j, c, 0]) < 1e-9 and abs(W[c, j, c, 2]) < 1e-9
    assert np.abs(W[c, c, c]).max() < 1e-9, "no wall within h of the centre"
    assert W[0, 0, 0, 3] > W[c, 0, c, 3], "a corner has more solid around it than a face"


def test_obstacles_count_as_solid():
    p = Params.create(n=32, h=0.2)
    disc = Annulus((0.5, 0.5), 0.0, 0.2, 0.4, 0.5)
    plain, with_disc = wall_field(p), wall_field(p, (disc,))
    k, j, i = 16, int(0.55 / p.dx), 16          # just above the disc, in the middle
    assert plain[k, j, i, 3] < 1e-9 < with_disc[k, j, i, 3]
    assert with_disc[k, j, i, 1] < 0, "G points into the solid below"
