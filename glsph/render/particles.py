"""Particles as shaded sphere impostors: one point sprite per particle slot.

The vertex stage fetches the particle's state by gl_VertexID straight from the
simulation's state textures (no readback, no vertex buffer) and sizes the
sprite to the sphere's projected diameter; the fragment stage turns the sprite
into a sphere with a per-pixel normal and writes that sphere's depth, so
spheres intersect and occlude each other and the scenery correctly. The same
vertex stage feeds the fluid surface's depth and thickness passes.
"""
from __future__ import annotations

import moderngl

from ..gpu.shaders import set_uniforms
from .programs import load

POSITIONS_UNIT, VELOCITIES_UNIT = 0, 1


def particle_spacing(params) -> float:
    """Edge of the cube one particle fills at rest density: the natural sphere size."""
    return (params.mass / params.rest_density) ** (1.0 / 3.0)


class Sprites:
    """The empty vertex array that draws `count` sprites with a given program."""

    def __init__(self, ctx, program):
        self.ctx = ctx
        self.program = program
        set_uniforms(program, positions=POSITIONS_UNIT, velocities=VELOCITIES_UNIT)
        self.vao = ctx.vertex_array(program, [])

    def draw(self, positions, velocities, count: int):
        positions.use(POSITIONS_UNIT)
        velocities.use(VELOCITIES_UNIT)
        self.vao.render(moderngl.POINTS, vertices=count)

    def release(self):
        self.vao.release()


class ParticleSpheres:
    """The particle style: spheres of half the particle spacing, coloured by a quantity."""

    def __init__(self, ctx, radius: float, color_quantity: int, color_range, cache: dict, **shared):
        self.ctx = ctx
        program = load(ctx, "render_particle.vert", "render_particle.frag", cache)
        set_uniforms(program, **shared, radius=radius, color_quantity=color_quantity,
                     color_range=tuple(float(c) for c in color_range))
        self.sprites = Sprites(ctx, program)

    def draw(self, positions, velocities, count: int):
        self.ctx.enable_only(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
        self.sprites.draw(positions, velocities, count)

    def release(self):
        self.sprites.release()
