"""The solid pass (wall_force = "solid"): S[c] = sum over the solid cells s the liquid
reaches of w_s grad W_rho(x_c - x_s) (the density kernel), w_s = M p(D[s]) / D[s]^2, one sprite per solid
cell as the particles' splats are (glsph/model/walls.py says why; the twin is
glsph.reference.solid). A block of cells is drawn only where the wall reach pass found liquid
within h of it (glsph/passes/wall_reach.py)."""
from ..gpu import units
from .declare import Pass


def run(pipe):
    pipe.bind_density()
    pipe.solid_cells.use(location=units.SOLID_CELLS)
    program = pipe.program(PASS.vertex, PASS.fragment)
    pipe.splat(program, pipe.solid_atlas, ranges=pipe.solid_ranges, reached=pipe.reach_queries)


PASS = Pass("solid", "solid.vert", "solid.frag", reads=("density", "reach"), writes=("solid",), run=run, twin="solid")
