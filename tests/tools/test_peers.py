"""The peers of `glsph bench --peers` (Taichi, Warp) against the float64 baseline on a small
block, and the side-by-side tables. The peer tests skip without the optional extra
(pip install -e .[peers])."""
import math

import numpy as np
import pytest

from glsph.model.errors import ParameterError
from glsph.tools.bench import peers
from glsph.tools.bench.peers import run as peer_run

BOUND_RMS, BOUND_MAX = 0.01, 0.05        # g; float32 measured 3e-4 / 3e-3 g on 2448 particles


def _needs(name):
    if not peers.available(name):
        pytest.skip(f"{peers.PEERS[name][0]} is not installed (pip install -e .[peers])")


def _small(regime, **changes):
    """The 600-particle block; "mass" is a factor (1.5: compressed, so that a clamped pressure
    still pushes)."""
    state, params = peer_run.block(600, regime)
    if "mass" in changes:
        changes["mass"] *= params.mass
    return state, params.replace(**changes) if changes else params


@pytest.mark.parametrize("name", sorted(peers.PEERS))
@pytest.mark.parametrize("regime, changes", [("paper", {}), ("liquid", {}),
                                             ("paper", {"pressure_kernel": "spiky", "density_kernel": "wendland"}),
                                             ("liquid", {"pressure_kernel": "poly6", "clamp_pressure": True, "mass": 1.5})])
def test_peer_first_step_is_the_baseline_step(name, regime, changes):
    _needs(name)
    state, params = _small(regime, **changes)
    peer = peers.make_peer(name, params, state.position, state.velocity)
    err = peers.first_step_error(peer, state.position, state.velocity, params)
    assert err["finite"]
    assert err["accel_scale_g_rms"] > 10.0, "the block must have forces to get wrong"
    assert err["accel_g_rms"] < BOUND_RMS and err["accel_g_max"] < BOUND_MAX, err


@pytest.mark.parametrize("name", sorted(peers.PEERS))
def test_a_wrong_peer_fails_the_check(name):
    """The check is not vacuous: a peer stepping another viscosity (a 1% change of the
    pressure would be as visible) is far outside the bound."""
    _needs(name)
    state, params = _small("paper")
    peer = peers.make_peer(name, params.replace(viscosity=params.viscosity * 3), state.position, state.velocity)
    err = peers.first_step_error(peer, state.position, state.velocity, params)
    assert err["accel_g_rms"] > 10 * BOUND_RMS, err


def test_peers_refuse_what_they_do_not_implement():
    _, params = _small("paper")
    with pytest.raises(ParameterError, match="surface_tension"):
        peers.peer_model(params.replace(surface_tension=0.02))
    with pytest.raises(ParameterError, match="integrator"):
        peers.peer_model(params.replace(integrator="verlet"))


def test_blocks_regimes():
    _, paper = peer_run.block(2448, "paper")
    _, liquid = peer_run.block(2448, "liquid")
    assert paper.h == 0.2
    assert math.isclose(liquid.h, 2.4 * 0.04)
    assert paper.rest_density == paper.gas_constant == 1000.0


def test_equal_accuracy_picks_the_cheapest_grid_within_the_goal():
    base = {"regime": "paper", "particles": 10, "goal_g": 0.2}
    rows = [dict(base, impl="glsph", grid=16, ms_step=1.0, error_g=3.0),
            dict(base, impl="glsph", grid=32, ms_step=5.0, error_g=0.19),
            dict(base, impl="glsph", grid=64, ms_step=9.0, error_g=0.01),
            dict(base, impl="taichi", ms_step=2.0, error_g=1e-4)]
    (entry,) = peer_run.equal_accuracy(rows)
    assert entry["glsph"]["grid"] == 32 and entry["peers"]["taichi"]["ms_step"] == 2.0
    rows[1]["error_g"] = 0.3
    assert peer_run.equal_accuracy(rows)[0]["glsph"]["grid"] == 64
    rows[2]["error_g"] = 0.3
    assert peer_run.equal_accuracy(rows)[0]["glsph"] is None


def test_side_by_side_block(ctx, tmp_path):
    """One tiny block through the whole measurement: every implementation timed, glsph's
    error stated, the tables written (peers that are not installed say so)."""
    settings = peer_run.PeerSettings(out=tmp_path, counts=(600,), regimes=("paper",), grids={"paper": (16,)},
                                     rounds=1, steps=1, warmup=1)
    rows = peer_run.run(settings, command="test", log=lambda *_: None)
    glsph = [r for r in rows if r["impl"] == "glsph"]
    assert len(glsph) == 1 and glsph[0]["ms_step"] > 0 and np.isfinite(glsph[0]["error_g"])
    for r in rows:
        if r["impl"] in peers.PEERS:
            assert ("ms_step" in r and r["first_step_ok"]) if peers.available(r["impl"]) else "not installed" in r["note"]
    text = (tmp_path / "peers.md").read_text()
    assert f"| {glsph[0]['particles']} |" in text and "At equal accuracy" in text
