"""glsph.baseline against the oracle, and `glsph bench` on a tiny sweep."""
import numpy as np
import pytest

from glsph import Params, baseline, oracle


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
    from glsph.walls import wall_field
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

def test_bench_tiny_sweep(ctx, tmp_path):
    from glsph import bench, passes
    original = dict(vars(passes))
    groups = {
        "grid": [bench.Case("cup", 16)],
        "pareto": [bench.Case("cup", 16, self_correction=c) for c in (False, True)]
                  + [bench.Case("cup", 16, precision="float16")],
        "states": [bench.Case("tank", 16), bench.Case("cloud", 32, count=600, self_correction=True)],
        "h": [bench.Case("cup", 16, h=0.15)],
        "count": [bench.Case("block", 16, count=600)],
        "regimes": [bench.Case("block", 16, h=0.092, count=600)],      # h < 2 dx: skipped, said why
    }
    settings = bench.Settings(out=tmp_path, settle=150, tank_settle=30, budget_s=0.3, min_steps=2, max_steps=3,
                              baseline_budget_s=0.1)
    lines = []
    rows = bench.run(groups, settings, log=lines.append, command="test")
    assert lines[0].startswith("renderer: ")
    assert vars(passes) == original, "the pass timer must put the pass functions back"
    for name in ("results.csv", "results.md", "bench_pareto.png", "bench_figure4.png", "cup_settled_150.npz"):
        assert (tmp_path / name).is_file(), name

    with open(tmp_path / "results.csv") as f:
        assert f.readline().strip().split(",") == bench.COLUMNS
    table = bench.read_csv(tmp_path / "results.csv")
    assert len(table) == len(rows) == 8          # grid and pareto share the cup at 16^3
    assert table[0]["group"] == "grid+pareto"
    measured = [r for r in table if "ms_step" in r]
    assert len(measured) == 7
    skipped = [r for r in table if "ms_step" not in r]
    assert "h = 0.092" in skipped[0]["note"] and "two cells" in skipped[0]["note"]
    for r in measured:
        where = f"{r['state']} n={r['n']} {r['precision']}"
        assert r["ms_step"] > 0 and r["fps"] > 0 and r["passes"], where
        # fenced per-pass wall clock: every pass of the step ran and took time
        assert all(r[f"fenced_{p}"] > 0 for p in ("density", "force", "integrate")), where
        assert r["baseline_ms"] > 0 and r["speedup"] > 0, where
        assert r["nonfinite"] == 0, where
        for term in ("density", "acceleration", "force"):
            for m in ("l2", "p99"):
                assert np.isfinite(r[f"{term}_{m}"]), (where, term, m)
        # stated bounds (docs/bench.md): 16^3 with h = 0.15-0.2 is only 2.4-3.2 cells per kernel radius
        assert r["density_l2"] < 0.15, where
    cloud = next(r for r in measured if r["state"] == "cloud")
    assert cloud["density_l2"] < 0.02 and cloud["pressure_l2"] < 0.25 and cloud["viscosity_l2"] < 0.02
    assert cloud["surface_l2"] < 0.15 and cloud["acceleration_l2"] < 0.25
    report = (tmp_path / "results.md").read_text()
    assert "paper FPS" in report and "Pareto" in report
    (tmp_path / "results.md").unlink()
    bench.rebuild(tmp_path, log=lines.append)           # --report-only: the same tables from the CSV
    assert (tmp_path / "results.md").read_text() == report


def test_pareto_front_and_errors():
    from glsph import bench
    rows = [{"ms_step": t, "acceleration_l2": e} for t, e in ((1, 0.5), (2, 0.6), (2, 0.3), (3, 0.3), (4, 0.1))]
    assert [(r["ms_step"], r["acceleration_l2"]) for r in bench.pareto_front(rows)] == [(1, 0.5), (2, 0.3), (4, 0.1)]
    alive = np.array([True, True, False])
    ref = {k: np.array([[1.0, 0, 0], [0, -1.0, 0], [5, 5, 5]]) for _, k in bench.TERMS if k != "force_per_mass"}
    ref["density"] = np.array([1.0, 2.0, 3.0])
    got = {k: v * 1.01 for k, v in ref.items()}
    got["surface_force"] = np.zeros((3, 3))
    ref["surface_force"] = np.zeros((3, 3))
    err = bench.rel_errors(got, ref, alive)
    assert abs(err["density_l2"] - 0.01) < 1e-12 and abs(err["pressure_p99"] - 0.01) < 1e-12
    assert np.isnan(err["surface_l2"])           # absent term: no error to state


def test_bench_command_line(tmp_path, capsys):
    from glsph import cli
    assert cli.main(["bench", "--only", "grid,nope", "--out", str(tmp_path)]) == 1
    assert "--only: unknown group(s) ['nope']" in capsys.readouterr().err
