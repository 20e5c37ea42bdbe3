"""RenderJob: run a simulation and write its frames, with checkpoints and resume.

Frame i shows the state after i * steps_per_frame steps (frame 0 is the
initial state). After each frame the PNG (and the optional particle export)
is written, every `checkpoint_every` frames and at the end or on a stop
request the simulation is checkpointed, and frames.json is rewritten. A resume
loads the checkpoint, which restores the state bit for bit, and carries on
from the frame after it, so its frames equal those of an uninterrupted run.
The frame a checkpoint belongs to is derived from its step count, so a crash
between writing the checkpoint and frames.json cannot misplace it.
"""
from __future__ import annotations

import re
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from . import export, frames
from ..model.errors import OutputError, ParameterError
from ..sim.health import HealthError
from ..mesh import surface_mesh_of, write_mesh_ply
from .camera import Camera
from .progress import Progress
from .renderer import Renderer

CHECKPOINT_NAME = "checkpoint.npz"
EXPORTS = (*export.FORMATS, "mesh")   # particle files, or the surface mesh (glsph.mesh)
MAX_GIF_FPS = 50.0                  # GIF delays are in 1/100 s; browsers slow down anything faster


@dataclass(frozen=True)
class RenderSettings:
    """Everything that decides the pictures; a resume must use the same (frames may grow)."""
    frames: int
    steps_per_frame: int
    size: tuple
    style: str
    color: str
    color_range: tuple | None
    camera: dict
    export: str | None
    checkpoint_every: int

    def __post_init__(self):
        for name, lo in (("frames", 1), ("steps_per_frame", 1), ("checkpoint_every", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ParameterError(f"{name.replace('_', '-')} must be an integer >= {lo}, got {value!r}")
        if self.export is not None and self.export not in EXPORTS:
            raise ParameterError(f"export {self.export!r} must be one of {', '.join(EXPORTS)}")
        object.__setattr__(self, "size", tuple(self.size))
        if self.color_range is not None:
            object.__setattr__(self, "color_range", tuple(self.color_range))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict):
        return cls(**data)


class RenderJob:
    def __init__(self, sim, settings: RenderSettings, out: Path, log: frames.FrameLog, first_frame: int):
        self.sim = sim
        self.settings = settings
        self.out = Path(out)
        self.log = log
        self.first_frame = first_frame
        self.stop_requested = False     # set from a signal handler: stop after the current frame
        self.last_frame = first_frame - 1
        self.timing = {"simulation": 0.0, "rendering": 0.0, "output": 0.0, "steps": 0}
        camera = Camera.from_scene(settings.camera, sim.params.domain)
        self.renderer = Renderer(sim.ctx, settings.size, sim.params, sim.scene.obstacles if sim.scene else (),
                                 camera, settings.style, settings.color, settings.color_range)

    @classmethod
    def start(cls, sim, settings: RenderSettings, out, source: str):
        out = Path(out)
        try:
            out.mkdir(parents=True, exist_ok=True)
            # a checkpoint left by an earlier run in this folder belongs to other frames
            (out / CHECKPOINT_NAME).unlink(missing_ok=True)
            frames.remove_stale_temporaries(out)
        except OSError as exc:
            raise OutputError(f"cannot use {out} for output: {exc.strerror or exc}") from None
        header = {"scene": sim.scene.name if sim.scene else source, "source": source,
                  "params": sim.params.to_dict(), "render": settings.to_dict(),
                  "frame_pattern": frames.FRAME_PATTERN, "warnings": list(sim.warnings)}
        job = cls(sim, settings, out, frames.FrameLog(out, header), 0)
        job._write(out / frames.LOG_NAME, job.log.write)    # fails now, not after the first frame's steps
        return job

    @classmethod
    def resume(cls, out, frames_total: int | None = None):
        from ..sim.simulation import Simulation
        out = Path(out)
        if not (out / frames.LOG_NAME).is_file() or not (out / CHECKPOINT_NAME).is_file():
            raise ParameterError(f"{out} holds no {frames.LOG_NAME} and {CHECKPOINT_NAME} to resume from; "
                                 "render without --resume first")
        log = frames.FrameLog.read(out)
        frames.remove_stale_temporaries(out)     # a killed run may leave a half-written temporary
        log.header.pop("failure", None)
        stored = dict(log.header["render"])
        if frames_total is not None:
            stored["frames"] = frames_total
        settings = RenderSettings.from_dict(stored)
        log.header["render"] = settings.to_dict()
        sim = Simulation.load_checkpoint(out / CHECKPOINT_NAME)
        frame, rest = divmod(sim.steps_done, settings.steps_per_frame)
        if rest:
            raise ParameterError(f"{out / CHECKPOINT_NAME}: {sim.steps_done} steps is not a whole number of "
                                 f"frames of {settings.steps_per_frame} steps")
        log.truncate(frame)
        log.checkpoint = cls._checkpoint_entry(sim, frame)
        if not (out / frames.FRAME_PATTERN.format(frame)).is_file():
            # the run failed to write frames.json after the checkpoint and took the
            # frame back: draw it again (zero steps from the checkpoint)
            log.truncate(frame - 1)
            return cls(sim, settings, out, log, frame)
        if not any(f["index"] == frame for f in log.frames):
            # killed between writing the checkpoint and frames.json: its frame's
            # picture is on disk (written first), only the entry is missing
            log.add(cls._frame_entry(sim, frame, settings))
        return cls(sim, settings, out, log, frame + 1)

    @staticmethod
    def _frame_entry(sim, index: int, settings) -> dict:
        entry = {"index": index, "file": frames.FRAME_PATTERN.format(index),
                 "time": sim.time, "steps_done": sim.steps_done}
        if settings.export == "mesh":
            entry["export"] = frames.SURFACE_PATTERN.format(index)
        elif settings.export:
            entry["export"] = f"particles_{index:05d}.{settings.export}"
        return entry

    @staticmethod
    def _checkpoint_entry(sim, frame: int) -> dict:
        return {"file": CHECKPOINT_NAME, "frame": frame, "time": sim.time, "steps_done": sim.steps_done}

    def run(self, progress: Progress | None = None) -> bool:
        """Render the remaining frames; False when a stop request ended the run early.
        A state that fails the health check is never drawn: HealthError, with the
        last good checkpoint left in place."""
        s, sim = self.settings, self.sim
        for index in range(self.first_frame, s.frames):
            t0 = time.perf_counter()
            steps = index * s.steps_per_frame - sim.steps_done
            try:
                sim.step(steps)
                sim.check_health()          # every frame: no picture of a bad state
            except HealthError as exc:
                self._fail(index, exc)
            sim.ctx.finish()                # so the split below charges the GPU work where it belongs
            t1 = time.perf_counter()
            stopping = self._write_frame(index)
            self.last_frame = index
            self.timing["simulation"] += t1 - t0
            self.timing["steps"] += steps
            if progress is not None:
                progress.frame(index, steps, t1 - t0)
            if stopping:
                return False
        return True

    def _write_frame(self, index) -> bool:
        """Draw and write frame `index`, checkpoint when due; True when a stop request ends the run."""
        s, sim = self.settings, self.sim
        name = self.log.header["scene"]
        t1 = time.perf_counter()
        mesh = surface_mesh_of(sim) if s.style == "mesh" else None
        image = self.renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                                     caption=f"{name}  t = {sim.time:.3f} s", mesh=mesh)
        t2 = time.perf_counter()
        entry = self._frame_entry(sim, index, s)
        written = [self.out / entry["file"]] + ([self.out / entry["export"]] if s.export else [])
        last = index == s.frames - 1
        stopping = self.stop_requested and not last   # read once: a signal may set it any time
        try:
            self._write(written[0], frames.write_png, written[0], image)
            if s.export == "mesh":
                self._write(written[1], write_mesh_ply, written[1],
                            *(mesh if mesh is not None else surface_mesh_of(sim)),
                            comment=f"glsph {name} frame {index} t = {sim.time:.6f}")
            elif s.export:
                self._write(written[1], export.write, s.export, written[1], sim.read_particles(),
                            f"glsph {name} frame {index} t = {sim.time:.6f}")
            self.log.add(entry)
            if last or stopping or (index + 1) % s.checkpoint_every == 0:
                self._write(self.out / CHECKPOINT_NAME, sim.save_checkpoint, self.out / CHECKPOINT_NAME)
                self.log.checkpoint = self._checkpoint_entry(sim, index)
            self._write(self.out / frames.LOG_NAME, self.log.write)
        except OutputError:
            # a frame is on disk only together with its frames.json entry
            for path in written:
                path.unlink(missing_ok=True)
            raise
        self.timing["rendering"] += t2 - t1
        self.timing["output"] += time.perf_counter() - t2
        return stopping

    def _write(self, path, write, *args, **kw):
        """Run one file write; an OSError (folder full, read-only, removed) becomes an
        OutputError that names the file. Writes are atomic: nothing partial stays."""
        try:
            write(*args, **kw)
        except OSError as exc:
            kept = self.log.checkpoint["frame"] if self.log.checkpoint else None
            raise OutputError(f"cannot write {path}: {exc.strerror or exc} (is {self.out} full or read-only?); "
                              "nothing partial was left" + (f"; the checkpoint of frame {kept} is kept"
                                                            if kept is not None else "")) from None

    def _fail(self, index, exc):
        kept = self.log.checkpoint
        where = (f"the last good checkpoint (frame {kept['frame']}, step {kept['steps_done']}) is kept"
                 if kept else "no checkpoint was written")
        self.log.header["failure"] = {"frame": index, "message": str(exc)}
        self._write(self.out / frames.LOG_NAME, self.log.write)
        raise HealthError(f"{exc}; frame {index} and later were not written, {where}", exc.report) from None

    @property
    def gif_name(self) -> str:
        """SCENE.gif (cup.gif), the name reduced to characters every file system takes."""
        return (re.sub(r"[^A-Za-z0-9_.-]+", "_", self.log.header["scene"]).strip("._") or "animation") + ".gif"

    def write_gif(self) -> Path:
        dt = self.settings.steps_per_frame * self.sim.params.dt
        paths = [self.out / frames.FRAME_PATTERN.format(i) for i in range(self.settings.frames)]
        path = self.out / self.gif_name
        frames.write_gif(path, paths, fps=min(MAX_GIF_FPS, 1.0 / dt))
        return path

    def release(self):
        self.renderer.release()
