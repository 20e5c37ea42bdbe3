"""The solid cells' pressure (wall_force = "solid", glsph.reference.solid) is the exact
gradient of their energy E = M sum_c u(D[c]): a_i = -(1/m) dE/dx_i, checked by central
differences on particles resting near a floor and a corner (a sign or factor error in
the force fails it); the sampled twin (the GPU's path) agrees with the direct sum to the
sampling's error."""
import numpy as np

from glsph.model.walls import wall_field
from glsph.reference import oracle
from glsph.reference.sph import internal_energy
from tests.helpers import cloud_params


def _setup(rng):
    p = cloud_params(n=32, walls=True, wall_force="solid", clamp_pressure=True, pressure_kernel="poly6")
    x = rng.uniform(0.0, 0.12, (60, 3))
    x[:, 0] += 0.4                       # on the floor, against the z = 0 wall
    return p, x, wall_field(p)


def _energy(x, walls, p):
    D = oracle.density(x, None, p) + walls[..., 3]
    on = walls[..., 5] > 0
    return p.rest_density * p.dx ** 3 * internal_energy(D[on], p).sum()       # M = rho_0 dx^3


def test_solid_force_is_the_gradient_of_the_solid_energy(rng):
    p, x, walls = _setup(rng)
    D = oracle.density(x, None, p) + walls[..., 3]
    acc = oracle.solid_force(D, walls, x, np.ones(len(x)), p)       # rho = 1: the acceleration
    assert np.abs(acc).max() > 1.0, "the solid pushes (test setup)"
    eps = 1e-6
    for i in (0, 7, 23):
        for a in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, a] += eps
            xm[i, a] -= eps
            want = -(_energy(xp, walls, p) - _energy(xm, walls, p)) / (2 * eps) / p.mass
            assert abs(acc[i, a] - want) < 1e-5 * np.abs(acc).max() + 1e-9, (i, a, acc[i, a], want)


def test_sampled_solid_force_follows_the_direct_sum(rng):
    """The GPU's path samples the solid field (cubic) instead of summing at the particle:
    within 2% of the force's largest value on this state."""
    p, x, walls = _setup(rng)
    D = oracle.density(x, None, p) + walls[..., 3]
    rho = np.full(len(x), 1.3)
    exact = oracle.solid_force(D, walls, x, rho, p)
    sampled = oracle.solid_force(D, walls, x, rho, p, exact=False)
    err = np.abs(sampled - exact).max() / np.abs(exact).max()
    assert err < 0.02, err
