"""evaluate(): the per-particle terms the integrate pass would apply, read back.

The same field passes as a step, with the force pass run twice (pressure and
viscosity apart) and the integrate shader's EVALUATE variant writing density and
the forces into four textures instead of moving the particles.
"""
import numpy as np

from . import force, integrate, step
from .declare import Pass

OUTPUTS = ("density", "pressure_force", "viscosity_force", "surface_force", "acceleration")


def run(pipe) -> dict:
    for p in step.field_passes(pipe):
        if p is not force.PASS:
            p.run(pipe)
    force.run(pipe, "pressure")
    force.run(pipe, "viscosity")
    state = pipe.state
    if pipe.eval_targets is None:
        size = (state.width, state.height)
        textures = [pipe.ctx.texture(size, 4, dtype="f4") for _ in range(4)]
        pipe.eval_targets = (textures, pipe.ctx.framebuffer(color_attachments=textures))
    textures, fbo = pipe.eval_targets
    pipe.bind_state(state.current)
    pipe.bind_fields()
    program = pipe.program(PASS.vertex, PASS.fragment, **integrate.defines(pipe, evaluate=True))
    pipe.full_screen(program, fbo, "evaluate")
    rows = [np.frombuffer(t.read(), dtype=np.float32).reshape(-1, 4)[:state.count] for t in textures]
    return {
        "density": rows[0][:, 3].copy(),
        "pressure_force": rows[0][:, :3].copy(),
        "viscosity_force": rows[1][:, :3].copy(),
        "surface_force": rows[2][:, :3].copy(),
        "acceleration": rows[3][:, :3].copy(),
    }


PASS = Pass("evaluate", "fullscreen.vert", "integrate.frag", reads=integrate.PASS.reads, writes=OUTPUTS, run=run)
