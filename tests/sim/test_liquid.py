"""The model on its defaults is a liquid; at the paper's spacings per h it is not
(glsph/tools/validation/liquid.py measures both: scripts/liquid_table.py prints the table).

A column at rest at 2.4 spacings per h keeps its particles apart, at 4 it pairs them within
0.2 s; the tank at rest for 2 s meets the goals a liquid at rest must, the tank in the paper's
regime does not. Both are long runs (1 and 4 min on llvmpipe): marked slow."""
import pytest

from glsph.tools.accuracy import paper_tank_spec
from glsph.tools.validation import liquid, regime

# a liquid at rest for 2 s (the tank): the fastest particle over the last second under 5% of
# sqrt(2 g H), the kinetic energy under 1e-4 g H, the top within 1%, at most 3% paired
AT_REST = {"fastest": 0.05, "kinetic_gH": 1e-4, "top_drift": 0.01, "paired": 0.03}


def failed(result, goals=AT_REST):
    return [k for k, bound in goals.items() if not abs(result[k]) < bound]


@pytest.mark.slow
def test_a_column_at_the_default_spacing_keeps_its_particles_apart_the_paper_regime_pairs(ctx):
    """The column at rest of scripts/regime.py, free for 0.2 s after a short settling: none
    of its particles paired at 2.4 spacings per h there, 25% at 4 (1 min)."""
    apart = regime.run_pairing(2.4, t_free=0.2, every=0.05)
    assert apart["paired_start"] == 0.0 and apart["paired"] < 0.03, apart["paired"]
    pairs = regime.run_pairing(4.0, t_free=0.2, every=0.05)
    assert pairs["paired"] > 0.10, pairs["paired"]


@pytest.mark.slow
def test_the_tank_holds_at_rest_the_paper_regime_does_not(ctx):
    tank = liquid.measure("tank", 2.0)
    print("\n".join(liquid.table([tank])))
    assert not failed(tank), (failed(tank), tank)
    paper = liquid.measure(paper_tank_spec(), 2.0)
    print("\n".join(liquid.table([paper])))
    assert failed(paper), paper
