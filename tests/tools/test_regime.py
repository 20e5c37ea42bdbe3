"""Where particles pair (glsph.tools.validation.regime): the measures and the studies' cases
on tiny runs. The study's numbers are docs/validation.md's ("Where particles pair")."""
import math

import numpy as np
import pytest

from glsph.model.params import Params
from glsph.sim import timestep
from glsph.sim.scenes import build_scene
from glsph.tools.validation import regime as R
from glsph.tools.validation.rest import paired, pairing_cause


def lattice(n=5, s=0.01):
    g = (np.arange(n) + 0.5) * s
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)


def test_a_lattice_pairs_nobody_and_a_doubled_one_everybody():
    s = 0.01
    x = lattice(5, s)
    assert paired(x, np.ones(len(x), bool), s) == 0.0
    doubled = np.concatenate([x, x + 0.2 * s])      # each particle's twin 0.35 s away
    assert paired(doubled, np.ones(len(doubled), bool), s) == 1.0
    # 0.6 s apart along each axis (1.04 s): no longer a pair
    apart = np.concatenate([x, x + 0.6 * s])
    assert paired(apart, np.ones(len(apart), bool), s) == 0.0


def test_pairing_cause_tells_the_paired_from_the_others():
    """Stacked twins (0.17 s) on a thin lattice's corner, loose twins (0.35 s) elsewhere, each
    given a density: the fractions under rho_0, the medians and the neighbour counts are of
    the right particles."""
    s = 0.01
    x = lattice(6, s)
    params = Params(h=2.4 * s, rest_density=1.0, domain=(0.08, 0.08, 0.08), grid=(32, 32, 32))
    first, second = np.arange(4), np.arange(4, 8)                  # twins of these
    pos = np.concatenate([x, x[first] + 0.1 * s, x[second] + 0.2 * s])
    n = len(x)
    rho = np.full(len(pos), 1.01)
    rho[n:] = 0.9                                                  # the twins under rho_0 ...
    rho[np.r_[first, second]] = 0.95                               # ... and their partners too
    rho[8:12] = 0.98                                               # four unpaired under rho_0
    c = pairing_cause(pos, np.ones(len(pos), bool), rho * params.rest_density, params, s)
    paired_ids = np.r_[first, second, np.arange(n, len(pos))]
    assert c["paired"] == pytest.approx(len(paired_ids) / len(pos))
    assert c["stacked"] == pytest.approx(0.5)                      # the 0.1 s twins and partners
    assert c["of_paired"]["under_rest"] == 1.0 and c["of_paired"]["rho"] == pytest.approx(0.925)
    assert c["of_others"]["under_rest"] == pytest.approx(4 / (n - 8))
    assert c["of_others"]["rho"] == pytest.approx(1.01)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    within_h = (d < params.h).sum(axis=1) - 1                     # by brute force, itself left out
    others = np.setdiff1d(np.arange(len(pos)), paired_ids)
    assert c["of_paired"]["neighbours"] == np.median(within_h[paired_ids])
    assert c["of_others"]["neighbours"] == np.median(within_h[others])
    lone = pairing_cause(x, np.ones(n, bool), np.ones(n), params, s)
    assert lone["paired"] == 0.0 and np.isnan(lone["stacked"]) and np.isnan(lone["of_paired"]["rho"])


def test_the_measured_onset_is_the_smallest_h_over_the_threshold():
    hs = (4.0, 2.0, 3.0, 2.4)
    assert R.measured_onset(hs, (0.5, 0.0, 0.04, 0.02)) == 3.0
    assert R.measured_onset(hs, (0.01, 0.0, 0.02, 0.03)) is None     # 3% is not over 3%


@pytest.mark.parametrize("h_over_s", R.H_OVER_S)
def test_the_pairing_box_is_the_column_at_the_dam_breaks_model(h_over_s):
    sc = build_scene(R.regime_spec(h_over_s))
    p, s = sc.params, R.SPACING
    assert len(sc.position) == np.prod(R.COLUMN)
    assert p.domain[0] == pytest.approx(R.COLUMN[0] * s) and p.domain[2] == pytest.approx(R.COLUMN[2] * s)
    assert p.h == pytest.approx(h_over_s * s)
    assert 4.0 - 1e-9 <= p.h / p.dx <= 5.25 + 1e-9           # "about 4-6 cells per h"
    assert p.viscosity == pytest.approx(0.02 * p.h * math.sqrt(p.gas_constant) / 8)
    assert p.dt <= timestep.scene_bound(p, sc.velocity[:, :3])[0]
    assert p.density_kernel == p.pressure_kernel == "wendland" and p.wall_force == "solid" and p.clamp_pressure


def test_the_accuracy_grids_share_one_box():
    boxes = set()
    for c in R.ACCURACY_CELLS:
        p = build_scene(R.accuracy_spec(c)).params
        assert p.h / p.dx == pytest.approx(c)
        assert p.h == pytest.approx(R.ACCURACY_H * R.SPACING)
        boxes.add(tuple(round(L, 12) for L in p.domain))
    assert len(boxes) == 1


def test_a_short_pairing_run_reads_a_column_near_rest(ctx):
    """h = 4 s, its grid the smallest (8x24x8): settled 2 ms from the lattice, 6 ms free."""
    r = R.run_pairing(4.0, "gpu", t_settle=0.002, t_free=0.006, every=0.002)
    assert r["count"] == np.prod(R.COLUMN) and r["steps"] == round(0.006 / r["dt"])
    assert r["paired_start"] == 0.0 and 0.0 <= r["paired"] < 0.03
    # the lattice barely moves in 8 ms: the top within half a spacing, the first layer
    # still about half a spacing off each face, no particle on one
    assert abs(r["top_drift"]) < 0.5
    so = r["stand_off"]
    assert all(0.35 < so[k] < 0.65 for k in ("x", "z", "floor")) and so["on_face"] == 0, so
    assert 0.0 < r["kinetic_end"] < 0.05 and np.all(np.isfinite(r["kinetic"]))
    assert len(r["t"]) == 3 and r["ms_per_step"] > 0


def test_the_force_error_falls_on_a_finer_grid(ctx):
    """The lattice after 3 direct-sum steps at h = 2.4 s: at 3.2 cells per h the GPU's force
    was 8.6 g rms from the direct sums on the settled column, at 4.8 cells 1.5 g."""
    state = R.accuracy_state(t_settle=0.0005)
    assert not np.any(np.isnan(state.position))
    coarse, fine = R.run_accuracy(state, cells=(3.2, 4.8), steps=1)
    for r in (coarse, fine):
        assert r["count"] == np.prod(R.ACCURACY_COLUMN) and r["wall_particles"] > 0
        assert np.isfinite(r["total_g_rms"]) and r["total_g_p99"] >= r["total_g_rms"] > 0
    assert fine["total_g_rms"] < 0.5 * coarse["total_g_rms"]
    assert fine["density_rms"] < coarse["density_rms"]
