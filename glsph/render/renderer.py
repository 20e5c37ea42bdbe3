"""Renderer: one frame of the liquid, its scenery and a legend, as an RGB image.

It draws from the simulation's state textures through the shared context, so
nothing but the finished frame is read back. Every program, mesh and target is
made once for a run's size, camera and style; each frame only binds the
current state textures and draws. GL state is set explicitly before each pass
and put back to the defaults at the end, so the simulation's passes that share
the context see what they would without a renderer.

Styles: "particles" (spheres coloured by speed or density, with a colour
bar), "surface" (the reconstructed free surface, surface.py), "both"
(particles left, surface right, each half the width) and "mesh" (the
surface mesh glsph.mesh extracts, mesh.py; render() is then given it).
"""
from __future__ import annotations

import moderngl
import numpy as np
from PIL import Image

from ..gpu.context import park_framebuffer
from ..model.errors import ParameterError
from . import overlay
from .camera import Camera, gl_matrix
from .colormap import QUANTITIES, VIRIDIS, default_range
from .mesh import LiquidMesh
from .particles import ParticleSpheres, particle_spacing
from .scenery import Scenery
from .surface import FluidSurface

STYLES = ("particles", "surface", "both", "mesh")
BACKGROUND = (0.86, 0.88, 0.9)
LIGHT = (0.35, 0.8, 0.5)        # eye space, towards the light: above, right, in front
MAX_SIZE = 8192


class Renderer:
    def __init__(self, ctx, size, params, obstacles=(), camera: Camera | None = None, style="particles",
                 color="speed", color_range=None):
        width, height = (int(c) for c in size)
        limit = min(MAX_SIZE, ctx.info.get("GL_MAX_TEXTURE_SIZE", MAX_SIZE))
        if not (16 <= width <= limit and 16 <= height <= limit):
            raise ParameterError(f"image size {width}x{height}: width and height must lie in [16, {limit}]")
        if style not in STYLES:
            raise ParameterError(f"style {style!r} must be one of {', '.join(STYLES)}")
        if color not in QUANTITIES:
            raise ParameterError(f"color {color!r} must be one of {', '.join(QUANTITIES)}")
        self.color_range = tuple(color_range) if color_range is not None else default_range(color, params)
        if len(self.color_range) != 2 or not self.color_range[0] < self.color_range[1]:
            raise ParameterError(f"color range {self.color_range} must be two numbers lo < hi")
        self.ctx = ctx
        self.size = (width, height)
        self.style = style
        self.color = color
        self.camera = camera or Camera.from_scene(None, params.domain)
        # "both" draws two panels of half the width (the left one takes the odd pixel)
        self.panel = ((width + 1) // 2, height) if style == "both" else (width, height)
        self._cache = {}
        light = np.asarray(LIGHT) / np.linalg.norm(LIGHT)
        shared = dict(view=gl_matrix(self.camera.view()),
                      projection=gl_matrix(self.camera.projection(self.panel[0] / self.panel[1])),
                      viewport_size=tuple(float(c) for c in self.panel), light_dir=tuple(light),
                      ambient=0.3, shininess=48.0, specular=0.35, colormap=VIRIDIS,
                      background=BACKGROUND)
        spacing = particle_spacing(params)
        self.scenery = Scenery(ctx, obstacles, params.domain, self._cache, **shared)
        self.particles = self.surface = self.mesh = None
        if style in ("particles", "both"):
            self.particles = ParticleSpheres(ctx, 0.5 * spacing, QUANTITIES[color][0], self.color_range,
                                             self._cache, **shared)
        if style in ("surface", "both"):
            self.surface = FluidSurface(ctx, self.panel, spacing, self._cache, **shared)
        if style == "mesh":
            self.mesh = LiquidMesh(ctx, self._cache, **shared)
        self._color = ctx.renderbuffer(self.panel, 4)
        self._depth = ctx.depth_renderbuffer(self.panel)
        self.fbo = ctx.framebuffer([self._color], self._depth)

    def render(self, positions, velocities, count: int, caption: str | None = None, mesh=None) -> Image.Image:
        """The frame for particle state textures (RGBA32F, CONVENTIONS.md layout) holding
        `count` slots; `caption` is written at the top left. The mesh style draws
        `mesh`, (vertices, faces, normals) as glsph.mesh.surface_mesh_of(sim) returns them."""
        panels = []
        if self.mesh is not None:
            if mesh is None:
                raise ParameterError("the mesh style needs the frame's mesh: "
                                     "render(..., mesh=glsph.mesh.surface_mesh_of(sim))")
            panels.append(self._panel(lambda: self.mesh.draw(*mesh)))
        if self.particles is not None:
            panels.append(self._panel(lambda: self.particles.draw(positions, velocities, count)))
        if self.surface is not None:
            panels.append(self._panel(lambda: self.surface.draw(self.fbo, positions, velocities, count)))
        self._reset_state()
        pixels = np.hstack(panels)[:, :self.size[0]]
        image = Image.fromarray(np.ascontiguousarray(pixels), "RGB")
        self._annotate(image, caption)
        return image

    def _panel(self, draw_liquid) -> np.ndarray:
        self.fbo.use()
        self.fbo.clear(*BACKGROUND, 1.0, depth=1.0)
        self.scenery.draw_floor()
        draw_liquid()
        self.scenery.draw_glass(self.fbo)
        width, height = self.panel
        data = self.fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(height, width, 3)[::-1]

    def _reset_state(self):
        ctx = self.ctx
        ctx.enable_only(moderngl.NOTHING)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.cull_face = "back"
        ctx.depth_func = "<"

    def _annotate(self, image: Image.Image, caption):
        width, height = image.size
        margin = max(4, height // 60)
        if caption:
            overlay.text(image, (margin, margin), caption)
        if self.style == "both":
            line = overlay.text_height(image)
            overlay.text(image, (margin, height - margin - line), "particles")
            overlay.text(image, (self.panel[0] + margin, height - margin - line), "surface")
        if self.particles is not None:
            right = self.panel[0] - margin - 2
            bar = max(6, width // 60)
            box = (right - bar, int(0.3 * height), right, int(0.7 * height))
            overlay.colorbar(image, box, self.color_range, QUANTITIES[self.color][1])

    def release(self):
        park_framebuffer(self.ctx)      # our framebuffers must not stay bound once released
        for part in (self.particles, self.surface, self.mesh, self.scenery):
            if part is not None:
                part.release()
        for obj in (self.fbo, self._color, self._depth, *self._cache.values()):
            obj.release()
