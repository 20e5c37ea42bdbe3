"""The density pass: D[c] = sum_j m W_rho(|x_c - P_j|) (the density kernel), started from the walls' density.

With the scheme's culling each draw records in an occlusion query whether it
produced a fragment, so the later splats skip the slice groups it left empty.
"""
from .declare import Pass


def run(pipe):
    pipe.bind_state(pipe.state.current)
    program = pipe.program(PASS.vertex, PASS.fragment, PASS_DENSITY=True)
    pipe.splat(program, pipe.density_atlas, pipe.slabs(record=True))


PASS = Pass("density", "splat.vert", "density.frag", reads=("state",), writes=("density",), run=run, twin="density")
