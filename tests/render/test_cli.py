"""The `glsph` command line, run as a user runs it: in a subprocess.

Small scenes (--set n=16, a few steps, tiny images) keep each run to about a
second on llvmpipe.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from glsph.sim.scenes import SCENES

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["--set", "n=20", "--size", "96x72", "--no-gif"]  # the scenes' h = 2.4 spacings is 2 cells of 20^3 or more


def glsph(*args, timeout=120, extra_path=None, **kw):
    """The CLI in a subprocess on this checkout; extra_path goes first on its module path."""
    paths = ([str(extra_path)] if extra_path else []) + [str(ROOT), os.environ.get("PYTHONPATH", "")]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
    return subprocess.run([sys.executable, "-m", "glsph.cli", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout, **kw)


def assert_clean_failure(result, *words):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glsph: error: "), result.stderr
    for word in words:
        assert word in lines[0]


def pixels(path):
    with Image.open(path) as image:
        assert image.format == "PNG" and image.mode == "RGB"
        return np.asarray(image)


@pytest.fixture(scope="module")
def empty_scene(tmp_path_factory):
    """The tank's view with no liquid: its single particle is emitted long after the end."""
    camera = SCENES["tank"]()["camera"]
    path = tmp_path_factory.mktemp("scene") / "empty.toml"
    path.write_text(f'name = "tank"\n[camera]\neye = {camera["eye"]}\ntarget = {camera["target"]}\n'
                    f'fov = {camera["fov"]}\n[emitter]\ncenter = [0.5, 0.9, 0.5]\nradius = 0.01\n'
                    'velocity = [0.0, -1.0, 0.0]\nspacing = 0.05\ncount = 1\nstart = 1000.0\n')
    return path


def test_render_writes_valid_frames_that_show_the_liquid(tmp_path, empty_scene):
    out, background = tmp_path / "tank", tmp_path / "empty"
    result = glsph("render", "tank", "--out", out, "--frames", 3, "--steps-per-frame", 5, *SMALL[:-1])
    assert result.returncode == 0, result.stderr
    assert glsph("render", empty_scene, "--out", background, "--frames", 3, "--steps-per-frame", 5,
                 *SMALL).returncode == 0
    log = json.loads((out / "frames.json").read_text())
    assert log["scene"] == "tank" and log["params"]["grid"] == [20, 20, 20]
    assert [(f["index"], f["steps_done"]) for f in log["frames"]] == [(0, 0), (1, 5), (2, 10)]
    assert log["frames"][2]["time"] == pytest.approx(10 * log["params"]["dt"])
    assert sorted(p.name for p in out.glob("frame_*.png")) == [f"frame_{i:05d}.png" for i in range(3)]
    for i in range(3):
        frame, empty = pixels(out / f"frame_{i:05d}.png"), pixels(background / f"frame_{i:05d}.png")
        assert frame.shape == (72, 96, 3)
        changed = (np.abs(frame.astype(int) - empty.astype(int)).max(axis=2) > 24).mean()
        assert changed > 0.05, f"frame {i}: only {changed:.1%} of the pixels show liquid"
    with Image.open(out / "tank.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (96, 72)
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*"))


def test_resume_gives_the_frames_of_an_uninterrupted_run(tmp_path):
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    common = ["--steps-per-frame", 10, "--style", "both", "--checkpoint-every", 1, *SMALL]
    assert glsph("render", "cup", "--out", whole, "--frames", 4, *common).returncode == 0
    assert glsph("render", "cup", "--out", parts, "--frames", 2, *common).returncode == 0
    result = glsph("render", "--out", parts, "--frames", 4, "--resume")
    assert result.returncode == 0, result.stderr
    for i in range(4):
        name = f"frame_{i:05d}.png"
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
    frames = [json.loads((d / "frames.json").read_text())["frames"] for d in (whole, parts)]
    assert frames[0] == frames[1]
    # a resume cannot change what the pictures show
    assert_clean_failure(glsph("render", "--out", parts, "--frames", 6, "--resume", "--style", "surface"),
                         "--style")


@pytest.mark.parametrize("fmt", ["ply", "vtk"])
def test_exports_hold_the_particles_of_their_frame(tmp_path, fmt):
    from glsph import Simulation
    from test_render import read_ply, read_vtk
    out = tmp_path / fmt
    assert glsph("render", "tank", "--out", out, "--frames", 2, "--steps-per-frame", 5,
                 "--export", fmt, *SMALL).returncode == 0
    # the checkpoint written with the last frame holds the same state as its export
    state = Simulation.load_checkpoint(out / "checkpoint.npz").read_particles()
    alive = state["alive"]
    if fmt == "ply":
        table = read_ply(out / "particles_00001.ply")
        position = np.column_stack([table["x"], table["y"], table["z"]])
        velocity = np.column_stack([table["vx"], table["vy"], table["vz"]])
        density = table["density"]
    else:
        position, _, velocity, density = read_vtk(out / "particles_00001.vtk")
    assert np.array_equal(position, state["position"][alive])
    assert np.array_equal(velocity, state["velocity"][alive])
    assert np.array_equal(density, state["density"][alive])


def test_ctrl_c_stops_after_a_frame_and_says_how_to_resume(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "glsph.cli", "render", "tank", "--out", str(out),
                             "--frames", "500", "--steps-per-frame", "2", *SMALL], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "frame_00001.png").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "--resume" in stderr
    log = json.loads((out / "frames.json").read_text())
    last = log["frames"][-1]["index"]
    assert log["checkpoint"]["frame"] == last < 499
    assert sorted(out.glob("frame_*.png"))[-1].name == f"frame_{last:05d}.png"
    result = glsph("render", "--out", out, "--frames", last + 2, "--resume")
    assert result.returncode == 0, result.stderr
    assert (out / f"frame_{last + 1:05d}.png").exists()


def test_bad_scene_files_and_settings_fail_with_one_clear_line(tmp_path):
    unknown_key = tmp_path / "typo.toml"
    unknown_key.write_text('[params]\nviscosityy = 0.1\n[[block]]\nlo = [0, 0, 0]\nhi = [1, 0.3, 1]\nspacing = 0.05\n')
    broken = tmp_path / "broken.toml"
    broken.write_text("[params\n")
    out = tmp_path / "out"
    assert_clean_failure(glsph("render", unknown_key, "--out", out), "viscosityy")
    assert_clean_failure(glsph("render", broken, "--out", out), "broken.toml", "TOML")
    assert_clean_failure(glsph("render", tmp_path / "missing.toml", "--out", out), "missing.toml")
    assert_clean_failure(glsph("render", "cup", "--out", out, "--set", "h=-0.1"), "h")
    assert_clean_failure(glsph("render", "cup", "--out", out, "--set", "gravity=[0, 1]"), "gravity")
    assert_clean_failure(glsph("render", "cup", "--out", out, "--set", "nosuch=1"), "nosuch")
    assert_clean_failure(glsph("render", "cup", "--out", out, "--set", "h"), "key=value")
    assert_clean_failure(glsph("render", "cup", "--out", out, "--size", "big"), "--size")
    assert_clean_failure(glsph("render", "--out", tmp_path / "never", "--resume"), "resume")
    assert not list(out.glob("frame_*"))


def test_scenes_and_info():
    scenes = glsph("scenes")
    assert scenes.returncode == 0
    names = [line.split()[0] for line in scenes.stdout.splitlines()]
    assert names == list(SCENES)
    info = glsph("info")
    assert info.returncode == 0 and "renderer:" in info.stdout and "version:" in info.stdout
    assert glsph("render", "--help").returncode == 0
