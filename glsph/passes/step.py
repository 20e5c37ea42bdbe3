"""The declared step: the passes of one time step, in order, as the scene needs them.

    [mask] -> density -> particle density -> [wall reach -> solid] -> [color] -> force -> integrate (A -> B) -> swap

mask runs in the "glsph" scheme only (the paper shades every cell); solid only
with wall_force = "solid", and wall reach before it in the "glsph" scheme (the paper
draws every solid cell); color only with surface tension. Every pass runs between the pipeline's observers.
"""
from . import color, density, force, integrate, mask, particle_density, solid, wall_reach

ALL = (mask.PASS, density.PASS, particle_density.PASS, wall_reach.PASS, solid.PASS, color.PASS, force.PASS, integrate.PASS)


def field_passes(pipe) -> list:
    """The passes that fill the fields of the current state, before integrate."""
    todo = [mask.PASS] if pipe.masking else []
    todo += [density.PASS, particle_density.PASS]
    if pipe.has_solid:
        todo += [wall_reach.PASS, solid.PASS] if pipe.reach_queries is not None else [solid.PASS]
    if pipe.has_surface_tension:
        todo.append(color.PASS)
    return todo + [force.PASS]


def run_fields(pipe):
    for p in field_passes(pipe):
        with pipe.observed(p.name):
            p.run(pipe)


def run(pipe, time_after: float):
    """One step: the field passes, then integrate into the next state set at time_after."""
    run_fields(pipe)
    pipe.time_after = time_after
    with pipe.observed(integrate.PASS.name):
        integrate.PASS.run(pipe)
