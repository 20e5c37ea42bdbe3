"""The energy account of glsph.tools.validation.energy closes (docs/validation.md, section 4,
"Where the column at rest gets its energy").

The column a / 2 wide (648 particles, from the lattice), inviscid, 500 steps by direct sums,
three ways. With the energy-consistent forces (Müller's form with the poly6 gradient, half
the wall force), with or without the solid's own pressure energy (the solid walls with poly6), the
conserved energy moves only by what the collisions take and Müller's second-order
deviation; with the wall force of before the wall force's non-potential half does work
that grows. In all the change of the energy equals the sum of the works it records, so
an account that drops or mis-scales a term (the wall's work, the U/2 of Müller's form, the
collisions' potential step, the solid's energy) fails one of them. Bounds from runs of 2026-12-16: residual
2e-4 and 1e-4, consistent energy beyond collisions +0.008, model wall work +0.27 (in g a).
"""
import pytest

from glsph.tools.validation.energy import balance, run_energy


@pytest.fixture(scope="module")
def runs():
    common = dict(width=0.05, viscosity=0.0)
    consistent = dict(kernel="poly6", wallscale=0.5, wallgrad="exact", **common)
    return {"consistent": run_energy(0.08, 0.016, **consistent),
            "solid": run_energy(0.08, 0.016, solid=True, **consistent),
            "model": run_energy(0.08, 0.016, **common)}


def test_the_account_closes_in_both(runs):
    for name, r in runs.items():
        b = balance(r)
        assert abs(b["residual"]) < 2e-3, (name, b)


@pytest.mark.parametrize("name", ["consistent", "solid"])
def test_the_energy_consistent_forces_conserve(runs, name):
    r = runs[name]
    assert (r["w_wall"] == 0).all()
    beyond_collisions = (r["energy"][-1] - r["energy"][0]) - (r["w_coll"][-1] - r["w_coll"][0])
    assert abs(beyond_collisions) < 0.02, beyond_collisions
    if name == "solid":
        assert r["e_solid"].max() > 0, "the solid holds energy (test setup)"


def test_the_models_wall_force_does_growing_work(runs):
    r = runs["model"]
    w = r["w_wall"]
    assert w[-1] > 0.15 and (w[-3:] > w[-4:-1]).all(), w
    assert r["energy"][-1] - r["energy"][0] > 0.2
