"""RenderJob: run a simulation and write its frames, with checkpoints and resume.

Frame i shows the state after i * steps_per_frame steps (frame 0 is the
initial state). After each frame the PNG (and the optional particle export)
is written, every `checkpoint_every` frames and at the end or on a stop
request the simulation is checkpointed (and the USD file, when exported,
saved just before), and frames.json is rewritten. A resume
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

from . import export, frames, usd, video
from ..model.errors import OutputError, ParameterError
from ..sim.health import HealthError
from ..mesh import surface_mesh_of, write_mesh_ply
from .camera import Camera
from .progress import Progress
from .renderer import Renderer

CHECKPOINT_NAME = "checkpoint.npz"
PER_FRAME = (*export.FORMATS, "mesh")    # a file a frame: particles, or the surface mesh (glsph.mesh)
EXPORTS = (*PER_FRAME, "usd")           # usd: one file for the whole render (usd.py), with any of the others
MAX_GIF_FPS = 50.0                  # GIF delays are in 1/100 s; browsers slow down anything faster


def export_names(value) -> tuple | None:
    """The exports asked for as a tuple in EXPORTS' order, None for none; a single name
    (what frames.json held before usd could join another export) counts as a list of one."""
    if value is None:
        return None
    names = (value,) if isinstance(value, str) else tuple(value)
    unknown = [n for n in names if n not in EXPORTS]
    if unknown:
        raise ParameterError(f"export {unknown[0]!r} must be one of {', '.join(EXPORTS)}")
    per_frame = [n for n in PER_FRAME if n in names]
    if len(per_frame) > 1:
        raise ParameterError(f"export: at most one of {', '.join(PER_FRAME)} (usd goes with any), "
                             f"got {', '.join(per_frame)}")
    return tuple(n for n in EXPORTS if n in names) or None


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
    export: tuple | None        # names from EXPORTS (export_names)
    checkpoint_every: int

    def __post_init__(self):
        for name, lo in (("frames", 1), ("steps_per_frame", 1), ("checkpoint_every", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ParameterError(f"{name.replace('_', '-')} must be an integer >= {lo}, got {value!r}")
        object.__setattr__(self, "export", export_names(self.export))
        object.__setattr__(self, "size", tuple(self.size))
        if self.color_range is not None:
            object.__setattr__(self, "color_range", tuple(self.color_range))

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def per_frame(self) -> str | None:
        """The export written as a file a frame (ply, vtk or mesh), if any."""
        return next((n for n in self.export or () if n in PER_FRAME), None)

    @property
    def usd(self) -> bool:
        return "usd" in (self.export or ())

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
        self.usd = None             # the USD export's stage (usd.UsdExport), when asked for

    @classmethod
    def start(cls, sim, settings: RenderSettings, out, source: str):
        out = Path(out)
        if settings.usd:
            usd.require()           # before any folder or frame: the export asked for cannot be made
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
        if settings.usd:
            name = job.output_name(".usdc")
            job.usd = usd.UsdExport.create(out / name, sim.params, sim.obstacles, job.renderer.camera,
                                           job.renderer.panel, job.frame_rate, f"glsph render of {header['scene']}")
            header["usd"] = {"file": name, "frames": 0}
        job._write(out / frames.LOG_NAME, job._write_log)    # fails now, not after the first frame's steps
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
            first = frame
        else:
            if not any(f["index"] == frame for f in log.frames):
                # killed between writing the checkpoint and frames.json: its frame's
                # picture is on disk (written first), only the entry is missing
                log.add(cls._frame_entry(sim, frame, settings))
            first = frame + 1
        job = cls(sim, settings, out, log, first)
        if settings.usd:
            # saved just before the checkpoint: it holds this frame, and perhaps a later one to drop
            job.usd = usd.UsdExport.resume(out / log.header["usd"]["file"], sim.params, frame)
        return job

    @staticmethod
    def _frame_entry(sim, index: int, settings) -> dict:
        report = sim.last_health
        if report is None or report.step != sim.steps_done:
            report = sim.measure_health()           # a resume's frame: a few floats read back
        entry = {"index": index, "file": frames.FRAME_PATTERN.format(index),
                 "time": sim.time, "steps_done": sim.steps_done, "particles": report.alive}
        if settings.per_frame == "mesh":
            entry["export"] = frames.SURFACE_PATTERN.format(index)
        elif settings.per_frame:
            entry["export"] = f"particles_{index:05d}.{settings.per_frame}"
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
        if s.per_frame == "mesh" and mesh is None:
            mesh = surface_mesh_of(sim)
        entry = self._frame_entry(sim, index, s)
        written = [self.out / entry["file"]] + ([self.out / entry["export"]] if s.per_frame else [])
        last = index == s.frames - 1
        stopping = self.stop_requested and not last   # read once: a signal may set it any time
        try:
            self._write(written[0], frames.write_png, written[0], image)
            particles = sim.read_particles() if s.usd or s.per_frame in export.FORMATS else None
            if s.per_frame == "mesh":
                self._write(written[1], write_mesh_ply, written[1], *mesh,
                            comment=f"glsph {name} frame {index} t = {sim.time:.6f}")
            elif s.per_frame:
                self._write(written[1], export.write, s.per_frame, written[1], particles,
                            f"glsph {name} frame {index} t = {sim.time:.6f}")
            self.log.add(entry)
            if self.usd is not None:
                self.usd.add(index, particles, mesh if s.per_frame == "mesh" else None)
            if last or stopping or (index + 1) % s.checkpoint_every == 0:
                if self.usd is not None:
                    self._save_usd()
                self._write(self.out / CHECKPOINT_NAME, sim.save_checkpoint, self.out / CHECKPOINT_NAME)
                self.log.checkpoint = self._checkpoint_entry(sim, index)
            self._write(self.out / frames.LOG_NAME, self._write_log)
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
        self._write(self.out / frames.LOG_NAME, self._write_log)
        raise HealthError(f"{exc}; frame {index} and later were not written, {where}", exc.report) from None

    def _save_usd(self):
        self._write(self.usd.path, self.usd.save, self.frame_rate)
        self.log.header["usd"]["frames"] = self.usd.last + 1

    def _write_log(self):
        self.log.header["frame_rate"] = self.frame_rate
        self.log.write()

    @property
    def frame_rate(self) -> float:
        """Frames a second of simulated time, 1 / (steps_per_frame dt); with adaptive_dt,
        whose frames are not evenly spaced, their mean rate over the frames written."""
        times = [f["time"] for f in self.log.frames]
        if self.sim.params.adaptive_dt and len(times) > 1 and times[-1] > times[0]:
            return (len(times) - 1) / (times[-1] - times[0])
        return 1.0 / (self.settings.steps_per_frame * self.sim.params.dt)

    def output_name(self, suffix: str) -> str:
        """SCENE + suffix (cup.gif), the name reduced to characters every file system takes."""
        return (re.sub(r"[^A-Za-z0-9_.-]+", "_", self.log.header["scene"]).strip("._") or "animation") + suffix

    @property
    def gif_name(self) -> str:
        return self.output_name(".gif")

    def _frame_paths(self):
        return [self.out / frames.FRAME_PATTERN.format(i) for i in range(self.settings.frames)]

    def write_gif(self) -> Path:
        path = self.out / self.gif_name
        frames.write_gif(path, self._frame_paths(), fps=min(MAX_GIF_FPS, self.frame_rate))
        return path

    def write_video(self) -> Path:
        """SCENE.mp4 of all the frames at the frame rate (needs the video extra: video.available())."""
        path = self.out / self.output_name(".mp4")
        video.write_mp4(path, self._frame_paths(), self.frame_rate)
        return path

    def release(self):
        self.renderer.release()
