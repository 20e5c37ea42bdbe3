"""The one place that creates the headless OpenGL context (moderngl on EGL).

`get_context()` returns a process-wide context, created on first use and
checked for everything the pipeline relies on; a missing piece raises
ContextError saying what is missing and, for EGL itself, where to get it.
"""
from __future__ import annotations

import os

from ..model.errors import ContextError

REQUIRED_VERSION = 430          # compute-free GL 4.3 core is enough; llvmpipe gives 4.5
REQUIRED_DRAW_BUFFERS = 8       # the paper's four MRT slice atlases, twice: the force pass writes F and A
                                # in one draw (8 is GL 4.3's own minimum, so every 4.3 driver has them)
REQUIRED_TEXTURE_UNITS = 32     # integrate's evaluate variant samples 26 textures in one fragment stage
REQUIRED_CLIP_DISTANCES = 2     # two user clip planes per slice group

EGL_HELP = (
    "glsph renders headless through EGL. On Debian/Ubuntu install the loader and a driver: "
    "`apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (Mesa, software llvmpipe) "
    "or the NVIDIA driver's EGL (libnvidia-egl / libnvidia-gl packages); with glvnd, "
    "__EGL_VENDOR_LIBRARY_FILENAMES may point at the vendor's json file."
)

_context = None
_parking = {}


def get_context():
    """The shared moderngl context; created and checked on first call."""
    global _context
    if _context is None:
        _context = create_context()
    return _context


def create_context(require=True):
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - install problem
        raise ContextError(f"moderngl is not installed ({exc}); pip install moderngl") from exc
    try:
        kwargs = {"standalone": True, "backend": "egl", "require": REQUIRED_VERSION}
        device = os.environ.get("GLSPH_EGL_DEVICE")
        if device is not None:
            kwargs["device_index"] = int(device)
        ctx = moderngl.create_context(**kwargs)
    except Exception as exc:
        raise ContextError(f"could not create an OpenGL {REQUIRED_VERSION // 100}.{REQUIRED_VERSION // 10 % 10} "
                           f"core context on EGL: {exc}. {EGL_HELP}") from exc
    if require:
        missing = missing_capabilities(ctx)
        if missing:
            renderer = ctx.info.get("GL_RENDERER", "?")
            ctx.release()
            raise ContextError(f"the OpenGL context ({renderer}) lacks what glsph needs: " + "; ".join(missing))
    return ctx


def park_framebuffer(ctx):
    """Bind a tiny framebuffer that is never released.

    moderngl rebinds the current framebuffer after creating a new one, so a
    framebuffer about to be released must not stay bound; framebuffer 0 is no
    refuge on a surfaceless EGL context (it has no draw buffer to select)."""
    if id(ctx) not in _parking:
        tex = ctx.texture((1, 1), 4)
        _parking[id(ctx)] = (tex, ctx.framebuffer(color_attachments=[tex]))
    _parking[id(ctx)][1].use()


def limits(ctx) -> dict:
    """The numbers that matter to the pipeline, for `glsph info` and for checks."""
    info = ctx.info
    return {
        "renderer": info.get("GL_RENDERER"),
        "vendor": info.get("GL_VENDOR"),
        "version": info.get("GL_VERSION"),
        "version_code": ctx.version_code,
        "max_draw_buffers": info.get("GL_MAX_DRAW_BUFFERS"),
        "max_color_attachments": info.get("GL_MAX_COLOR_ATTACHMENTS"),
        "max_clip_distances": info.get("GL_MAX_CLIP_DISTANCES"),
        "point_size_range": tuple(info.get("GL_POINT_SIZE_RANGE") or (0, 0)),
        "max_texture_size": info.get("GL_MAX_TEXTURE_SIZE"),
        "max_texture_units": info.get("GL_MAX_TEXTURE_IMAGE_UNITS"),
    }


def missing_capabilities(ctx) -> list:
    lim = limits(ctx)
    missing = []
    if ctx.version_code < REQUIRED_VERSION:
        missing.append(f"GL {ctx.version_code / 100:.1f} < 4.3 core")
    if (lim["max_draw_buffers"] or 0) < REQUIRED_DRAW_BUFFERS:
        missing.append(f"GL_MAX_DRAW_BUFFERS = {lim['max_draw_buffers']} < {REQUIRED_DRAW_BUFFERS}")
    if (lim["max_texture_units"] or 0) < REQUIRED_TEXTURE_UNITS:
        missing.append(f"GL_MAX_TEXTURE_IMAGE_UNITS = {lim['max_texture_units']} < {REQUIRED_TEXTURE_UNITS}")
    if (lim["max_clip_distances"] or 0) < REQUIRED_CLIP_DISTANCES:
        missing.append(f"GL_MAX_CLIP_DISTANCES = {lim['max_clip_distances']} < {REQUIRED_CLIP_DISTANCES}")
    if lim["point_size_range"][1] < 16:
        missing.append(f"point sizes up to {lim['point_size_range'][1]} px only (need >= 16)")
    if not _float_blending_works(ctx):
        missing.append("additive blending into RGBA32F render targets")
    return missing


def _float_blending_works(ctx) -> bool:
    """Probe: clear an RGBA32F target to 0.25 and add 0.5 twice with ONE, ONE blending."""
    import moderngl
    import numpy as np
    tex = ctx.texture((2, 2), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[tex])
    prog = ctx.program(
        vertex_shader="#version 430 core\nvoid main(){vec2 p=vec2((gl_VertexID&1)*4-1,(gl_VertexID&2)*2-1);"
                      "gl_Position=vec4(p,0,1);}",
        fragment_shader="#version 430 core\nout vec4 c; void main(){c=vec4(0.5, 1e5, -3.0, 0.125);}")
    vao = ctx.vertex_array(prog, [])
    try:
        fbo.use()
        fbo.clear(0.25, 0.25, 0.25, 0.25)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        ctx.blend_equation = moderngl.FUNC_ADD
        vao.render(moderngl.TRIANGLES, vertices=3)
        vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.disable(moderngl.BLEND)
        got = np.frombuffer(tex.read(), dtype=np.float32)[:4]
        return bool(np.allclose(got, [1.25, 2e5 + 0.25, -5.75, 0.5]))
    finally:
        park_framebuffer(ctx)
        for obj in (vao, prog, fbo, tex):
            obj.release()
