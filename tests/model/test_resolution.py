"""Resolution from physics (glsph/model/resolution.py): h from the spacing, the grid from h,
dt from the stability bound, each replaceable by the scene; the pairing regime warns."""
import json
import math

import pytest

from glsph.model import resolution
from glsph.model.errors import GlsphWarning, ParameterError
from glsph.sim import timestep
from glsph.sim.scenes import scene_from_toml

POOL = """
name = "pool"
[params]
{params}
[[block]]
lo = [0.0, 0.0, 0.0]
hi = [0.5, 0.1, 0.5]
spacing = 0.025
"""


def pool(**params):
    params.setdefault("domain", [0.5, 0.25, 0.5])
    return scene_from_toml(POOL.format(params="\n".join(f"{k} = {json.dumps(v)}" for k, v in params.items())))


def test_h_grid_and_dt_follow_from_the_spacing():
    p = pool().params
    assert p.h == pytest.approx(resolution.H_PER_SPACING * 0.025)
    # the mass at which the block's lattice reads the rest density inside (not rho_0 s^3,
    # which Wendland C2 reads 1.7% high at 2.4 spacings)
    reading = resolution.lattice_reading(0.025, p.h, p.density_kernel)
    assert reading == pytest.approx(1.0175, abs=1e-4)
    assert p.mass * reading / 0.025 ** 3 == pytest.approx(p.rest_density, rel=1e-12)
    # the coarsest grid of cubic cells no larger than h / CELLS_PER_H, every axis a multiple of 4
    assert p.dx <= p.h / resolution.CELLS_PER_H + 1e-12
    assert all(c % 4 == 0 for c in p.grid) and p.grid[0] == 2 * p.grid[1] == p.grid[2]
    assert p.grid[1] - 4 < 0.25 / (p.h / resolution.CELLS_PER_H)
    bound, _ = timestep.scene_bound(p, [[0.0, 0.0, 0.0]])
    assert 0.9 * bound <= p.dt <= bound


def test_a_scene_may_give_each_of_them():
    p = pool(h=0.1, grid=[40, 20, 40], dt=1e-4).params
    assert (p.h, p.grid, p.dt) == (0.1, (40, 20, 40), 1e-4)
    assert pool(h=0.1).params.grid == resolution.grid_from_h((0.5, 0.25, 0.5), 0.1)
    assert pool(grid=[32, 16, 32]).params.grid == (32, 16, 32)


def test_the_grid_is_the_coarsest_that_resolves_h():
    assert resolution.grid_from_h((1.0, 1.0, 1.0), 0.1) == (64, 64, 64)       # h / dx = 6.4 exactly
    assert resolution.grid_from_h((1.0, 1.0, 1.0), 0.099) == (68, 68, 68)
    # non-cubic boxes: a common cubic cell with every axis a multiple of 4
    grid = resolution.grid_from_h((1.5, 0.25, 0.075), 0.02)
    dx = 1.5 / grid[0]
    assert all(abs(L / dx - g) < 1e-9 and g % 4 == 0 for L, g in zip((1.5, 0.25, 0.075), grid))


def test_a_domain_without_such_a_grid_is_refused_by_name():
    with pytest.raises(ParameterError, match=r"domain .*no grid of cubic cells.*give grid"):
        resolution.grid_from_h((1.0, math.pi / 3, 1.0), 0.1)


def test_the_pairing_regime_warns_in_the_log_and_in_the_run(ctx):
    import glsph
    assert resolution.pairing_warning(0.1, 0.1 / 2.4) is None
    assert resolution.pairing_warning(0.1, 0.1 / (0.99 * resolution.PAIRING_ONSET)) is None
    assert resolution.pairing_warning(0.1, 0.1 / resolution.PAIRING_ONSET) is not None
    text = resolution.pairing_warning(0.2, 0.032)
    assert "6.25 particle spacings" in text and "Where particles pair" in text
    # the default short-range part holds the column to 3.5 spacings; from 4 it pairs as well
    assert resolution.pairing_warning(0.1, 0.1 / 3.5, 1e-4) is None
    assert resolution.pairing_warning(0.1, 0.1 / 3.5, 1e-5) is not None
    assert "from 4 spacings" in resolution.pairing_warning(0.1, 0.1 / 4.0, 1e-4)
    scene = pool(h=0.15, grid=[32, 32, 32], domain=[0.5, 0.5, 0.5])            # 6 spacings
    with pytest.warns(GlsphWarning, match=r"6\.00 particle spacings"):
        sim = glsph.Simulation.from_scene(scene)
    try:
        assert any("particle spacings" in w for w in sim.warnings)
    finally:
        sim.release()
    calm = glsph.Simulation.from_scene(pool(h=3.5 * 0.025))          # the default repulsion, 1e-4
    try:
        assert not any("particle spacings" in w for w in calm.warnings)
    finally:
        calm.release()
