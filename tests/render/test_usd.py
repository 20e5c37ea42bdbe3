"""`glsph render --export usd`: one SCENE.usdc per render, read back by pxr: a time sample
of the particles per frame with frames.json's counts and the checkpoint's values, the
surface mesh per frame with --export mesh, the camera and the cup; a resume continues the
same file. The extra's tests skip where usd-core is missing; CI installs it (.ci/run)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from glsph.model.errors import ParameterError
from glsph.render.job import RenderSettings, export_names
from test_cli import SMALL, assert_clean_failure, glsph


def need_usd():
    pytest.importorskip("pxr.Usd", reason="the usd extra (pip install 'glsph[usd]') is not installed")
    from pxr import Usd, UsdGeom
    return Usd, UsdGeom


@pytest.fixture(scope="module")
def cup_usd(tmp_path_factory):
    """The paper cup's pour at 20^3: particles appear frame by frame, so each sample has its own
    count (the paper's 2400 particles fill a frame of 25 steps; the liquid cup's are fewer)."""
    need_usd()
    out = tmp_path_factory.mktemp("usd") / "cup"
    result = glsph("render", "paper-cup", "--out", out, "--frames", 4, "--steps-per-frame", 25, "--checkpoint-every", 2,
                   "--export", "usd", "--export", "mesh", *SMALL)
    assert result.returncode == 0, result.stderr
    Usd, _ = need_usd()
    return out, json.loads((out / "frames.json").read_text()), Usd.Stage.Open(str(out / "paper-cup.usdc"))


def test_one_file_with_a_sample_of_the_particles_per_frame(cup_usd):
    from glsph import Simulation
    _, UsdGeom = need_usd()
    out, log, stage = cup_usd
    assert [p.name for p in out.glob("*.usd*")] == ["paper-cup.usdc"]
    assert log["usd"] == {"file": "paper-cup.usdc", "frames": 4}
    points = UsdGeom.Points(stage.GetPrimAtPath("/World/Particles"))
    attr = points.GetPointsAttr()
    assert attr.GetTimeSamples() == [f["index"] for f in log["frames"]]
    counts = [len(attr.Get(f["index"])) for f in log["frames"]]
    assert counts == [f["particles"] for f in log["frames"]]
    assert len(set(counts)) == 4, "the emitter adds particles every frame"
    assert stage.GetTimeCodesPerSecond() == pytest.approx(log["frame_rate"])
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0, 3)
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    # the last frame's sample holds the checkpoint's alive particles, in slot order
    state = Simulation.load_checkpoint(out / "checkpoint.npz").read_particles()
    alive = state["alive"]
    density = UsdGeom.PrimvarsAPI(points).GetPrimvar("density")
    assert density.GetInterpolation() == UsdGeom.Tokens.vertex
    for got, want in ((attr.Get(3), state["position"][alive]), (points.GetVelocitiesAttr().Get(3), state["velocity"][alive]),
                      (density.Get(3), state["density"][alive]), (points.GetIdsAttr().Get(3), np.flatnonzero(alive))):
        assert np.array_equal(np.asarray(got), want)
    spacing = (log["params"]["mass"] / log["params"]["rest_density"]) ** (1 / 3)
    assert np.allclose(np.asarray(points.GetWidthsAttr().Get(3)), spacing)


def test_the_surface_mesh_per_frame_equals_the_ply_export(cup_usd):
    from test_mesh import parse_ply
    _, UsdGeom = need_usd()
    out, log, stage = cup_usd
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Surface"))
    assert mesh.GetPointsAttr().GetTimeSamples() == [0, 1, 2, 3]
    assert mesh.GetSubdivisionSchemeAttr().Get() == "none"
    for frame in log["frames"][1:]:         # frame 0: nothing emitted yet
        v, f, n = parse_ply(out / frame["export"])
        t = frame["index"]
        assert len(f) > 0
        assert np.array_equal(np.asarray(mesh.GetPointsAttr().Get(t)), v)
        assert np.array_equal(np.asarray(mesh.GetFaceVertexIndicesAttr().Get(t)), f.ravel())
        assert set(mesh.GetFaceVertexCountsAttr().Get(t)) == {3}
        assert np.array_equal(np.asarray(mesh.GetNormalsAttr().Get(t)), n)


def test_camera_and_cup_are_where_the_render_has_them(cup_usd):
    Usd, UsdGeom = need_usd()
    out, log, stage = cup_usd
    camera = UsdGeom.Camera(stage.GetPrimAtPath("/World/Camera")).GetCamera(Usd.TimeCode.Default())
    scene_camera = log["render"]["camera"]
    assert np.allclose(camera.frustum.GetPosition(), scene_camera["eye"], atol=1e-6)
    eye, target = np.array(scene_camera["eye"]), np.array(scene_camera["target"])
    forward = camera.frustum.ComputeViewDirection()
    assert np.allclose(forward, (target - eye) / np.linalg.norm(target - eye), atol=1e-6)
    # 96x72 is the scene's 4:3, so its fov is the vertical one as given
    assert camera.GetFieldOfView(camera.FOVVertical) == pytest.approx(scene_camera["fov"], rel=1e-5)
    cups = [p for p in stage.Traverse() if str(p.GetPath()).startswith("/World/Obstacles/")]
    assert len(cups) == 2, "the cup's wall and its base"
    for prim in cups:
        mesh = UsdGeom.Mesh(prim)
        points = np.asarray(mesh.GetPointsAttr().Get())
        radius = np.hypot(points[:, 0] - 0.5, points[:, 2] - 0.5)
        assert radius.max() == pytest.approx(0.32, rel=1e-5), "the cup's outer radius"
        assert not mesh.GetPointsAttr().GetTimeSamples(), "the cup does not move"


def test_resume_continues_the_same_file(tmp_path, cup_usd):
    Usd, UsdGeom = need_usd()
    out, log, whole = cup_usd
    parts = tmp_path / "parts"
    common = ["--steps-per-frame", 25, "--checkpoint-every", 2, "--export", "usd,mesh", *SMALL]
    assert glsph("render", "paper-cup", "--out", parts, "--frames", 2, *common).returncode == 0
    result = glsph("render", "--out", parts, "--frames", 4, "--resume", "--export", "mesh", "--export", "usd")
    assert result.returncode == 0, result.stderr
    resumed = Usd.Stage.Open(str(parts / "paper-cup.usdc"))
    for path in ("/World/Particles", "/World/Surface"):
        a, b = (stage.GetPrimAtPath(path).GetAttribute("points") for stage in (whole, resumed))
        assert a.GetTimeSamples() == b.GetTimeSamples() == [0, 1, 2, 3]
        for t in a.GetTimeSamples():
            assert np.array_equal(np.asarray(a.Get(t)), np.asarray(b.Get(t))), (path, t)
    assert_clean_failure(glsph("render", "--out", parts, "--frames", 5, "--resume", "--export", "usd"), "--export")


def test_resume_drops_the_samples_after_the_checkpoint(tmp_path):
    """A run killed after saving the USD file but before its checkpoint: the file holds a
    frame the resume draws again; it must hold it once, as drawn again."""
    Usd, UsdGeom = need_usd()
    from glsph.render.usd import UsdExport
    from glsph import Params
    stage_path = tmp_path / "run.usdc"
    params = Params.create(n=16, h=0.2, mass=1e-4, rest_density=1.0, dt=1e-3)
    from glsph.render.camera import Camera
    export = UsdExport.create(stage_path, params, (), Camera((0.5, 0.5, 2.0), (0.5, 0.5, 0.5)), (64, 48), 20.0, "t")
    particles = {"position": np.zeros((3, 3)), "velocity": np.zeros((3, 3)), "density": np.ones(3),
                 "alive": np.array([True, True, False])}
    for index in range(3):
        export.add(index, particles)
    export.save(20.0)
    resumed = UsdExport.resume(stage_path, params, 1)
    attr = resumed.stage.GetPrimAtPath("/World/Particles").GetAttribute("points")
    assert attr.GetTimeSamples() == [0, 1] and resumed.stage.GetEndTimeCode() == 1
    assert [p.name for p in tmp_path.iterdir()] == ["run.usdc"], "no temporary left"


def test_export_settings_name_what_is_wrong():
    assert export_names("mesh") == ("mesh",), "frames.json from before usd joined the list"
    assert export_names(["usd", "mesh"]) == ("mesh", "usd")
    assert RenderSettings(frames=1, steps_per_frame=1, size=(16, 16), style="particles", color="speed",
                          color_range=None, camera={}, export=["usd", "ply"], checkpoint_every=1).per_frame == "ply"
    with pytest.raises(ParameterError, match="at most one of ply, vtk, mesh.*got ply, mesh"):
        export_names(["mesh", "ply"])
    with pytest.raises(ParameterError, match="export 'obj' must be one of"):
        export_names(["obj"])


def test_without_usd_core_the_export_fails_at_once_and_says_what_to_install(tmp_path):
    hidden = tmp_path / "hidden"
    (hidden / "pxr").mkdir(parents=True)
    (hidden / "pxr" / "__init__.py").write_text('raise ImportError("hidden by the test")\n')
    out = tmp_path / "run"
    result = glsph("render", "tank", "--out", out, "--frames", 2, "--export", "usd", *SMALL, extra_path=hidden)
    assert_clean_failure(result, "usd-core", "pip install 'glsph[usd]'")
    assert not out.exists(), "nothing simulated or written"


def test_a_killed_runs_video_and_usd_temporaries_are_removed_and_nothing_else(tmp_path):
    from glsph.model.files import atomic_target
    from glsph.render.frames import remove_stale_temporaries
    for name, suffix in (("cup.mp4", ".tmp"), ("cup.usdc", ".tmp.usdc")):     # as the writers name them
        with pytest.raises(RuntimeError), atomic_target(tmp_path / name, suffix=suffix) as tmp:
            tmp.write_bytes(b"half a file")
            raise RuntimeError("the writer failed")
    assert not list(tmp_path.iterdir()), "atomic_target removes its temporary on any failure"
    stale = [tmp_path / ".cup.mp4.k2_x9a.tmp", tmp_path / ".cup.usdc.0d_Zq1.tmp.usdc"]
    kept = [tmp_path / "cup.usdc", tmp_path / "cup.mp4", tmp_path / "notes.tmp.usdc"]
    for path in stale + kept:
        path.write_bytes(b"x")
    remove_stale_temporaries(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in kept)
