"""The dump's comparison with glsph.reference.oracle: each GPU field against the
oracle's float64 field computed from the same inputs, the integrate pass against
oracle.step, as error tables with the worst cells and particles named."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .layout import COMPONENTS, decode


@dataclass
class OracleCheck:
    """What the oracle says of one dump's fields and, with integrate, of its step."""
    reference: dict = field(default_factory=dict)    # name -> the oracle's float64 field
    errors: dict = field(default_factory=dict)       # name -> field_errors
    integrate: dict | None = None                    # state_errors, when integrate ran
    step: dict | None = None                         # oracle.step's result, when integrate ran


def check(sim, capture) -> OracleCheck:
    """The oracle's fields and step for what `capture` (glsph.tools.dump.driver.Capture)
    read: colour and force from the GPU's own density field, so each pass is judged on
    its own inputs; integrate against oracle.step from the same input state."""
    from ...reference import oracle as ref
    t = time.perf_counter()
    out, params, cap = OracleCheck(), sim.params, capture
    x4, v4 = cap.inputs[cap.current_before]
    alive = x4[:, 3] > 0.5
    D = cap.fields.get("density")
    walls = sim.pipeline.walls          # the static wall field, when params.walls
    scheme = sim.pipeline.scheme.name   # the pressure form the force field holds
    for name in cap.fields:
        if name == "density":
            # with walls the GPU's density pass starts from the walls' density
            out.reference[name] = ref.density(x4, alive, params) + (walls[..., 3] if walls is not None else 0.0)
        elif name == "color":
            out.reference[name] = ref.color(x4, alive, D, params)
        elif name == "pressure_weights":
            out.reference[name] = ref.pressure_weights(x4, alive, D, params)
        else:
            out.reference[name] = ref.force(x4, v4, alive, D, params, scheme=scheme)
        index, offsets, _ = cap.maps[name]
        names = [c[0] for c in COMPONENTS[name]]
        out.errors[name] = field_errors(cap.fields[name], out.reference[name], index,
                                        [r.shape for r in cap.raws[name]], offsets, names)
    if "integrate" in cap.run:
        prev = cap.inputs[(cap.current_before - 1) % len(cap.inputs)][0] if params.integrator == "verlet" else None
        step_params = params if cap.dt == params.dt else params.replace(dt=cap.dt)
        out.step = ref.step(x4, v4, alive, step_params, sim.obstacles, prev_positions=prev,
                            time=cap.time_before, emit_times=cap.emit, walls=walls, scheme=scheme)
        out_pos, out_vel = cap.outputs[cap.current_after]
        out.integrate = state_errors(out_pos, out_vel, x4, out.step)
    cap.timing["oracle"] = time.perf_counter() - t
    return out


def field_errors(gpu, want, index, shapes, offsets, names, worst=5):
    """Max and relative errors of a GPU field against the oracle's, overall, per component
    and per slice, the worst cells named with the texel that holds them. Relative = max
    |gpu - oracle| / max |oracle| of the whole field (of the component, for a component's
    row), also for a slice's row, so that empty slices do not read as large errors."""
    g = np.asarray(gpu, np.float64)
    o = np.asarray(want, np.float64)
    if g.ndim == 3:
        g, o, idx = g[..., None], o[..., None], index[..., None]
    else:
        idx = index
    d = g - o
    ad = np.where(np.isfinite(d), np.abs(d), np.inf)

    def cell(flat):
        k, j, i, c = np.unravel_index(flat, ad.shape)
        a, y, x, ch = decode(idx[k, j, i, c], shapes, offsets)
        return {"cell": [int(i), int(j), int(k)], "component": names[c], "texel": {
            "attachment": int(a), "x": int(x), "y": int(y), "channel": int(ch)},
            "gpu": float(g[k, j, i, c]), "oracle": float(o[k, j, i, c]), "error": float(d[k, j, i, c])}

    def summary(err, ref, flat_of):
        scale = float(np.abs(ref).max()) if ref.size else 0.0
        top = float(err.max())
        return {"max_abs_error": top, "max_abs_oracle": scale,
                "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                "worst": cell(flat_of(int(np.argmax(err))))}

    flat = ad.reshape(-1)
    order = np.argsort(flat)[::-1][:worst]
    out = summary(ad, o, lambda f: f)
    out["worst_cells"] = [cell(int(f)) for f in order]
    out["components"] = {}
    for c, name in enumerate(names):
        sub = ad[..., c]
        out["components"][name] = summary(sub, o[..., c],
                                          lambda f, c=c: np.ravel_multi_index(np.unravel_index(f, sub.shape) + (c,), ad.shape))
    scale = out["max_abs_oracle"]
    per_slice = []
    for k in range(ad.shape[0]):
        sub = ad[k]
        top = float(sub.max())
        f = int(np.argmax(sub))
        per_slice.append({"k": k, "max_abs_error": top,
                          "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                          "worst": cell(np.ravel_multi_index((k,) + np.unravel_index(f, sub.shape), ad.shape))})
    out["slices"] = per_slice
    return out


def state_errors(gpu_pos, gpu_vel, before_pos, want):
    """One integrate pass against oracle.step: position relative to the largest oracle
    displacement (comparing with |x| would hide errors), velocity to the largest oracle
    speed, velocity.w to the largest density; the worst particles named."""
    rows = {}
    disp = np.abs(want["position"] - before_pos[:, :3])
    for key, got, ref, scale_of in (
            ("position", gpu_pos[:, :3], want["position"], disp),
            ("velocity", gpu_vel[:, :3], want["velocity"], np.abs(want["velocity"])),
            ("density", gpu_vel[:, 3:4], want["density"][:, None], np.abs(want["density"])[:, None])):
        err = np.abs(np.asarray(got, np.float64) - ref)
        err = np.where(np.isfinite(err), err, np.inf).max(axis=1)
        scale = float(scale_of.max()) if scale_of.size else 0.0
        top = float(err.max()) if err.size else 0.0
        worst = [{"particle": int(p), "gpu": np.asarray(got[p], np.float64).tolist(),
                  "oracle": np.asarray(ref[p], np.float64).tolist(), "error": float(err[p])}
                 for p in np.argsort(err)[::-1][:3]]
        rows[key] = {"max_abs_error": top, "scale": scale,
                     "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                     "worst_particles": worst}
    alive_gpu = gpu_pos[:, 3] > 0.5
    rows["alive_mismatches"] = int((alive_gpu != want["alive"]).sum())
    return rows


def brief(x):
    """A number in three significant digits (tables, the command's summary)."""
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def _v(x):
    return f"{x:.7g}" if isinstance(x, float) else str(x)


def errors_markdown(header: str, fields: dict, integrate: dict | None) -> str:
    out = [f"# Oracle comparison: {header}", "",
           "Relative error = max |gpu - oracle| / max |oracle| over the whole field (or component). "
           "A slice's relative error uses its whole field's max |oracle|, so empty slices stay small. "
           "Colour and force are compared on the GPU's own density field (each pass on its own inputs). "
           "Cell (i, j, k) is field[k, j, i]; texel (attachment, x, y, channel) is where the GPU holds it.", "",
           "| field | component | max abs error | max abs oracle | relative | worst cell (i, j, k) "
           "| texel (att, x, y, ch) | gpu | oracle |", "|---|---|---|---|---|---|---|---|---|"]
    for name, e in fields.items():
        rows = [("all", e)] + (list(e["components"].items()) if len(e["components"]) > 1 else [])
        for comp, r in rows:
            w = r["worst"]
            t = w["texel"]
            out.append(f"| {name} | {comp if comp != 'all' else '**all**'} | {brief(r['max_abs_error'])} "
                       f"| {brief(r['max_abs_oracle'])} | {brief(r['relative'])} "
                       f"| {tuple(w['cell'])} {w['component']} "
                       f"| ({t['attachment']}, {t['x']}, {t['y']}, {t['channel']}) | {_v(w['gpu'])} | {_v(w['oracle'])} |")
    if integrate is not None:
        out += ["", "## Integrate (the state it wrote against glsph.reference.oracle.step)", "",
                "| quantity | max abs error | scale | relative | worst particle | gpu | oracle |",
                "|---|---|---|---|---|---|---|"]
        for key in ("position", "velocity", "density"):
            r = integrate[key]
            w = r["worst_particles"][0] if r["worst_particles"] else None
            where = (f"{w['particle']} | {[float(f'{v:.7g}') for v in w['gpu']]} | "
                     f"{[float(f'{v:.7g}') for v in w['oracle']]}") if w else "- | - | -"
            out.append(f"| {key} | {brief(r['max_abs_error'])} | {brief(r['scale'])} | {brief(r['relative'])} "
                       f"| {where} |")
        out.append(f"\nAlive flags that differ: {integrate['alive_mismatches']}.")
    for name, e in fields.items():
        out += ["", f"## {name}, per slice", "", "| k | max abs error | relative | worst cell (i, j, k) | gpu | oracle |",
                "|---|---|---|---|---|---|"]
        for s in e["slices"]:
            w = s["worst"]
            where = (f"{tuple(w['cell'])} {w['component']} | {_v(w['gpu'])} | {_v(w['oracle'])}"
                     if s["max_abs_error"] != 0 else "- | - | -")
            out.append(f"| {s['k']} | {brief(s['max_abs_error'])} | {brief(s['relative'])} | {where} |")
    return "\n".join(out) + "\n"
