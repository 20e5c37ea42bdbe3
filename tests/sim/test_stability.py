"""The health check, the time step bound and extreme inputs.

Every extreme input must give a clean result (finite, inside the domain) or a
clean error (HealthError / ParameterError naming what is wrong); never a
driver crash or a silent NaN.
"""
import warnings

import numpy as np
import pytest

import glsph
from glsph import GlsphWarning, HealthError, ParameterError, Params
from glsph.tools.stress import trial
from tests.helpers import cloud, cloud_params, make_sim


def planted(sim, index, column, value, part="velocity"):
    pos, vel = sim.state.download()
    (vel if part == "velocity" else pos)[index, column] = value
    sim.state.upload_rows(pos, vel)


def clean(sim):
    r = sim.read_particles()
    x = r["position"][r["alive"]]
    return (np.isfinite(x).all() and np.isfinite(r["velocity"]).all()
            and ((x >= 0) & (x <= np.array(sim.params.domain))).all())


def test_health_names_a_planted_nan(ctx, rng):
    x, v = cloud(rng, 300)
    sim = make_sim(cloud_params(n=16), x, v)
    sim.step(3)
    planted(sim, 7, 1, np.nan)
    with pytest.raises(HealthError, match=r"step 3 .*particle 7 velocity .* is not finite"):
        sim.check_health()


def test_health_names_an_escaped_particle(ctx, rng):
    x, v = cloud(rng, 300)
    sim = make_sim(cloud_params(n=16), x, v)
    planted(sim, 123, 0, 1.5, part="position")
    with pytest.raises(HealthError, match=r"step 0 .*particle 123 position .* outside the domain"):
        sim.check_health()


def test_nan_stops_the_run_at_the_next_check_and_keeps_the_last_checkpoint(ctx, rng, tmp_path):
    x, v = cloud(rng, 300)
    sim = make_sim(cloud_params(n=16), x, v)
    sim.health_every = 5
    sim.step(5)
    sim.save_checkpoint(tmp_path / "good.npz")
    good = (tmp_path / "good.npz").read_bytes()
    planted(sim, 42, 0, np.inf)
    with pytest.raises(HealthError, match="step 10"):
        sim.step(20)
    assert sim.steps_done == 10, "the run must stop at the failing check"
    with pytest.raises(HealthError):
        sim.save_checkpoint(tmp_path / "good.npz")
    assert (tmp_path / "good.npz").read_bytes() == good, "a bad state overwrote the last good checkpoint"


def test_health_report_numbers(ctx, rng):
    x, v = cloud(rng, 300)
    sim = make_sim(cloud_params(n=16), x, v)
    sim.step(2)
    report = sim.measure_health()
    r = sim.read_particles()
    assert report.ok and report.alive == 300
    assert report.max_speed == pytest.approx(np.linalg.norm(r["velocity"], axis=1).max(), rel=1e-6)
    ratio = r["density"] / sim.params.rest_density
    assert report.max_density_ratio == pytest.approx(ratio.max(), rel=1e-6)
    assert report.min_density_ratio == pytest.approx(ratio.min(), rel=1e-6)


TINY = dict(n=16)


def test_dt_bound_warns_above_and_not_below(ctx):
    bound = glsph.Simulation.from_scene("tank", **TINY).dt_bound
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        glsph.Simulation.from_scene("tank", dt=0.99 * bound, **TINY)
    with pytest.warns(GlsphWarning, match="exceeds the stability bound"):
        glsph.Simulation.from_scene("tank", dt=1.01 * bound, **TINY)


def test_below_the_bound_holds_far_above_it_blows_up(ctx):
    bound = glsph.Simulation.from_scene("tank", **TINY).dt_bound
    assert trial("tank", 300, bound, **TINY).stable
    far = trial("tank", 300, 20 * bound, **TINY)
    assert not far.stable, "20x the CFL bound should be unstable"


def test_adaptive_dt_rescues_a_too_large_dt(ctx):
    fixed = trial("tank", 200, 0.03, **TINY)
    adaptive = trial("tank", 200, 0.03, adaptive_dt=True, **TINY)
    assert not fixed.stable and adaptive.stable, (fixed, adaptive)


# ---- extreme inputs ----

def test_particles_at_one_position(ctx):
    x = np.full((50, 3), 0.5)
    sim = make_sim(cloud_params(n=16), x)
    sim.step(20)
    assert clean(sim)


def rms_radius(x):
    return float(np.sqrt(((x - x.mean(axis=0)) ** 2).sum(axis=1).mean()))


def test_all_particles_in_one_cell(ctx, rng):
    """300 particles in one cell sit at about 11 rest densities (300 m W(0) / rho_0),
    under the health check's limit of 100: the pressure, positive everywhere,
    must blow the cluster apart, checked healthy every 10 steps. Within 50 steps
    (0.05 s) the cluster's rms radius must grow at least 3x: the gas's energy
    k (ln(rho/rho_0) + rho_0/rho - 1) = 31 J/kg at rho = 12 rho_0 gives 7.9 m/s,
    0.4 m in 0.05 s, against a start of 0.03 m.
    Mutation caught: the pressure's sign flipped (u_gas_constant = -k in
    glsph/passes/pipeline.py) pulls the cluster in and fails the spread."""
    params = cloud_params(n=16)
    x = 0.5 + rng.uniform(0, params.dx, (300, 3))
    sim = make_sim(params, x)
    sim.health_every = 10
    sim.step(50)                    # a HealthError here fails the test: this input must run clean
    assert sim.last_health.step == 50 and sim.last_health.ok
    assert clean(sim)
    r = sim.read_particles()
    assert rms_radius(r["position"]) > 3 * rms_radius(x)


def test_particles_on_faces_and_corners(ctx):
    corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)], float)
    faces = np.array([[0, .5, .5], [1, .5, .5], [.5, 0, .5], [.5, 1, .5], [.5, .5, 0], [.5, .5, 1]])
    x = np.r_[corners, faces]
    sim = make_sim(cloud_params(n=16), x, -np.sign(x - 0.5) * 3.0)
    sim.step(20)
    assert clean(sim)


def test_faster_than_a_cell_per_step(ctx, rng):
    x, v = cloud(rng, 200)
    v[0] = (300.0, -200.0, 100.0)   # 0.3 m per step: ten cells
    with pytest.warns(GlsphWarning, match="exceeds the stability bound"):
        sim = make_sim(cloud_params(n=32), x, v)
    sim.step(10)
    assert clean(sim)


def test_zero_viscosity_high_stiffness(ctx):
    """No viscosity and ten times the stiffness, at dt under the acoustic bound
    (3e-4 against 3.6e-4): nothing damps the lattice's noise,
    but the state must stay finite and inside the box through the health
    checks at steps 100, 200 and 300.
    Mutation caught: the box clamp removed from glsl/collide.glsl lets particles
    through the floor: HealthError (escaped) at step 100."""
    sim = glsph.Simulation.from_scene("tank", viscosity=0.0, gas_constant=4000.0, dt=3e-4, **TINY)
    assert sim.dt < sim.dt_bound
    sim.step(300)                   # the health check runs at 100, 200, 300: a HealthError fails
    assert sim.last_health.step == 300 and sim.last_health.ok
    assert clean(sim)


def test_float16_overflow_is_caught(ctx, rng):
    # 400 particles within 0.01 of one point: the density sum passes float16's
    # 65504; drivers either overflow to inf (non-finite) or saturate at 65504
    # (llvmpipe): both must stop the run with a clean error at the first check
    # (Catmull-Rom's negative lobes read a saturated field up to ~10% beyond 65504)
    params = cloud_params(n=16, precision="float16", mass=2.0, surface_tension=0.0)
    x = 0.5 + rng.uniform(-0.005, 0.005, (400, 3))
    sim = make_sim(params, x)
    sim.health_every = 1
    with pytest.raises(HealthError, match=r"step 1 .*(not finite|density ratio rho/rho_0 reached [67]\.\d+e\+04)"):
        sim.step(1)


@pytest.mark.parametrize("kw, words", [({"n": 16, "h": 0.1}, "under two cells"),
                                        ({"n": 16, "h": 0.6}, "at most half the smallest domain side")])
def test_h_too_small_or_too_large(kw, words):
    with pytest.raises(ParameterError, match=words):
        Params.create(**kw)
