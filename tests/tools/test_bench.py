"""glsph.reference.baseline against the oracle, and `glsph bench` on a tiny sweep."""
from pathlib import Path

import numpy as np
import pytest

from glsph import Params
from glsph.reference import baseline, oracle


def _cloud_params(**kw):
    base = dict(h=0.2, mass=1.0 / 600 * 0.125, rest_density=1.0, gas_constant=20.0, viscosity=0.05,
                surface_tension=0.02, surface_threshold=0.5, dt=0.001)
    base.update(kw)
    return Params.create(n=32, **base)


@pytest.mark.parametrize("kw", [{}, {"surface_tension": 0.0, "clamp_pressure": True}])
def test_baseline_equals_direct_sums(rng, kw):
    """The cell-list step computes the oracle's direct sums: every pair within h, once."""
    params = _cloud_params(**kw)
    x = rng.uniform(0.25, 0.75, (600, 3))
    v = rng.normal(0.0, 0.3, (600, 3))
    x[7] = x[8]                                   # a pair at r = 0: grad W_spiky(0) = 0
    x[9] = [0.25, 0.25, 0.25]
    x[10] = [0.25 + params.h, 0.25, 0.25]         # a pair at exactly r = h: no contribution
    alive = rng.random(600) > 0.1
    want = oracle.evaluate(x, v, params, alive)
    got = baseline.evaluate(x, v, params, alive)
    for key, ref in want.items():
        scale = max(np.abs(ref).max(), 1e-300)
        assert np.abs(got[key] - ref).max() <= 1e-12 * scale, key
        assert not got[key][~alive].any(), key


def test_baseline_with_walls_equals_the_oracle(rng):
    from glsph.model.walls import wall_field
    params = _cloud_params(walls=True, surface_tension=0.0)
    x = rng.uniform(0.0, 1.0, (500, 3))
    v = rng.normal(0.0, 0.3, (500, 3))
    walls = wall_field(params)
    want = oracle.evaluate(x, v, params, walls=walls)
    got = baseline.evaluate(x, v, params, walls=walls)
    for key, ref in want.items():
        assert np.abs(got[key] - ref).max() <= 1e-12 * max(np.abs(ref).max(), 1e-300), key


def test_baseline_chunks_and_split_change_nothing(rng, monkeypatch):
    params = _cloud_params()
    x = rng.uniform(0.0, 1.0, (800, 3))
    v = rng.normal(0.0, 0.3, (800, 3))
    want = baseline.evaluate(x, v, params)
    monkeypatch.setattr(baseline, "CANDIDATE_BUDGET", 5000)     # many chunks
    monkeypatch.setattr(baseline, "KEEP_BUDGET", 0)             # regenerate pairs for the forces
    monkeypatch.setattr(baseline, "SPLIT", 1)                   # cells of edge h
    got = baseline.evaluate(x, v, params)
    for key in want:
        np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-12 * np.abs(want[key]).max())


def test_baseline_step_is_the_oracle_step(rng):
    params = _cloud_params()
    x = rng.uniform(0.25, 0.75, (400, 3))
    v = rng.normal(0.0, 0.3, (400, 3))
    want = oracle.step(x, v, None, params, direct=True)
    got = baseline.step(x, v, None, params)
    for key in ("position", "velocity", "density"):
        np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-12)


def test_neighbour_counts(rng):
    x = rng.uniform(0.0, 1.0, (500, 3))
    h = 0.15
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    want = (d < h).sum(axis=1) - 1
    np.testing.assert_array_equal(baseline.neighbour_counts(x, h), want)


# ---- glsph bench on a tiny sweep ----

DATA = Path(__file__).resolve().parents[1] / "data"


def test_bench_tiny_sweep(ctx, tmp_path):
    from glsph.tools import accuracy, bench
    from glsph import passes
    original = dict(vars(passes))
    case = bench.case
    groups = {
        "grid": [case("cup", 16)],
        "pareto": [case("cup", 16, self_correction=c) for c in (False, True)] + [case("cup", 16, precision="float16")]
                  + [case("cup", 16, scheme="paper")]
                  + [case("cup", 16, no_such_knob=1)],          # a knob this Params lacks: skipped, said why
        "accuracy": [case("tank", 16), case("cloud", 32, count=600)],
        "h": [case("cup", 16, h=0.15)],
        "count": [case("block", 16, count=600)],
        "regimes": [case("block", 16, h=0.092, count=600)],      # h < 2 dx: skipped, said why
    }
    shipped = {name: accuracy.state_from_file(name, DATA / f"{name}_direct_{steps}.npz")
               for name, steps in (("cup", 1800), ("tank", 300))}
    settings = bench.Settings(out=tmp_path, budget_s=0.3, min_steps=2, max_steps=3, baseline_budget_s=0.1,
                              states=shipped)
    lines = []
    rows = bench.run(groups, settings, log=lines.append, command="test")
    assert lines[0].startswith("renderer: ")
    assert vars(passes) == original, "the pass timer observes the passes; it must not replace them"
    for name in ("results.csv", "results.md", "bench_pareto.png", "bench_figure4.png"):
        assert (tmp_path / name).is_file(), name

    with open(tmp_path / "results.csv") as f:
        assert f.readline().strip().split(",") == bench.COLUMNS
    table = bench.read_csv(tmp_path / "results.csv")
    assert len(table) == len(rows) == 10         # grid and pareto share the cup at 16^3
    assert table[0]["group"] == "grid+pareto"
    measured = [r for r in table if "ms_step" in r]
    assert len(measured) == 8
    assert sorted(r["scheme"] for r in measured).count("paper") == 1
    skipped = [r for r in table if "ms_step" not in r]
    assert any("no_such_knob" in r["note"] for r in skipped)
    assert any("h = 0.092" in r["note"] and "two cells" in r["note"] for r in skipped)
    for r in measured:
        where = f"{r['state']} n={r['n']} {r['precision']}"
        assert r["ms_step"] > 0 and r["fps"] > 0 and r["passes"], where
        # fenced per-pass wall clock: every pass of the step ran and took time
        assert all(r[f"fenced_{p}"] > 0 for p in ("density", "force", "integrate")), where
        assert r["baseline_ms"] > 0 and r["speedup"] > 0, where
        assert r["nonfinite"] == 0, where
        for key in ("total_g_rms", "total_g_p99", "pressure_g_rms", "viscosity_g_rms", "density_rms",
                    "density_p99", "compression_rms", "acceleration_rel_l2"):
            assert np.isfinite(r[key]), (where, key)
        # stated bound (docs/bench.md): 16^3 with h = 0.15-0.2 is only 2.4-3.2 cells per kernel radius;
        # measured up to 9.9% of rho_0 (the cup in float16)
        assert r["density_rms"] < 0.12, where
    cups = [r for r in measured if r["state"] == "cup" and r["group"] != "h"]
    for r in cups:            # the Pareto axis: both settled states at the cup's knobs
        assert 0 < min(r["cup_g_rms"], r["tank_g_rms"]) <= r["settled_g_rms"] <= max(r["cup_g_rms"], r["tank_g_rms"])
        assert r["cup_g_rms"] == r["total_g_rms"]
    tank = next(r for r in measured if r["state"] == "tank")
    # the field's margin samples particles on the walls as well as inside (measured at
    # 16^3: 0.32% at the walls, 0.58% inside; clamped sampling had the walls 10x worse)
    assert tank["wall_particles"] > 0 and tank["density_rms_wall"] < 2 * tank["density_rms_inside"]
    cloud = next(r for r in measured if r["state"] == "cloud")
    # the cloud at 32^3 (600 particles): measured 1.54 g RMS total, 0.02 g surface, 0.69% density
    assert cloud["density_rms"] < 0.008 and cloud["total_g_rms"] < 1.8 and cloud["surface_g_rms"] < 0.03
    assert cloud["wall_particles"] == 0
    report = (tmp_path / "results.md").read_text()
    assert "paper FPS" in report and "Pareto front" in report and "Accuracy" in report
    front = bench.pareto_front([r for r in measured if "pareto" in r["group"]])
    assert front and all(f"{r['ms_step']:.1f} ms" in report for r in front)
    (tmp_path / "results.md").unlink()
    bench.rebuild(tmp_path, log=lines.append)           # --report-only: the same tables from the CSV
    assert (tmp_path / "results.md").read_text() == report


def test_pareto_front_and_errors():
    from glsph.tools import bench
    rows = [{"ms_step": t, "settled_g_rms": e} for t, e in ((1, 0.5), (2, 0.6), (2, 0.3), (3, 0.3), (4, 0.1))]
    assert [(r["ms_step"], r["settled_g_rms"]) for r in bench.pareto_front(rows)] == [(1, 0.5), (2, 0.3), (4, 0.1)]
    alive = np.array([True, True, False])
    ref = {k: np.array([[1.0, 0, 0], [0, -1.0, 0], [5, 5, 5]]) for _, k in bench.TERMS if k != "force_per_mass"}
    ref["density"] = np.array([1.0, 2.0, 3.0])
    got = {k: v * 1.01 for k, v in ref.items()}
    got["surface_force"] = np.zeros((3, 3))
    ref["surface_force"] = np.zeros((3, 3))
    err = bench.rel_errors(got, ref, alive)
    assert abs(err["density_rel_l2"] - 0.01) < 1e-12 and abs(err["pressure_rel_p99"] - 0.01) < 1e-12
    assert np.isnan(err["surface_rel_l2"])           # absent term: no error to state


def test_bench_command_line(tmp_path, capsys):
    from glsph import cli
    assert cli.main(["bench", "--only", "grid,nope", "--out", str(tmp_path)]) == 1
    assert "--only: unknown group(s) ['nope']" in capsys.readouterr().err


# ---- the roofline's counts ----

def test_roofline_counts_the_passes_work(ctx):
    """The density pass's kept fragments (its own occlusion queries) are the cells within the
    sized sprites' reach counted on the CPU, exactly; the force pass keeps at most the same
    count for its 4-slice draws (the mask only removes cells); the throughputs are positive
    and the limit is below the measured time."""
    import warnings
    from glsph.sim.simulation import Simulation
    from glsph.tools import accuracy
    from glsph.tools.bench import roofline
    st = accuracy.block_state(600, rest_density=1000.0, gas_constant=1000.0)
    params = st.params.replace(n=16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(params, st.position, st.velocity, st.alive, ctx=ctx)
    try:
        x = sim.read_particles()["position"]
        work = roofline.pass_work(sim)
        assert work["density"]["kept"] == roofline.cells_in_reach(x, params, 16)
        assert 0.5 * roofline.cells_in_reach(x, params, 4) < work["force"]["kept"] <= roofline.cells_in_reach(x, params, 4)
        assert work["force"]["attachments"] == 8
        pairs = roofline.cells_in_reach(x, params, 1)
        # every pair within h is a slice the density draws evaluate, and more (the sprites' squares)
        assert pairs < 16 * work["density"]["kept"]
        rows, rates = roofline.roofline(sim, steps=2)
    finally:
        sim.release()
    assert all(rates[k] > 0 for k in ("blend_1", "blend_4", "blend_8", "clear_8", "tap", "draw_s"))
    by = {r["name"]: r for r in rows}
    assert set(by) >= {"density", "particle_density", "force", "integrate"}
    for r in by.values():
        assert r["ms"] > 0 and r["limit_ms"] > 0, r
