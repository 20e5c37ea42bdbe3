"""Per-particle terms and whole steps on the GPU against the oracle.

Two references: the grid oracle (the same method in float64: tolerances of
float32 rounding) and the direct sums of Müller 2003 (the method's own
discretisation error: tolerances from the measured errors, with margin).
"""
import numpy as np
import pytest

from glsph.reference import oracle
from glsph.model.obstacles import Annulus, cup
from tests.helpers import cloud, cloud_params, make_sim, rel_l2

KEYS = ("density", "pressure_force", "viscosity_force", "surface_force", "acceleration")
# float32 against float64 through the same grid method: sums of hundreds of
# terms with cancellation (pressure) leave a few 1e-5 relative
GRID_TOL = {"density": 1e-5, "pressure_force": 1e-4, "viscosity_force": 2e-4,
            "surface_force": 2e-4, "acceleration": 1e-4}
# grid method against the direct sums, 600-particle cloud, h = 0.2, self
# correction on (without it the own splat's interpolation bias dominates)
DIRECT_TOL = {16: {"density": 0.06, "acceleration": 0.5},
              32: {"density": 0.02, "acceleration": 0.25},
              64: {"density": 0.006, "acceleration": 0.12}}


def compare(got, want, tol, label):
    errors = {k: rel_l2(got[k], want[k]) for k in tol}
    print(f"{label}: " + ", ".join(f"{k} {e:.2e}" for k, e in errors.items()))
    bad = {k: e for k, e in errors.items() if not e < tol[k]}
    assert not bad, f"{label}: relative L2 errors {bad} over tolerances {tol}"
    return errors


@pytest.mark.parametrize("n", [16, 32, 64])
def test_evaluate_matches_grid_and_direct_oracle(ctx, rng, n):
    params = cloud_params(n=n, self_correction=True)
    x, v = cloud(rng)
    got = make_sim(params, x, v).evaluate()
    compare(got, oracle.evaluate_grid(x, v, params), GRID_TOL, f"gpu vs grid oracle n={n}")
    compare(got, oracle.evaluate(x, v, params), DIRECT_TOL[n], f"gpu vs direct n={n}")


@pytest.mark.parametrize("kw", [{}, {"sampling": "hardware"}, {"self_correction": True, "viscosity": 0.0},
                                {"sampling": "cubic"}, {"pressure_kernel": "wendland"},
                                {"density_kernel": "wendland", "pressure_kernel": "wendland"},
                                {"sampling": "cubic", "pressure_kernel": "wendland", "self_correction": False},
                                {"clamp_pressure": True, "surface_tension": 0.0},
                                {"scheme": "paper"}, {"scheme": "paper", "self_correction": False},
                                {"splat_filter": True}, {"splat_filter": True, "scheme": "paper"},
                                {"splat_filter": True, "sampling": "cubic", "density_kernel": "wendland",
                                 "pressure_kernel": "wendland"},
                                {"repulsion": 1e-3}, {"repulsion": 1e-3, "scheme": "paper"},
                                {"repulsion": 1e-3, "density_kernel": "wendland", "pressure_kernel": "wendland",
                                 "clamp_pressure": True}])
def test_evaluate_variants_match_grid_oracle(ctx, rng, kw):
    kw = dict(kw)
    scheme = kw.pop("scheme", "glsph")
    params = cloud_params(n=32, **kw)
    x, v = cloud(rng, 500)
    got = make_sim(params, x, v, scheme=scheme).evaluate()
    tol = GRID_TOL if kw.get("sampling") != "hardware" else {k: 3 * t for k, t in GRID_TOL.items()}
    compare(got, oracle.evaluate_grid(x, v, params, scheme=scheme), tol, f"variant {kw} {scheme}")


def test_one_particle_self_correction(ctx):
    params = cloud_params(n=32, self_correction=True)
    x = np.array([[0.437, 0.512, 0.611]])
    got = make_sim(params, x, np.zeros((1, 3))).evaluate()
    w0 = 315 / (64 * np.pi * params.h ** 3)  # W_poly6(0) = 315/(64 pi h^9) h^6
    assert got["density"][0] == pytest.approx(params.mass * w0, rel=1e-5)
    # alone, a particle feels gravity only: its own splat's pressure force, of
    # order m |p| / rho * 45/(pi h^6) h^2 uncorrected, is removed to rounding
    rho = params.mass * w0
    scale = params.mass * params.gas_constant * abs(rho - params.rest_density) / rho * 45 / (np.pi * params.h ** 4)
    assert np.abs(got["pressure_force"]).max() < 1e-6 * scale
    np.testing.assert_allclose(got["acceleration"][0], params.gravity, atol=2e-3)  # float32 cancellation


def test_two_particles_hand_worked(ctx):
    """Two particles 0.1 apart along x, h = 0.2, no viscosity: by hand,
    rho = m (W(0) + W(0.1)), p = k (rho - rho0), f_p = -m p/rho grad W_spiky(0.1) (x2 halves),
    grad W_spiky(r) = -45/(pi h^6) (h - r)^2 r_vec/r."""
    h, m, k, rho0 = 0.2, 2e-3, 10.0, 1.0
    params = cloud_params(n=64, h=h, mass=m, gas_constant=k, rest_density=rho0, viscosity=0.0,
                          surface_tension=0.0, self_correction=True, gravity=(0, 0, 0),
                          pressure_kernel="spiky")
    x = np.array([[0.45, 0.5, 0.5], [0.55, 0.5, 0.5]])
    w = lambda r: 315 / (64 * np.pi * h ** 9) * (h * h - r * r) ** 3  # noqa: E731
    rho = m * (w(0.0) + w(0.1))
    p = k * (rho - rho0)
    f = -m * (p + p) / (2 * rho) * (-45 / (np.pi * h ** 6) * (h - 0.1) ** 2) * -1.0  # r_vec/r = -x for particle 0
    got = make_sim(params, x, np.zeros((2, 3))).evaluate()
    np.testing.assert_allclose(got["density"], [rho, rho], rtol=5e-3)  # the neighbour term is interpolated
    # equal and opposite along x, by hand within the grid's sampling error
    assert got["pressure_force"][0, 0] == pytest.approx(f, rel=0.05)
    assert got["pressure_force"][1, 0] == pytest.approx(-f, rel=0.05)
    assert np.abs(got["pressure_force"][:, 1:]).max() < 0.02 * abs(f)


def test_repulsion_parts_a_pair_the_clamped_pressure_leaves(ctx):
    """Two particles 0.06 apart, far under rho_0 with the pressure clamped: Müller's force is 0,
    the short-range part alone pushes them apart, by hand -m p_r (W(r)/W(s))^4 / rho grad W_spiky
    (p_r = repulsion k rho_0, s = (m / rho_0)^(1/3) the spacing, W = W_poly6)."""
    h, m, k, rho0, beta = 0.2, 2e-3, 10.0, 1.0, 1e-3
    params = cloud_params(n=64, h=h, mass=m, gas_constant=k, rest_density=rho0, viscosity=0.0,
                          surface_tension=0.0, self_correction=True, gravity=(0, 0, 0),
                          pressure_kernel="spiky", clamp_pressure=True, repulsion=beta)
    x = np.array([[0.47, 0.5, 0.5], [0.53, 0.5, 0.5]])
    w = lambda r: 315 / (64 * np.pi * h ** 9) * (h * h - r * r) ** 3  # noqa: E731
    r, s = 0.06, (m / rho0) ** (1 / 3)
    rho = m * (w(0.0) + w(r))
    assert rho < rho0                               # so p_i = p_j = 0
    f = -m * beta * k * rho0 * (w(r) / w(s)) ** 4 / rho * (-45 / (np.pi * h ** 6) * (h - r) ** 2) * -1.0
    got = make_sim(params, x, np.zeros((2, 3))).evaluate()
    assert f < 0                                    # particle 0, on the left, is pushed left
    assert got["pressure_force"][0, 0] == pytest.approx(f, rel=0.05)
    assert got["pressure_force"][1, 0] == pytest.approx(-f, rel=0.05)
    want = oracle.evaluate(x, np.zeros((2, 3)), params)["pressure_force"]
    np.testing.assert_allclose(want[:, 0], [f, -f], rtol=1e-9)     # the direct sums, exactly
    off = make_sim(params.replace(repulsion=0.0), x, np.zeros((2, 3))).evaluate()
    assert np.abs(off["pressure_force"]).max() < 1e-3 * abs(f)   # without it nothing parts them


def run_one_step(params, x, v, obstacles=(), emit=None, alive=None):
    sim = make_sim(params, x, v, alive=alive, obstacles=obstacles, emit_times=emit)
    sim.step(1)
    got = sim.read_particles()
    want = oracle.step(x, v, np.ones(len(x), bool) if alive is None else alive, params, obstacles,
                       time=0.0, emit_times=emit)
    return got, want


@pytest.mark.parametrize("integrator", ["symplectic_euler", "verlet"])
def test_one_step_matches_oracle_step(ctx, rng, integrator):
    params = cloud_params(n=32, integrator=integrator, dt=0.002)
    x, v = cloud(rng, 500, 0.05, 0.95)
    got, want = run_one_step(params, x, v)
    # positions move by dt v ~ 1e-3; compare the displacement, not the position
    disp_err = rel_l2(got["position"] - x, want["position"] - x)
    vel_err = rel_l2(got["velocity"] - v, want["velocity"] - v)
    print(f"one step {integrator}: displacement {disp_err:.2e}, velocity change {vel_err:.2e}")
    assert disp_err < 1e-4 and vel_err < 1e-3
    np.testing.assert_allclose(got["density"], want["density"], rtol=1e-5)


def test_step_collisions_and_emission_match_oracle(ctx, rng):
    params = cloud_params(n=32, dt=0.004, restitution=0.5)
    obstacles = cup(center=(0.5, 0.5), r_in=0.25, r_out=0.32, height=0.5, base=0.05) + (
        Annulus((0.2, 0.8), 0.0, 0.1, 0.6, 0.7),)
    # particles just outside each face, moving in fast, and some at the box faces moving out
    x = np.array([[0.5, 0.505, 0.5], [0.5 + 0.325, 0.3, 0.5], [0.5 + 0.245, 0.3, 0.5], [0.5, 0.495 + 0.01, 0.2],
                  [0.2, 0.59, 0.8], [0.2, 0.65, 0.8], [0.001, 0.5, 0.5], [0.999, 0.5, 0.5], [0.5, 0.999, 0.999]])
    v = np.array([[0, -3.0, 0], [-3.0, 0, 0], [3.0, 0, 0], [0, -3.0, 0], [0, 5.0, 0], [0, 0, 0],
                  [-2.0, 0, 0], [2.0, 0, 0], [0, 2.0, 2.0]])
    xe, ve = cloud(rng, 40, 0.4, 0.6)
    emit = np.r_[np.full(len(x), -np.inf), np.where(np.arange(40) % 2, 0.5 * params.dt, 5.0)]
    alive = np.isneginf(emit)
    got, want = run_one_step(params, np.r_[x, xe], np.r_[v, ve], obstacles, emit, alive)
    np.testing.assert_array_equal(got["alive"], want["alive"])
    np.testing.assert_allclose(got["position"], want["position"], atol=2e-6)
    np.testing.assert_allclose(got["velocity"], want["velocity"], atol=2e-4 * np.abs(want["velocity"]).max())
    # no particle is left inside a solid (up to float32 rounding of the face position)
    eps = 1e-6
    for o in obstacles:
        core = Annulus(o.center, o.r_in + eps if o.r_in > 0 else 0.0, o.r_out - eps, o.y0 + eps, o.y1 - eps)
        assert not core.contains(got["position"][got["alive"]]).any()


@pytest.mark.parametrize("kw", [{}, {"sampling": "hardware"}, {"scheme": "paper", "self_correction": True},
                                {"scheme": "paper"}, {"sampling": "cubic", "pressure_kernel": "wendland"},
                                {"no_slip": "all"}, {"no_slip": "all", "skin_friction": 2.0},
                                {"wall_force": "solid", "pressure_kernel": "poly6"},
                                {"wall_force": "solid", "density_kernel": "wendland", "pressure_kernel": "wendland"},
                                {"wall_force": "solid", "scheme": "paper"}])
def test_walls_match_the_grid_oracle(ctx, rng, kw):
    """With walls the GPU adds the static wall density, -(p_i / rho_i) G (half of it with
    wall_force = "solid", plus the solid cells' pressure, the cup's cells included) and,
    with no-slip walls, -mu v_i L_w as the oracle does."""
    # a sparse cloud over the whole box, rest density below its own: p > 0 everywhere
    kw = dict(kw)
    scheme = kw.pop("scheme", "glsph")
    params = cloud_params(n=32, walls=True, clamp_pressure=True, rest_density=0.05, **kw)
    x, v = cloud(rng, 500, 0.0, 1.0)        # reaching every wall
    obstacles = cup(center=(0.5, 0.5), r_in=0.25, r_out=0.32, height=0.5, base=0.05)
    x = x[~np.any([o.contains(x) for o in obstacles], axis=0)]
    v = v[:len(x)]
    sim = make_sim(params, x, v, obstacles=obstacles, scheme=scheme)
    walls = sim.pipeline.walls
    tol = GRID_TOL if kw.get("sampling") != "hardware" else {k: 3 * t for k, t in GRID_TOL.items()}
    compare(sim.evaluate(), oracle.evaluate_grid(x, v, params, walls=walls, scheme=scheme), tol,
            f"walls {kw} {scheme}")
    # and they matter: without them the near-wall densities are far lower
    plain = oracle.evaluate_grid(x, v, params.replace(walls=False))
    assert rel_l2(plain["density"], sim.evaluate()["density"]) > 0.05
