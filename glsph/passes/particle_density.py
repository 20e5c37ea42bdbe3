"""The particle density pass: rho_j = S_D(P_j) of every particle, once per step
(with the self-correction of CONVENTIONS.md), so later passes read one texel."""
from ..gpu import units
from .declare import Pass


def run(pipe):
    pipe.bind_state(pipe.state.current)
    pipe.density_atlas.bind(units.DENSITY)
    if pipe.wall_atlas is not None:
        pipe.wall_atlas.bind(units.WALL)
    pipe.full_screen(pipe.program(PASS.vertex, PASS.fragment), pipe.rho_fbo, "particle density")


PASS = Pass("particle_density", "fullscreen.vert", "particle_density.frag", reads=("state", "density"),
            writes=("rho",), run=run, twin="particle_density")
