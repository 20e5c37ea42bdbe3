"""ParticleState: particle positions and velocities in RGBA32F textures.

Particle id p is texel (p % width, p // width). Two state sets flip-flop
(symplectic Euler); the two-step Verlet integrator uses a ring of three, as
the paper suggests. position.w is the alive flag, velocity.w the density of
the step that wrote the set. An optional R32F texture holds emission times.
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from ..model.errors import ParameterError


def _state_texture(ctx, size, components):
    """A float32 texture read only by texelFetch: never filtered."""
    tex = ctx.texture(size, components, dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


class StateSet:
    def __init__(self, ctx, size):
        self.position = _state_texture(ctx, size, 4)
        self.velocity = _state_texture(ctx, size, 4)
        self.fbo = ctx.framebuffer(color_attachments=[self.position, self.velocity])

    def release(self):
        self.fbo.release()
        self.position.release()
        self.velocity.release()


class ParticleState:
    def __init__(self, ctx, count: int, sets: int = 2):
        max_size = ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384)
        if count < 1:
            raise ParameterError("particle count must be at least 1")
        if count > max_size * max_size:
            raise ParameterError(f"{count} particles exceed the state texture's capacity of "
                                 f"{max_size}^2 = {max_size * max_size} (GL_MAX_TEXTURE_SIZE {max_size})")
        self.ctx = ctx
        self.count = count
        self.width = min(max_size, max(1, math.ceil(math.sqrt(count))))
        self.height = math.ceil(count / self.width)
        self.capacity = self.width * self.height
        self.sets = [StateSet(ctx, (self.width, self.height)) for _ in range(sets)]
        self.current_index = 0
        self.emit_time = None

    @property
    def current(self) -> StateSet:
        return self.sets[self.current_index]

    def following(self, offset: int = 1) -> StateSet:
        return self.sets[(self.current_index + offset) % len(self.sets)]

    @property
    def previous(self) -> StateSet:
        return self.following(-1)

    def advance(self):
        """The set just written becomes current (flip-flop, or ring of three)."""
        self.current_index = (self.current_index + 1) % len(self.sets)

    def _texels(self, rows: np.ndarray) -> bytes:
        block = np.zeros((self.capacity, rows.shape[1]), dtype=np.float32)
        block[:self.count] = rows
        return block.tobytes()

    def upload(self, position: np.ndarray, velocity: np.ndarray, alive: np.ndarray,
               density: np.ndarray | None = None, which: StateSet | None = None):
        pos4 = np.column_stack([position, alive.astype(np.float32)]).astype(np.float32)
        dens = np.zeros(self.count, np.float32) if density is None else density
        vel4 = np.column_stack([velocity, np.where(alive, dens, 0.0)]).astype(np.float32)
        self.upload_rows(pos4, vel4, which)

    def upload_rows(self, position4: np.ndarray, velocity4: np.ndarray | None = None,
                    which: StateSet | None = None):
        """Raw (count, 4) rows, as download() returns them: bit-exact round trips."""
        target = which or self.current
        target.position.write(self._texels(position4))
        if velocity4 is not None:
            target.velocity.write(self._texels(velocity4))

    def upload_emit_times(self, emit_times: np.ndarray):
        if self.emit_time is None:
            self.emit_time = _state_texture(self.ctx, (self.width, self.height), 1)
        block = np.full(self.capacity, np.inf, dtype=np.float32)
        block[:self.count] = emit_times
        self.emit_time.write(block.tobytes())

    def download(self, which: StateSet | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Raw (count, 4) position and velocity rows of a set (default: current)."""
        source = which or self.current
        pos = np.frombuffer(source.position.read(), dtype=np.float32).reshape(-1, 4)[:self.count]
        vel = np.frombuffer(source.velocity.read(), dtype=np.float32).reshape(-1, 4)[:self.count]
        return pos.copy(), vel.copy()

    def release(self):
        for s in self.sets:
            s.release()
        if self.emit_time is not None:
            self.emit_time.release()
