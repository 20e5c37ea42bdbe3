"""The model on its defaults is a liquid; at the paper's spacings per h it is not
(glsph/tools/validation/liquid.py measures both: scripts/liquid_table.py prints the table).

A column at rest at 2.4 spacings per h keeps its particles apart, at 4 it pairs them within
0.2 s; the tank at rest for 2 s stays within bounds that the tank in the paper's regime fails on
every count. Both are long runs (minutes on llvmpipe): marked slow."""
import pytest

from glsph.tools.accuracy import paper_tank_spec
from glsph.tools.validation import liquid, regime

# At rest for 2 s from its settled start (scripts/liquid_table.py, llvmpipe): the tank pairs
# 0.0% of its particles, keeps 5.8e-5 g H of kinetic energy, its fastest particle over the last
# second at 0.040 sqrt(2 g H) and its top within -0.09%; the paper's tank (h = 4 spacings) 47%,
# 1.1e-3 g H, 0.169 and -7.6%. The bounds are a liquid's at rest, which the paper's tank fails on
# every count.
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
    assert set(failed(paper)) == set(AT_REST), (failed(paper), paper)


@pytest.mark.slow
def test_an_obstacle_standing_in_the_tank_lets_the_liquid_calm(ctx):
    """The tank with a ring standing through its pool (liquid.ring_in_tank, 1.5 s, 2 min): the
    liquid starts disturbed (none within 0.02 of the ring) and calms, 0.054 to 0.029 J/kg from
    0.5 to 1.5 s, its top at 0.27-0.28 m (the ring's cells solid cells). With the cells inside the ring's wall pushing straight
    up, the energy rose to 0.97 J/kg and the pool climbed the ring to 0.57 m."""
    rows = liquid.ring_in_tank(1.5)
    kinetic = [r["kinetic"] for r in rows]
    print(rows)
    assert kinetic[-1] < 0.6 * max(kinetic) and kinetic[-1] < 0.06, kinetic
    assert max(r["top"] for r in rows) < 0.32, [r["top"] for r in rows]
