"""glsph.tools.accuracy: the error metrics near rest, and bounds on today's GPU numerics.

The settled states are shipped in tests/data (written by glsph.tools.accuracy.load_state:
the cup after 1800 and the tank after 300 steps of Müller's direct sums, exact
neighbours, with the scenes' wall field, and the pool after 1600, the first 1500 damped),
so no test waits for a direct-sum run.
The bounds are the accuracy goals (stated where they are defined), with what
the defaults measure noted beside them.
"""
from pathlib import Path

import numpy as np
import pytest

from glsph import Params
from glsph.tools import accuracy as A

DATA = Path(__file__).resolve().parents[1] / "data"
SHIPPED = {"cup": "cup_direct_1800.npz", "tank": "tank_direct_300.npz", "pool": "pool_direct_1600.npz"}

# Bounds from the accuracy goals, not from the code's output: near rest the force
# per mass may be off by at most 0.15 g RMS at 32^3 and 0.05 g at 64^3, and the
# density by 0.1% of rho_0 (a tenth of the 1% compression a weakly compressible
# liquid is allowed), particles on the walls included. The mean error (net) may be
# a third of the RMS bound: a bias that large would drift a liquid at rest.
# Measured on the paper's model (Catmull-Rom, poly6's density, the wall force grad D_w, llvmpipe
# float32): cup 0.061 / 0.005 g RMS at 32^3 / 64^3 (wall band 0.079 / 0.006 g), tank
# 0.051 / 0.0062 g; density 0.049% / 0.005% (cup), 0.037% / 0.005% (tank). With the
# GPU's pressure force scaled by 0.9 the cup reads 0.117 / 0.124 g RMS and a net 0.092 /
# 0.077 g, the tank 0.192 / 0.171 g and 0.116 / 0.106 g.
FORCE_32_G, FORCE_64_G = 0.15, 0.05
DENSITY = 0.001

def _bounds(n):
    force = FORCE_32_G if n == 32 else FORCE_64_G
    return {"total_g_rms": force, "total_g_rms_wall": force, "total_net_g": force / 3,
            "density_rms": DENSITY, "density_rms_wall": DENSITY}


# The pool is the liquid model's tank at 2.4 spacings, settled by the direct sums, read back by
# the defaults' six-point stencil. On its own 32^3 grid (6.4 cells per h) the GPU is 0.089 g RMS
# (walls 0.078 g) and 0.043% from them; by Catmull-Rom it was 0.27 g and 0.14%, over the goal.
# At 64^3 (12.8 cells per h) it is within the 64^3 bound.
BOUNDS = {(state, n): _bounds(n) for state in ("cup", "tank", "pool") for n in (32, 64)}
COUNTS = {"cup": 2400, "tank": 2400, "pool": 864}


def failures(m: dict, bounds: dict) -> list:
    """The metrics over their bound (a NaN fails too: no number is no pass)."""
    return [f"{k} = {m[k]:.4g} > {b:g}" for k, b in bounds.items() if not m[k] <= b]


@pytest.fixture(scope="module")
def measured(ctx):
    """(state, n) -> (state, params, gpu terms, direct sums) for the shipped settled states."""
    out = {}
    for name, n in BOUNDS:
        state = A.state_from_file(name, DATA / SHIPPED[name])
        params = A.at_grid(state.params, n)
        out[name, n] = (state, params, A.gpu_terms(state, params, ctx), A.reference(state, params))
    return out


def _metrics(entry, got=None):
    state, params, gpu, ref = entry
    near = A.wall_distance(state.position, params, state.obstacles) < A.WALL_BAND * params.h
    return A.metrics(gpu if got is None else got, ref, params, state.alive, near)


@pytest.mark.parametrize("key", list(BOUNDS), ids=lambda k: f"{k[0]}-{k[1]}")
def test_force_error_near_rest(measured, key):
    state = measured[key][0]
    assert state.alive.sum() == COUNTS[state.name]
    m = _metrics(measured[key])
    assert not failures(m, BOUNDS[key]), failures(m, BOUNDS[key])


def weaker_pressure(got: dict, factor: float) -> dict:
    """The GPU's result with its pressure force scaled by `factor`, and the acceleration
    changed to match (a = (f_p + f_v + f_s) / rho + g, rho the GPU's density)."""
    out = dict(got)
    rho = np.where(got["density"] > 0, got["density"], 1.0)[:, None]
    out["pressure_force"] = factor * got["pressure_force"]
    out["acceleration"] = got["acceleration"] + (factor - 1.0) * got["pressure_force"] / rho
    return out


@pytest.mark.parametrize("key", list(BOUNDS), ids=lambda k: f"{k[0]}-{k[1]}")
def test_a_10_percent_pressure_error_fails_the_check(measured, key):
    """The bounds are tight enough to catch f_p scaled by 0.9 on either state and grid: near rest
    the pressure carries about 1 g, so a tenth less of it is a net sag of about 0.1 g, over the
    mean's bound, even where its RMS (0.11 g on the cup at 32^3) stays under 0.15 g."""
    entry = measured[key]
    assert not failures(_metrics(entry), BOUNDS[key])
    bad = _metrics(entry, weaker_pressure(entry[2], 0.9))
    assert failures(bad, BOUNDS[key])


def test_metrics_in_units_of_g_and_rest_density():
    """Known answers: every particle 0.5 g off in y and 2% dense, two near the wall."""
    params = Params.create(n=32, rest_density=2.0)
    g = 9.81
    alive = np.array([True, True, True, True, False])
    ref = {"density": np.full(5, 2.2), "acceleration": np.zeros((5, 3))}
    for _, key in A.FORCE_TERMS:
        ref[key] = np.zeros((5, 3))
    ref["pressure_force"][:, 1] = 2.2 * g          # f/rho = g up: the particles rest
    got = {k: v.copy() for k, v in ref.items()}
    got["density"] = ref["density"] + 0.04          # 2% of rho_0 = 2
    got["pressure_force"][:, 1] = got["density"] * 1.5 * g
    got["acceleration"][:, 1] += 0.5 * g
    got["density"][4] = np.nan                      # not alive: never counted
    near = np.array([True, True, False, False, True])
    m = A.metrics(got, ref, params, alive, near)
    assert m["total_g_rms"] == pytest.approx(0.5) and m["total_g_p99"] == pytest.approx(0.5)
    assert m["total_net_g"] == pytest.approx(0.5) and m["pressure_g_rms"] == pytest.approx(0.5)
    assert m["pressure_ref_g_rms"] == pytest.approx(1.0) and m["total_ref_g_rms"] == pytest.approx(1.0)
    assert m["viscosity_g_rms"] == 0.0
    assert m["pressure_rel_l2"] == pytest.approx((2.24 * 1.5 - 2.2) / 2.2)
    assert m["density_rms"] == pytest.approx(0.02) and m["compression_rms"] == pytest.approx(0.1)
    assert m["density_vs_compression"] == pytest.approx(0.2)
    assert m["wall_particles"] == 2 and m["density_rms_wall"] == pytest.approx(0.02)
    # one particle wrong by 3 g: the RMS, the p99 and the inside/wall split see it
    got["acceleration"][3, 0] += 3 * g
    m = A.metrics(got, ref, params, alive, near)
    assert m["total_g_rms_inside"] > m["total_g_rms_wall"] == pytest.approx(0.5)
    assert m["total_g_p99"] > 2.5
    got["acceleration"][0, 0] = np.inf              # non-finite: infinite error, not a smaller one
    assert A.metrics(got, ref, params, alive, near)["total_g_rms"] == np.inf


def test_wall_distance_box_and_cup():
    from glsph.sim.scenes import load_scene
    cup = load_scene("cup")
    x = np.array([[0.5, 0.5, 0.5], [0.02, 0.6, 0.5], [0.5, 0.08, 0.5], [0.5, 0.3, 0.5 + 0.24],
                  [0.5, 0.6, 0.5]])
    d = A.wall_distance(x, cup.params, cup.obstacles)
    # the cup's axis: 0.26 from its inner wall; 0.1 above its rim: 0.26 across and 0.1 up
    np.testing.assert_allclose(d, [0.26, 0.02, 0.03, 0.02, np.hypot(0.26, 0.1)], atol=1e-12)
    assert A.wall_distance(x, cup.params)[0] == pytest.approx(0.5)    # the box alone


def test_grid_at_scales_non_cubic_scenes():
    from glsph.sim.scenes import load_scene
    dam = load_scene("dambreak").params
    assert dam.grid == (480, 80, 24)      # the scene's own grid is its "32"
    assert A.grid_at(dam, 32) == tuple(dam.grid) and A.grid_at(dam, 16) == (240, 40, 12)
    assert A.grid_at(Params(), 64) == (64, 64, 64)


def test_direct_states_are_cached_by_their_physics(tmp_path):
    first = A._scene_state("tank", 2, 2, tmp_path, None)
    path = tmp_path / "tank_direct_2.npz"
    assert path.is_file()
    again = A._scene_state("tank", 2, 2, tmp_path, None)     # read back, not rerun
    np.testing.assert_array_equal(first.position, again.position)
    assert not np.array_equal(first.position, A.state_from_file("tank", DATA / SHIPPED["tank"]).position)
    changed = A.physics_key(first.params.replace(viscosity=0.3))
    assert changed != A.physics_key(first.params)
    assert A.physics_key(first.params.replace(sampling="hardware")) == A.physics_key(first.params)


def test_a_start_settled_from_a_file_is_part_of_the_key():
    """The dam break's column is read from glsph/data: the same scene built again keys the
    same, the column moved (settled again) keys differently; a scene built from its
    description alone adds nothing to the key (the shipped cup and tank states keep theirs)."""
    from glsph.sim.scenes import load_scene
    db = load_scene("dambreak")
    assert A.start_key(db) == A.start_key(load_scene("dambreak")) != ""
    db.position[0, 1] += 1e-4
    assert A.start_key(db) != A.start_key(load_scene("dambreak"))
    assert A.start_key(load_scene("paper-cup")) == ""
