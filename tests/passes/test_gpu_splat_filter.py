"""The compensated density splat (`splat_filter`) against the direct sums.

At the dam break's resolution (Wendland C2, h = 3.2 cells, Catmull-Rom) the
grid reads a lattice denser than its direct sums, because a neighbour reads a
splat smoothed by the sampling. The lattice is turned at random so that it is
not locked to the grid: what is left is the mean bias the filter is for. A
table that does not compensate, or a shader that ignores it, fails here.
"""
import numpy as np

from glsph import Params
from glsph.reference import oracle
from tests.helpers import make_sim

BIAS_WITHOUT = 0.012    # the bias the filter takes out must be there: measured +1.65%
BIAS_WITH = 0.005       # measured -0.27%


def turned_lattice(rng, spacing, centre, radius):
    g = np.arange(-int(radius / spacing) - 1, int(radius / spacing) + 2) * spacing
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    x = x @ q.T
    return x[np.linalg.norm(x, axis=1) < radius] + centre


def test_the_filter_takes_out_the_grids_density_bias(ctx):
    h, rho0 = 3.2 / 32, 1.0
    spacing = h / 2.4
    base = dict(n=32, h=h, mass=rho0 * spacing ** 3, rest_density=rho0, gas_constant=20.0, viscosity=0.0,
                density_kernel="wendland", pressure_kernel="wendland", sampling="cubic")
    x = turned_lattice(np.random.default_rng(7), spacing, np.full(3, 0.5), 0.3)
    inner = np.linalg.norm(x - 0.5, axis=1) < 0.3 - h
    want = oracle.evaluate(x, np.zeros_like(x), Params.create(**base))["density"]
    bias = {}
    for on in (False, True):
        got = make_sim(Params.create(splat_filter=on, **base), x).evaluate()["density"]
        bias[on] = float(np.mean(got[inner] / want[inner] - 1.0))
    print(f"grid density over the direct sums, {inner.sum()} inner particles: "
          f"{bias[False]:+.4f} without the filter, {bias[True]:+.4f} with it")
    assert bias[False] > BIAS_WITHOUT
    assert abs(bias[True]) < BIAS_WITH
