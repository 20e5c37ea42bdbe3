"""glsph.tools.compare: short runs of the GPU against the direct sums, with stated tolerances.

The full comparison is scripts/compare.py (docs/compare.md). Here each scene runs a
few hundred steps at most; the bounds are budgets above what these runs measure
today (llvmpipe, float32, the defaults), in the quantity's own unit.
"""
import csv
import math

import numpy as np
import pytest

from glsph.tools import compare
from glsph.sim.scenes import load_scene

CUP_STEPS = 240                  # the first 435 particles have reached the cup's floor
CUP_FILL_DIFFERENCE_M = 0.003    # measured 0.7 mm (the particle spacing is 32 mm)
CUP_IN_CUP_DIFFERENCE = 0.02     # measured 435 against 435 particles in the cup
TANK_STEPS = 40
TANK_P_DIFFERENCE = 0.08         # measured 0.054 rho_0 g H (RMS over depth)
TANK_TOP_DIFFERENCE = 0.01       # measured 0.002 H
DAMBREAK_STEPS = 120             # T = 0.27
DAMBREAK_FRONT_DIFFERENCE_A = 0.03   # measured 0.011 a RMS


def _numbers(path):
    with open(path) as f:
        return {row["name"]: row["value"] for row in csv.DictReader(f)}


def test_fill_height_and_profile_of_a_column_at_rest():
    """A lattice at the cup scene's spacing filling its inner radius 8 layers high at rest
    density: the fill fraction is the lattice's in the column, the height its top to a
    fraction of a spacing."""
    scene = load_scene("paper-cup")
    s = scene.params.mass ** (1 / 3)
    wall = max(scene.obstacles, key=lambda o: o.r_in)
    floor = 0.05
    g = np.arange(-wall.r_in, wall.r_in, s) + s / 2
    y = floor + (np.arange(8) + 0.5) * s
    x = np.stack(np.meshgrid(g + 0.5, y, g + 0.5, indexing="ij"), -1).reshape(-1, 3)
    x = x[np.hypot(x[:, 0] - 0.5, x[:, 2] - 0.5) < wall.r_in - s / 2]
    alive = np.ones(len(x), bool)
    z, f = compare.fill_profile(x, alive, scene)
    # the lattice's own cross-section is a little under the circle's (cells cut at the edge)
    fraction = len(x) / len(y) * s * s / (math.pi * wall.r_in ** 2)
    assert f[(z > 2 * s) & (z < 6 * s)] == pytest.approx(fraction, rel=0.02)
    assert compare.fill_height(x, alive, scene) == pytest.approx(8 * s, abs=0.5 * s)
    jet = x[:50].copy()
    jet[:, 1] += 0.35                      # a few particles well above: no liquid surface there
    both = np.concatenate([x, jet])
    assert compare.fill_height(both, np.ones(len(both), bool), scene) == pytest.approx(
        compare.fill_height(x, alive, scene), abs=1e-3)
    assert compare.fill_height(x, np.zeros(len(x), bool), scene) == 0.0


def test_compare_cup_short(tmp_path):
    """The paper's cup, whose 32^3 grid pours in a few hundred steps; `cup` runs the same code."""
    compare.run("paper-cup", tmp_path, steps=CUP_STEPS, log=None)
    n = _numbers(tmp_path / "paper-cup_numbers.csv")
    assert (tmp_path / "paper-cup.png").stat().st_size > 0
    assert float(n["fill_height_direct_m"]) > 0.01, "the liquid has reached the floor"
    assert abs(float(n["fill_height_difference_m"])) < CUP_FILL_DIFFERENCE_M
    a, b = int(n["in_cup_gpu"]), int(n["in_cup_direct"])
    assert abs(a - b) <= CUP_IN_CUP_DIFFERENCE * b and b > 100
    with open(tmp_path / "paper-cup_curves.csv") as f:
        curves = {row["curve"] for row in csv.DictReader(f)}
    assert curves == {"fill height", "settled profile"}


def test_compare_tank_short(tmp_path):
    compare.run("tank", tmp_path, steps=TANK_STEPS, log=None)
    n = _numbers(tmp_path / "tank_numbers.csv")
    assert float(n["p_half_rms_difference"]) < TANK_P_DIFFERENCE
    assert abs(float(n["top_over_H_gpu"]) - float(n["top_over_H_direct"])) < TANK_TOP_DIFFERENCE


def test_compare_dambreak_short_from_the_command_line(tmp_path, capsys):
    from glsph import cli
    assert cli.main(["compare", "dambreak", "--steps", str(DAMBREAK_STEPS), "--out", str(tmp_path)]) == 0
    assert "wrote" in capsys.readouterr().out
    n = _numbers(tmp_path / "dambreak_numbers.csv")
    assert float(n["front_rms_difference_a"]) < DAMBREAK_FRONT_DIFFERENCE_A
    assert (tmp_path / "dambreak.png").is_file()
    assert cli.main(["compare", "dambreak", "--steps", "5", "--out", str(tmp_path)]) == 1
    assert "at least 10" in capsys.readouterr().err
