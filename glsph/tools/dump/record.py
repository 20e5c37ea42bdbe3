"""What a dump writes from its capture (driver.Capture): the state sets, each
field's attachments, field, montages and oracle files, and the manifest."""
from __future__ import annotations

import time

import numpy as np

from .files import FORMAT, VERSION
from .layout import COMPONENTS
from .montage import channel_montages
from .oracle_errors import errors_markdown


def set_roles(state, steps_done):
    n, c = len(state.sets), state.current_index
    roles = []
    for s in range(n):
        back = (c - s) % n
        after = steps_done - back
        roles.append({"set": s, "current": s == c,
                      "holds": (f"the state after {after} steps" if after >= 0 else
                                "no step has written it yet (zeros, or the Verlet start set)")})
    return roles


def write_state(writer, state, cap, steps_done):
    """Every state set as it is after the dump's passes, and the emission times."""
    roles = set_roles(state, steps_done)
    for s, (pos, vel) in enumerate(cap.outputs):
        role = roles[s]
        for what, rows, meaning in (("position", pos, "xyz, w = alive flag (1 alive, 0 not)"),
                                    ("velocity", vel, "xyz, w = density rho_i of the step that wrote it")):
            writer.npy(f"state_set{s}_{what}.npy", rows, f"state set {s} ({'current; ' if role['current'] else ''}"
                       f"{role['holds']}) {what}: row p = particle p = texel (p % W, p // W); {meaning}",
                       kind="state", set=s)
    if cap.emit is not None:
        writer.npy("state_emit_time.npy", cap.emit, "emission time of each particle (inf: never; -inf: alive from "
                   "the start)", kind="state")


def write_field(writer, cap, name, checked) -> dict:
    """One field's files (attachments, reassembled field, montages, with the oracle its
    field and the difference); returns the manifest's entry for its atlas."""
    field, atlas, raws = cap.fields[name], cap.atlases[name], cap.raws[name]
    index, offsets, table = cap.maps[name]
    comps = COMPONENTS[name]
    shapes = [r.shape for r in raws]
    for a, raw in enumerate(raws):
        writer.npy(f"{name}_attachment{a}.npy", raw, f"attachment {a} of the {name} atlas exactly as "
                   "the GPU holds it: [y, x, channel], row 0 = GL's bottom row", pass_=name, kind="atlas")
    writer.npy(f"{name}_field.npy", field, f"the {name} field reassembled, [z, y, x" +
               (", component]" if field.ndim == 4 else "]") + " = cell (i, j, k) at [k, j, i]",
               pass_=name, kind="field", components=[c[0] for c in comps])
    if table is None:
        writer.npy(f"{name}_index.npy", index, "for each cell of the field, the flat index of its texel "
                   "in the attachments laid end to end (the layout is not one rectangle per slice)",
                   pass_=name, kind="layout")
    covered = np.zeros(offsets[-1], bool)
    covered[index.reshape(-1)] = True
    flat = np.concatenate([r.reshape(-1) for r in raws])
    outside = ~covered & (flat != 0)
    finite = np.isfinite(field)
    info = {
        "layout": atlas.layout.describe(), "gpu_dtype": getattr(atlas, "dtype", None),
        "texture_shapes": [list(s) for s in shapes],
        "components": [{"name": c[0], "meaning": c[1]} for c in comps],
        "slices": table, "slices_note": ("cell (i, j) of slice k, component c is texel (x0 + i, y0 + j), "
                                         "channel `channel` of attachment `attachment`: "
                                         f"{name}_attachment<a>.npy[y0 + j, x0 + i, channel]"),
        "min_finite": float(field[finite].min()) if finite.any() else None,
        "max_finite": float(field[finite].max()) if finite.any() else None,
        "nonfinite_cells": int((~finite).sum()),
        "nonzero_texels_outside_slices": int(outside.sum()),
    }
    if name in cap.step_fields:
        info["step"] = _step_field(writer, name, cap.step_fields[name], field)
    t = time.perf_counter()
    channel_montages(writer, name, raws, index, offsets, table, shapes, comps, cap.steps_before)
    if checked is not None and name in checked.reference:
        want = checked.reference[name]
        diff = np.asarray(field, np.float64) - want
        writer.npy(f"{name}_oracle.npy", want, f"glsph.reference.oracle's float64 {name} field, "
                   "same indexing as the field", pass_=name, kind="oracle")
        writer.npy(f"{name}_diff.npy", diff, f"{name} field minus the oracle's (float64)", pass_=name,
                   kind="difference")
        diff_atlas = np.zeros(offsets[-1])
        diff_atlas[index.reshape(-1)] = diff.reshape(-1)
        images = [diff_atlas[offsets[a]:offsets[a + 1]].reshape(shapes[a]) for a in range(len(shapes))]
        channel_montages(writer, name, images, index, offsets, table, shapes, comps, cap.steps_before, diff=True)
    cap.timing["montages"] += time.perf_counter() - t
    return info


def _step_field(writer, name, got, whole) -> dict:
    """What the step's own field pass left in the atlas, against the whole field: the same,
    or (the glsph scheme's mask) only the cells its particles sample, then also written."""
    if np.array_equal(got, whole, equal_nan=True):
        return {"identical_to_field": True}
    cells = got != 0 if got.ndim == 3 else (got != 0).any(axis=-1)
    differ = np.abs(np.asarray(got, np.float64) - whole)
    differ = differ if differ.ndim == 3 else differ.max(axis=-1)
    writer.npy(f"{name}_step_field.npy", got, f"the {name} field as the step's own pass left it (the integrate "
               "pass sampled this one): only some cells computed, the others 0", pass_=name, kind="field")
    return {"identical_to_field": False, "cells_computed": int(cells.sum()), "cells": int(cells.size),
            "max_difference_where_computed": float(differ[cells].max()) if cells.any() else 0.0}


def write_oracle(writer, cap, checked):
    """oracle.step's state, when integrate ran, and errors.md."""
    if checked.step is not None:
        writer.npy("integrate_oracle_position.npy", checked.step["position"], "glsph.reference.oracle.step's "
                   "positions from the same input state (compare with the current state set)", pass_="integrate",
                   kind="oracle")
        writer.npy("integrate_oracle_velocity.npy", np.column_stack([checked.step["velocity"],
                                                                     checked.step["density"]]),
                   "glsph.reference.oracle.step's velocity xyz and density rho_i (the GPU's velocity.w)",
                   pass_="integrate", kind="oracle")
    header = f"step {cap.steps_before + 1} (from the state after {cap.steps_before} steps)"
    writer.text("errors.md", errors_markdown(header, checked.errors, checked.integrate),
                "the oracle comparison as markdown tables (the same numbers as the manifest's errors)",
                kind="table")


def programs(pipe) -> list:
    """The shader programs the pipeline has built so far (vertex, fragment and the pass's
    own #defines, and the scene's and scheme's flags the files declare): which .glsl files
    made the textures of this dump. The keys are glsph.gpu.shaders.build_program's."""
    out = []
    for vertex, fragment, defines, _flags in pipe.cache:
        out.append({"vertex": vertex, "fragment": fragment, "pass_defines": {str(k): v for k, v in defines}})
    return out


def manifest(sim, cap, reason, atlas_info, checked) -> dict:
    """The manifest, but for timing, size and the file list (driver.dump adds them)."""
    from ... import __version__
    from ...gpu.context import limits
    params, state = sim.params, sim.state
    out = {
        "format": FORMAT, "version": VERSION, "glsph": __version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "reason": reason,
        "scene": getattr(sim.scene, "name", None),
        "step": {"dumped": cap.steps_before + 1, "steps_before": cap.steps_before, "time_before": cap.time_before,
                 "steps_after": sim.steps_done, "time_after": sim.time, "dt": cap.dt},
        "passes": {"ran": cap.run, "added_as_prerequisites": cap.added, "failed": cap.failures,
                   "note": ("the passes ran as the step runs them (with integrate: sim.step(1); colour and "
                            "force: glsph.passes.step.run_fields) from the state "
                            "after steps_before steps; the field atlases were read afterwards (integrate "
                            "writes only the next state set)"),
                   "programs": programs(sim.pipeline)},
        "gl": limits(sim.ctx),
        "params": params.to_dict(),
        "grid": {"shape": "fields are [z, y, x] = [k, j, i] (a 4th axis: components)",
                 "cells": list(params.field_grid), "dx": params.dx, "domain": list(params.domain),
                 "margin": params.field_margin,
                 "cell_centre": "cell (i, j, k) has its centre at ((i - margin + 0.5) dx, (j - margin + 0.5) dx, "
                                "(k - margin + 0.5) dx): the field grid reaches margin cells beyond every face"},
        "atlases": atlas_info,
        "state": {"count": state.count, "width": state.width, "height": state.height,
                  "sets": set_roles(state, sim.steps_done), "current_index": state.current_index,
                  "input_set": cap.current_before,
                  "particle": "particle p = row p of every state .npy = texel (p % width, p // width)"},
    }
    if checked is not None:
        out["oracle"] = {
            "what": "glsph.reference.oracle's float64 grid twin; colour and force computed from the GPU's density "
                    "field, so each pass is judged on its own inputs; integrate against oracle.step",
            "relative_error": "max |gpu - oracle| / max |oracle| of the whole field (component)",
            "errors": checked.errors, "integrate": checked.integrate}
    return out
