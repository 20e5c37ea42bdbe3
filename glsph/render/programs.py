"""Building the render_* programs and setting their uniforms by name.

Every program includes render_common.glsl, so each one gets the same defines
and the same camera/light/colour-map uniforms. A uniform the compiler removed
as unused is simply skipped, so callers can hand the shared values to every
program without knowing which of them each one reads.
"""
from __future__ import annotations

import numpy as np

from ..gpu.shaders import build_program
from .colormap import VIRIDIS

DEFINES = {"COLORMAP_SIZE": len(VIRIDIS)}


def load(ctx, vertex: str, fragment: str, cache: dict):
    return build_program(ctx, vertex, fragment, DEFINES, cache)


def set_uniforms(program, **values):
    """Set uniforms that exist in `program`: numpy arrays as raw float32/int32 bytes
    (matrices already column-major, see camera.gl_matrix), everything else by value."""
    for name, value in values.items():
        if name not in program:
            continue
        if isinstance(value, bytes):
            program[name].write(value)
        elif isinstance(value, np.ndarray):
            program[name].write(np.ascontiguousarray(value, dtype=np.float32).tobytes())
        else:
            program[name].value = value
