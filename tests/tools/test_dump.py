"""Shader debugging dumps (glsph.tools.dump): files, layout, oracle, CLI, broken shaders.

The scene is the cup at 16^3 (h = 0.15) with surface tension switched on, so
that all four passes run, stepped 30 times so that about a hundred particles
have left the nozzle. The reassembly below is written from the manifest's
numbers alone, independently of glsph.gpu.atlas.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import glsph
from glsph.tools import dump as dumps
from glsph.model.errors import GlsphError, ParameterError, ShaderError

ROOT = Path(__file__).resolve().parents[2]
SCENE = dict(n=16, h=0.15, surface_tension=0.02)
STEPS = 30
# float32 GPU against the float64 oracle: max |gpu - oracle| / max |oracle| per field
# (the same tolerance as tests/passes/test_gpu_fields.py); the integrate pass's position error
# is relative to the largest displacement of the step, its velocity error to the
# largest speed (max norm over particles, so wider than test_gpu_particles' L2 norm)
FIELD_TOL = 2e-5
STATE_TOL = 1e-4
# the CLI runs use h = 0.2, where the cup's dt is within the stability bound (no warning
# on stderr besides the one error line); in-process, the bound's warning is expected
CLI_SCENE = ["--set", "n=20"]                   # h = 2.4 spacings = 2 cells: no regime warning
pytestmark = pytest.mark.filterwarnings("ignore:dt = .* exceeds the stability bound")


def cup(**kw):
    sim = glsph.Simulation.from_scene("paper-cup", **{**SCENE, **kw})
    sim.step(STEPS)
    return sim


def manifest_of(directory):
    return json.loads((Path(directory) / "manifest.json").read_text())


@pytest.fixture(scope="module")
def full(ctx, tmp_path_factory):
    """A dump of all four passes with the oracle, and what the simulation said around it."""
    sim = cup()
    before = sim.state.download()
    fields = sim.read_fields()
    out = tmp_path_factory.mktemp("full")
    dumps.dump(sim, out, oracle=True)
    return dict(dir=out, manifest=manifest_of(out), fields=fields, before=before,
                after=sim.state.download(), sim=sim)


def reassemble(directory, name, manifest):
    """The field from the attachment .npy files and the manifest's slice table only."""
    info = manifest["atlases"][name]
    nx, ny, nz = manifest["grid"]["cells"]
    raw = [np.load(Path(directory) / f"{name}_attachment{a}.npy") for a in range(len(info["texture_shapes"]))]
    ncomp = len(info["components"])
    field = np.full((nz, ny, nx, ncomp), np.nan, np.float32)
    for s in info["slices"]:
        x0, y0 = s["x0"], s["y0"]
        field[s["k"], :, :, s["component"]] = raw[s["attachment"]][y0:y0 + ny, x0:x0 + nx, s["channel"]]
    covered = [np.zeros(r.shape, bool) for r in raw]
    for s in info["slices"]:
        covered[s["attachment"]][s["y0"]:s["y0"] + ny, s["x0"]:s["x0"] + nx, s["channel"]] = True
    outside = sum(int(np.count_nonzero(r[~c])) for r, c in zip(raw, covered))
    return (field[..., 0] if ncomp == 1 else field), outside


# ---------------------------------------------------------------- files and layout

def test_dump_holds_exactly_the_files_its_manifest_lists(full):
    m, d = full["manifest"], full["dir"]
    assert m["format"] == "glsph-dump" and m["passes"]["ran"] == ["density", "color", "force", "integrate"]
    assert set(os.listdir(d)) == set(m["files"]) | {"manifest.json"}
    for name, info in m["files"].items():
        assert info["holds"], name
        if name.endswith(".npy"):
            arr = np.load(d / name)
            assert list(arr.shape) == info["shape"] and str(arr.dtype) == info["dtype"], name
        elif name.endswith(".png"):
            with Image.open(d / name) as image:
                assert image.format == "PNG" and list(image.size) == info["size"], name
    for field in ("density", "color", "force", "pressure_weights"):
        for a in range(4):
            assert f"{field}_attachment{a}.npy" in m["files"]
        assert {f"{field}_field.npy", f"{field}_oracle.npy", f"{field}_diff.npy", f"{field}_ch0.png",
                f"{field}_diff_ch0.png"} <= set(m["files"])
    assert m["gl"]["renderer"] and m["params"]["h"] == SCENE["h"]
    dt = m["params"]["dt"]
    assert m["step"] == {"dumped": STEPS + 1, "steps_before": STEPS, "time_before": pytest.approx(STEPS * dt),
                         "steps_after": STEPS + 1, "time_after": pytest.approx((STEPS + 1) * dt), "dt": dt}
    programs = {p["fragment"] for p in m["passes"]["programs"]}
    assert "density.frag" in programs and "integrate.frag" in programs


def test_fields_equal_read_fields(full):
    for name, want in full["fields"].items():
        if want is None:                 # a field this scene does not compute (the solid's)
            assert not (full["dir"] / f"{name}_field.npy").exists()
            continue
        got = np.load(full["dir"] / f"{name}_field.npy")
        assert got.shape == want.shape and np.array_equal(got, want), name
        # what the step's own pass left for integrate: the same, or the same where computed
        step = full["manifest"]["atlases"][name]["step"]
        if not step["identical_to_field"]:
            masked = np.load(full["dir"] / f"{name}_step_field.npy")
            computed = masked != 0
            assert step["max_difference_where_computed"] == 0 and np.array_equal(masked[computed], want[computed])
            assert 0 < step["cells_computed"] < step["cells"]


@pytest.mark.parametrize("packed", [True, False])
def test_attachments_reassemble_through_the_manifest(full, ctx, tmp_path, packed):
    if packed:
        d, m, fields = full["dir"], full["manifest"], full["fields"]
    else:
        sim = cup(scheme="paper")         # the paper's scheme: one density slice per texel
        fields = sim.read_fields()
        d = dumps.dump(sim, tmp_path, passes="density")
        m = manifest_of(d)
    for name, info in m["atlases"].items():
        field, outside = reassemble(d, name, m)
        assert np.array_equal(field, fields[name]), name
        assert np.array_equal(field, np.load(d / f"{name}_field.npy")), name
        assert outside == info["nonzero_texels_outside_slices"] == 0, name
        # one entry per slice and component, each cell of the field exactly once
        assert len(info["slices"]) == m["grid"]["cells"][2] * len(info["components"])


def test_state_sets_and_which_is_current(full):
    m, d = full["manifest"], full["dir"]
    state = m["state"]
    assert len(state["sets"]) == 2 and state["current_index"] != state["input_set"]
    assert [s["current"] for s in state["sets"]] == [i == state["current_index"] for i in range(2)]
    for which, rows in ((state["input_set"], full["before"]), (state["current_index"], full["after"])):
        assert np.array_equal(np.load(d / f"state_set{which}_position.npy"), rows[0])
        assert np.array_equal(np.load(d / f"state_set{which}_velocity.npy"), rows[1])
    assert f"after {STEPS + 1} steps" in state["sets"][state["current_index"]]["holds"]
    assert 20 < (full["before"][0][:, 3] > 0.5).sum() < full["sim"].count      # some poured, not all


def test_oracle_errors_are_float32_rounding(full):
    m, d = full["manifest"], full["dir"]
    errors = m["oracle"]["errors"]
    assert set(errors) == {"density", "color", "force", "pressure_weights"}   # the glsph scheme's pressure weights
    for name, e in errors.items():
        assert e["max_abs_oracle"] > 0 and e["relative"] < FIELD_TOL, (name, e["relative"])
        assert len(e["slices"]) == full["sim"].params.field_grid[2] and max(s["relative"] for s in e["slices"]) == pytest.approx(e["relative"])
        diff = np.load(d / f"{name}_diff.npy")
        want = np.load(d / f"{name}_oracle.npy")
        got = np.load(d / f"{name}_field.npy").astype(np.float64)
        assert np.array_equal(diff, got - want)
        assert np.abs(diff).max() == pytest.approx(e["max_abs_error"])
        # the worst cell is named by cell and by texel, and both hold the GPU's value
        w = e["worst"]
        i, j, k = w["cell"]
        c = [x["name"] for x in m["atlases"][name]["components"]].index(w["component"])
        t = w["texel"]
        raw = np.load(d / f"{name}_attachment{t['attachment']}.npy")
        assert raw[t["y"], t["x"], t["channel"]] == np.float32(w["gpu"])
        assert (got[k, j, i] if got.ndim == 3 else got[k, j, i, c]) == pytest.approx(w["gpu"])
    integ = m["oracle"]["integrate"]
    assert integ["alive_mismatches"] == 0
    for key in ("position", "velocity", "density"):
        assert integ[key]["relative"] < STATE_TOL, (key, integ[key]["relative"])
    table = (d / "errors.md").read_text()
    assert "| density | **all** |" in table and "## force, per slice" in table and "| position |" in table


def test_montage_shows_the_atlas(full):
    m, d = full["manifest"], full["dir"]
    with Image.open(d / "force_ch1.png") as image:
        pixels = np.asarray(image.convert("RGB"))
    assert pixels.shape[0] > 256 and pixels.shape[1] > 512
    # tile borders are drawn in white over the coloured texels, the colour bar is there
    assert (pixels == 255).all(axis=2).sum() > 1000
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 20
    assert m["files"]["force_ch1.png"]["colour_range"][0] < 0       # gravity pulls the jet down: F.y < 0


# ---------------------------------------------------------------- the dump as a whole

def test_dump_without_integrate_leaves_the_state(ctx, tmp_path):
    sim = cup()
    state = sim.state.download()
    d = dumps.dump(sim, tmp_path / "a", passes=["force"])
    m = manifest_of(d)
    # colour and force run together, as in the step; every pass that ran is dumped
    assert m["passes"]["ran"] == ["density", "color", "force"]
    assert m["passes"]["added_as_prerequisites"] == ["density", "color"]
    assert sim.steps_done == STEPS and np.array_equal(sim.state.download()[0], state[0])
    fields = sim.read_fields()
    for name in ("density", "color", "force", "pressure_weights"):
        assert np.array_equal(np.load(d / f"{name}_field.npy"), fields[name])
    d = dumps.dump(sim, tmp_path / "b", passes="density")
    assert manifest_of(d)["passes"]["ran"] == ["density"]
    assert not any(name.startswith(("color", "force", "pressure")) for name in os.listdir(d))


def test_redump_replaces_an_old_dump_and_refuses_other_folders(ctx, tmp_path, monkeypatch):
    sim = cup()
    d = tmp_path / "d"
    dumps.dump(sim, d, passes="density,color,force")
    # an interrupted dump: no manifest, the journal says so
    monkeypatch.setattr(dumps.Writer, "finish", lambda self, manifest: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        dumps.dump(sim, d, passes="density", oracle=True)
    monkeypatch.undo()
    assert not (d / "manifest.json").exists() and (d / "dump.incomplete").exists()
    with pytest.raises(GlsphError, match="incomplete"):
        dumps.load_manifest(d)
    dumps.dump(sim, d, passes="density")
    m = dumps.load_manifest(d)
    assert set(os.listdir(d)) == set(m["files"]) | {"manifest.json"}
    assert not any(name.startswith(("force", "color")) for name in os.listdir(d))
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not empty and holds no glsph dump"):
        dumps.dump(sim, other)
    assert os.listdir(other) == ["notes.txt"]


def test_bad_passes_are_refused(ctx, tmp_path):
    sim = glsph.Simulation.from_scene("paper-cup", n=16, h=0.15)
    with pytest.raises(ParameterError, match="'bogus' is not a pass"):
        dumps.dump(sim, tmp_path, passes="density,bogus")
    with pytest.raises(ParameterError, match="surface tension"):
        dumps.dump(sim, tmp_path, passes="color")
    assert os.listdir(tmp_path) == []


def test_failure_dump_never_raises_and_keeps_both_sets(ctx, tmp_path):
    sim = cup()
    before = sim.state.download()
    d = dumps.dump_on_failure(sim, tmp_path / "fail", "density NaN at particle 7 (a test)")
    m = dumps.load_manifest(d)
    assert m["reason"] == "density NaN at particle 7 (a test)" and "integrate" not in m["passes"]["ran"]
    assert np.array_equal(sim.state.download()[0], before[0])
    assert {"state_set0_position.npy", "state_set1_position.npy"} <= set(m["files"])
    # a NaN velocity poisons the force field near its particle: counted, and magenta in the montage
    pos, vel = sim.state.download()
    p = int(np.flatnonzero(pos[:, 3] > 0.5)[0])
    vel[p, :3] = np.nan
    sim.state.upload_rows(pos, vel)
    d = dumps.dump_on_failure(sim, tmp_path / "nan", f"velocity NaN at particle {p}")
    m = dumps.load_manifest(d)
    assert m["atlases"]["force"]["nonfinite_cells"] > 0 and m["atlases"]["density"]["nonfinite_cells"] == 0
    with Image.open(d / "force_ch0.png") as image:
        assert (np.asarray(image.convert("RGB")) == (255, 0, 255)).all(axis=2).any()
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the folder should be")
    with pytest.warns(UserWarning, match="failed"):
        assert dumps.dump_on_failure(sim, blocked, "x") is None


def test_failure_hook_dumps_before_the_health_error(ctx, tmp_path):
    sim = cup()
    sim.failure_hooks.append(dumps.failure_hook(tmp_path / "hooked"))
    pos, vel = sim.state.download()
    p = int(np.flatnonzero(pos[:, 3] > 0.5)[0])
    pos[p, :3] = np.nan
    sim.state.upload_rows(pos, vel)
    with pytest.raises(glsph.HealthError) as err:
        sim.check_health()
    m = dumps.load_manifest(tmp_path / "hooked")
    assert m["reason"] == str(err.value) and f"particle {p}" in m["reason"]
    assert "integrate" not in m["passes"]["ran"]


def test_render_in_debug_mode_dumps_the_failing_state(tmp_path, monkeypatch, capsys):
    """glsph render with GLSPH_DEBUG set registers the dump's failure hook; gas_constant
    1e37 overflows float32 pressures within two steps (as in tests/sim/test_faults.py)."""
    from glsph import cli
    monkeypatch.setenv("GLSPH_DEBUG", "1")
    monkeypatch.setenv("GLSPH_DUMP_DIR", str(tmp_path / "failure"))
    rc = cli.main(["render", "tank", "--out", str(tmp_path / "run"), "--frames", "3", "--steps-per-frame", "2",
                   "--set", "n=16", "--set", "gas_constant=1e37", "--set", "dt=0.001", "--force",
                   "--size", "48x36", "--no-gif"])
    assert rc == 1 and "not finite" in capsys.readouterr().err
    m = dumps.load_manifest(tmp_path / "failure")
    assert m["reason"].startswith("step 2 ") and m["step"]["steps_before"] == 2


# ---------------------------------------------------------------- glsph dump

def glsph_cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "glsph", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def test_cli_dump(tmp_path):
    out = tmp_path / "dump"
    result = glsph_cli("dump", "cup", "--step", 20, "--out", out, "--oracle", *CLI_SCENE)
    assert result.returncode == 0, result.stderr
    assert "wrote the dump of step 21" in result.stdout and "relative errors against the oracle" in result.stdout
    m = dumps.load_manifest(out)
    assert m["step"]["steps_before"] == 20 and m["passes"]["ran"] == ["density", "force", "integrate"]
    assert set(os.listdir(out)) == set(m["files"]) | {"manifest.json"}


@pytest.mark.parametrize("args, words", [
    (["--passes", "density,bogus"], ["--passes", "'bogus' is not a pass"]),
    (["--passes", "color"], ["surface tension"]),
    (["--step", "-3"], ["--step"]),
])
def test_cli_refuses_bad_arguments_in_one_line(tmp_path, args, words):
    result = glsph_cli("dump", "cup", "--step", 1, "--out", tmp_path / "x", *CLI_SCENE, *args)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glsph: error: "), result.stderr
    for word in words:
        assert word in lines[0]


# ---------------------------------------------------------------- broken shaders

def _plant(directory: Path, name: str) -> int:
    """Put an undefined name at global scope of glsl/<name>; returns its line number."""
    path = directory / name
    lines = path.read_text().splitlines()
    mains = [i for i, line in enumerate(lines) if line.startswith("void main")]
    at = mains[0] if mains else len(lines)
    lines.insert(at, "float planted_error() { return planted_undefined_name; }")
    path.write_text("\n".join(lines) + "\n")
    return at + 1


@pytest.mark.parametrize("file", ["density.frag", "common.glsl"])
def test_broken_shader_names_the_file_and_line(ctx, tmp_path, monkeypatch, file):
    import glsph.gpu.shaders as shaders
    glsl = tmp_path / "glsl"
    shutil.copytree(shaders.glsl_dir(), glsl)
    line = _plant(glsl, file)
    monkeypatch.setattr(shaders, "glsl_dir", lambda: glsl)
    sim = glsph.Simulation.from_scene("paper-cup", n=16, h=0.15)
    with pytest.raises(ShaderError) as err:
        dumps.dump(sim, tmp_path / "d")
    message = str(err.value)
    assert f"{file}:{line}:" in message and "planted_undefined_name" in message
    assert f">{line:5d} | float planted_error()" in message
    # the dump stopped before its manifest: recognisably incomplete
    assert (tmp_path / "d" / "dump.incomplete").exists() and not (tmp_path / "d" / "manifest.json").exists()
    sim.release()
