"""The solid pass (wall_force = "solid"): S[c] = sum over the solid cells s the liquid
reaches of w_s grad W_rho(x_c - x_s) (the density kernel), w_s = M p(D[s]) / D[s]^2, one sprite per solid
cell as the particles' splats are (glsph/model/walls.py says why; the twin is
glsph.reference.solid)."""
from ..gpu import units
from .declare import Pass


def run(pipe):
    pipe.bind_density()
    pipe.solid_cells.use(location=units.SOLID_CELLS)
    program = pipe.program(PASS.vertex, PASS.fragment)
    pipe.splat(program, pipe.solid_atlas, pipe.slabs(), ranges=pipe.solid_ranges)


PASS = Pass("solid", "solid.vert", "solid.frag", reads=("density",), writes=("solid",), run=run, twin="solid")
