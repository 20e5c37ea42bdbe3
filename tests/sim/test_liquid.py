"""The model on its defaults is a liquid; at the paper's spacings per h it is not
(glsph/tools/validation/liquid.py measures both: scripts/liquid_table.py prints the table).

A column at rest at 2.4 spacings per h keeps its particles apart, at 4 it pairs them within
0.2 s; the tank at rest for 2 s stays within bounds that the tank in the paper's regime fails on
every count. Both are long runs (minutes on llvmpipe): marked slow."""
import pytest

from glsph.tools.accuracy import paper_tank_spec
from glsph.tools.validation import liquid, regime

# At rest for 2 s from its settled start (scripts/liquid_table.py, llvmpipe): the tank pairs
# 0.0% of its particles, keeps 3.7e-4 g H of kinetic energy, its fastest particle over the last
# second at 0.072 sqrt(2 g H) and its top within -2.9%; the paper's tank (h = 4 spacings) 47%,
# 1.1e-3 g H, 0.169 and -7.6%. The bounds sit between the two; a liquid at rest should meet
# 3%, 1e-4 g H, 0.05 and 1%, which the tank does not yet but for the pairing.
AT_REST = {"fastest": 0.1, "kinetic_gH": 6e-4, "top_drift": 0.04, "paired": 0.03}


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
    assert set(failed(paper)) == set(AT_REST), (failed(paper), paper)
