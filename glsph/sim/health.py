"""The GPU health check: a mip-style reduction of the particle state.

Every few steps the state texture is reduced 2 x 2 at a time to one texel
(glsl/health_first.frag, health_reduce.frag) and eight floats are read back:
maximum speed and |dv|/dt, the range of rho/rho_0, and counts of non-finite
particles and particles outside the box with the first bad particle's id.
The simulation stops with HealthError naming the step, the particle and the
quantity, rather than carry on into NaN frames.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict

import numpy as np

from ..gpu.context import park_framebuffer
from ..model.errors import GlsphError
from ..gpu import units
from ..gpu.shaders import build_program, set_uniforms

NONE = 1.0e30


class HealthError(GlsphError):
    """The state went bad: NaN or infinite values, escaped particles, runaway density."""

    def __init__(self, message, report=None):
        super().__init__(message)
        self.report = report


@dataclass
class HealthReport:
    step: int
    time: float
    max_speed: float
    max_accel: float
    max_density_ratio: float
    min_density_ratio: float
    nonfinite: int
    outside: int
    first_bad: int | None
    alive: int

    @property
    def ok(self) -> bool:
        return self.nonfinite == 0 and self.outside == 0

    def as_dict(self):
        return asdict(self)


class HealthCheck:
    def __init__(self, ctx, state, params):
        self.ctx, self.state, self.params = ctx, state, params
        self.first = build_program(ctx, "fullscreen.vert", "health_first.frag")
        self.reduce = build_program(ctx, "fullscreen.vert", "health_reduce.frag")
        set_uniforms(self.first, {**units.SAMPLERS,
                                  "u_count": state.count, "u_state_size": (state.width, state.height),
                                  "u_state_width": state.width, "u_domain": params.domain,
                                  "u_rest_density": params.rest_density})
        set_uniforms(self.reduce, units.SAMPLERS)
        self.levels = []
        size = (state.width, state.height)
        while True:
            size = (math.ceil(size[0] / 2), math.ceil(size[1] / 2))
            textures = [ctx.texture(size, 4, dtype="f4") for _ in range(2)]
            self.levels.append((size, textures, ctx.framebuffer(color_attachments=textures)))
            if size == (1, 1):
                break
        self.vao_first = ctx.vertex_array(self.first, [])
        self.vao_reduce = ctx.vertex_array(self.reduce, [])

    def measure(self, step: int, time: float, dt: float, has_previous: bool) -> HealthReport:
        import moderngl
        ctx, state = self.ctx, self.state
        ctx.disable(moderngl.BLEND)
        ctx.scissor = None
        state.current.position.use(location=units.POSITION)
        state.current.velocity.use(location=units.VELOCITY)
        state.previous.velocity.use(location=units.PREV_VELOCITY)
        self.first["u_dt"].value = dt
        self.first["u_has_previous"].value = has_previous
        source = None
        for size, textures, fbo in self.levels:
            fbo.use()
            ctx.viewport = (0, 0) + size
            if source is None:
                self.vao_first.render(moderngl.TRIANGLES, vertices=3)
            else:
                source[1][0].use(location=units.EXTREMES)
                source[1][1].use(location=units.COUNTS)
                self.reduce["u_source_size"].value = source[0]
                self.vao_reduce.render(moderngl.TRIANGLES, vertices=3)
            source = (size, textures)
        extremes = np.frombuffer(source[1][0].read(), np.float32)
        counts = np.frombuffer(source[1][1].read(), np.float32)
        return HealthReport(step=step, time=time, max_speed=float(extremes[0]), max_accel=float(extremes[1]),
                            max_density_ratio=float(extremes[2]),
                            min_density_ratio=float(extremes[3]) if extremes[3] < NONE else 0.0,
                            nonfinite=int(counts[0]), outside=int(counts[1]),
                            first_bad=int(counts[2]) if counts[2] < NONE else None, alive=int(counts[3]))

    def release(self):
        park_framebuffer(self.ctx)
        for _, textures, fbo in self.levels:
            fbo.release()
            for t in textures:
                t.release()
        for obj in (self.vao_first, self.vao_reduce, self.first, self.reduce):
            obj.release()


def describe_failure(report: HealthReport, position: np.ndarray, velocity: np.ndarray, domain) -> str:
    """Name the first bad particle and what is wrong with it (reads its state on the CPU)."""
    i = report.first_bad
    where = f"step {report.step} (t = {report.time:.6g} s)"
    if i is None:
        return f"{where}: health check failed without a bad particle ({report})"
    p, v = position[i], velocity[i]
    if not np.isfinite(p[:3]).all():
        what = f"position {p[:3].tolist()} is not finite"
    elif not np.isfinite(v[:3]).all():
        what = f"velocity {v[:3].tolist()} is not finite"
    elif not np.isfinite(v[3]):
        what = f"density {v[3]} is not finite"
    else:
        what = f"position {p[:3].tolist()} is outside the domain [0, {list(domain)}]"
    return (f"{where}: particle {i} {what} ({report.nonfinite} non-finite and {report.outside} "
            f"escaped particles of {report.alive} alive)")
