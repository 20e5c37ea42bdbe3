"""Simulation: owns the GPU state and the passes; step() is the pass list.

    mask -> density -> particle density -> [color] -> force -> integrate (A -> B) -> swap

Python only orchestrates: between passes and between steps the data stays on
the GPU. Readbacks (read_particles, evaluate, read_fields) are for output,
tests and dumps.
"""
from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import numpy as np

from . import passes
from .atlas import TileLayout
from .context import get_context, park_framebuffer
from .errors import ParameterError
from .obstacles import MAX_OBSTACLES, Annulus
from .params import Params
from .state import ParticleState
from . import timestep
from .errors import GlsphWarning
from .health import HealthCheck, HealthError, HealthReport, describe_failure

ADAPT_EVERY = 10   # steps between dt updates with adaptive_dt

CHECKPOINT_VERSION = 1


def _particle_array(name, value, count=None, columns=3):
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != columns or (count is not None and arr.shape[0] != count):
        want = f"({count if count is not None else 'N'}, {columns})"
        raise ParameterError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{name} of particle {i} is not finite ({arr[i].tolist()}); "
                             f"{int(bad.sum())} particle(s) have NaN or infinite {name}")
    return arr


class Simulation:
    def __init__(self, params: Params, positions, velocities=None, alive=None, obstacles=(),
                 emit_times=None, scene=None, ctx=None, debug=None, health_every=100,
                 max_density_ratio=100.0, warn_dt=True):
        if not isinstance(params, Params):
            raise ParameterError(f"params must be a glsph.Params, got {type(params).__name__}")
        self.params = params
        self.scene = scene
        self.obstacles = tuple(obstacles)
        positions = _particle_array("position", positions)
        count = positions.shape[0]
        if count == 0:
            raise ParameterError("a simulation needs at least one particle")
        velocities = np.zeros_like(positions) if velocities is None else _particle_array("velocity", velocities, count)
        alive = np.ones(count, bool) if alive is None else np.asarray(alive, bool).reshape(count)
        domain = np.asarray(params.domain)
        outside = ((positions < 0) | (positions > domain)).any(axis=1)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise ParameterError(f"particle {i} at {positions[i].tolist()} is outside the domain "
                                 f"[0, {params.domain[0]:g}] x [0, {params.domain[1]:g}] x [0, {params.domain[2]:g}]; "
                                 f"{int(outside.sum())} particle(s) outside")
        if len(self.obstacles) > MAX_OBSTACLES or not all(isinstance(o, Annulus) for o in self.obstacles):
            raise ParameterError(f"obstacles must be at most {MAX_OBSTACLES} glsph.obstacles.Annulus")
        if emit_times is not None:
            emit_times = np.asarray(emit_times, np.float64).reshape(count)
            if np.isnan(emit_times).any():
                raise ParameterError("emit_times must not be NaN (use inf for never)")

        self.ctx = ctx or get_context()
        self._check_limits()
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
        self.pipeline = passes.Pipeline(self.ctx, params, self.state, self.obstacles,
                                        has_emitter=emit_times is not None, debug=debug)
        self.time = 0.0
        self.steps_done = 0
        self.dt = params.dt               # the current step; adaptive_dt lowers it as needed
        self._emit_times = emit_times
        self.health_every = health_every  # steps between health checks; 0: never
        self.max_density_ratio = max_density_ratio
        self.last_health = None
        self._health = None
        self.dt_bound, self.dt_limits = timestep.scene_bound(params, velocities[alive] if alive.any() else velocities)
        if params.adaptive_dt:
            self.dt = min(params.dt, self.dt_bound)   # until the first measurement
            self.pipeline.set_dt(self.dt)
        elif params.dt > self.dt_bound and warn_dt:
            warnings.warn(f"dt = {params.dt:g} exceeds the stability bound {self.dt_bound:.3g} s "
                          f"({', '.join(f'{k} {v:.3g}' for k, v in self.dt_limits.items())}); "
                          "expect trouble, or set adaptive_dt", GlsphWarning, stacklevel=2)

    def _check_limits(self):
        p, info = self.params, self.ctx.info
        lo, hi = info.get("GL_POINT_SIZE_RANGE") or (1.0, 64.0)
        if p.point_size > hi:
            raise ParameterError(
                f"h = {p.h:g} needs point sprites of {p.point_size:.1f} px (2h/dx + 1) but this context "
                f"allows at most {hi:g} px: h must be at most {(hi - 1) * p.dx / 2:g} at dx = {p.dx:g}")
        size = TileLayout(p.field_grid).size
        limit = info.get("GL_MAX_TEXTURE_SIZE", 16384)
        if max(size) > limit:
            raise ParameterError(f"grid {p.grid} needs {size[0]}x{size[1]} atlas textures, over the "
                                 f"context's GL_MAX_TEXTURE_SIZE {limit}")

    # ---- construction from scenes and checkpoints ----

    @classmethod
    def from_scene(cls, name_or_path, debug=None, **overrides):
        from .scenes import load_scene
        scene = load_scene(name_or_path, **overrides)
        return cls(scene.params, scene.position, scene.velocity, scene.alive, scene.obstacles,
                   scene.emit_time, scene=scene, debug=debug)

    @property
    def count(self) -> int:
        return self.state.count

    # ---- stepping ----

    def step(self, steps: int = 1):
        if steps < 0:
            raise ParameterError(f"steps = {steps} must be >= 0")
        pipe = self.pipeline
        for _ in range(steps):
            passes.fields(pipe)
            passes.integrate(pipe, self.time + self.dt)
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
        if self.pipeline.debug:
            self._dump_failure(message)
        raise HealthError(message, report)

    def _dump_failure(self, message):
        try:
            from .dump import dump_on_failure
        except ImportError:
            return
        dump_on_failure(self, os.environ.get("GLSPH_DUMP_DIR", "glsph-failure"), message)

    def _adapt_dt(self, report: HealthReport):
        dt, _ = timestep.bound(self.params, report.max_speed, report.max_accel)
        self.dt = min(self.params.dt, dt)
        self.pipeline.set_dt(self.dt)

    # ---- readback ----

    def read_particles(self) -> dict:
        pos, vel = self.state.download()
        return {"position": pos[:, :3], "velocity": vel[:, :3], "density": vel[:, 3],
                "alive": pos[:, 3] > 0.5}

    def evaluate(self) -> dict:
        """Per-particle density and forces for the current state, without integrating."""
        return passes.evaluate(self.pipeline)

    def read_fields(self) -> dict:
        """The density, colour (None without surface tension), force and pressure-weight
        (None without split_pressure) fields of the current state, as (nz, ny, nx[, 4])
        arrays indexed [z, y, x]."""
        pipe = self.pipeline
        masking, pipe.masking = pipe.masking, False   # whole fields, not only the cells sampled
        try:
            passes.fields(pipe)
        finally:
            pipe.masking = masking
        return {"density": pipe.density_atlas.read(),
                "color": pipe.color_atlas.read() if pipe.color_atlas is not None else None,
                "force": pipe.force_atlas.read(),
                "pressure_weights": pipe.weight_atlas.read() if pipe.weight_atlas is not None else None}

    def surface_mesh(self, settings=None, **options):
        """The liquid's free surface as a closed triangle mesh (glsph.mesh): float32
        vertices (V, 3), int32 faces (F, 3) wound counter-clockwise seen from outside,
        float32 unit normals (V, 3). Options: glsph.mesh.MeshSettings' fields."""
        from .mesh import SurfaceField, surface_mesh
        if getattr(self, "_surface_field", None) is None:
            self._surface_field = SurfaceField(self.ctx)
        return surface_mesh(self, self._surface_field, settings, **options)

    def dump(self, directory, **options):
        """Write every intermediate texture of a step for debugging (glsph.dump)."""
        from .dump import dump
        return dump(self, directory, **options)

    # ---- checkpoints ----

    def checkpoint(self) -> dict:
        """Everything needed to continue bit-identically."""
        pos, vel = self.state.download()
        data = {"version": CHECKPOINT_VERSION, "position": pos, "velocity": vel,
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
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **self.checkpoint())
            os.chmod(tmp, 0o644)  # mkstemp makes it private; a checkpoint is an ordinary output file
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def load_checkpoint(cls, path):
        import ast
        from .scenes import scene_from_toml
        with np.load(path, allow_pickle=False) as data:
            if int(data["version"]) != CHECKPOINT_VERSION:
                raise ParameterError(f"{path}: checkpoint version {int(data['version'])} is not {CHECKPOINT_VERSION}")
            params = Params(**{k: tuple(v) if isinstance(v, list) else v
                               for k, v in ast.literal_eval(str(data["params"])).items()})
            scene_text = str(data["scene"])
            scene = scene_from_toml(scene_text) if scene_text else None
            obstacles = tuple(Annulus((r[0], r[1]), r[2], r[3], r[4], r[5]) for r in data["obstacles"])
            pos, vel = data["position"], data["velocity"]
            emit = data["emit_time"] if "emit_time" in data else None
            # the run was checked against the bound when it started
            sim = cls(params, pos[:, :3], vel[:, :3], pos[:, 3] > 0.5, obstacles, emit, scene=scene, warn_dt=False)
            # exact bits back, density in velocity.w included
            sim.state.upload_rows(pos, vel)
            if "prev_position" in data:
                sim.state.upload_rows(data["prev_position"], which=sim.state.previous)
            sim.time = float(data["time"])
            sim.dt = float(data["dt"])
            sim.pipeline.set_dt(sim.dt)
            sim.steps_done = int(data["steps_done"])
        return sim

    def release(self):
        """Free the GPU objects now instead of at garbage collection."""
        if self._health is not None:
            self._health.release()
        if getattr(self, "_surface_field", None) is not None:
            self._surface_field.release()
        self.pipeline.release()
        self.state.release()
