"""Every field a pass of the declared step writes, against the float64 twin the
declarations name (glsph.passes.FIELDS, glsph.passes.step.ALL).

The oracle function is found by the declared name and called with its arguments
bound by parameter name from one pool (positions, velocities, alive, D, params,
scheme, walls), so a new pass or field is tested by being declared. Tolerance: float32
sums against float64, 2e-5 of the field's largest magnitude (tests/passes/test_gpu_fields.py);
rho_j 1e-5 relative. Mutation caught: a declaration naming the wrong atlas or twin,
and any kernel or layout change in the pass (as in test_gpu_fields)."""
import inspect

import numpy as np
import pytest

from glsph.passes import FIELDS
from glsph.passes import step
from glsph.reference import oracle
from tests.helpers import cloud, cloud_params, make_sim, rel_err

TOL = {"slices": 2e-5, "particles": 1e-5}
WRITERS = {name: p for p in step.ALL for name in p.writes if name in FIELDS}


def call_twin(name, pool):
    fn = getattr(oracle, name)
    wanted = inspect.signature(fn).parameters
    return fn(**{k: v for k, v in pool.items() if k in wanted})


def read(pipe, field):
    target = getattr(pipe, field.atlas)
    if field.layout == "particles":
        data = np.frombuffer(target.read(), dtype=np.float32)
        return data[:pipe.state.count]
    return target.read()


def test_every_declared_field_has_a_writer_and_a_twin():
    assert set(WRITERS) == set(FIELDS), f"fields no pass writes: {set(FIELDS) - set(WRITERS)}"
    missing = [f.twin for f in FIELDS.values() if not callable(getattr(oracle, f.twin, None))]
    assert not missing, f"twins not in glsph.reference.oracle: {missing}"


# fields only a scene with walls has: the solid cells' pressure, from a cloud against a corner
WALLED = {"solid": dict(walls=True, wall_force="solid", clamp_pressure=True)}


@pytest.mark.parametrize("scheme", ["glsph", "paper"])
@pytest.mark.parametrize("name", sorted(FIELDS))
def test_declared_field_matches_its_twin(ctx, rng, name, scheme):
    field = FIELDS[name]
    x, v = cloud(rng, 400, *((0.0, 0.4) if name in WALLED else ()))
    sim = make_sim(cloud_params(n=32, **WALLED.get(name, {})), x, v, scheme=scheme)
    pipe = sim.pipeline
    if getattr(pipe, field.atlas) is None:
        assert name == "pressure_weights" and scheme == "paper", f"{name} not allocated in {scheme}"
        return
    pipe.masking = False                      # whole fields, as read_fields gives them
    step.run_fields(pipe)
    assert WRITERS[name] in step.field_passes(pipe), f"{WRITERS[name].name} did not run"
    got = read(pipe, field)
    alive = np.ones(len(x), bool)
    pool = {"positions": x, "velocities": v, "alive": alive, "params": sim.params, "scheme": scheme}
    pool["D"] = call_twin("density", pool)
    if pipe.walls is not None:
        pool["walls"] = pipe.walls
        pool["D"] = pool["D"] + pipe.walls[..., 3]
    want = call_twin(field.twin, pool)
    err = rel_err(got, want)
    sim.release()
    assert err < TOL[field.layout], f"{name} ({scheme}): {err:.3g} against {field.twin}"


def test_a_scene_pays_only_for_the_solid_it_uses(ctx, rng):
    """The solid pass and its atlas exist only with wall_force = "solid" (and walls on)."""
    x, v = cloud(rng, 100)
    for kw, used in (({}, False), ({"walls": True}, False), ({"walls": True, "wall_force": "solid"}, True),
                     ({"wall_force": "solid"}, False)):
        sim = make_sim(cloud_params(n=16, **kw), x, v)
        pipe = sim.pipeline
        ran = WRITERS["solid"] in step.field_passes(pipe)
        assert ran == used and (pipe.solid_atlas is not None) == used, kw
        sim.release()
