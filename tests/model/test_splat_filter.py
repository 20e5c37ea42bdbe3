"""The splat filter's table (glsph/model/splat_filter.py), by its defining property:
a pair reads, on average over where it sits on the grid, the kernel itself.

The reading is computed here with the stencil of tests/helpers.py, not the
module's own quadrature: a splat of K at the cell centres around the source,
sampled at the reader, averaged over random offsets of the pair on the grid
and over random directions.
"""
import numpy as np
import pytest

from glsph import Params
from glsph.model.kernels import kernel_constants, w_of
from glsph.model.splat_filter import w_splat
from tests.helpers import STENCIL_LOW, axis_weights_ref

# rms over radii of the mean reading's error, filtered over plain
RESIDUAL = {"cubic6": 0.13, "cubic": 0.13, "exact": 0.15}   # measured 0.10, 0.10 and 0.09 (one Van Cittert step,
# cubic and exact: 0.15 and 0.29)


def mean_reading(params, kernel, r, rng, samples=8000):
    """Mean over random grid offsets and directions of sum_c w_c(reader) kernel(|x_c - source|)."""
    d = rng.normal(size=(samples, 3))
    d *= r / np.linalg.norm(d, axis=1, keepdims=True)
    reader = rng.uniform(0.0, 1.0, (samples, 3))             # in cells, within the reader's cell
    wts = np.stack(axis_weights_ref(reader, params.sampling), axis=-1)  # (samples, 3, S)
    offs = STENCIL_LOW[params.sampling] + np.arange(wts.shape[-1])
    total = np.zeros(samples)
    for i, a in enumerate(offs):
        for j, b in enumerate(offs):
            for k, c in enumerate(offs):
                cell = np.array([a, b, c], float)
                rv = (cell - reader) * params.dx + d         # x_c - source, source = reader - d
                w = wts[:, 0, i] * wts[:, 1, j] * wts[:, 2, k]
                total += w * kernel(np.einsum("ij,ij->i", rv, rv))
    return float(total.mean())


@pytest.mark.parametrize("sampling", ["cubic6", "cubic", "exact"])
def test_a_pair_reads_the_kernel_on_average(sampling):
    # the dam break's resolution: Wendland C2, h = 3.2 cells, neighbours from about 0.3 h out
    params = Params.create(n=32, h=0.1, density_kernel="wendland", sampling=sampling)
    kc = kernel_constants(params.h)
    exact = lambda r2: w_of("wendland", kc, np.sqrt(r2))                  # noqa: E731
    filtered = lambda r2: w_splat(params.replace(splat_filter=True), r2)  # noqa: E731
    q = np.arange(0.2, 0.85, 0.1)
    raw, fixed = [], []
    for r in q * params.h:
        want = w_of("wendland", kc, r)
        raw.append(mean_reading(params, exact, r, np.random.default_rng(1)) - want)
        fixed.append(mean_reading(params, filtered, r, np.random.default_rng(1)) - want)
    raw, fixed = np.array(raw) / w_of("wendland", kc, 0.0), np.array(fixed) / w_of("wendland", kc, 0.0)
    print(f"{sampling}: mean reading - W in W(0) at r/h = {np.round(q, 1)}:\n  plain    {np.round(raw, 4)}"
          f"\n  filtered {np.round(fixed, 4)}")
    assert np.sqrt(np.mean(fixed ** 2)) < RESIDUAL[sampling] * np.sqrt(np.mean(raw ** 2))


def test_without_the_filter_the_splat_is_the_kernel():
    params = Params.create(n=32, h=0.1, density_kernel="wendland")
    r2 = np.linspace(0.0, 0.011, 50)
    np.testing.assert_array_equal(w_splat(params, r2), w_of("wendland", kernel_constants(0.1), np.sqrt(r2)))
