"""The mask pass: mark the cells the integrate pass will sample.

Depth 0 at every cell of each alive particle's sampling stencil, in the layout of
the colour and force atlases; their splats then test depth and shade nothing else.
"""
import moderngl

from .declare import Pass
from .pipeline import GL_CLIP_DISTANCE0


def run(pipe):
    ctx, layout = pipe.ctx, pipe.layout
    pipe.bind_state(pipe.state.current)
    depth, fbo = pipe.mask
    fbo.use()
    ctx.scissor = None
    fbo.clear(depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
    ctx.depth_func = "1"         # always: every marked cell gets depth 0
    ctx.enable_direct(GL_CLIP_DISTANCE0)
    program = pipe.program(PASS.vertex, PASS.fragment)
    vao = pipe.vao(program)
    for group in range(layout.tiles):
        x0, y0 = layout.tile_origin(group)
        ctx.viewport = ctx.scissor = (x0, y0, layout.nx, layout.ny)
        program["u_group"].value = group
        vao.render(moderngl.POINTS, vertices=pipe.state.count)
    ctx.disable_direct(GL_CLIP_DISTANCE0)
    ctx.disable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    ctx.scissor = None
    pipe.check("mask")


PASS = Pass("mask", "mask.vert", "mask.frag", reads=("state",), writes=("mask",), run=run)
