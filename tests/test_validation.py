"""Short versions of the validation cases of glsph.validation, with stated tolerances.

The full runs are scripts/validate.py (docs/validation.md). Here each case is
cut to a few seconds of llvmpipe time; the whole file takes about a minute.
"""
import math
from pathlib import Path

import numpy as np
import pytest

from glsph import validation as V

CSV = Path(__file__).resolve().parents[2] / "shared" / "validation" / "martin_moyce_1952.csv"


def test_martin_moyce_table_is_the_shared_csv():
    if not CSV.exists():
        pytest.skip(f"{CSV} is not in this checkout")
    T, Z = V.martin_moyce(CSV)
    T0, Z0 = V.martin_moyce()
    np.testing.assert_array_equal(T, T0)
    np.testing.assert_array_equal(Z, Z0)


def test_shape_measures_on_lattice_shapes():
    s = 1 / 12
    g = (np.arange(24) - 11.5) * s
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    R = (3 / (4 * math.pi)) ** (1 / 3)
    ones = lambda p: (np.ones(len(p)), np.ones(len(p), bool))   # noqa: E731
    ball = x[np.linalg.norm(x, axis=1) < R]
    cube = x[(np.abs(x) < 0.5).all(axis=1)]
    b = V.drop_shape(ball, *ones(ball), 1.0)
    c = V.drop_shape(cube, *ones(cube), 1.0)
    assert b["sphericity"] > 0.97 and c["sphericity"] < 0.9
    assert c["a4"] < -0.5 and abs(b["a4"]) < 0.08
    # a sphere bulged to r = R (1 + eps K4): a4 = eps (on a finer lattice, 27 000 particles)
    g = (np.arange(60) - 29.5) / 30
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    u = x / np.linalg.norm(x, axis=1)[:, None]
    for eps in (0.1, -0.1):
        bulged = x[np.linalg.norm(x, axis=1) < R * (1 + eps * V.cubic_harmonic(u))]
        assert V.drop_shape(bulged, *ones(bulged), 1.0)["a4"] == pytest.approx(eps, abs=0.015)
    # spray (density under half the rest density) is left out and counted
    rho = np.ones(len(ball))
    rho[:10] = 0.1
    assert V.drop_shape(ball, rho, np.ones(len(ball), bool), 1.0)["spray"] == 10


def test_rayleigh_and_the_oscillation_fit():
    # l = 2, water, R = 1 mm: omega^2 = 8 sigma / (rho R^3) = 8 * 0.0728 / (1000 * 1e-9)
    r = V.rayleigh(2, 7.28e-5, 1.0, 1e-3)
    assert r["period"] == pytest.approx(2 * math.pi / math.sqrt(8 * 0.0728 / 1e-6), rel=1e-12)
    assert r["decay_time"] is None
    assert V.rayleigh(4, 7.28e-5, 1.0, 1e-3, nu=1e-6)["decay_time"] == pytest.approx(1e-6 / (27 * 1e-6))
    t = np.linspace(0, 0.2, 201)
    y = 0.3 * np.exp(-t / 0.08) * np.cos(2 * math.pi * t / 0.045 + 0.4) - 0.02
    fit = V.fit_oscillation(t, y, 0.0, period_guess=0.04)
    assert fit["period"] == pytest.approx(0.045, rel=0.01) and fit["r2"] > 0.999


def test_direct_reference_is_the_oracle():
    """The "direct" runs (glsph.baseline's cell list) step exactly as
    glsph.oracle.step(direct=True) on the dambreak scene."""
    c = V.oracle_check(steps=1)
    assert c["position"] < 1e-12 and c["density"] < 1e-12


def test_dambreak_front_follows_martin_moyce(ctx):
    """Up to T = 2.1 on the scene's grid: the front within 20% of the data at
    T = 1.22 and T = 2.0 (measured: -5% and +6%), and the density within a few
    percent (99th percentile of rho / rho_0 under 1.10; measured 1.077)."""
    r = V.run_dambreak(T_end=2.1)
    e = V.front_error(r)
    assert e["points"] == 3
    for T, zd, zs in zip(e["T"], e["Z_data"], e["Z_sim"]):
        if T > 1.0:
            assert abs(zs - zd) < 0.2 * zd, f"front {zs:.3f} a at T = {T}, data {zd:.3f} a"
    assert np.nanmax(r["rho_p99"]) < 1.10
    assert r["Z"][-1] > 2.0


def test_hydrostatic_tank(ctx):
    """The tank scene (walls on) after 0.5 s: the pool stands (its top within 15% of
    the nominal depth H: without the wall field it falls to half), the SPH density
    within h of the floor within 5% of rest, and the pressure, halved as Müller's
    force needs (hydrostatic_errors), within 25% rms of rho_0 g (H - y) over the
    depth (measured: top 0.91 H, floor 1.013, 17%). The pool is only 1.5 h deep:
    every layer is within a kernel of the floor or the free surface."""
    r = V.run_tank(0.5, 0.1, samples=3, scene="tank")
    assert r["top_over_H"] > 0.85
    assert abs(r["rho_sph_floor"] - 1) < 0.05
    assert r["p_half_all"] < 0.25
    assert r["v_rms"][-1] < 0.2


def test_drop_becomes_round(ctx):
    """Surface tension rounds the cube within 12 ms (sphericity from 0.88 above 0.93;
    measured 0.977); without it the cube stays a cube (within 0.01 over 5 ms;
    measured +0.006)."""
    r = V.run_drop(t_end=0.012, every=40)
    assert r["sphericity"][0] < 0.9
    assert r["sphericity"].max() > 0.93
    still = V.run_drop(t_end=0.005, every=50, surface_tension=0.0)
    assert abs(still["sphericity"][-1] - still["sphericity"][0]) < 0.01
