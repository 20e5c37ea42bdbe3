"""Property-based fuzzing of every way in: `--set` parsing, Params.create, the
scene loader (dicts and TOML text), Simulation(...) and checkpoint files.
Whatever comes in, glsph either accepts it or raises one of its own errors
(glsph/model/errors.py), and what it accepts is finite: no NaN parameter, particle
or state.

Example counts are modest so the suite stays fast: pure-Python properties
run 150-300 examples, the GL ones 10.
"""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

import glsph
from glsph import GlsphError, Params
from glsph.model.inputs import parse_override
from glsph.model.errors import CheckpointError
from glsph.model.params import names
from glsph.sim.scenes import build_scene, load_scene, scene_from_toml
from glsph.sim.tomlwrite import _toml_value as toml_value, dump_toml

FAST = settings(deadline=None, max_examples=300, database=None, suppress_health_check=[HealthCheck.too_slow])
SCENES = settings(deadline=None, max_examples=150, database=None, suppress_health_check=[HealthCheck.too_slow])
GL = settings(deadline=None, max_examples=10, database=None, suppress_health_check=[HealthCheck.too_slow])

PARAM_NAMES = sorted(names())
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.sampled_from([0, 1, 4, 16, 32, -1]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 1e-6, 0.05, 0.2, 0.5, 1.0, 1e308]),
    st.text(max_size=6), st.sampled_from(["exact", "verlet", "float16", "cup", "annulus", "000"]))
values = st.one_of(scalars, st.lists(scalars, max_size=4), st.dictionaries(st.text(max_size=3), scalars, max_size=2))
plausible = st.one_of(st.sampled_from([0.0, 0.05, 0.1, 0.3, 0.5, 0.9, 1.0]), st.floats(-0.5, 1.5))
point = st.lists(plausible, min_size=3, max_size=3)


def only_our_errors(call, *args, **kw):
    """Call; return the result, or None after one of glsph's errors. Anything else fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", glsph.GlsphWarning)
            return call(*args, **kw)
    except GlsphError:
        return None


def assert_finite_params(p: Params):
    for key, value in p.to_dict().items():
        for v in (value if isinstance(value, tuple) else (value,)):
            assert not isinstance(v, float) or math.isfinite(v), key


def junk_or(strategy):
    """Mostly (7 in 8) values of the right kind, sometimes anything."""
    return st.integers(0, 7).flatmap(lambda i: values if i == 7 else strategy)


unit = st.floats(0.0, 1.0)
GOOD = {"n": st.sampled_from([8, 16, 32]), "h": st.sampled_from([0.25, 0.3, 0.5]),
        "dt": st.floats(1e-6, 0.01), "mass": st.floats(1e-6, 1.0), "rest_density": st.floats(0.1, 10.0),
        "gas_constant": st.floats(0.0, 1e4), "viscosity": st.floats(0.0, 1.0), "restitution": unit,
        "surface_tension": st.floats(0.0, 1.0), "surface_threshold": st.floats(0.0, 10.0),
        "gravity": st.lists(st.floats(-20, 20), min_size=3, max_size=3),
        "integrator": st.sampled_from(["symplectic_euler", "verlet"]), "sampling": st.sampled_from(["exact", "hardware"]),
        "precision": st.sampled_from(["float32", "float16"]), "domain": st.just([1.0, 1.0, 1.0])}
GOOD.update({name: st.booleans() for name in PARAM_NAMES if name not in GOOD and name != "grid"})
GOOD["grid"] = st.sampled_from([[8, 8, 8], [16, 16, 16]])


@FAST
@given(st.one_of(st.text(max_size=30),
                 st.sampled_from(sorted(GOOD)).flatmap(lambda k: GOOD[k].map(lambda v: f"{k}={toml_value(v)}")),
                 st.builds(lambda k, v: f"{k}={v}", st.sampled_from(PARAM_NAMES + ["x", ""]),
                           st.one_of(st.text(max_size=12), st.from_regex(r"\[[-0-9., \"a-z]{0,12}\]", fullmatch=True),
                                     st.sampled_from(["1e400", "nan", "inf", '"000"', "true", "1979-05-27",
                                                      "{a=1}", "[[1]]", "0x10", "'s'"])))))
def test_set_parsing(text):
    parsed = only_our_errors(parse_override, text)
    if parsed is not None:
        key, value = parsed
        scene = only_our_errors(load_scene, "tank", **{key: value})
        if scene is not None:
            assert_finite_params(scene.params)


@FAST
@given(st.lists(st.sampled_from(PARAM_NAMES + ["bogus"]), max_size=5, unique=True).flatmap(
    lambda keys: st.fixed_dictionaries({k: junk_or(GOOD.get(k, values)) for k in keys})))
def test_params_create(fields):
    p = only_our_errors(Params.create, **fields)
    if p is not None:
        assert_finite_params(p)
        assert p.h >= 2 * p.dx and all(g % 4 == 0 for g in p.grid)


lo_corner = st.lists(st.floats(0.0, 0.45), min_size=3, max_size=3)
hi_corner = st.lists(st.floats(0.55, 1.0), min_size=3, max_size=3)
block = st.fixed_dictionaries({"lo": junk_or(lo_corner), "hi": junk_or(hi_corner),
                               "spacing": junk_or(st.sampled_from([0.05, 0.1, 0.2, 1e-6, 2.0, -0.1]))},
                              optional={"velocity": junk_or(point), "jitter": junk_or(st.floats(0, 0.6))})
emitter = st.fixed_dictionaries({"center": junk_or(st.lists(st.floats(0.3, 0.7), min_size=3, max_size=3)),
                                 "radius": junk_or(st.sampled_from([0.05, 0.1, 1e3])),
                                 "velocity": junk_or(point), "spacing": junk_or(st.sampled_from([0.03, 0.05, 1e-6])),
                                 "count": junk_or(st.integers(-5, 3000))},
                                optional={"start": junk_or(st.floats(0, 1e300)), "jitter": values})
obstacle = st.fixed_dictionaries({"type": junk_or(st.sampled_from(["cup", "annulus"]))},
                                 optional={k: junk_or(plausible) for k in ("r_in", "r_out", "y0", "y1", "height")}
                                 | {"center": junk_or(st.lists(plausible, min_size=2, max_size=2))})
params = st.lists(st.sampled_from(["h", "dt", "gravity", "mass", "walls", "viscosity"]), max_size=2,
                  unique=True).flatmap(lambda keys: st.fixed_dictionaries({k: junk_or(GOOD[k]) for k in keys})) \
    .map(lambda d: {"n": 16, "dt": 1e-3, **d})


def sometimes_a_typo(table):
    """One draw in ten gets an unknown key."""
    return st.tuples(table, st.integers(0, 9)).map(lambda t: {**t[0], "typo": 1} if t[1] == 7 else t[0])


block = sometimes_a_typo(block)
spec = sometimes_a_typo(st.fixed_dictionaries({"params": junk_or(params), "block": junk_or(
    st.integers(0, 5).flatmap(lambda i: block if i == 5 else st.lists(block, min_size=i == 0, max_size=2))
)}, optional={
    "emitter": junk_or(st.one_of(emitter, st.lists(emitter, max_size=1))),
    "obstacle": junk_or(st.one_of(st.lists(obstacle, max_size=2), obstacle)),
    "camera": junk_or(st.fixed_dictionaries({}, optional={"eye": point, "target": point, "fov": scalars})),
    "name": junk_or(st.text(max_size=5))}))


def assert_sane_scene(scene):
    assert_finite_params(scene.params)
    assert np.isfinite(scene.position).all() and np.isfinite(scene.velocity).all()
    L = np.array(scene.params.domain)
    assert ((scene.position >= 0) & (scene.position <= L)).all()


@SCENES
@given(spec)
@example({"params": {"n": 16, "dt": 0.001}, "emitter": None,      # found by this test: to_toml failed
          "block": [{"lo": [0.0, 0.0, 0.0], "hi": [1.0, 1.0, 1.0], "spacing": 0.05}]})
@example({"params": {"n": 16, "dt": 0.001}, "name": "\x1f",           # found: written raw, TOML refused it
          "block": [{"lo": [0.0, 0.0, 0.0], "hi": [1.0, 1.0, 1.0], "spacing": 0.05}]})
def test_scene_loader(spec):
    scene = only_our_errors(build_scene, spec)
    if scene is not None:
        assert_sane_scene(scene)
        again = only_our_errors(scene_from_toml, scene.to_toml())   # what it writes loads back
        assert again is not None and again.params == scene.params


@SCENES
@given(spec, st.integers(0, 200))
def test_scene_files(tmp_path_factory, spec, cut):
    """The same specs as TOML files, whole or cut anywhere: errors name the file."""
    try:
        text = dump_toml(spec)
    except (TypeError, AttributeError):
        return                                   # not expressible as TOML by our writer
    path = tmp_path_factory.mktemp("fuzz") / "s.toml"
    path.write_text(text[:cut] if cut < len(text) else text)
    try:
        assert_sane_scene(load_scene(path))
    except GlsphError as exc:
        assert str(exc).startswith(str(path))


arrays = junk_or(st.lists(st.lists(unit, min_size=3, max_size=3), min_size=1, max_size=60)).map(
    lambda a: a if isinstance(a, list) and a and isinstance(a[0], list) else
    [[[0.5, math.nan, 0.5]], [[0.5, 0.5]], [], "abc", [[0.5, 0.5, 0.5], [1]], [[2.0, 0.5, 0.5]], a][len(repr(a)) % 7])


@GL
@given(positions=arrays, speed=st.sampled_from([0.0, 1.0, 50.0, math.inf]),
       p=st.fixed_dictionaries({"h": st.sampled_from([0.25, 0.3, 0.5]), "gas_constant": st.sampled_from([0, 20, 1e6]),
                                "dt": st.sampled_from([1e-4, 1e-3, 0.05]), "viscosity": st.sampled_from([0, 0.05]),
                                "mass": st.sampled_from([1e-4, 1.0]), "surface_tension": st.sampled_from([0, 0.02])}),
       alive=st.sampled_from([None, "all", "some", [2, 0]]))
def test_simulation(ctx, positions, speed, p, alive):
    params = Params.create(n=8, **p)
    count = len(positions) if isinstance(positions, list) else 0
    v = None if speed == 0 else np.full((count, 3), speed)
    mask = {None: None, "all": np.ones(count, bool), "some": np.arange(count) % 2 == 0}.get(alive, alive) \
        if not isinstance(alive, list) else alive
    sim = only_our_errors(glsph.Simulation, params, positions, v, mask)
    if sim is None:
        return
    try:
        sim.step(3)                              # under health_every: no check inside
        report = only_our_errors(sim.check_health)
        if report is not None:                   # a state the health check passes is finite and inside
            r = sim.read_particles()
            on = r["alive"]
            assert np.isfinite(r["position"][on]).all() and np.isfinite(r["velocity"][on]).all()
            assert ((r["position"][on] >= 0) & (r["position"][on] <= 1.0)).all()
    finally:
        sim.release()


@pytest.fixture(scope="module")
def checkpoint_bytes(ctx, tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "c.npz"
    sim = glsph.Simulation.from_scene("tank", n=16)
    sim.step(2)
    sim.save_checkpoint(path)
    sim.release()
    return path.read_bytes()


@GL
@given(cut=st.integers(0, 10 ** 6), flips=st.lists(st.tuples(st.integers(0, 10 ** 6), st.integers(1, 255)),
                                                   max_size=3))
def test_checkpoint_files(checkpoint_bytes, tmp_path_factory, cut, flips):
    """A checkpoint cut short or with bytes changed anywhere is refused with
    CheckpointError, or (a change the format does not cover) loads a finite state."""
    data = bytearray(checkpoint_bytes[:cut] if cut < len(checkpoint_bytes) else checkpoint_bytes)
    for where, mask in flips:
        if data:
            data[where % len(data)] ^= mask
    path = tmp_path_factory.mktemp("bad") / "c.npz"
    path.write_bytes(bytes(data))
    try:
        sim = glsph.Simulation.load_checkpoint(path)
    except CheckpointError as exc:
        assert str(exc).startswith(str(path))
        return
    r = sim.read_particles()
    sim.release()
    assert np.isfinite(r["position"]).all() and np.isfinite(r["velocity"]).all()
