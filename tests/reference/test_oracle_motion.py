"""The float64 oracle's motion (glsph/reference/motion.py): collisions with obstacles and
the box, the integrators, emission and whole steps, against hand-worked values."""
import math

import numpy as np
import pytest

from glsph.reference import oracle
from glsph.model.obstacles import Annulus
from tests.helpers import plain_params


# ---------------------------------------------------------------- collisions

E = 0.5


def collide1(x, v, obstacles=(), params=None):
    params = params or plain_params(n=16, h=0.2, restitution=E)
    xs, vs = oracle.collide(np.array([x], float), np.array([v], float), params, obstacles)
    return xs[0], vs[0]


WALL = Annulus((0.5, 0.5), r_in=0.25, r_out=0.375, y0=0.125, y1=0.625)


@pytest.mark.parametrize("x, v, x_want, v_want", [
    # top face: depth 0.025 beats outer/inner 0.0625; vy -2 reflected to +1
    ((0.8125, 0.6, 0.5), (0.1, -2.0, 0.3), (0.8125, 0.625, 0.5), (0.1, 1.0, 0.3)),
    # top face, moving out already: only the position changes
    ((0.8125, 0.6, 0.5), (0.1, 1.0, 0.3), (0.8125, 0.625, 0.5), (0.1, 1.0, 0.3)),
    # bottom face
    ((0.5, 0.15, 0.8125), (0.0, 2.0, 0.0), (0.5, 0.125, 0.8125), (0.0, -1.0, 0.0)),
    # outer face at rho = 0.36 in direction (0.6, 0, 0.8): v.n = -0.6
    ((0.716, 0.4, 0.788), (-1.0, 0.0, 0.0), (0.725, 0.4, 0.8), (-0.46, 0.0, 0.72)),
    # inner face at rho = 0.26 in direction -z: normal +z
    ((0.5, 0.4, 0.24), (0.0, 0.0, -1.0), (0.5, 0.4, 0.25), (0.0, 0.0, 0.5)),
    # inner face at rho = 0.26 in direction (0.6, 0, -0.8): normal (-0.6, 0, 0.8), v.n = -0.6
    ((0.656, 0.4, 0.292), (1.0, 0.0, 0.0), (0.65, 0.4, 0.3), (0.46, 0.0, 0.72)),
    # not strictly inside: in the hole, on the inner face, on the top face, outside
    ((0.5, 0.4, 0.4), (0.0, -1.0, 0.0), (0.5, 0.4, 0.4), (0.0, -1.0, 0.0)),
    ((0.75, 0.4, 0.5), (1.0, 0.0, 0.0), (0.75, 0.4, 0.5), (1.0, 0.0, 0.0)),
    ((0.8125, 0.625, 0.5), (0.0, -1.0, 0.0), (0.8125, 0.625, 0.5), (0.0, -1.0, 0.0)),
    ((0.95, 0.4, 0.5), (-1.0, 0.0, 0.0), (0.95, 0.4, 0.5), (-1.0, 0.0, 0.0)),
])
def test_collide_annulus_faces(x, v, x_want, v_want):
    xs, vs = collide1(x, v, [WALL])
    np.testing.assert_allclose(xs, x_want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(vs, v_want, rtol=1e-13, atol=1e-15)


def test_collide_disc_on_axis_and_ties():
    disc = Annulus((0.5, 0.5), r_in=0.0, r_out=0.125, y0=0.0, y1=0.5)
    # rho = 0: outer face (0.125 < 0.25) in the +x direction
    xs, vs = collide1((0.5, 0.25, 0.5), (-1.0, 0.0, 0.5), [disc])
    np.testing.assert_allclose(xs, (0.625, 0.25, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.5, 0.0, 0.5), rtol=1e-15)
    # off axis, top face; no inner face in a disc even close to the axis
    xs, vs = collide1((0.501, 0.49, 0.5), (0.0, -1.0, 0.0), [disc])
    np.testing.assert_allclose(xs, (0.501, 0.5, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, 0.5, 0.0), rtol=1e-15)
    # tie between top and bottom (0.25 each, exact): the first in the order, top, wins
    wide = Annulus((0.5, 0.5), r_in=0.0, r_out=0.5, y0=0.0, y1=0.5)
    xs, vs = collide1((0.5, 0.25, 0.5), (0.0, 0.0, 0.0), [wide])
    np.testing.assert_allclose(xs, (0.5, 0.5, 0.5), rtol=1e-15)


def test_collide_order_obstacles_then_box():
    a1 = Annulus((0.5, 0.5), 0.0, 0.25, 0.5, 0.6)
    a2 = Annulus((0.5, 0.5), 0.0, 0.25, 0.55, 0.7)
    # a1 first: top of a1 (y 0.6, vy -1 -> 0.5), now inside a2: its bottom (y 0.55, vy 0.5 -> -0.25)
    xs, vs = collide1((0.5, 0.58, 0.6), (0.0, -1.0, 0.0), [a1, a2])
    np.testing.assert_allclose(xs, (0.5, 0.55, 0.6), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, -0.25, 0.0), rtol=1e-15)
    # a2 first: bottom of a2 (moving away, v kept), then inside a1: its top wins (vy -1 -> 0.5)
    xs, vs = collide1((0.5, 0.58, 0.6), (0.0, -1.0, 0.0), [a2, a1])
    np.testing.assert_allclose(xs, (0.5, 0.6, 0.6), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, 0.5, 0.0), rtol=1e-15)
    # an obstacle pushing past the wall: the box comes after and clamps it back
    post = Annulus((0.9, 0.5), 0.0, 0.25, 0.0, 1.0)
    xs, vs = collide1((0.95, 0.5, 0.5), (-1.0, 0.0, 0.0), [post])
    np.testing.assert_allclose(xs, (1.0, 0.5, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (-0.25, 0.0, 0.0), rtol=1e-15)


@pytest.mark.parametrize("x, v, x_want, v_want", [
    ((-0.1, 0.25, 2.5), (-1.0, 2.0, 3.0), (0.0, 0.25, 2.0), (0.5, 2.0, -1.5)),
    ((1.5, -0.5, 1.0), (2.0, -4.0, 0.0), (1.0, 0.0, 1.0), (-1.0, 2.0, 0.0)),
    ((0.5, 0.6, -1.0), (0.0, -1.0, 1.0), (0.5, 0.5, 0.0), (0.0, -1.0, 1.0)),   # already moving back in
    ((-0.1, -0.2, -0.3), (-1.0, -1.0, -1.0), (0.0, 0.0, 0.0), (0.5, 0.5, 0.5)),  # corners
    ((1.1, 0.6, 2.1), (1.0, 1.0, 1.0), (1.0, 0.5, 2.0), (-0.5, -0.5, -0.5)),
    ((0.0, 0.5, 2.0), (-1.0, 1.0, 1.0), (0.0, 0.5, 2.0), (-1.0, 1.0, 1.0)),     # on the faces: nothing
])
def test_collide_box(x, v, x_want, v_want):
    p = plain_params(grid=(16, 8, 32), domain=(1.0, 0.5, 2.0), h=0.2, restitution=E)
    xs, vs = collide1(x, v, params=p)
    np.testing.assert_array_equal(xs, x_want)
    np.testing.assert_array_equal(vs, v_want)


# ---------------------------------------------------------------- integration

def test_symplectic_euler_constant_acceleration():
    p = plain_params(n=16, h=0.2, dt=0.01)
    x, v = np.array([[0.5, 0.5, 0.5]]), np.array([[0.5, 1.0, 0.0]])
    a = np.array([[0.0, -10.0, 3.0]])
    x1, v1, al = oracle.integrate(x, v, [True], a, p)
    np.testing.assert_allclose(v1, [[0.5, 0.9, 0.03]], rtol=1e-14)
    np.testing.assert_allclose(x1, [[0.505, 0.509, 0.5003]], rtol=1e-14)
    assert al.tolist() == [True]
    for _ in range(9):
        x1, v1, _ = oracle.integrate(x1, v1, [True], a, p)
    # x_n = x0 + n dt v0 + dt^2 a n (n + 1) / 2, v_n = v0 + n dt a
    np.testing.assert_allclose(x1, x + 0.1 * v + 1e-4 * a * 55, rtol=1e-13)
    np.testing.assert_allclose(v1, v + 0.1 * a, rtol=1e-13, atol=1e-14)


def test_verlet_first_step_and_after():
    p = plain_params(n=16, h=0.2, dt=0.01, integrator="verlet")
    x0, v0 = np.array([[0.5, 0.5, 0.5]]), np.array([[0.5, 1.0, 0.0]])
    a = np.array([[0.0, -10.0, 3.0]])
    x1, v1, _ = oracle.integrate(x0, v0, [True], a, p)          # x_prev = x - dt v
    np.testing.assert_allclose(x1, [[0.505, 0.509, 0.5003]], rtol=1e-14)   # x + dt v + dt^2 a
    np.testing.assert_allclose(v1, [[0.5, 0.9, 0.03]], rtol=1e-12)         # (x' - x)/dt
    xs = [x0, x1]
    for _ in range(9):
        xn, vn, _ = oracle.integrate(xs[-1], v1, [True], a, p, prev_positions=xs[-2])
        xs.append(xn)
    # constant a: the same closed form as above
    np.testing.assert_allclose(xs[-1], x0 + 0.1 * v0 + 1e-4 * a * 55, rtol=1e-12)
    np.testing.assert_allclose(vn, v0 + 0.1 * a, rtol=1e-9)
    # (N, 4) previous state: a particle not alive there takes the first-step rule
    x = np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    v = np.array([[0.5, 1.0, 0.0], [0.5, 1.0, 0.0]])
    prev = np.array([[0.5, 0.5, 0.5, 1.0], [0.1, 0.1, 0.1, 0.0]])
    xn, vn, _ = oracle.integrate(x, v, [True, True], np.zeros((2, 3)), p, prev_positions=prev)
    np.testing.assert_allclose(xn, [[0.5, 0.5, 0.5], [0.505, 0.51, 0.5]], rtol=1e-14)
    np.testing.assert_allclose(vn, [[0, 0, 0], [0.5, 1.0, 0.0]], rtol=1e-12, atol=1e-12)


def test_verlet_collision_uses_the_position_velocity():
    p = plain_params(n=16, h=0.2, dt=0.01, integrator="verlet", restitution=E)
    x, v = np.array([[0.5, 0.001, 0.5]]), np.array([[0.0, -1.0, 0.0]])
    xn, vn, _ = oracle.integrate(x, v, [True], np.zeros((1, 3)), p)   # x' y = -0.009
    np.testing.assert_allclose(xn, [[0.5, 0.0, 0.5]], atol=1e-15)
    np.testing.assert_allclose(vn, [[0.0, 0.5, 0.0]], rtol=1e-12)


def test_emission_and_inactive_particles():
    p = plain_params(n=16, h=0.2, dt=0.01)
    x = np.array([[0.5, 0.5, 0.5], [0.2, 0.3, 0.4], [0.6, 0.7, 0.8], [0.1, 0.1, 0.1]])
    v = np.array([[1.0, 0.0, 0.0], [0.0, -3.0, 0.0], [0.0, 0.0, 2.0], [1.0, 1.0, 1.0]])
    a = np.full((4, 3), 100.0)
    emit = np.array([0.0, 0.005, 0.01, 0.5])     # 0.01 <= t + dt exactly: emitted
    xn, vn, al = oracle.integrate(x, v, [True, False, False, False], a, p, time=0.0, emit_times=emit)
    assert al.tolist() == [True, True, True, False]
    np.testing.assert_allclose(xn[0], [0.5 + 0.01 * 2.0, 0.5 + 0.01 * 1.0, 0.5 + 0.01 * 1.0], rtol=1e-14)
    np.testing.assert_array_equal(xn[1:], x[1:])     # emitted or not, not integrated this step
    np.testing.assert_array_equal(vn[1:], v[1:])
    # the next step moves the emitted ones; the last is due at 0.5
    xn2, _, al2 = oracle.integrate(xn, vn, al, a, p, time=0.01, emit_times=emit)
    assert al2.tolist() == [True, True, True, False]
    assert not np.allclose(xn2[1], x[1]) and np.array_equal(xn2[3], x[3])
    _, _, al3 = oracle.integrate(x, v, [True, False, False, False], a, p, time=0.49, emit_times=emit)
    assert al3.tolist() == [True, True, True, True]


def test_step_single_particle_free_fall_and_density():
    p = plain_params(n=16, h=0.2, dt=0.01, mass=0.01, self_correction=True)
    x = np.array([[0.4, 0.6, 0.5], [0.9, 0.9, 0.9]])
    v = np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    W0 = 315 / (64 * math.pi * 0.2 ** 3)
    for direct in (True, False):
        out = oracle.step(x, v, [True, False], p, emit_times=[0.0, 0.005], direct=direct)
        np.testing.assert_allclose(out["velocity"][0], [0.1, -0.0981, 0.0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out["position"][0], [0.401, 0.6 - 0.000981, 0.5], rtol=1e-9)
        assert out["density"][0] == pytest.approx(0.01 * W0, rel=1e-12)
        assert out["density"][1] == 0.0 and out["alive"].tolist() == [True, True]
        np.testing.assert_array_equal(out["position"][1], x[1])
