"""The integrate pass: sample the fields at each particle, add the per-particle
terms, step and collide, from state set A into B (flip-flop); then swap."""
from .declare import Pass


def defines(pipe, evaluate=False) -> dict:
    d = {"HAS_SURFACE_TENSION": True} if pipe.has_surface_tension else {}
    if evaluate:
        return {**d, "EVALUATE": True, "FORCE_SPLIT": True}
    flags = {"HAS_OBSTACLES": bool(pipe.obstacles), "HAS_EMITTER": pipe.has_emitter,
             "INTEGRATOR_VERLET": pipe.params.integrator == "verlet"}
    return {**d, **{k: True for k, on in flags.items() if on}}


def run(pipe):
    """Into the state set after the current one, at time pipe.time_after (the emitter's clock)."""
    state = pipe.state
    verlet = pipe.params.integrator == "verlet"
    pipe.bind_state(state.current, previous=state.previous if verlet else None)
    pipe.bind_fields()
    program = pipe.program(PASS.vertex, PASS.fragment, **defines(pipe))
    if "u_time_after" in program:
        program["u_time_after"].value = pipe.time_after
    pipe.full_screen(program, state.following(1).fbo, "integrate")
    state.advance()


PASS = Pass("integrate", "fullscreen.vert", "integrate.frag",
            reads=("state", "density", "rho", "solid", "color", "force", "pressure_weights"), writes=("state",), run=run, twin="integrate")
