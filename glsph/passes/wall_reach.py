"""The wall reach pass (wall_force = "solid", in a scheme that culls): which blocks of solid
cells (glsph.model.reach: squares of a box face's cells, all their depth) the liquid comes
within h of, for the solid pass to draw only those (conditional rendering), so that a wall
the liquid is nowhere near costs no sprites.

Two draws: each face's particles within h of it, in a cell from which its solid cells are in
reach (glsph.model.reach.reach_map), mark the blocks their kernels overlap along the face:
depth 0 in the block map, one texel per block, one point per corner of that span. Then one
point per block tests its texel under the block's occlusion query. Liquid reaches a solid cell only from within h of it, so
the pass drops only cells the solid pass would give no weight (the twin is
glsph.reference.solid.reached)."""
import moderngl

from ..gpu import units
from ..model.reach import tiles
from .declare import Pass


def run(pipe):
    ctx, n = pipe.ctx, tiles(pipe.params)
    pipe.bind_state(pipe.state.current)
    pipe.reach_texture.use(location=units.REACH_MAP)
    program = pipe.program(PASS.vertex, PASS.fragment)
    vao = pipe.vao(program)
    pipe.block_fbo.use()
    ctx.scissor = None
    pipe.block_fbo.clear(depth=1.0)
    ctx.disable(moderngl.BLEND)
    ctx.enable(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
    ctx.viewport = (0, 0, n, 6 * n)
    ctx.depth_func = "1"         # marking: always, depth 0
    program["u_testing"].value = False
    for face in range(6):
        program["u_face"].value = face
        vao.render(moderngl.POINTS, vertices=4 * pipe.state.count)     # a corner of its span each
    ctx.depth_func = ">="        # testing at depth 0.5: passes where a particle marked 0
    program["u_testing"].value = True
    for (face, tu, tv), query in zip(pipe.solid_blocks, pipe.reach_queries):
        program["u_block_texel"].value = (tu, face * n + tv)
        with query:
            vao.render(moderngl.POINTS, vertices=1)
    ctx.disable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    pipe.check("wall reach")


PASS = Pass("wall_reach", "wall_reach.vert", "wall_reach.frag", reads=("state",), writes=("reach",), run=run,
            twin="reached")
