"""The static wall field against integrals worked out by hand.

Above an infinite floor at height y the solid's density is
rho_0 int_y^h (pi/4) poly6 (h^2 - z^2)^4 dz (poly6 integrated over a plane at
distance z), and by the divergence theorem G_y = -int_plane W_p dA with
W_p the pressure kernel (spiky, 15/(pi h^6) (h - r)^3, or Wendland C2); both
are 1-D integrals done here by the trapezoid rule, independent of the FFT in
glsph.walls. Field cell j has its centre at (j - FIELD_MARGIN + 0.5) dx.
"""
import numpy as np
import pytest

from glsph import Params
from glsph.kernels import kernel_constants
from glsph.obstacles import Annulus
from glsph.params import FIELD_MARGIN
from glsph.walls import wall_field


def floor_values(p, y):
    kc, h = kernel_constants(p.h), p.h
    z = np.linspace(y, h, 20001)
    density = p.rest_density * np.trapezoid(np.pi / 4 * kc.poly6 * (h * h - z * z) ** 4, z)
    rho = np.linspace(0, np.sqrt(h * h - y * y), 20001)
    r = np.sqrt(rho ** 2 + y * y)
    if p.pressure_kernel == "wendland":
        q = r / h
        w_p = 21 / (2 * np.pi * h ** 3) * (1 - q) ** 4 * (1 + 4 * q)
    else:
        w_p = 15 / (np.pi * h ** 6) * (h - r) ** 3
    gy = -np.trapezoid(w_p * 2 * np.pi * rho, rho)
    return density, gy


@pytest.mark.parametrize("n,kernel", [(32, "spiky"), (64, "spiky"), (32, "wendland")])
def test_floor_matches_the_half_space_integrals(n, kernel):
    p = Params.create(n=n, h=0.2, rest_density=1.0, pressure_kernel=kernel)
    W = wall_field(p)
    M = FIELD_MARGIN
    c = n // 2 + M
    for j in (0, 1, 3):
        density, gy = floor_values(p, (j + 0.5) * p.dx)
        # the FFT's trapezoid rule on its dx/2 grid converges as dx^2: measured
        # 1.9% (spiky) and 2.6% (Wendland) at 3.5 cells above the floor at 32^3, a
        # quarter of that on a dx/4 grid; 3% bounds it
        assert W[c, j + M, c, 3] == pytest.approx(density, rel=0.03, abs=1e-3)
        assert W[c, j + M, c, 1] == pytest.approx(gy, rel=0.03, abs=1e-2)
        assert abs(W[c, j + M, c, 0]) < 1e-9 and abs(W[c, j + M, c, 2]) < 1e-9
    assert np.abs(W[c, c, c]).max() < 1e-9, "no wall within h of the centre"
    assert W[M, M, M, 3] > W[c, M, c, 3], "a corner has more solid around it than a face"


def test_obstacles_count_as_solid():
    p = Params.create(n=32, h=0.2)
    disc = Annulus((0.5, 0.5), 0.0, 0.2, 0.4, 0.5)
    plain, with_disc = wall_field(p), wall_field(p, (disc,))
    M = FIELD_MARGIN
    k, j, i = 16 + M, int(0.55 / p.dx) + M, 16 + M   # just above the disc, in the middle
    assert plain[k, j, i, 3] < 1e-9 < with_disc[k, j, i, 3]
    assert with_disc[k, j, i, 1] < 0, "G points into the solid below"
