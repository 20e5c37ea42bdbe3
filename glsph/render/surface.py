"""The free liquid surface by screen-space fluid rendering.

Why screen space and not a ray-marched density isosurface: the cost here
follows the pixels, not a volume. Each frame is a depth splat of the particle
spheres, a thickness splat, a few separable bilateral smoothing passes and one
shading pass: about a dozen full-screen-sized passes, ~4 M fragments and ~30 M
texel fetches at 640x480, which llvmpipe shades in well under a second. A
ray-march would first need a rendering density field splatted into a 3D atlas
(the force grid at 32^3 is too coarse for a smooth surface, a finer one
multiplies the splat cost by its slices) and then ~100 trilinear samples per
pixel, ~30 M filtered 3D fetches before any shading, and it would not reuse
the impostor machinery the particle style already has. The price of screen
space is view-dependence: a surface hidden behind the front layer is not
reconstructed and thin sheets can look blobby; for a cup seen from above and in
front that is an acceptable trade. (Method: van der Laan, Green & Sainz,
"Screen space fluid rendering with curvature flow", I3D 2009; Green, GDC 2010,
which uses the bilateral filter chosen here instead of curvature flow, as it
needs 2-3 iterations instead of 40-60.)

Passes: fluid_depth (nearest sphere surface, depth-tested) -> thickness
(additive chords) -> smooth x/y ping-pong -> surface (normals from depth,
Fresnel sky reflection, Beer-Lambert transmission of the scene behind, blended
into the frame and depth-written so the glass drawn afterwards sorts with it).
"""
from __future__ import annotations

import math

import moderngl

from .particles import Sprites
from ..gpu.shaders import set_uniforms
from .programs import load

DISTANCES_UNIT, THICKNESS_UNIT = 2, 3
# In particle spacings: spheres that overlap at rest spacing, so the depth layer is closed;
# thickness splats wider than that, so the absorption term is smooth across the silhouette
# (each scaled to carry one particle's volume, so the thickness is the liquid's depth).
DEPTH_RADIUS = 0.75
THICKNESS_RADIUS = 1.5
FILTER_RADIUS = 3.0             # spatial half-width of the smoothing: irons out the lattice
DEPTH_FALLOFF = 1.0             # depth difference the smoothing still bridges
SMOOTHING_ITERATIONS = 3        # each is an x then a y pass
MAX_FILTER_PIXELS = 16          # a filter half-width cap: bounds the cost when the liquid is near
ABSORPTION = 12.0               # per world unit: 4 cm of liquid lets 60 % through, 25 cm 5 %


class FluidSurface:
    def __init__(self, ctx, size, spacing: float, cache: dict, **shared):
        self.ctx = ctx
        self.size = size
        depth_program = load(ctx, "render_particle.vert", "render_fluid_depth.frag", cache)
        thickness_program = load(ctx, "render_particle.vert", "render_thickness.frag", cache)
        self.smooth_program = load(ctx, "fullscreen.vert", "render_smooth.frag", cache)
        self.surface_program = load(ctx, "fullscreen.vert", "render_surface.frag", cache)
        set_uniforms(depth_program, **shared, radius=DEPTH_RADIUS * spacing)
        thickness_radius = THICKNESS_RADIUS * spacing
        set_uniforms(thickness_program, **shared, radius=thickness_radius,
                     volume_scale=spacing ** 3 / (4.0 / 3.0 * math.pi * thickness_radius ** 3))
        set_uniforms(self.smooth_program, **shared, distances=DISTANCES_UNIT, filter_radius=FILTER_RADIUS * spacing,
                     depth_falloff=DEPTH_FALLOFF * spacing, max_radius_px=MAX_FILTER_PIXELS)
        set_uniforms(self.surface_program, **shared, distances=DISTANCES_UNIT, thickness=THICKNESS_UNIT,
                     water_color=(0.16, 0.42, 0.72), absorption=ABSORPTION,
                     sky_horizon=(0.85, 0.9, 0.95), sky_zenith=(0.35, 0.55, 0.85))
        self.depth_sprites = Sprites(ctx, depth_program)
        self.thickness_sprites = Sprites(ctx, thickness_program)
        self.fullscreen = [ctx.vertex_array(p, []) for p in (self.smooth_program, self.surface_program)]

        def target():
            tex = ctx.texture(size, 1, dtype="f4")
            tex.filter = moderngl.NEAREST, moderngl.NEAREST
            return tex
        self.distance = [target(), target()]        # ping-pong pair of the smoothing passes
        self.thickness = target()
        self._depth = ctx.depth_renderbuffer(size)
        self.depth_fbo = ctx.framebuffer([self.distance[0]], self._depth)
        self.distance_fbos = [ctx.framebuffer([t]) for t in self.distance]
        self.thickness_fbo = ctx.framebuffer([self.thickness])

    def draw(self, fbo, positions, velocities, count: int):
        """Reconstruct the surface of the particles and shade it into fbo."""
        ctx = self.ctx
        self.depth_fbo.use()
        self.depth_fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
        self.depth_sprites.draw(positions, velocities, count)

        self.thickness_fbo.use()
        self.thickness_fbo.clear(0.0, 0.0, 0.0, 0.0)
        ctx.enable_only(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        self.thickness_sprites.draw(positions, velocities, count)

        ctx.enable_only(moderngl.NOTHING)
        smooth = self.fullscreen[0]
        for _ in range(SMOOTHING_ITERATIONS):
            for source, direction in ((0, (1, 0)), (1, (0, 1))):
                self.distance_fbos[1 - source].use()
                self.distance[source].use(DISTANCES_UNIT)
                self.smooth_program["direction"].value = direction
                smooth.render(moderngl.TRIANGLES, vertices=3)

        fbo.use()
        self.distance[0].use(DISTANCES_UNIT)
        self.thickness.use(THICKNESS_UNIT)
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        self.fullscreen[1].render(moderngl.TRIANGLES, vertices=3)

    def release(self):
        for obj in (self.depth_sprites, self.thickness_sprites, *self.fullscreen, *self.distance_fbos,
                    self.depth_fbo, self.thickness_fbo, self._depth, self.thickness, *self.distance):
            obj.release()
