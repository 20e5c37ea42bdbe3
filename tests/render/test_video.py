"""`glsph render --video`: SCENE.mp4 at the frame rate of the simulated time, read back by
imageio's ffmpeg reader; and, without the video extra, the PNGs and GIF as before and one
line that says what to install.

The extra's tests skip where imageio-ffmpeg is missing; CI installs it (.ci/run). The
bare-install test hides the package behind a module of the same name that fails to
import, so it runs with the extra installed too."""
from __future__ import annotations

import json

import numpy as np
import pytest

from test_cli import SMALL, glsph, pixels


def need_video():
    return pytest.importorskip("imageio_ffmpeg", reason="the video extra (pip install 'glsph[video]') is not installed")


def read_video(path):
    """(meta, frames as (n, height, width, 3) uint8) decoded by imageio-ffmpeg."""
    reader = need_video().read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    frames = [np.frombuffer(chunk, np.uint8).reshape(height, width, 3) for chunk in reader]
    return meta, np.array(frames)


@pytest.mark.parametrize("size", ["96x72", "97x73"])
def test_video_holds_the_frames_in_order_at_the_frame_rate(tmp_path, size):
    need_video()
    out = tmp_path / "cup"
    # the paper cup's pour: each frame differs from the others, so their order shows
    result = glsph("render", "paper-cup", "--out", out, "--frames", 4, "--steps-per-frame", 25, "--video",
                   *SMALL[:2], "--size", size)
    assert result.returncode == 0, result.stderr
    assert "paper-cup.mp4" in result.stdout
    log = json.loads((out / "frames.json").read_text())
    assert log["frame_rate"] == pytest.approx(1 / (25 * log["params"]["dt"]), rel=1e-12)
    meta, frames = read_video(out / "paper-cup.mp4")
    assert meta["codec"] == "h264"
    # ffmpeg prints the rate with two decimals
    assert meta["fps"] == pytest.approx(log["frame_rate"], abs=0.006)
    pngs = np.array([pixels(out / f["file"]) for f in log["frames"]]).astype(float)
    width, height = (int(c) for c in size.split("x"))
    assert frames.shape == (4, height + height % 2, width + width % 2, 3), "odd sizes padded by one, not scaled"
    # every decoded frame is nearest to its own PNG (lossy: not equal)
    error = np.abs(frames[:, None, :height, :width].astype(float) - pngs[None]).mean(axis=(2, 3, 4))
    assert (error.argmin(axis=1) == np.arange(4)).all(), error
    assert error.diagonal().max() < 3.0, error
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*"))


def test_resumed_run_gives_the_video_of_an_uninterrupted_one(tmp_path):
    need_video()
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    common = ["--steps-per-frame", 20, "--checkpoint-every", 1, "--video", *SMALL[:-1]]
    assert glsph("render", "cup", "--out", whole, "--frames", 4, *common).returncode == 0
    assert glsph("render", "cup", "--out", parts, "--frames", 2, *common).returncode == 0
    result = glsph("render", "--out", parts, "--frames", 4, "--resume", "--video")
    assert result.returncode == 0, result.stderr
    a, b = read_video(whole / "cup.mp4")[1], read_video(parts / "cup.mp4")[1]
    assert len(a) == 4 and np.array_equal(a, b)
    # a finished run: its frames encoded again, nothing simulated
    (parts / "cup.mp4").unlink()
    result = glsph("render", "--out", parts, "--resume", "--video")
    assert result.returncode == 0 and "already holds all 4 frames" in result.stderr, result.stderr
    assert np.array_equal(read_video(parts / "cup.mp4")[1], a)


def test_without_the_extra_the_frames_and_gif_are_written_and_the_message_says_what_to_install(tmp_path):
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "imageio_ffmpeg.py").write_text('raise ImportError("hidden by the test")\n')
    out = tmp_path / "run"
    result = glsph("render", "tank", "--out", out, "--frames", 2, "--steps-per-frame", 2, "--video",
                   *SMALL[:-1], extra_path=hidden)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    notes = [line for line in result.stderr.splitlines() if "imageio-ffmpeg" in line]
    assert len(notes) == 1 and "pip install 'glsph[video]'" in notes[0], result.stderr
    assert (out / "tank.gif").is_file() and (out / "frame_00001.png").is_file()
    assert not (out / "tank.mp4").exists()


@pytest.mark.slow
def test_the_cup_render_as_a_video_and_one_usd_file(tmp_path):
    """The cup's render, its video, and its USD file with the mesh: the first 24 frames (1.2 s, the
    jet and its splash), which exercise every output at a quarter of the default run's time."""
    need_video()
    pytest.importorskip("pxr.Usd", reason="the usd extra (pip install 'glsph[usd]') is not installed")
    from pxr import Usd
    out = tmp_path / "cup"
    result = glsph("render", "cup", "--out", out, "--video", "--export", "usd", "--export", "mesh",
                   "--size", "320x240", "--frames", "24", timeout=1800)
    assert result.returncode == 0, result.stderr
    log = json.loads((out / "frames.json").read_text())
    meta, frames = read_video(out / "cup.mp4")
    assert len(frames) == len(log["frames"]) == 24
    assert meta["fps"] == pytest.approx(log["frame_rate"], abs=0.006)
    assert [p.name for p in out.glob("*.usd*")] == ["cup.usdc"]
    stage = Usd.Stage.Open(str(out / "cup.usdc"))
    points = stage.GetPrimAtPath("/World/Particles").GetAttribute("points")
    surface = stage.GetPrimAtPath("/World/Surface").GetAttribute("faceVertexIndices")
    assert points.GetTimeSamples() == surface.GetTimeSamples() == list(range(24))
    assert [len(points.Get(f["index"])) for f in log["frames"]] == [f["particles"] for f in log["frames"]]
