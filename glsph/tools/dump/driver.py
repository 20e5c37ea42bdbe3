"""The dump itself: run the next step's passes as the step runs them, read every
atlas they wrote and the state sets, then write the files (record.py), the
oracle's comparison (oracle_errors.py) and the manifest, last."""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...model.errors import GlsphError, ParameterError
from ...passes import density
from . import record
from .files import Writer
from .layout import FIELD_PASSES, PASSES, atlas_of, slice_table, texel_map
from .oracle_errors import check


def plan(passes, has_surface_tension: bool) -> tuple[list, list]:
    """(passes that run, in step order; those of them not asked for).

    The passes run as the step runs them: density alone, or the step's field passes
    (density, [color], force: glsph.passes.step.run_fields), or the whole step. So asking for force runs density, colour
    (with surface tension) and force, and every pass that ran is dumped."""
    if passes is None:
        asked = list(PASSES)
    else:
        asked = [p.strip() for p in passes.split(",")] if isinstance(passes, str) else list(passes)
        bad = [p for p in asked if p not in PASSES]
        if bad or not asked:
            raise ParameterError(f"passes: {bad[0] if bad else 'nothing'!r} is not a pass; "
                                 f"choose from {', '.join(PASSES)}")
        if "color" in asked and not has_surface_tension:
            raise ParameterError("passes: color runs only with surface tension (surface_tension > 0 "
                                 "in the parameters); this simulation has none")
    last = max(PASSES.index(p) for p in asked)
    if last >= PASSES.index("color"):      # colour and force run together (glsph.passes.step.run_fields)
        last = max(last, PASSES.index("force"))
    run = [p for p in PASSES[:last + 1] if p != "color" or has_surface_tension]
    return run, [p for p in run if p not in asked]


@dataclass
class Capture:
    """What one dump read from the GPU, before any file is written."""
    run: list                  # the passes that run, in step order
    added: list                # those of them not asked for
    steps_before: int
    time_before: float
    dt: float                  # the step's dt (adaptive_dt may lower it)
    current_before: int        # the state set the passes read
    inputs: list               # every state set before the passes, (position, velocity) rows
    emit: np.ndarray | None    # emission times, when the scene has an emitter
    timing: dict
    failures: dict = field(default_factory=dict)
    fields: dict = field(default_factory=dict)       # name -> the whole field (atlas.read())
    raws: dict = field(default_factory=dict)         # name -> its attachments (read_textures())
    maps: dict = field(default_factory=dict)         # name -> (texel index, offsets, slice table or None)
    atlases: dict = field(default_factory=dict)
    step_fields: dict = field(default_factory=dict)  # name -> what the step's own passes left (integrate)
    outputs: list = field(default_factory=list)      # every state set afterwards
    current_after: int = 0


def _run_fields(sim, run) -> dict:
    """The field passes from the current state: density alone, or all of them through
    sim.read_fields() (whole fields: the step itself computes colour and force only at
    the cells its particles sample, the glsph scheme's mask)."""
    if "force" in run:
        return {name: values for name, values in sim.read_fields().items() if values is not None}
    density.run(sim.pipeline)
    return {"density": sim.pipeline.density_atlas.read()}


def _download_sets(state):
    return [state.download(which=s) for s in state.sets]


def _emit_times(state):
    if getattr(state, "emit_time", None) is None:
        return None
    return np.frombuffer(state.emit_time.read(), dtype=np.float32)[:state.count].copy()


def _read_atlases(pipe, cap: Capture, best_effort: bool):
    """Each field's attachments and its probed texel map, checked against the field."""
    for name in list(cap.fields):
        t = time.perf_counter()
        try:
            atlas = atlas_of(pipe, name)
            cap.raws[name] = atlas.read_textures()
            cap.timing["readback"] += time.perf_counter() - t
            shapes = [r.shape for r in cap.raws[name]]
            index, offsets = texel_map(atlas.layout, shapes, cap.fields[name].shape)
            flat = np.concatenate([r.reshape(-1) for r in cap.raws[name]])
            if not np.array_equal(flat[index], cap.fields[name], equal_nan=True):
                raise GlsphError(f"{name}: the probed texel map does not reproduce the field read back")
            cap.maps[name] = (index, offsets, slice_table(index, shapes, offsets))
            cap.atlases[name] = atlas
        except Exception as exc:
            if not best_effort:
                raise
            cap.failures[name] = f"{type(exc).__name__}: {exc}"
            cap.fields.pop(name)
            cap.raws.pop(name, None)


def capture(sim, run, added, best_effort=False) -> Capture:
    """Run the passes of `run` on sim (with integrate: sim.step(1)) and read back what
    they wrote. best_effort: record a failing pass in cap.failures and go on."""
    clock, state = time.perf_counter, sim.state
    cap = Capture(run, added, sim.steps_done, sim.time, getattr(sim, "dt", sim.params.dt), state.current_index,
                  _download_sets(state), _emit_times(state),
                  {"passes": 0.0, "readback": 0.0, "oracle": 0.0, "montages": 0.0})
    t = clock()
    try:
        cap.fields = _run_fields(sim, run)
    except Exception as exc:
        if not best_effort:
            raise
        cap.failures["fields"] = f"{type(exc).__name__}: {exc}"
    cap.timing["passes"] = clock() - t
    _read_atlases(sim.pipeline, cap, best_effort)
    if "integrate" in run:
        t = clock()
        sim.step(1)      # the core's own step: its field passes, integrate, swap
        cap.timing["passes"] += clock() - t
        t = clock()
        for name, atlas in cap.atlases.items():
            cap.step_fields[name] = atlas.read()   # integrate writes only the state: these are what it sampled
        cap.timing["readback"] += clock() - t
    t = clock()
    cap.outputs = _download_sets(state)
    cap.current_after = state.current_index
    cap.timing["readback"] += clock() - t
    return cap


def dump(sim, directory, passes=None, oracle=False, reason=None, _best_effort=False) -> Path:
    """Run the next step's passes on `sim` as the step runs them and write their targets
    to `directory`.

    passes: names or a comma-separated string out of density, color, force, integrate
    (default: all the step runs); passes that run with them are dumped too (see plan).
    Without integrate the simulation's state is left as it was; with it, sim has done
    one more step. oracle: also write glsph.reference.oracle's fields, the differences and an
    error table. reason: a note for the manifest (the health check's). Returns the
    folder. (_best_effort: record a failing pass in the manifest and go on.)"""
    t_start = time.perf_counter()
    run, added = plan(passes, sim.pipeline.has_surface_tension)
    writer = Writer(directory)
    cap = capture(sim, run, added, _best_effort)
    checked = check(sim, cap) if oracle else None
    record.write_state(writer, sim.state, cap, sim.steps_done)    # first: in a failure dump it matters most
    atlas_info = {name: record.write_field(writer, cap, name, checked) for name in cap.fields}
    if checked is not None:
        record.write_oracle(writer, cap, checked)
    manifest = record.manifest(sim, cap, reason, atlas_info, checked)
    cap.timing["total"] = time.perf_counter() - t_start
    manifest["timing_s"] = cap.timing
    manifest["bytes"] = writer.bytes
    writer.finish(manifest)
    return writer.directory


def dump_on_failure(sim, directory, reason: str):
    """For the health check: dump the fields of the current (failing) state and all state
    sets, with `reason` in the manifest. No integrate pass (it would overwrite the set that
    holds the state before the failure) and no oracle. Never raises: a failed dump must not
    hide the failure it reports; returns the folder, or None (with a warning) if it failed."""
    try:
        passes = [p for p in FIELD_PASSES if p != "color" or sim.pipeline.has_surface_tension]
        return dump(sim, directory, passes=passes, oracle=False, reason=reason, _best_effort=True)
    except Exception as exc:   # noqa: BLE001 (reporting a failure must not raise another)
        warnings.warn(f"glsph: the dump of the failure ({reason}) to {directory} failed: {exc}")
        return None


def failure_hook(directory):
    """A Simulation.failure_hooks entry: dump_on_failure into `directory` when a health
    check fails (`sim.failure_hooks.append(failure_hook("glsph-failure"))`)."""
    def hook(sim, message):
        dump_on_failure(sim, directory, message)
    return hook
