"""The force pass: F[c] (pressure and viscosity summands) and, in the split form,
the pressure weights A[c] in the same draw (CONVENTIONS.md)."""
from .declare import Pass


def run(pipe, part: str = "all"):
    """part: "all" (the step), or "pressure" / "viscosity" alone for evaluate()."""
    defines, target = {}, pipe.force_target or pipe.force_atlas
    if part == "pressure":
        defines["FORCE_PRESSURE_ONLY"] = True
    elif part == "viscosity":
        defines["FORCE_VISCOSITY_ONLY"] = True
        target = pipe.viscosity_atlas()
    pipe.bind_state(pipe.state.current)
    pipe.bind_density()
    pipe.splat(pipe.program(PASS.vertex, PASS.fragment, **defines), target, pipe.slabs())


PASS = Pass("force", "splat.vert", "force.frag", reads=("state", "density", "rho"),
            writes=("force", "pressure_weights"), run=run, twin="force")
