"""The colour pass (surface tension only): C[c] = sum_j m/rho_j (grad W_poly6, lapl W_poly6)."""
from .declare import Pass


def run(pipe):
    pipe.bind_state(pipe.state.current)
    pipe.bind_density()
    pipe.splat(pipe.program(PASS.vertex, PASS.fragment), pipe.color_atlas, pipe.slabs())


PASS = Pass("color", "splat.vert", "color.frag", reads=("state", "density", "rho"), writes=("color",), run=run, twin="color")
