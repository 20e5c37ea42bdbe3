"""The model on its defaults is a liquid; at the paper's spacings per h it is not
(glsph/tools/validation/liquid.py measures both: scripts/liquid_table.py prints the table).

A pool started on a lattice at 2.4 spacings per h keeps its particles apart; the same pool at
6 spacings per h (the paper's regime, its own mass and grid) pairs them within a few tenths of
a second. The tank at rest for 2 s meets the goals a liquid at rest must (slow: 2 min)."""
import pytest

from glsph.tools.accuracy import paper_tank_spec
from glsph.tools.validation import liquid

POOL = {"name": "pool", "params": {"domain": [0.4, 0.4, 0.4], "rest_density": 1.0, "gas_constant": 400.0},
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [0.4, 0.1, 0.4], "spacing": 0.025}]}
# a liquid at rest for 2 s (the tank): the fastest particle over the last second under 5% of
# sqrt(2 g H), the kinetic energy under 1e-4 g H, the top within 1%, at most 3% paired
AT_REST = {"fastest": 0.05, "kinetic_gH": 1e-4, "top_drift": 0.01, "paired": 0.03}


def failed(result, goals=AT_REST):
    return [k for k, bound in goals.items() if not abs(result[k]) < bound]


def test_a_pool_at_the_default_spacing_keeps_its_particles_apart_the_paper_regime_pairs(ctx):
    apart = liquid.measure(POOL, 0.3, every=0.1)
    assert apart["spacings_per_h"] == pytest.approx(2.4, rel=0.01)
    assert apart["paired"] < 0.03, apart
    paired = liquid.measure(POOL, 0.3, every=0.1, h=0.15, n=16)      # 6 spacings, 6 cells
    assert paired["paired"] > 0.10, paired


@pytest.mark.slow
def test_the_tank_holds_at_rest_the_paper_regime_does_not(ctx):
    tank = liquid.measure("tank", 2.0)
    print("\n".join(liquid.table([tank])))
    assert not failed(tank), (failed(tank), tank)
    paper = liquid.measure(paper_tank_spec(), 2.0)
    print("\n".join(liquid.table([paper])))
    assert failed(paper), paper
