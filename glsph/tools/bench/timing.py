"""Timing for `glsph bench`: the whole step by wall clock, each pass by GL timer
queries and by fenced wall clock, through the pipeline's observers."""
from __future__ import annotations

import statistics
import time


class PassTimer:
    """A pipeline observer (sim.pipeline.observers): every pass of a step runs between
    its begin(name) and end(name), here timed in a GL timer query of its own or, fenced,
    by wall clock between two ctx.finish(). Passes do not nest, so neither do the queries."""

    def __init__(self, ctx, fenced=False):
        self.ctx = ctx
        # fenced: a deferred renderer (llvmpipe) runs queued draws when something waits on
        # them, so its timer queries can charge one pass for another's work; fencing cannot
        self.fenced = fenced
        self.pool = []
        self.pending = []          # (name, query or ms) of the passes since the last collect
        self.running = None        # (name, query or start time) of the pass under way

    def begin(self, name: str):
        if self.fenced:
            self.ctx.finish()
            self.running = (name, time.perf_counter())
            return
        query = self.pool.pop() if self.pool else self.ctx.query(time=True)
        query.__enter__()          # the query's own `with` block, split across begin and end
        self.running = (name, query)

    def end(self, name: str):
        started, what = self.running
        self.running = None
        if self.fenced:
            self.ctx.finish()
            self.pending.append((started, 1e3 * (time.perf_counter() - what)))
            return
        what.__exit__(None, None, None)
        self.pending.append((started, what))

    def collect(self) -> dict:
        """Milliseconds per pass name for the passes run since the last collect."""
        ms = {}
        for name, query in self.pending:
            if isinstance(query, float):
                ms[name] = ms.get(name, 0.0) + query
                continue
            ms[name] = ms.get(name, 0.0) + query.elapsed / 1e6
            self.pool.append(query)
        self.pending.clear()
        return ms


def _per_pass(sim, fenced: bool, steps: int) -> dict:
    """Median ms per pass over `steps` steps, with a PassTimer attached meanwhile."""
    timer = PassTimer(sim.ctx, fenced)
    per_pass = {}
    sim.pipeline.observers.append(timer)
    try:
        for _ in range(steps):
            sim.step(1)
            for name, ms in timer.collect().items():
                per_pass.setdefault(name, []).append(ms)
    finally:
        sim.pipeline.observers.remove(timer)
    return {name: statistics.median(v) for name, v in per_pass.items()}


def time_simulation(sim, settings) -> dict:
    """Median wall-clock ms per step and median ms per pass, by GL timer query and
    fenced (settings: warmup, min_steps, max_steps, budget_s as in
    glsph.tools.bench.measure.Settings)."""
    ctx = sim.ctx
    sim.step(settings.warmup)
    ctx.finish()
    t0 = time.perf_counter()
    sim.step(1)
    ctx.finish()
    first = time.perf_counter() - t0
    steps = int(min(settings.max_steps, max(settings.min_steps, settings.budget_s / 2 / max(first, 1e-4))))
    wall = []
    for _ in range(steps):
        t0 = time.perf_counter()
        sim.step(1)
        ctx.finish()
        wall.append(1e3 * (time.perf_counter() - t0))
    passes = _per_pass(sim, False, max(3, steps // 2))
    fenced = _per_pass(sim, True, max(3, steps // 2))
    return {"ms_step": statistics.median(wall), "ms_step_min": min(wall), "steps_timed": steps,
            "passes": passes, "fenced": fenced}
