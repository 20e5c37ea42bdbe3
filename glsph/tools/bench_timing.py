"""Timing for `glsph bench`: the whole step by wall clock, each pass by GL timer
queries and by fenced wall clock, and neighbour counts for the tables."""
from __future__ import annotations

import functools
import statistics
import time

import numpy as np

from .. import passes

SEED = 20050104


def neighbours(x, h, sample=1000):
    """Mean and max neighbours within r < h (itself not counted), over a seeded sample
    of up to `sample` particles against all of them."""
    x = np.asarray(x, np.float64)
    pick = x if len(x) <= sample else x[np.random.default_rng(SEED).choice(len(x), sample, replace=False)]
    counts = np.zeros(len(pick), np.int64)
    for s in range(0, len(pick), 64):
        d = pick[s:s + 64, None, :] - x[None, :, :]
        counts[s:s + 64] = (np.einsum("ijk,ijk->ij", d, d) < h * h).sum(axis=1) - 1
    return float(counts.mean()), int(counts.max())




class PassTimer:
    """While active, the public pass functions of glsph.passes are wrapped. GL timer
    queries do not nest, so `trace()` first runs one step recording which pass calls
    which; afterwards only the leaves (passes that call no other pass) are timed, each
    in a GL timer query named after it, and a pass that only calls others is timed
    through them."""

    def __init__(self, ctx, fenced=False):
        self.ctx = ctx
        # fenced: each leaf by wall clock between two ctx.finish() instead of a timer query.
        # A deferred renderer (llvmpipe) runs queued draws when something waits on them, so
        # its timer queries can charge one pass for another's work; fencing cannot.
        self.fenced = fenced
        self.pool = []
        self.pending = []          # (name, query) of the current step
        self.stack = []
        self.parents = set()       # passes seen calling another pass
        self.tracing = False
        self.saved = {}

    def _wrap(self, name, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            if self.tracing or name in self.parents:
                if self.stack:
                    self.parents.add(self.stack[-1])
                self.stack.append(name)
                try:
                    return fn(*args, **kwargs)
                finally:
                    self.stack.pop()
            if self.fenced:
                self.ctx.finish()
                t0 = time.perf_counter()
                try:
                    return fn(*args, **kwargs)
                finally:
                    self.ctx.finish()
                    self.pending.append((name, 1e3 * (time.perf_counter() - t0)))
            query = self.pool.pop() if self.pool else self.ctx.query(time=True)
            try:
                with query:
                    return fn(*args, **kwargs)
            finally:
                self.pending.append((name, query))
        return timed

    def __enter__(self):
        import inspect
        for name, fn in vars(passes).items():
            if (inspect.isfunction(fn) and fn.__module__ == passes.__name__ and not name.startswith("_")
                    and name != "evaluate" and list(inspect.signature(fn).parameters)[:1] == ["pipe"]):
                self.saved[name] = fn
                setattr(passes, name, self._wrap(name, fn))
        return self

    def __exit__(self, *exc):
        for name, fn in self.saved.items():
            setattr(passes, name, fn)
        self.saved.clear()

    def trace(self, step):
        self.tracing = True
        try:
            step()
        finally:
            self.tracing = False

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


def time_simulation(sim, settings) -> dict:
    """Median wall-clock ms per step and median GL-timer ms per pass (settings: warmup,
    min_steps, max_steps, budget_s as in glsph.tools.bench.Settings)."""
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
    medians = {}
    for fenced in (False, True):
        per_pass = {}
        with PassTimer(ctx, fenced) as timer:
            timer.trace(lambda: sim.step(1))
            for _ in range(max(3, steps // 2)):
                sim.step(1)
                for name, ms in timer.collect().items():
                    per_pass.setdefault(name, []).append(ms)
        medians[fenced] = {name: statistics.median(v) for name, v in per_pass.items()}
    return {"ms_step": statistics.median(wall), "ms_step_min": min(wall), "steps_timed": steps,
            "passes": medians[False], "fenced": medians[True]}


