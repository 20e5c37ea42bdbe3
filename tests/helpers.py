"""Small shared pieces of the GPU tests."""
import numpy as np

import glsph
from glsph import Params


def rel_err(got, want):
    """max |got - want| / max |want|: one number per field, scale-free."""
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return float(np.abs(got - want).max() / max(np.abs(want).max(), 1e-300))


def rel_l2(got, want):
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return float(np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-300))


def cloud_params(n=32, **kw):
    """A unit box with h = 0.2 and O(1) fields: about 600 particles at density ~1."""
    base = dict(h=0.2, mass=1.0 / 600 * 0.125, rest_density=1.0, gas_constant=20.0,
                viscosity=0.05, surface_tension=0.02, surface_threshold=0.5, dt=0.001)
    base.update(kw)
    return Params.create(n=n, **base)


def cloud(rng, count=600, lo=0.25, hi=0.75):
    x = rng.uniform(lo, hi, (count, 3))
    v = rng.normal(0.0, 0.3, (count, 3))
    return x, v


def make_sim(params, x, v=None, **kw):
    return glsph.Simulation(params, x, v, **kw)
