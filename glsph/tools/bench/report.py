"""results.md of `glsph bench`: every table of a run, from its rows (as measured or
read back from results.csv).

The headline error is the force per mass in units of |g| on the settled states
(glsph.tools.accuracy); the relative L2 of the acceleration stays as a column only: near
rest its denominator, the reference's net acceleration, is near zero.
"""
from __future__ import annotations

import math

from ...model.params import Params
from .results import BASE_KNOBS, GOAL_FACTOR, PAPER_CARD, PAPER_FPS, PARETO_ERROR, PASSES


def describe(row: dict) -> str:
    if "ms_step" not in row:
        return f"{row['state']} n={row['n']}: {row.get('note', '')}"
    text = (f"{row['state']} N={row['particles']} n={row['n']} h={row['h']:g} {_knobs(row)}"
            f"{'' if is_split(row) else ', paper scheme'}: {row['ms_step']:.1f} ms/step, "
            f"force error {_g(row.get('total_g_rms'))} g RMS, density {_pct(row.get('density_rms'))} of rho_0")
    if math.isfinite(row.get("settled_g_rms", math.nan)):
        text += f", settled cup+tank {_g(row['settled_g_rms'])} g"
    if row.get("nonfinite"):
        text += f", {row['nonfinite']} non-finite"
    if "speedup" in row:
        text += f", numpy {row['baseline_ms']:.0f} ms ({row['speedup']:.1f}x)"
    return text


# ---------------------------------------------------------------- formatting

def _fmt(value, digits=2):
    """A relative error as a percentage."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    if abs(value) >= 0.1:
        return f"{100 * value:.1f}%" if value < 10 else f"{value:.3g}"
    return f"{100 * value:.{digits}g}%"


def _pct(value):
    if value is None or not math.isfinite(value):
        return "-" if value is None or math.isnan(value) else "inf"
    return f"{100 * value:.2g}%" if value < 0.1 else f"{100 * value:.1f}%"


def _g(value):
    """Force per mass in units of |g|."""
    if value is None or not math.isfinite(value):
        return "-" if value is None or math.isnan(value) else "inf"
    return f"{value:.3f}" if value < 1 else f"{value:.3g}"


def _ms(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.1f}" if value < 1000 else f"{value:.0f}"


def _table(headers, lines) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out) + "\n"


def in_group(row, group) -> bool:
    """A measured row of that group (a row may belong to several: "grid+pareto")."""
    return group in row.get("group", "").split("+") and "ms_step" in row


def is_split(row) -> bool:
    """glsph's scheme (p_i applied at the particle), not the paper's (p(x_c) in the force field)."""
    return row["scheme"] == "glsph"


def _knobs(row):
    text = (f"{row['precision']}, {row['sampling']}, {row['pressure_kernel']}, "
            f"corr {'on' if row['self_correction'] else 'off'}, {'p_i split' if is_split(row) else 'p(x_c)'}")
    return text + (f", {row['knobs']}" if row.get("knobs") else "")


def _config(row) -> tuple:
    return (row["n"], *(row.get(k) for k in BASE_KNOBS), row.get("knobs", ""))


def _order(row) -> tuple:
    """Grid first (as a number), then the knobs as text."""
    return (row["n"], *(str(c) for c in _config(row)[1:]))


def _both(row, key):
    return f"{_g(row.get(key + '_rms'))} / {_g(row.get(key + '_p99'))}"


def pareto_front(rows: list, error=PARETO_ERROR) -> list:
    """The rows no other row beats in both ms per step and `error` (lower is better)."""
    ok = [r for r in rows if "ms_step" in r and math.isfinite(r.get(error, math.nan))]
    ok.sort(key=lambda r: (r["ms_step"], r[error]))
    front, best = [], math.inf
    for r in ok:
        if r[error] < best:
            front.append(r)
            best = r[error]
    return front


# ---------------------------------------------------------------- results.md

def report(rows: list, info: dict, command: str = "", elapsed: float | None = None) -> str:
    """results.md: every table of the run."""
    md = [f"# glsph bench\n\nRenderer: **{info['renderer']}** ({info['vendor']}, {info['version']}), "
          f"{info['cpus']} CPUs; {info['python']}; glsph {info['glsph']}; {info['date']}"
          + (f"; {elapsed / 60:.1f} min" if elapsed else "") + ".\n"]
    if command:
        md.append(f"Command: `{command}`\n")
    loads = [r["load"] for r in rows if "load" in r]
    if loads:
        md.append(f"1-minute load average while measuring: {min(loads):.1f} to {max(loads):.1f} "
                  f"({info['cpus']} CPUs: above {info['cpus']}, other work competed for them and the "
                  "times are inflated; `min` columns are the fastest step).\n")
    md.append("Times: median ms per step by wall clock (`step(1)` + `ctx.finish()`); per pass the median of "
              "GL timer queries and (`fenced`) of wall clock between two `ctx.finish()`. Errors: "
              "`Simulation.evaluate()` against Müller's float64 direct sums on the same state, per particle: "
              "force per mass |a_gpu - a_ref| in units of |g| (RMS / p99 over the particles; net = |mean|), "
              "density |rho_gpu - rho_ref| / rho_0; `wall` = particles within 0.25 h of a wall. "
              "`accel rel. L2` is the old relative L2 of the acceleration: near rest its denominator is near "
              "zero, so it is no measure there and ranks nothing. `numpy` = glsph.reference.baseline (cell list, "
              "float64) on the same state; `x` = its time / glsph's.\n")
    for section in (_grid_section, _accuracy_section, _pareto_section, _count_section, _h_section,
                    _regimes_section, _states_section):
        md.extend(section(rows))
    skipped = [r for r in rows if "ms_step" not in r]
    if skipped:
        md.append("\nNot measured: " + "; ".join(f"{r['state']} n={r['n']}: {r['note']}" for r in skipped) + "\n")
    return "\n".join(md)


def _grid_section(rows):
    grid = sorted((r for r in rows if in_group(r, "grid")), key=lambda r: r["n"])
    if not grid:
        return []
    lines = []
    for r in grid:
        paper, goal = PAPER_FPS.get(r["n"]), GOAL_FACTOR.get(r["n"])
        met = "-" if paper is None else ("yes" if r["fps"] >= goal * paper else "no")
        lines.append([f"{r['n']}^3", *(f"{_ms(r.get('ms_' + p))} / {_ms(r.get('fenced_' + p))}" for p in PASSES),
                      _ms(r["ms_step"]), _ms(r.get("ms_step_min")), f"{r['fps']:.1f}", paper or "-",
                      f"{r['fps'] / paper:.1f}x" if paper else "-", f"{goal:g}x: {met}" if paper else "-",
                      _both(r, "total_g"), _fmt(r.get("acceleration_rel_l2")), _ms(r.get("baseline_ms")),
                      f"{r['speedup']:.1f}x" if "speedup" in r else "-"])
    md = ["## The paper's cup at its grid sizes (2400 particles, h = 0.2, settled by the direct sums)\n",
          _table(["grid", *(f"{p} query / fenced" for p in PASSES), "full step ms", "min", "FPS",
                  f"paper FPS ({PAPER_CARD})", "ratio", "goal", "force error g RMS / p99", "accel rel. L2",
                  "numpy ms", "x"], lines)]
    paper_scheme = {r["n"]: r for r in rows if in_group(r, "paper_scheme")}
    if paper_scheme:
        md.append("\nThe paper's scheme (p(x_c) in the force field, no work skipped) with its own summands:\n")
        lines = [[f"{n}^3", _ms(r["ms_step"]), f"{r['fps']:.1f}",
                  next((f"{r['ms_step'] / g['ms_step']:.1f}x" for g in grid if g["n"] == n), "-"),
                  _both(r, "total_g")] for n, r in sorted(paper_scheme.items())]
        md.append(_table(["grid", "ms/step", "FPS", "its time / the defaults'", "force error g RMS / p99"], lines))
    return md


def _accuracy_section(rows):
    acc = sorted((r for r in rows if in_group(r, "accuracy")), key=lambda r: (r["state"], r["n"]))
    if not acc:
        return []
    lines = [[r["state"], r["particles"], r["grid"], _ms(r["ms_step"]),
              _both(r, "pressure_g"), _both(r, "viscosity_g"), _both(r, "surface_g"), _both(r, "total_g"),
              _g(r.get("total_net_g")), _g(r.get("total_ref_g_rms")),
              f"{_pct(r.get('density_rms'))} / {_pct(r.get('density_p99'))}", _pct(r.get("compression_rms")),
              _g(r.get("density_vs_compression")), r.get("wall_particles", "-"),
              f"{_pct(r.get('density_rms_wall'))} / {_pct(r.get('density_rms_inside'))}",
              f"{_g(r.get('total_g_rms_wall'))} / {_g(r.get('total_g_rms_inside'))}",
              _fmt(r.get("acceleration_rel_l2"))] for r in acc]
    return ["\n## Accuracy: force per mass in g and density against rho_0, on states no grid settled "
            "(defaults)\n",
            _table(["state", "particles", "grid", "ms/step", "pressure g RMS / p99", "viscosity g", "surface g",
                    "total g RMS / p99", "net g", "SPH force g RMS (reference)", "density err RMS / p99",
                    "compression RMS", "density err / compression", "wall particles",
                    "density err wall / inside", "total g wall / inside", "accel rel. L2"], lines)]


def _pareto_section(rows):
    pareto = [r for r in rows if in_group(r, "pareto")]
    if not pareto:
        return []
    front = {id(r) for r in pareto_front(pareto)}
    lines = [[("* " if id(r) in front else "") + f"{r['n']}^3", _knobs(r), _ms(r["ms_step"]),
              _both(r, "total_g"), _g(r.get("tank_g_rms")), _g(r.get(PARETO_ERROR)), _g(r.get("total_net_g")),
              _pct(r.get("density_rms")), _fmt(r.get("acceleration_rel_l2")), r.get("nonfinite", 0)]
             for r in sorted(pareto, key=_order)]
    return ["\n## Error against time: the settled cup and tank, every knob\n",
            "`*` marks the Pareto front of (ms per step of the cup, force error in g RMS over the settled cup "
            "and tank together).\n",
            _table(["grid", "precision, sampling, kernel, correction, pressure", "cup ms/step", "cup g RMS / p99",
                    "tank g RMS", "settled g RMS", "cup net g", "cup density err", "accel rel. L2", "non-finite"],
                   lines), "\n" + summary(rows) + "\n"]


def _count_section(rows):
    count = sorted((r for r in rows if in_group(r, "count")), key=lambda r: r["particles"])
    if not count:
        return []
    lines = [[r["particles"], f"{r['neighbours_mean']:.0f} / {r['neighbours_max']:.0f}", _ms(r["ms_step"]),
              f"{r['fps']:.2f}", _pct(r.get("density_rms")), _both(r, "total_g"), _ms(r.get("baseline_ms")),
              f"{r['speedup']:.1f}x" if "speedup" in r else "-"] for r in count]
    return ["\n## Figure 4, top: FPS against particle count (block, 32^3, h = 0.2)\n",
            _table(["particles", "neighbours mean / max", "ms/step", "FPS", "density err", "force g RMS / p99",
                    "numpy ms", "x"], lines)]


def _h_section(rows):
    hs = sorted((r for r in rows if in_group(r, "h")), key=lambda r: r["h"])
    if not hs:
        return []
    lines = [[f"{r['h']:g}", f"{r['h_dx']:.1f}", f"{r['neighbours_mean']:.0f}", _ms(r["ms_step"]),
              f"{r['fps']:.1f}", _pct(r.get("density_rms")), _both(r, "total_g"), _ms(r.get("baseline_ms")),
              f"{r['speedup']:.1f}x" if "speedup" in r else "-"] for r in hs]
    return ["\n## Figure 4, bottom: FPS against kernel radius (settled cup, 2400 particles, 32^3)\n",
            _table(["h", "h/dx", "neighbours", "ms/step", "FPS", "density err", "force g RMS / p99", "numpy ms",
                    "x"], lines)]


def _regimes_section(rows):
    regimes = sorted((r for r in rows if in_group(r, "regimes")), key=lambda r: (r["particles"], -r["h"], r["n"]))
    if not regimes:
        return []
    lines = [[r["particles"], f"{r['h']:g}", f"{r['neighbours_mean']:.0f} / {r['neighbours_max']:.0f}",
              f"{r['n']}^3", f"{r['h_dx']:.1f}", _knobs(r), _ms(r["ms_step"]), _pct(r.get("density_rms")),
              _both(r, "total_g"), _ms(r.get("baseline_ms")), f"{r['speedup']:.1f}x" if "speedup" in r else "-"]
             for r in regimes]
    return ["\n## Regimes: the block at two kernel radii and two densities, glsph against numpy in the same run\n",
            _table(["particles", "h", "neighbours mean / max", "grid", "h/dx", "knobs", "glsph ms", "density err",
                    "force g RMS / p99", "numpy ms", "x numpy"], lines)]


def _states_section(rows):
    states = sorted((r for r in rows if in_group(r, "states")), key=lambda r: (r["state"], _order(r)))
    if not states:
        return []
    lines = [[r["state"], r["particles"], f"{r['n']}^3", _knobs(r), _ms(r["ms_step"]), _both(r, "total_g"),
              _both(r, "pressure_g"), _pct(r.get("density_rms")), _fmt(r.get("acceleration_rel_l2")),
              r.get("nonfinite", 0)] for r in states]
    return ["\n## The states under other knobs\n",
            _table(["state", "particles", "grid", "precision, sampling, kernel, correction, pressure", "ms/step",
                    "total g RMS / p99", "pressure g RMS / p99", "density err", "accel rel. L2", "non-finite"],
                   lines)]


def _versus(a: dict, b: dict) -> str:
    """What changing configuration a into b does to the errors and the time (differences,
    not ratios: an error can be near zero)."""
    return (f"settled force error {_g(a.get(PARETO_ERROR))} -> {_g(b.get(PARETO_ERROR))} g RMS, cup density "
            f"{_pct(a.get('density_rms'))} -> {_pct(b.get('density_rms'))}; time {a['ms_step']:.1f} -> "
            f"{b['ms_step']:.1f} ms")


def summary(rows: list) -> str:
    """The defaults' error, what each knob buys, and which configurations are on the front."""
    pareto = [r for r in rows if in_group(r, "pareto")]
    by = {_config(r): r for r in pareto}
    d = Params()
    base = tuple("glsph" if k == "scheme" else getattr(d, k) for k in BASE_KNOBS)
    lines = []
    for n in sorted({r["n"] for r in pareto}):
        r = by.get((n, *base, ""))
        if r:
            lines.append(f"- Defaults at {n}^3 ({_knobs(r)}): force error {_g(r.get('cup_g_rms'))} g RMS on the "
                         f"settled cup, {_g(r.get('tank_g_rms'))} g on the settled tank; {r['ms_step']:.1f} ms/step.")
    variants = (("trilinear sampling and the spiky gradient (the earlier defaults)",
                 dict(sampling="exact", pressure_kernel="spiky")),
                ("the spiky gradient", dict(pressure_kernel="spiky")), ("trilinear sampling", dict(sampling="exact")),
                ("self-correction off", dict(self_correction=False)), ("the paper's scheme", dict(scheme="paper")),
                ("hardware sampling", dict(sampling="hardware")), ("float16", dict(precision="float16")))
    for n in sorted({r["n"] for r in pareto}):
        a = by.get((n, *base, ""))
        for label, change in variants:
            knobs = dict(zip(BASE_KNOBS, base), **change)
            b = by.get((n, *(knobs[k] for k in BASE_KNOBS), ""))
            if a and b:
                lines.append(f"- {label} at {n}^3: " + _versus(a, b) + ".")
    front = pareto_front(pareto)
    if front:
        lines.append("- On the Pareto front (cup ms/step, settled force error): " + "; ".join(
            f"{r['n']}^3 {_knobs(r)}: {r['ms_step']:.1f} ms, {_g(r[PARETO_ERROR])} g" for r in front) + ".")
    return "\n".join(lines)
