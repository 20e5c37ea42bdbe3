"""Short versions of the validation cases of glsph.tools.validation. Every bound is
derived in its test's docstring from the data's resolution, theory or a stated
error budget, never from the code's own output.

The full runs are scripts/validate.py (docs/validation.md). Here each case is
cut to a few seconds of llvmpipe time; the whole file takes about a minute.
"""
import math

import numpy as np
import pytest

from glsph.tools import validation as V
from glsph.tools.accuracy import paper_tank_spec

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
    """The "direct" runs (glsph.reference.baseline's cell list) step exactly as
    glsph.reference.oracle.step(direct=True) on the dambreak scene."""
    c = V.oracle_check(steps=1)
    assert c["position"] < 1e-12 and c["density"] < 1e-12


# The model's own error against the data at this resolution, without any grid:
# Müller's direct sums on the dambreak scene (its floor's skin friction), 0.26 a rms up
# to T = 5.55 from the shipped column (docs/validation.md, section 4; 0.27 a from the
# column settled with the two-step splat filter, the bound's half a kernel covers it)
MODEL_FRONT_ERROR = 0.26


def test_dambreak_front_follows_martin_moyce(ctx):
    """Up to T = 2.0 on the scene's grid: the data's third point is at T = 1.997 and the
    front is sampled every 0.05 in T, so the run covers it and no more time than that.
    Bounds from data, theory and a budget:
    - |Z_sim - Z_data| < the model's own error (MODEL_FRONT_ERROR, direct sums)
      + the grid's resolution of the front (foremost particle + s/2): a kernel
      radius h plus half a spacing, (h + s/2) / a;
    - no faster than Ritter's inviscid dam break, Z <= 1 + 2 T (dZ/dT = 2 in
      these units: an inviscid front cannot outrun it without gaining energy);
    - rho / rho_0 (99th percentile) < 1 + 2 g 2a / c^2 (hydrostatic, doubled by
      Müller's force) + U^2 / 2c^2 (stagnation at Ritter's front speed U =
      2 sqrt(g 2a)) + 2.33 x 3.3% (the 99th percentile of the grid's density
      error, rms 3.3% at h = 3.2 dx in the README): 1.097.
    Mutations caught: gravity four times over in the shaders (u_gravity x 4 in
    the pipeline's constants) runs the front 1.0 a past the data at T = 1.22;
    the pressure force quartered (u_wendland_grad / 4) runs it 0.47 a past the
    data at T = 2 and compresses the column to rho_99% = 1.19 rho_0 (the MPS
    check alone would not catch it: that front stays within 0.15 a of MPS's)."""
    r = V.run_dambreak(T_end=2.0)
    assert r["start"] == "shipped"      # the column settled behind the gate, walls on
    e = V.front_error(r)
    assert e["points"] == 3
    # and near the experiment's own scatter (its two column sizes differ by about 0.2 a)
    # plus the goal for the GPU's distance from the direct sums of the same model (0.15 a):
    # 0.35 a. The goal of 0.25 a rms to T = 5 is not met (docs/validation.md); measured
    # +0.19, +0.27, +0.33 a at these three points (one step of the splat filter and its
    # column: +0.18, +0.28, +0.31; the plain splat before splat_filter,
    # from its own column: +0.20, +0.28, +0.30; the continuum wall before the solid's
    # layers: +0.17, +0.27, +0.31; its slip floor: +0.17, +0.28, +0.33; with
    # poly6's paired column before: +0.21, +0.31, +0.34; the walls before the solid's own
    # pressure: +0.12, +0.18, +0.21 a, with a column at rest that gained energy)
    assert np.all(np.abs(e["err"]) < 0.35), e["err"]
    h, a, s = r["h"], r["a"], r["spacing"]
    budget = MODEL_FRONT_ERROR + (h + s / 2) / a
    for T, zd, zs in zip(e["T"], e["Z_data"], e["Z_sim"]):
        assert abs(zs - zd) < budget, f"front {zs:.3f} a at T = {T}, data {zd:.3f} a"
        assert zs <= 1 + 2 * T, f"front {zs:.3f} a at T = {T} outruns Ritter's 1 + 2T"
    c2, g = r["gas_constant"], r["g"]
    U = 2 * math.sqrt(g * 2 * a)
    assert np.nanmax(r["rho_p99"]) < 1 + 2 * g * 2 * a / c2 + U * U / (2 * c2) + 2.33 * 0.033
    T_data, Z_data = V.martin_moyce()
    assert r["Z"][-1] > np.interp(r["T"][-1], T_data, Z_data) - budget
    # Koshizuka & Oka's MPS front, another particle model of the same collapse, leads the
    # data as this one does; within 0.15 a (the goal for the GPU against the direct sums
    # of its own model) at each of its points up to T = 2. Measured: at most 0.09 a.
    mps = V.front_error(r, V.koshizuka_oka_mps())
    assert mps["points"] >= 12 and mps["max_abs"] < 0.15, mps["err"]


def test_hydrostatic_tank(ctx):
    """The paper's tank (walls on, h = 4 spacings) after 0.5 s, against bounds from the kernel. No shorter:
    the lattice start sloshes until then (p_half_all between 0.16 and 0.23 from 0.2 to
    0.45 s on the GPU), and from 0.5 s on the profile is flat (p_half_all 0.176-0.179,
    top / H 0.909-0.910 up to 0.64 s), so the test sees the pool at rest.
    - the top h of the pool reads low and, with clamp_pressure, is squeezed to
      rest: at most by int_0^h f(d) dd = E[z+] of W_poly6 = 0.123 h (f(d) the
      kernel's share beyond a plane at depth d); the top particle layer sits s/2
      under H: top / H > 1 - (0.123 h + s/2) / H;
    - the SPH density within h of the floor is at rest within 2 g H / c^2
      (hydrostatic, doubled by Müller's force) + 0.83% (the grid's density
      error at h = 6.4 dx, README) + 0.3% (trilinear sampling of the wall field,
      (dx/h)^2 / 8): 2.6%, bound 3%;
    - Müller's force carries the weight at twice the pressure, so p / 2 follows
      rho_0 g (H - y) far better than p does (p_half_all < p_all / 2), and at
      worst the clamped top h carries none: rms sqrt((h/H)^3 / 3);
    - the squeeze's potential energy bounds the motion: v_rms < sqrt(2 g 0.123 h).
    Mutation caught: the pressure force quartered (u_wendland_grad / 4 in
    the pipeline's constants) compresses the floor layer past its density budget."""
    spec = paper_tank_spec()            # poly6's density, whose constants the bounds use
    r = V.run_tank(0.5, 0.1, samples=3, scene=spec)
    H, s, h = spec["block"][0]["hi"][1], spec["block"][0]["spacing"], spec["params"]["h"]
    c2, g = spec["params"]["gas_constant"], 9.81
    assert r["top_over_H"] > 1 - (0.123 * h + s / 2) / H
    assert abs(r["rho_sph_floor"] - 1) < 0.03 and 2 * g * H / c2 + 0.0083 + 0.003 < 0.03
    assert r["p_half_all"] < r["p_all"] / 2
    assert r["p_half_all"] < math.sqrt((h / H) ** 3 / 3)
    assert r["v_rms"][-1] < math.sqrt(2 * g * 0.123 * h)


def rayleigh_a4_bound(r, t):
    """|a4(t)| / |a4(0)| at most: the l = 4 mode a4(0) cos(2 pi t / T) exp(-t / tau)
    with Rayleigh's damped period T within 10% and Lamb's decay time tau, plus the
    lattice ball's own |a4| < 0.08 (test_shape_measures_on_lattice_shapes). The first
    swing passes it; the ringing after it is slower on the liquid model, 1.29x
    Rayleigh's on the GPU and 1.43x by the direct sums (docs/validation.md, "Drop")."""
    ray = r["rayleigh"][4]
    worst = max(abs(math.cos(2 * math.pi * t / (f * ray["damped_period"]))) for f in np.linspace(0.9, 1.1, 41))
    return worst * math.exp(-t / ray["decay_time"]) + 0.08 / abs(r["a4"][0])


def test_drop_becomes_round(ctx):
    """Surface tension pulls the cube's l = 4 deformation down as Rayleigh's mode
    does: after 12 ms (past the quarter period, 10.7 ms) |a4| is within
    rayleigh_a4_bound of its start; without surface tension it is not (a cube
    with no restoring force keeps its shape). The start is the lattice cube
    (sphericity < 0.9: test_shape_measures_on_lattice_shapes).
    Mutation caught: the surface force quartered (u_surface_tension / 4 in
    the pipeline's constants; period 2x) leaves |a4| above the bound."""
    r = V.run_drop(t_end=0.012, every=40)
    assert r["sphericity"][0] < 0.9
    bound = rayleigh_a4_bound(r, r["t"][-1])
    assert abs(r["a4"][-1]) < bound * abs(r["a4"][0])
    assert r["sphericity"][-1] > r["sphericity"][0]
    still = V.run_drop(t_end=0.012, every=120, surface_tension=0.0)
    assert abs(still["a4"][-1]) > bound * abs(still["a4"][0])


def test_the_report_keeps_the_walls_section(tmp_path):
    """scripts/validate.py rewrites sections 1-3 of validation.md; section 4 (the walls'
    own runs) is carried over whole, and a missing file gives none."""
    from glsph.tools.validation.report import walls_section
    doc = tmp_path / "validation.md"
    assert walls_section(doc) == ""
    doc.write_text("# Validation\n## 1. Dam break\nold numbers\n## 4. The walls\nkept\n### energy\nalso kept\n")
    assert walls_section(doc) == "\n## 4. The walls\nkept\n### energy\nalso kept\n"
