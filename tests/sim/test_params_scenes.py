"""Bad input gets a clear error naming the field and its range."""
import numpy as np
import pytest

import glsph
from glsph import ParameterError, Params
from glsph.sim.scenes import describe, load_scene


@pytest.mark.parametrize("kw, words", [
    ({"n": 30}, "multiple of 4"),
    ({"n": 32, "h": 0.05}, "under two cells"),
    ({"n": 32, "dt": -1.0}, "dt"),
    ({"n": 32, "gas_constant": float("nan")}, "gas_constant"),
    ({"n": 32, "restitution": 2.0}, "restitution"),
    ({"n": 32, "integrator": "rk4"}, "integrator"),
    ({"grid": (32, 32, 30)}, "multiple of 4"),
    ({"grid": (64, 32, 32)}, "non-cubic cells"),
    ({"n": 32, "nonsense": 1}, "unknown parameter"),
])
def test_bad_parameters(kw, words):
    with pytest.raises(ParameterError, match=words):
        Params.create(**kw)


def test_non_cubic_grid_is_allowed():
    p = Params.create(grid=(64, 16, 32), domain=(2.0, 0.5, 1.0), h=0.1)
    assert p.dx == pytest.approx(1 / 32) and p.groups == 8


def test_bad_particles(ctx):
    p = Params.create(n=16)
    with pytest.raises(ParameterError, match="not finite"):
        glsph.Simulation(p, [[0.5, np.nan, 0.5]])
    with pytest.raises(ParameterError, match="outside the domain"):
        glsph.Simulation(p, [[0.5, 1.5, 0.5]])
    with pytest.raises(ParameterError, match=r"shape \(N, 3\)"):
        glsph.Simulation(p, np.zeros((4, 2)))


def test_point_size_over_the_limit(ctx):
    lo, hi = ctx.info["GL_POINT_SIZE_RANGE"]
    n = 1024
    h = min(0.5, (hi + 8) / (2 * n))  # sprite of about hi + 9 px
    p = Params.create(n=n, h=h)
    with pytest.raises(ParameterError, match="point sprites"):
        glsph.Simulation(p, [[0.5, 0.5, 0.5]])


def test_state_texture_capacity(ctx, monkeypatch):
    from glsph.gpu.state import ParticleState
    info = dict(ctx.info)
    info["GL_MAX_TEXTURE_SIZE"] = 8
    fake = type("Ctx", (), {"info": info})()
    with pytest.raises(ParameterError, match="capacity of 8\\^2 = 64"):
        ParticleState(fake, 65)


def test_builtin_scenes_and_overrides():
    assert {"cup", "paper-cup", "tank"} <= set(describe())
    cup = load_scene("cup", n=16, h=0.15)
    assert cup.params.grid == (16, 16, 16) and cup.params.h == 0.15
    assert len(cup.position) == 800 and cup.emit_time is not None and not cup.alive.all()
    with pytest.raises(ParameterError, match="unknown parameter override"):
        load_scene("cup", hh=1)


def test_toml_scene_roundtrip_and_errors(tmp_path):
    scene = load_scene("tank")
    path = tmp_path / "tank.toml"
    path.write_text(scene.to_toml())
    again = load_scene(path)
    assert again.params == scene.params
    np.testing.assert_array_equal(again.position, scene.position)
    bad = tmp_path / "bad.toml"
    bad.write_text('[params]\nn = 32\nhx = 0.2\n[[block]]\nlo=[0,0,0]\nhi=[1,0.3,1]\nspacing=0.05\n')
    with pytest.raises(ParameterError, match=r"unknown key\(s\) \['hx'\] in \[params\]"):
        load_scene(bad)
    bad.write_text('[params]\nn = 32\n[[block]]\nlo=[0,0,0]\nhi=[1,0.3,2]\nspacing=0.05\n')
    with pytest.raises(ParameterError, match=r"\[\[block\]\] 1"):
        load_scene(bad)
    bad.write_text('[params]\nn = 32\n[[block]]\nlo=[0,0,0]\nhi=[1,0.3,1]\nspacing=0.05\nspeed=3\n')
    with pytest.raises(ParameterError, match="speed"):
        load_scene(bad)
    with pytest.raises(ParameterError, match="neither a built-in scene"):
        load_scene(tmp_path / "missing.toml")


@pytest.mark.parametrize("scheme", ["glsph", "paper"])
def test_checkpoint_roundtrip_is_bit_exact(ctx, tmp_path, scheme):
    """The checkpoint keeps the scheme: the paper's run continues in the paper's scheme
    (its p(x_c) force would differ from the default's after one step)."""
    sim = glsph.Simulation.from_scene("cup", n=16, h=0.15, scheme=scheme)
    sim.step(30)
    sim.save_checkpoint(tmp_path / "c.npz")
    again = glsph.Simulation.load_checkpoint(tmp_path / "c.npz")
    assert again.pipeline.scheme.name == scheme
    sim.step(10)
    again.step(10)
    a, b = sim.read_particles(), again.read_particles()
    assert again.steps_done == sim.steps_done and again.time == sim.time
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
