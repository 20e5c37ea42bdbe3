"""Faults: a render killed at any moment, damaged checkpoints, an output folder
that is full or read-only, a state that goes bad mid-run.

The kill test runs the glsph command in a subprocess; the others run it in
this process (glsph.cli.main) so that a fault can be injected into the file
writes. CI runs as root, where chmod does not stop writes, so "full" and
"read-only" are injected at the OS calls glsph's atomic writes make
(os.fdopen, tempfile.mkstemp); a real chmod runs too where it means something.
"""
import ast
import errno
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import glsph
from glsph import cli
from glsph.model.errors import CheckpointError

ROOT = Path(__file__).resolve().parents[2]
# 8 frames of 5 steps of the tank at 16^3: about 2 s on llvmpipe
RUN = ["tank", "--frames", "8", "--steps-per-frame", "5", "--checkpoint-every", "1", "--set", "n=16",
       "--size", "48x36", "--no-gif"]


def command(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return [sys.executable, "-m", "glsph.cli", *map(str, args)], env


def run(*args):
    argv, env = command(*args)
    return subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def frames_of(folder):
    return {p.name: p.read_bytes() for p in sorted(Path(folder).glob("frame_*.png"))}


def assert_consistent(folder):
    """What is on disk is whole: every frame a valid PNG listed in frames.json, no temporaries."""
    folder = Path(folder)
    assert not list(folder.glob("*.tmp")) and not list(folder.glob(".*")), list(folder.iterdir())
    log = json.loads((folder / "frames.json").read_text())
    assert sorted(f["file"] for f in log["frames"]) == sorted(frames_of(folder))
    for name in frames_of(folder):
        with Image.open(folder / name) as image:
            image.verify()
    return log


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    start = time.monotonic()
    result = run("render", *RUN, "--out", out)
    assert result.returncode == 0, result.stderr
    return out, time.monotonic() - start


def test_sigkill_at_a_random_moment_then_resume_gives_the_same_frames(tmp_path, uninterrupted):
    whole, seconds = uninterrupted
    seed = random.SystemRandom().randrange(2 ** 32)
    rng = random.Random(seed)
    out = tmp_path / "killed"
    argv, env = command("render", *RUN, "--out", out)
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (out / "checkpoint.npz").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, 0.6 * seconds))     # anywhere in the run, mid-write included
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    result = run("render", "--out", out, "--resume")
    assert result.returncode == 0, f"seed {seed}: {result.stderr}"
    assert frames_of(out) == frames_of(whole), f"seed {seed}: frames differ from the uninterrupted run"
    logs = [assert_consistent(d) for d in (whole, out)]
    assert logs[0]["frames"] == logs[1]["frames"], f"seed {seed}"


def test_resume_after_a_kill_between_checkpoint_and_log(tmp_path, uninterrupted):
    """The one window where frames.json lags the checkpoint: its frame's entry is rebuilt."""
    whole, _ = uninterrupted
    out = tmp_path / "lagging"
    assert run("render", *RUN, "--out", out, "--frames", 3).returncode == 0
    log = json.loads((out / "frames.json").read_text())
    log["frames"] = log["frames"][:-1]              # as if killed before the last log write
    log["checkpoint"]["frame"] -= 1
    (out / "frames.json").write_text(json.dumps(log))
    (out / ".frame_00003.png.abc123.tmp").write_bytes(b"half a frame")
    assert run("render", "--out", out, "--frames", 8, "--resume").returncode == 0
    assert frames_of(out) == frames_of(whole)
    assert assert_consistent(out)["frames"] == json.loads((whole / "frames.json").read_text())["frames"]


def damaged(good: bytes, how: str) -> bytes:
    middle = len(good) // 2
    return {"truncated": good[:middle], "empty": b"", "flipped": good[:middle] + bytes([good[middle] ^ 0x5A])
            + good[middle + 1:], "garbage": b"PK\x03\x04" + bytes(range(256)) * 4}[how]


@pytest.mark.parametrize("how", ["truncated", "empty", "flipped", "garbage"])
def test_a_damaged_checkpoint_is_refused(ctx, tmp_path, how):
    sim = glsph.Simulation.from_scene("tank", n=16)
    sim.step(2)
    sim.save_checkpoint(tmp_path / "good.npz")
    (tmp_path / "bad.npz").write_bytes(damaged((tmp_path / "good.npz").read_bytes(), how))
    with pytest.raises(CheckpointError, match=r"bad\.npz: .*(truncated or corrupted|not a glsph)"):
        glsph.Simulation.load_checkpoint(tmp_path / "bad.npz")


def test_a_checkpoint_with_wrong_contents_is_refused(ctx, tmp_path):
    sim = glsph.Simulation.from_scene("tank", n=16)
    data = sim.checkpoint()
    for change, words in ((lambda d: d.pop("velocity"), "no velocity"),
                          (lambda d: d.update(position=d["position"][:, :3]), "position is not a finite"),
                          (lambda d: d.update(params="{'h': 'x'}"), "invalid values: h = 'x'"),
                          (lambda d: d.update(params="__import__('os')"), "not a parameter table"),
                          (lambda d: d.update(dt=-1.0), "dt = -1.0"),
                          (lambda d: d.update(scheme="fast"), "scheme = 'fast'"),
                          (lambda d: d.pop("scheme"), "no scheme"),
                          # an older version: named as one, not as a file missing what came later
                          (lambda d: (d.update(version=1), d.pop("scheme")), "checkpoint version 1 is not 4"),
                          # version 3 ran without the pair pressure's short-range part
                          (lambda d: d.update(version=3), r"version 3 is not 4, .*written by an older glsph"),
                          (lambda d: d.update(version=5), r"version 5 is not 4, .*written by a newer glsph"),
                          (lambda d: d.update(version="4"), "its version is .*not an integer"),
                          # a field that is gone, in a file of this version: named, not a TypeError
                          (lambda d: d.update(params=repr({**ast.literal_eval(d["params"]), "solid_mass": 1.0})),
                           "its params hold solid_mass, which Params does not have")):
        bad = dict(data)
        change(bad)
        np.savez(tmp_path / "c.npz", **bad)
        with pytest.raises(CheckpointError, match=words):
            glsph.Simulation.load_checkpoint(tmp_path / "c.npz")


def test_a_version_2_checkpoint_is_refused_as_older(ctx, tmp_path):
    """Version 2 saved Params' solid_mass and allowed the mirror wall force; such a file is
    refused by its version, before its params could fail as an unknown field."""
    data = glsph.Simulation.from_scene("tank", n=16).checkpoint()
    old = {**ast.literal_eval(data["params"]), "solid_mass": 1.0, "wall_force": "mirror"}
    np.savez(tmp_path / "v2.npz", **{**data, "version": 2, "params": repr(old)})
    with pytest.raises(CheckpointError, match=r"v2\.npz: checkpoint version 2 is not 4, the one this glsph reads "
                                              r"\(written by an older glsph: start the run again\)$"):
        glsph.Simulation.load_checkpoint(tmp_path / "v2.npz")


def test_resume_from_a_truncated_checkpoint_fails_with_one_line(tmp_path):
    out = tmp_path / "run"
    assert run("render", *RUN, "--out", out, "--frames", 2).returncode == 0
    path = out / "checkpoint.npz"
    path.write_bytes(path.read_bytes()[:1000])
    result = run("render", "--out", out, "--resume", "--frames", 4)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith(f"glsph: error: {path}: ")


# ---- output folder full or read-only ----

def fail_at_write(monkeypatch, call_number, error):
    """Make the n-th os.fdopen'd file write half its data, then raise `error`."""
    real = os.fdopen
    calls = {"n": 0}

    class Failing:
        def __init__(self, f):
            self.f = f

        def write(self, data):
            self.f.write(bytes(data)[:len(data) // 2])
            raise error

        def __getattr__(self, name):
            return getattr(self.f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    def fdopen(fd, *args, **kw):
        calls["n"] += 1
        f = real(fd, *args, **kw)
        return Failing(f) if calls["n"] == call_number else f

    monkeypatch.setattr(os, "fdopen", fdopen)


def render_here(capsys, out, *extra):
    args = ["render", "--out", str(out), "--resume"] if extra == ("--resume",) else \
        ["render", *RUN, "--out", str(out), *extra]
    rc = cli.main(args)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err.strip().splitlines()


# the writes of a run, in order: frames.json at the start, then per frame the
# PNG, the checkpoint and frames.json
@pytest.mark.parametrize("call, what", [(1, "frames.json"), (2, "frame_00000.png"), (6, "checkpoint.npz"),
                                        (8, "frame_00002.png")])
def test_a_full_disk_stops_with_a_clear_error_and_nothing_partial(capsys, monkeypatch, tmp_path, uninterrupted,
                                                                  call, what):
    """...and once there is room again, --resume finishes the run with the frames
    of an uninterrupted one."""
    out = tmp_path / "full"
    fail_at_write(monkeypatch, call, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    rc, lines = render_here(capsys, out)
    monkeypatch.undo()
    assert rc == 1
    assert lines[-1].startswith(f"glsph: error: cannot write {out / what}: No space left on device"), lines
    assert "nothing partial was left" in lines[-1]
    if not (out / "frames.json").exists():
        assert not list(out.iterdir())
        return
    log = assert_consistent(out)
    if log["checkpoint"] is None:
        return
    rc, lines = render_here(capsys, out, "--resume")
    assert rc == 0, lines
    assert frames_of(out) == frames_of(uninterrupted[0])


def test_a_read_only_folder_fails_before_any_step(capsys, monkeypatch, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    real = tempfile.mkstemp

    def mkstemp(*args, dir=None, **kw):
        if dir is not None and Path(dir) == out:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(dir))
        return real(*args, dir=dir, **kw)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    rc, lines = render_here(capsys, out)
    monkeypatch.undo()
    assert rc == 1 and lines == [f"glsph: error: cannot write {out / 'frames.json'}: Permission denied "
                                 f"(is {out} full or read-only?); nothing partial was left"]
    assert not list(out.iterdir())


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into a read-only folder; the injected test above covers root")
def test_a_real_read_only_folder(tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        result = run("render", *RUN, "--out", out)
    finally:
        out.chmod(0o755)
    assert result.returncode == 1 and "Permission denied" in result.stderr.splitlines()[-1]
    assert not list(out.iterdir())


# ---- a state that goes bad mid-run ----

def test_a_failing_health_check_stops_the_render(capsys, tmp_path):
    """gas_constant 1e37 overflows float32 pressures within two steps: the run
    stops with status 1 at frame 1, draws nothing of the bad state and keeps the
    checkpoint of frame 0. (Without the per-frame check, frames 1-7 were drawn
    from inf positions and the run exited 0.)"""
    out = tmp_path / "bad"
    with pytest.warns(glsph.GlsphWarning, match="exceeds the stability bound"):
        rc = cli.main(["render", *RUN, "--out", str(out), "--steps-per-frame", "2", "--set", "gas_constant=1e37",
                       "--set", "dt=0.001", "--force"])      # a dt of its own: the bound's would be 1e-20 s
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and err[-1].startswith("glsph: error: step 2 ") and "not finite" in err[-1]
    assert "the last good checkpoint (frame 0, step 0) is kept" in err[-1]
    log = assert_consistent(out)
    assert [f["index"] for f in log["frames"]] == [0] and log["failure"]["frame"] == 1
    good = glsph.Simulation.load_checkpoint(out / "checkpoint.npz")
    assert good.steps_done == 0 and good.check_health().ok
    good.release()


def test_a_particle_on_an_upper_face_round_trips(ctx, tmp_path):
    """The GPU keeps a particle that hit an upper face at float32(L), which for L = 0.3 is
    a rounding beyond L: the state (and its checkpoint) is still accepted, and resumes
    bit-identically; a particle clearly beyond the face is still refused."""
    p = glsph.Params.create(grid=(8, 8, 8), domain=(0.3, 0.3, 0.3), h=0.1)
    face = float(np.float32(0.3))
    assert face > 0.3
    x = np.array([[0.15, 0.15, face], [0.1, 0.1, 0.1]])
    sim = glsph.Simulation(p, x)
    sim.save_checkpoint(tmp_path / "c.npz")
    back = glsph.Simulation.load_checkpoint(tmp_path / "c.npz")
    assert np.array_equal(back.state.download()[0], sim.state.download()[0])
    with pytest.raises(glsph.model.errors.ParameterError, match="outside the domain"):
        glsph.Simulation(p, x + [0.0, 0.0, 1e-4])
