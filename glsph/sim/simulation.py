"""Simulation: owns the GPU state and the pipeline; step() runs the declared step
(glsph.passes.step):

    [mask] -> density -> particle density -> [color] -> force -> integrate (A -> B) -> swap

Python only orchestrates: between passes and between steps the data stays on
the GPU. Readbacks (read_particles, evaluate, read_fields) are for output,
tests and dumps.
"""
from __future__ import annotations

import os
import zipfile
import zlib
import warnings
from pathlib import Path

import numpy as np

from ..gpu.context import get_context, park_framebuffer
from ..gpu.state import ParticleState
from ..model import inputs, resolution
from ..model.errors import CheckpointError, GlsphWarning, ParameterError
from ..model.files import write_atomic
from ..model.obstacles import MAX_OBSTACLES, Annulus
from ..model.params import SCHEMES, Params, names
from ..passes import FIELDS, Pipeline, step as passes_step
from ..passes.evaluate import run as evaluate_pass
from . import resources, timestep
from .health import HealthCheck, HealthError, HealthReport, describe_failure

ADAPT_EVERY = 10   # steps between dt updates with adaptive_dt

# 2: the scheme is saved, and Params lost the retired speed-up switches; 3: Params lost solid_mass and
# the mirror wall force, and its defaults became the liquid model; 4: Params gained the pair
# pressure's short-range repulsion, on by default (a version-3 state ran without it)
CHECKPOINT_VERSION = 4
# a position within this fraction of L beyond an upper face is on it: float32(L) may round past L
ON_FACE = 4 * float(np.finfo(np.float32).eps)


def _rows(name, value, count=None):
    """A checkpoint's raw (N, 4) float32 state rows, finite."""
    if value.dtype != np.float32 or value.ndim != 2 or value.shape[1] != 4 or \
            (count is not None and len(value) != count) or not np.isfinite(value).all():
        raise CheckpointError(f"its {name} is not a finite (N, 4) float32 array "
                              f"(got {value.dtype} {value.shape})")
    return value


class Simulation:
    """A simulation of particles on the GPU: their state, the passes, stepping and readback.

    Simulation(params, positions, velocities=None, alive=None, obstacles=(), emit_times=None, ...):
    positions and velocities are (N, 3) arrays inside params.domain; alive an (N,) bool mask
    (particles not alive take no part until emitted); emit_times (N,) the times at which
    particles not alive are emitted; obstacles at most MAX_OBSTACLES Annulus. health_every is the
    steps between health checks (0: never), max_density_ratio the density ratio the check refuses,
    warn_dt whether a fixed dt over the stability bound and an h in the pairing regime warn,
    max_memory (bytes) the memory a run may need (ResourceError before allocation otherwise), debug (or GLSPH_DEBUG=1) a GL error
    check after every pass, scheme "glsph" or "paper" (Kolb & Cuntz's scheme as published).
    Simulation.from_scene builds one from a scene, Simulation.load_checkpoint from a checkpoint.
    Invalid input raises ParameterError naming the value."""

    def __init__(self, params: Params, positions, velocities=None, alive=None, obstacles=(),
                 emit_times=None, scene=None, ctx=None, debug=None, health_every=100,
                 max_density_ratio=100.0, warn_dt=True, max_memory=None, scheme="glsph"):
        if not isinstance(params, Params):
            raise ParameterError(f"params must be a glsph.Params, got {type(params).__name__}")
        self.params = params
        self.scene = scene
        self.obstacles = tuple(obstacles)
        positions = inputs.particle_array("position", positions)
        count = positions.shape[0]
        if count == 0:
            raise ParameterError("a simulation needs at least one particle")
        if count > inputs.MAX_PARTICLES:
            raise ParameterError(f"{count} particles: at most {inputs.MAX_PARTICLES:.0e}")
        velocities = (np.zeros_like(positions) if velocities is None
                      else inputs.particle_array("velocity", velocities, count))
        alive = np.ones(count, bool) if alive is None else inputs.flags("alive", alive, count)
        domain = np.asarray(params.domain)
        # a particle the GPU left on an upper face holds float32(L), which may lie a rounding
        # beyond L: within a few float32 ulps it is on the face (and is put there)
        outside = ((positions < 0) | (positions > domain * (1 + ON_FACE))).any(axis=1)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise ParameterError(f"particle {i} at {positions[i].tolist()} is outside the domain "
                                 f"[0, {params.domain[0]:g}] x [0, {params.domain[1]:g}] x [0, {params.domain[2]:g}]; "
                                 f"{int(outside.sum())} particle(s) outside")
        positions = np.minimum(positions, domain)
        if len(self.obstacles) > MAX_OBSTACLES or not all(isinstance(o, Annulus) for o in self.obstacles):
            raise ParameterError(f"obstacles must be at most {MAX_OBSTACLES} glsph.model.obstacles.Annulus")
        if emit_times is not None:
            emit_times = inputs.times("emit_times", emit_times, count)
        if not isinstance(health_every, int) or health_every < 0:
            raise ParameterError(f"health_every = {health_every!r}: expected an integer >= 0")
        self.warnings = []                # what a render also records in frames.json
        self._warn_inside_obstacles(positions)

        self.ctx = ctx or get_context()
        self.estimate = resources.estimate(params, count, emit_times is not None, scheme)
        resources.check(self.estimate, self.ctx.info, max_memory)
        # creating a framebuffer rebinds the bound one: make sure that one is alive
        park_framebuffer(self.ctx)
        sets = 3 if params.integrator == "verlet" else 2
        self.state = ParticleState(self.ctx, count, sets)
        self.state.upload(positions, velocities, alive)
        if params.integrator == "verlet":
            # "not alive" in the previous set makes the first step start from v
            self.state.upload(positions, velocities, np.zeros(count, bool), which=self.state.previous)
        if emit_times is not None:
            self.state.upload_emit_times(emit_times)
        if debug is None:
            debug = os.environ.get("GLSPH_DEBUG", "") not in ("", "0")
        # scheme: "glsph", or "paper" to measure against Kolb & Cuntz's scheme as published
        self.pipeline = Pipeline(self.ctx, params, self.state, self.obstacles,
                                 has_emitter=emit_times is not None, debug=debug, scheme=scheme)
        self.time = 0.0
        self.steps_done = 0
        self.dt = params.dt               # the current step; adaptive_dt lowers it as needed
        self._emit_times = emit_times
        self.health_every = health_every  # steps between health checks; 0: never
        self.max_density_ratio = max_density_ratio
        self.last_health = None
        self._health = None
        self._release_hooks = []
        # hook(sim, message), run before a failing health check raises: the tools' way in
        # (glsph render with GLSPH_DEBUG adds the dump's glsph.tools.dump.failure_hook)
        self.failure_hooks = []
        self.dt_bound, self.dt_limits = timestep.scene_bound(params, velocities[alive] if alive.any() else velocities)
        if params.adaptive_dt:
            self.dt = min(params.dt, self.dt_bound)   # until the first measurement
            self.pipeline.set_dt(self.dt)
        elif params.dt > self.dt_bound and warn_dt:
            self._warn(f"dt = {params.dt:g} exceeds the stability bound {self.dt_bound:.3g} s "
                       f"({', '.join(f'{k} {v:.3g}' for k, v in self.dt_limits.items())}); "
                       "expect trouble, or set adaptive_dt")
        regime = resolution.pairing_warning(params.h, resolution.spacing_of(params.mass, params.rest_density),
                                            params.repulsion)
        if regime is not None and warn_dt:      # a checkpoint's run said so when it started
            self._warn(regime)

    def _warn(self, message):
        self.warnings.append(message)
        warnings.warn(message, GlsphWarning, stacklevel=3)

    def _warn_inside_obstacles(self, positions):
        # a particle the collision put on a face is stored in float32 (a checkpoint): within
        # that rounding of the face it is on it, not inside
        depth = 4.0 * float(np.finfo(np.float32).eps) * max(self.params.domain)
        for o, obstacle in enumerate(self.obstacles):
            inside = obstacle.contains(positions, depth)
            if inside.any():
                i = int(np.flatnonzero(inside)[0])
                self._warn(f"{int(inside.sum())} particle(s) start inside obstacle {o + 1} (first: particle {i} "
                           f"at {positions[i].round(6).tolist()}); the first step moves them onto its surface")

    # ---- construction from scenes and checkpoints ----

    @classmethod
    def from_scene(cls, name_or_path, debug=None, max_memory=None, scheme="glsph", **overrides):
        """A built-in name, a TOML file or a loaded glsph.sim.scenes.Scene; overrides are
        Params fields."""
        from .scenes import Scene, load_scene
        if isinstance(name_or_path, Scene):
            if overrides:
                raise ParameterError("overrides apply to a scene name or file, not to a loaded Scene")
            scene = name_or_path
        else:
            scene = load_scene(name_or_path, **overrides)
        return cls(scene.params, scene.position, scene.velocity, scene.alive, scene.obstacles,
                   scene.emit_time, scene=scene, debug=debug, max_memory=max_memory, scheme=scheme)

    @property
    def count(self) -> int:
        """The particles' capacity N: alive or not (emitted later, or removed)."""
        return self.state.count

    # ---- stepping ----

    def step(self, steps: int = 1):
        """Run `steps` whole steps on the GPU (time advances by dt each), with the health check
        every health_every steps (HealthError when it fails) and, with adaptive_dt, a new dt
        every ADAPT_EVERY steps."""
        if steps < 0:
            raise ParameterError(f"steps = {steps} must be >= 0")
        pipe = self.pipeline
        for _ in range(steps):
            passes_step.run(pipe, self.time + self.dt)
            self.steps_done += 1
            self.time += self.dt
            if self.params.adaptive_dt and self.steps_done % ADAPT_EVERY == 0:
                self._adapt_dt(self.check_health())
            elif self.health_every and self.steps_done % self.health_every == 0:
                self.check_health()

    # ---- health and time step ----

    def measure_health(self) -> HealthReport:
        """The GPU reduction of the current state: a few floats read back."""
        if self._health is None:
            self._health = HealthCheck(self.ctx, self.state, self.params)
        report = self._health.measure(self.steps_done, self.time, self.dt, has_previous=self.steps_done > 0)
        self.last_health = report
        return report

    def check_health(self) -> HealthReport:
        """Measure, and raise HealthError naming the step, particle and quantity if bad."""
        report = self.measure_health()
        if not report.ok:
            pos, vel = self.state.download()
            message = describe_failure(report, pos, vel, self.params.domain)
        elif report.max_density_ratio > self.max_density_ratio:
            message = (f"step {report.step} (t = {report.time:.6g} s): density ratio rho/rho_0 reached "
                       f"{report.max_density_ratio:.3g}, over the limit {self.max_density_ratio:g}: "
                       f"the liquid is collapsing (dt or gas_constant too large?)")
        else:
            return report
        for hook in list(self.failure_hooks):
            try:
                hook(self, message)
            except Exception as exc:   # noqa: BLE001 (a broken hook must not hide the failure)
                self._warn(f"failure hook {hook!r} raised {type(exc).__name__}: {exc}")
        raise HealthError(message, report)

    def _adapt_dt(self, report: HealthReport):
        dt, _ = timestep.bound(self.params, report.max_speed, report.max_accel)
        self.dt = min(self.params.dt, dt)
        self.pipeline.set_dt(self.dt)

    # ---- readback ----

    def read_particles(self) -> dict:
        """The state read back: position (N, 3), velocity (N, 3), density (N,) as sampled in the
        last step (0 before the first), alive (N,) bool."""
        pos, vel = self.state.download()
        return {"position": pos[:, :3], "velocity": vel[:, :3], "density": vel[:, 3],
                "alive": pos[:, 3] > 0.5}

    def evaluate(self) -> dict:
        """Per-particle density and forces for the current state, without integrating."""
        return evaluate_pass(self.pipeline)

    def read_fields(self) -> dict:
        """Every grid field the step's passes write (glsph.passes.FIELDS: density, colour,
        force, pressure weights), of the current state, as (nz, ny, nx[, 4]) arrays indexed
        [z, y, x]; None for a field this scene or scheme does not compute."""
        pipe = self.pipeline
        masking, pipe.masking = pipe.masking, False   # whole fields, not only the cells sampled
        try:
            passes_step.run_fields(pipe)
        finally:
            pipe.masking = masking
        out = {}
        for name, field in FIELDS.items():
            if field.layout == "slices":
                atlas = getattr(pipe, field.atlas)
                out[name] = atlas.read() if atlas is not None else None
        return out

    # ---- checkpoints ----

    def checkpoint(self) -> dict:
        """Everything needed to continue bit-identically."""
        pos, vel = self.state.download()
        data = {"version": CHECKPOINT_VERSION, "position": pos, "velocity": vel, "scheme": self.pipeline.scheme.name,
                "time": self.time, "steps_done": self.steps_done, "dt": self.dt,
                "params": repr(self.params.to_dict()),
                "scene": self.scene.to_toml() if self.scene is not None else "",
                "obstacles": np.array([o.as_vec4s() for o in self.obstacles]).reshape(-1, 8)}
        if self.params.integrator == "verlet":
            data["prev_position"] = self.state.download(self.state.previous)[0]
        if self._emit_times is not None:
            data["emit_time"] = self._emit_times
        return data

    def save_checkpoint(self, path):
        """Write a .npz whole or not at all (temp file + rename); a state that fails
        the health check is never written, so the last checkpoint stays good."""
        self.check_health()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = self.checkpoint()
        write_atomic(path, write=lambda f: np.savez(f, **data), prefix="")

    @classmethod
    def load_checkpoint(cls, path):
        """Continue a checkpoint bit for bit; a truncated, corrupted or foreign file
        raises CheckpointError naming the file and what is wrong with it."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                fields = {k: data[k] for k in data.files}
        except OSError as exc:
            if not path.exists():
                raise
            raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from None
        except (ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
            raise CheckpointError(f"{path}: not a glsph checkpoint, or truncated or corrupted "
                                  f"({type(exc).__name__}: {exc})") from None
        try:
            return cls._from_checkpoint(fields)
        except CheckpointError as exc:
            raise CheckpointError(f"{path}: {exc}") from None
        except ParameterError as exc:
            raise CheckpointError(f"{path}: the checkpoint holds invalid values: {exc}") from None

    @classmethod
    def _from_checkpoint(cls, data):
        import ast
        from .scenes import scene_from_toml
        if "version" not in data:
            raise CheckpointError("not a glsph checkpoint: no version")
        found = data["version"]
        if found.shape != () or found.dtype.kind not in "iu":
            raise CheckpointError(f"not a glsph checkpoint: its version is {found!r}, not an integer")
        # an older version is named as such, not as a file missing what this version added (or
        # holding a Params field that is gone)
        if int(found) != CHECKPOINT_VERSION:
            by = "an older glsph" if int(found) < CHECKPOINT_VERSION else "a newer glsph"
            raise CheckpointError(f"checkpoint version {int(found)} is not {CHECKPOINT_VERSION}, the one this glsph "
                                  f"reads (written by {by}: start the run again)")
        missing = {"position", "velocity", "time", "steps_done", "dt", "params", "scene",
                   "obstacles", "scheme"} - set(data)
        if missing:
            raise CheckpointError(f"not a glsph checkpoint: no {', '.join(sorted(missing))}")
        try:
            raw = ast.literal_eval(str(data["params"]))
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            raise CheckpointError("its params entry is not a parameter table") from None
        if not isinstance(raw, dict):
            raise CheckpointError("its params entry is not a parameter table")
        unknown = set(raw) - (names() - {"n"})      # n is create()'s shorthand, not a field
        if unknown:
            raise CheckpointError(f"its params hold {', '.join(sorted(map(str, unknown)))}, which Params "
                                  "does not have")
        params = Params(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
        scene_text = str(data["scene"])
        scene = scene_from_toml(scene_text) if scene_text else None
        obstacles = inputs.particle_array("obstacles", data["obstacles"], columns=8)
        obstacles = tuple(Annulus((r[0], r[1]), r[2], r[3], r[4], r[5]) for r in obstacles)
        pos = _rows("position", data["position"])
        vel = _rows("velocity", data["velocity"], len(pos))
        emit = inputs.times("emit_time", data["emit_time"], len(pos)) if "emit_time" in data else None
        time = inputs.number("time", data["time"].item() if data["time"].shape == () else data["time"])
        dt = inputs.number("dt", data["dt"].item() if data["dt"].shape == () else data["dt"], lo=0, lo_open=True)
        steps = inputs.number("steps_done", data["steps_done"].item() if data["steps_done"].shape == ()
                              else data["steps_done"], lo=0, integer=True)
        # the run was checked against the bound when it started
        scheme = inputs.choice("scheme", str(data["scheme"]), SCHEMES)
        sim = cls(params, pos[:, :3], vel[:, :3], pos[:, 3] > 0.5, obstacles, emit, scene=scene, warn_dt=False,
                  scheme=scheme)
        # exact bits back, density in velocity.w included
        sim.state.upload_rows(pos, vel)
        if "prev_position" in data:
            sim.state.upload_rows(_rows("prev_position", data["prev_position"], len(pos)), which=sim.state.previous)
        sim.time, sim.dt, sim.steps_done = time, dt, steps
        sim.pipeline.set_dt(sim.dt)
        return sim

    def on_release(self, hook):
        """Call hook() when release() frees this simulation's GPU objects: the GL objects a
        tool made for it (the surface mesh's field pass) go with them."""
        self._release_hooks.append(hook)

    def release(self):
        """Free the GPU objects now instead of at garbage collection."""
        for hook in self._release_hooks:
            hook()
        self._release_hooks.clear()
        if self._health is not None:
            self._health.release()
        self.pipeline.release()
        self.state.release()
