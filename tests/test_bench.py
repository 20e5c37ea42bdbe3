"""glsph.baseline against the oracle, and `glsph bench` on a tiny sweep."""
import numpy as np
import pytest

from glsph import Params, baseline, oracle


def _cloud_params(**kw):
    base = dict(h=0.2, mass=1.0 / 600 * 0.125, rest_density=1.0, gas_constant=20.0, viscosity=0.05,
                surface_tension=0.02, surface_threshold=0.5, dt=0.001)
    base.update(kw)
    return Params.create(n=32, **base)


@pytest.mark.parametrize("kw", [{}, {"surface_tension": 0.0, "clamp_pressure": True}])
def test_baseline_equals_direct_sums(rng, kw):
    """The cell-list step computes the oracle's direct sums: every pair within h, once."""
    params = _cloud_params(**kw)
    x = rng.uniform(0.25, 0.75, (600, 3))
    v = rng.normal(0.0, 0.3, (600, 3))
    x[7] = x[8]                                   # a pair at r = 0: grad W_spiky(0) = 0
    x[9] = [0.25, 0.25, 0.25]
    x[10] = [0.25 + params.h, 0.25, 0.25]         # a pair at exactly r = h: no contribution
    alive = rng.random(600) > 0.1
    want = oracle.evaluate(x, v, params, alive)
    got = baseline.evaluate(x, v, params, alive)
    for key, ref in want.items():
        scale = max(np.abs(ref).max(), 1e-300)
        assert np.abs(got[key] - ref).max() <= 1e-12 * scale, key
        assert not got[key][~alive].any(), key


def test_baseline_chunks_and_split_change_nothing(rng, monkeypatch):
    params = _cloud_params()
    x = rng.uniform(0.0, 1.0, (800, 3))
    v = rng.normal(0.0, 0.3, (800, 3))
    want = baseline.evaluate(x, v, params)
    monkeypatch.setattr(baseline, "CANDIDATE_BUDGET", 5000)     # many chunks
    monkeypatch.setattr(baseline, "KEEP_BUDGET", 0)             # regenerate pairs for the forces
    monkeypatch.setattr(baseline, "SPLIT", 1)                   # cells of edge h
    got = baseline.evaluate(x, v, params)
    for key in want:
        np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-12 * np.abs(want[key]).max())


def test_baseline_step_is_the_oracle_step(rng):
    params = _cloud_params()
    x = rng.uniform(0.25, 0.75, (400, 3))
    v = rng.normal(0.0, 0.3, (400, 3))
    want = oracle.step(x, v, None, params, direct=True)
    got = baseline.step(x, v, None, params)
    for key in ("position", "velocity", "density"):
        np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-12)


def test_neighbour_counts(rng):
    x = rng.uniform(0.0, 1.0, (500, 3))
    h = 0.15
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    want = (d < h).sum(axis=1) - 1
    np.testing.assert_array_equal(baseline.neighbour_counts(x, h), want)
