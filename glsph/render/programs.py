"""Building the render_* programs: every one includes render_common.glsl, so each
gets the same defines and reads the same camera/light/colour-map uniforms, which
callers set with glsph.gpu.shaders.set_uniforms (unused ones are skipped).
"""
from __future__ import annotations

from ..gpu.shaders import build_program
from .colormap import VIRIDIS

DEFINES = {"COLORMAP_SIZE": len(VIRIDIS)}


def load(ctx, vertex: str, fragment: str, cache: dict):
    return build_program(ctx, vertex, fragment, DEFINES, cache)
