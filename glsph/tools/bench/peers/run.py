"""`glsph bench --peers`: glsph at each grid beside Taichi and Warp, on the same blocks, in one run.

Blocks: glsph.tools.accuracy.block_state at rho_0 = 1000, k = 1000 (a lattice jittered by 5% of
its spacing in a unit box, small random velocities) after 5 direct-sum steps, in two regimes:
h = 0.2 (the paper's; at 2448 particles this is the bench's stiff_block) and h = 2.4 spacings
(the liquid regime). For each block:

- the direct sums (glsph.reference.baseline.evaluate, float64) on the block's state: glsph's
  force error at each grid is Simulation.evaluate against them (glsph.tools.accuracy.metrics,
  force per mass in units of |g|, RMS);
- each peer is built on the same state and checked against the baseline's step on its first
  step (peers.first_step_error), then every implementation is timed in ROUNDS rounds, in turn,
  each round the median of STEPS steps (each step followed by a sync: ctx.finish(), ti.sync(),
  wp.synchronize_device()); the time stated is the median of the rounds, so a burst of load on
  the shared machine falls on every implementation alike;
- the equal-accuracy row: glsph's cheapest grid whose error is at most the regime's goal,
  against each peer (the peers' own error is float32 rounding, under 0.01 g).
"""
from __future__ import annotations

import dataclasses
import json
import math
import platform
import statistics
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import results
from ....model.errors import GlsphError
from ...accuracy import STIFF_STEPS, block_state, metrics
from ....reference import baseline
from . import PEERS, available, first_step_error, make_peer

H_SPACINGS = 2.4               # the liquid regime's kernel radius, in particle spacings
GOALS = {"paper": 0.2, "liquid": 1.0}          # the equal-accuracy goals, force error in g RMS
GRIDS = {"paper": (16, 32, 64, 96, 128), "liquid": (32, 64, 128, 192, 256)}
# glsph's grids are skipped past this many particle-cell pairs within h (N 4/3 pi (h/dx)^3):
# 10108 particles at h = 0.2 on 128^3 (7e8) take seconds per step here, 50176 (3.5e9) minutes
CELL_PAIRS_LIMIT = 8e8
ROUND_MS = 2000.0              # a round's budget per implementation: fewer steps for the slow
QUICK_GRIDS = {"paper": (16, 32), "liquid": (32, 64)}
COUNTS = (2448, 10108)
LARGE = 50176


@dataclass
class PeerSettings:
    out: Path = Path("bench_peers")
    counts: tuple = COUNTS
    regimes: tuple = ("paper", "liquid")
    grids: dict = field(default_factory=lambda: dict(GRIDS))
    peers: tuple = ("taichi", "warp")
    device: str = "cpu"            # the peers' device: "cpu" or "cuda"
    threads: int = 2               # Taichi's CPU threads
    rounds: int = 3
    steps: int = 5
    warmup: int = 2
    max_pairs: float = CELL_PAIRS_LIMIT   # glsph grids past this many particle-cell pairs are not run


def block(count: int, regime: str):
    """The block's state and its Params (h = 0.2, or H_SPACINGS lattice spacings): the jittered
    lattice after STIFF_STEPS direct-sum steps at that h, as glsph.tools.accuracy.stiff_block
    (the same state for 2448 particles at h = 0.2), so the random start has relaxed a little."""
    state = block_state(count, rest_density=1000.0, gas_constant=1000.0)
    params = state.params
    if regime == "liquid":
        spacing = (params.mass / params.rest_density) ** (1 / 3)
        # the grid only has to allow this h (h >= 2 dx); each glsph row sets its own
        params = params.replace(h=H_SPACINGS * spacing, n=256)
    x, v, alive = state.position, state.velocity, state.alive
    for _ in range(STIFF_STEPS):
        r = baseline.step(x, v, alive, params)
        x, v, alive = r["position"], r["velocity"], r["alive"]
    return dataclasses.replace(state, position=x, velocity=v, alive=alive, params=params,
                               note=f"{state.note}, {STIFF_STEPS} direct-sum steps at h = {params.h:.3g}"), params


class _Glsph:
    """glsph at one grid, in the peers' interface."""

    def __init__(self, params, state, ctx):
        from ....sim.simulation import Simulation
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # a dt warning says nothing about a timing
            self.sim = Simulation(params, state.position, state.velocity, state.alive, ctx=ctx)
        self.ctx = ctx

    def step(self):
        self.sim.step(1)

    def sync(self):
        self.ctx.finish()

    def release(self):
        self.sim.release()


def _time(impl, steps: int, first_ms: float) -> float:
    times = []
    for _ in range(max(1, min(steps, int(ROUND_MS / max(first_ms, 1e-3))))):
        t0 = time.perf_counter()
        impl.step()
        impl.sync()
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def measure_block(count: int, regime: str, settings: PeerSettings, ctx, log=print) -> list:
    """One row per implementation (glsph at each grid, each peer) on one block."""
    state, params = block(count, regime)
    n = int(state.alive.sum())
    counts = baseline.neighbour_counts(state.position, params.h, state.alive)
    base = {"regime": regime, "particles": n, "h": params.h, "h_spacings": params.h / (params.mass / params.rest_density) ** (1 / 3),
            "neighbours": float(counts.mean()), "goal_g": GOALS[regime]}
    ref = baseline.evaluate(state.position, state.velocity, params, state.alive)
    impls, rows = {}, []
    for grid in settings.grids[regime]:
        pairs = n * 4 / 3 * math.pi * (params.h * grid / params.domain[0]) ** 3
        if pairs > settings.max_pairs:
            rows.append(dict(base, impl="glsph", grid=grid, note=f"not run: {pairs:.2g} particle-cell pairs"))
            continue
        try:
            p = params.replace(n=grid)
            impl = _Glsph(p, state, ctx)
        except GlsphError as exc:
            rows.append(dict(base, impl="glsph", grid=grid, note=f"not run: {str(exc).split(':')[0]}"))
            continue
        err = metrics(impl.sim.evaluate(), ref, p, state.alive)
        impls[f"glsph {grid}^3"] = impl
        rows.append(dict(base, impl="glsph", grid=grid, h_dx=p.h / p.dx, error_g=err["total_g_rms"],
                         error_g_p99=err["total_g_p99"]))
    for name in settings.peers:
        if not available(name):
            rows.append(dict(base, impl=name, note=f"not installed ({PEERS[name][0]}): pip install -e .[peers]"))
            continue
        peer = make_peer(name, params, state.position, state.velocity, settings.device, settings.threads)
        check = first_step_error(peer, state.position, state.velocity, params)
        impls[name] = peer
        rows.append(dict(base, impl=name, error_g=check["accel_g_rms"], first_step_g_max=check["accel_g_max"],
                         first_step_ok=check["finite"] and check["accel_g_max"] < 0.05))
    first = {}
    for key, impl in impls.items():                  # compile, allocate, fill caches
        for _ in range(settings.warmup):
            impl.step()
        impl.sync()
        first[key] = _time(impl, 1, 0.0)
    rounds = {key: [] for key in impls}
    for _ in range(settings.rounds):
        for key, impl in impls.items():
            rounds[key].append(_time(impl, settings.steps, first[key]))
    for row in rows:
        key = row["impl"] if row["impl"] != "glsph" else f"glsph {row['grid']}^3"
        if key in rounds:
            row["ms_step"] = statistics.median(rounds[key])
            row["ms_rounds"] = " ".join(f"{t:.1f}" for t in rounds[key])
    for impl in impls.values():
        if hasattr(impl, "release"):
            impl.release()
    for row in rows:
        log("  " + _line(row))
    return rows


def _line(row) -> str:
    what = row["impl"] + (f" {row['grid']}^3" if row["impl"] == "glsph" else "")
    ms = row.get("ms_step")
    err = row.get("error_g")
    return (f"{row['regime']} {row['particles']} {what}: " + (f"{ms:.1f} ms" if ms is not None else row.get("note", ""))
            + (f", error {err:.3g} g" if err is not None else ""))


def equal_accuracy(rows) -> list:
    """Per block: glsph's cheapest grid within the goal (or none) against each peer's time."""
    out = []
    blocks = sorted({(r["regime"], r["particles"]) for r in rows}, key=lambda b: (b[0] != "paper", b[1]))
    for regime, n in blocks:
        these = [r for r in rows if (r["regime"], r["particles"]) == (regime, n)]
        ok = [r for r in these if r["impl"] == "glsph" and r.get("error_g", math.inf) <= r["goal_g"]
              and "ms_step" in r]
        best = min(ok, key=lambda r: r["ms_step"]) if ok else None
        entry = {"regime": regime, "particles": n, "goal_g": these[0]["goal_g"],
                 "glsph": best, "peers": {r["impl"]: r for r in these if r["impl"] != "glsph" and "ms_step" in r}}
        out.append(entry)
    return out


def report(rows, info: dict, command: str, elapsed: float) -> str:
    """peers.md: the side-by-side table, the equal-accuracy rows, the first-step checks."""
    blocks = sorted({(r["regime"], r["particles"]) for r in rows}, key=lambda b: (b[0] != "paper", b[1]))
    grids = {reg: sorted({r["grid"] for r in rows if r["impl"] == "glsph" and r["regime"] == reg}) for reg, _ in blocks}
    peer_names = [p for p in PEERS if any(r["impl"] == p for r in rows)]
    md = [f"# glsph beside its peers, one run\n",
          f"{info['renderer']} | {info['version']} | {info['cpus']} CPUs | {info['python']} | peers on "
          f"{info['peer_device']} ({info['peer_versions']}) | {info['date']} | {elapsed:.0f} s\n",
          f"Command: `{command}`\n",
          "ms per step (median of the rounds' medians), glsph's force error against the float64 direct sums "
          "in brackets (g RMS); neighbours: mean count within h.\n"]
    for regime in dict.fromkeys(b[0] for b in blocks):
        head = ["block", "h", "neighbours"] + [f"glsph {g}^3" for g in grids[regime]] + peer_names
        md.append("| " + " | ".join(head) + " |")
        md.append("|" + "---|" * len(head))
        for reg, n in blocks:
            if reg != regime:
                continue
            these = [r for r in rows if (r["regime"], r["particles"]) == (reg, n)]
            r0 = these[0]
            cells = [f"{n}", f"{r0['h']:.3g} ({r0['h_spacings']:.1f} spacings)", f"{r0['neighbours']:.0f}"]
            for g in grids[regime]:
                r = next((r for r in these if r["impl"] == "glsph" and r["grid"] == g), None)
                if r and "ms_step" in r:
                    cells.append(f"{r['ms_step']:.1f} ({r['error_g']:.2g} g, h/dx {r['h_dx']:.1f})")
                else:
                    cells.append((r or {}).get("note", ""))
            for p in peer_names:
                r = next((r for r in these if r["impl"] == p), None)
                cells.append(f"{r['ms_step']:.1f}" if r and "ms_step" in r else (r or {}).get("note", ""))
            md.append("| " + " | ".join(cells) + " |")
        md.append("")
    md.append("## At equal accuracy\n")
    md.append("glsph's cheapest grid whose force error is within the goal, against each peer "
              "(ratio > 1: the peer is faster).\n")
    head = ["block", "goal", "glsph"] + peer_names
    md += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in equal_accuracy(rows):
        g = e["glsph"]
        cells = [f"{e['regime']}, {e['particles']}", f"{e['goal_g']:g} g",
                 f"{g['grid']}^3: {g['ms_step']:.1f} ms ({g['error_g']:.2g} g)" if g else "no grid within the goal"]
        for p in peer_names:
            r = e["peers"].get(p)
            if r is None:
                cells.append("")
            elif g:
                cells.append(f"{r['ms_step']:.1f} ms, glsph / {p} = {g['ms_step'] / r['ms_step']:.2g}")
            else:
                cells.append(f"{r['ms_step']:.1f} ms")
        md.append("| " + " | ".join(cells) + " |")
    md.append("\n## The peers' first step against the float64 baseline\n")
    md += ["| block | peer | accel. error g RMS | max | ok |", "|---|---|---|---|---|"]
    for r in rows:
        if r["impl"] in PEERS and "first_step_g_max" in r:
            md.append(f"| {r['regime']}, {r['particles']} | {r['impl']} | {r['error_g']:.2g} | "
                      f"{r['first_step_g_max']:.2g} | {'yes' if r['first_step_ok'] else 'NO'} |")
    md.append("\nEach round's medians: " + "; ".join(
        f"{r['regime']} {r['particles']} {r['impl']}{' ' + str(r['grid']) if r['impl'] == 'glsph' else ''}: "
        f"{r['ms_rounds']}" for r in rows if "ms_rounds" in r))
    return "\n".join(md) + "\n"


def _versions(names) -> str:
    out = []
    for name in names:
        if available(name):
            mod = __import__(PEERS[name][0])
            v = getattr(mod, "__version__", "?")
            out.append(f"{name} {'.'.join(map(str, v)) if isinstance(v, tuple) else v}")
    return ", ".join(out) or "none"


def run(settings: PeerSettings, command: str = "", log=print) -> list:
    from ....gpu.context import get_context
    ctx = get_context()
    out = Path(settings.out)
    out.mkdir(parents=True, exist_ok=True)
    info = results.machine(ctx)
    info.update(peer_device=settings.device + (f", {settings.threads} threads (Taichi)" if settings.device == "cpu" else ""),
                peer_versions=_versions(settings.peers), date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                host=platform.node())
    log(f"renderer: {info['renderer']} | {info['cpus']} CPUs | peers: {info['peer_versions']} on {settings.device}")
    t0 = time.perf_counter()
    rows = []
    for regime in settings.regimes:
        for count in settings.counts:
            t1 = time.perf_counter()
            rows += measure_block(count, regime, settings, ctx, log)
            log(f"[{regime}, {count}] {time.perf_counter() - t1:.0f} s")
    elapsed = time.perf_counter() - t0
    (out / "peers.json").write_text(json.dumps({"info": info, "command": command, "rows": rows}, indent=1, default=str))
    text = report(rows, info, command, elapsed)
    (out / "peers.md").write_text(text)
    log(text)
    return rows
