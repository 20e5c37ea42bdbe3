"""The CPU baseline: Müller's SPH step in plain numpy, float64, with a cell list.

This is what a user would write without a GPU pipeline, made as fast as plain
numpy allows, so that `glsph bench` can report glsph's speed as a ratio to it
on the same particle states. It computes exactly the direct sums of
`glsph.reference.oracle.evaluate` (CONVENTIONS.md's kernels, same keys, same conventions:
self pair included, pairs at r >= h skipped, grad W_spiky(0) = 0 (or Wendland's gradient, as Params.pressure_kernel says),
`clamp_pressure` honoured) but finds the neighbours with a cell list instead
of looking at all N^2 pairs (the kernels, the pressure law, the surface force
and the packing of the results are the oracle's own, glsph/reference/sph.py):

- cells of edge h/2; particles sorted by cell key (x major, z minor), so the
  five cells (cx + a, cy + b, cz - 2 .. cz + 2) are one contiguous run of the
  sorted array: the 125 cells that can hold a neighbour are 25 runs;
- each pair is visited once (i < j in sorted order): the particle's own run
  from i + 1, and the 12 runs with (a, b) after (0, 0) in (a, b) order; both
  ends of a pair are accumulated with np.bincount;
- the candidate pairs are expanded with np.repeat in chunks of particles
  (bounded memory), coordinates gathered per axis (1-D takes are several times
  faster than rows of an (N, 3) array), filtered by r < h, and kept for the
  force sweep when they fit in memory (otherwise regenerated).

Cells of edge h (27 cells, 5 runs) or h/3 were within the noise of h/2
on the 2 cores here.

`step` adds symplectic Euler or Verlet, emission and collisions by calling
`glsph.reference.motion.integrate` (the oracle's), so a baseline step is the same step as the GPU's,
with exact neighbour sums and the neighbour search redone every step.
"""
from __future__ import annotations

import numpy as np

from ..model.kernels import kernel_constants
from .motion import integrate
from .sampling import sample
from .solid import solid_force
from .sph import (alive_mask, density_kernel, grad_poly6, grad_pressure, lapl_poly6, lapl_visc, pack, pair_pressure,
                  pressure, short_range, surface, wall_forces, xyz)

CANDIDATE_BUDGET = 4_000_000     # candidate pairs expanded at once (~200 MB of temporaries)
KEEP_BUDGET = 30_000_000         # pairs kept between the density and the force sweep (~1.4 GB)
SPLIT = 2                        # cells of edge h / SPLIT


class CellList:
    """Particles sorted by cell; `chunks()` yields the pairs i < j with r < h.

    With cells of edge h/k, a neighbour of a particle in cell (cx, cy, cz) lies in
    cells cx - k .. cx + k (and so on), and (cx + a, cy + b, cz - k .. cz + k) is one
    run [lo, hi) of the sorted particles."""

    def __init__(self, x, h, split=None):
        x = np.asarray(x, dtype=np.float64)
        k = split or SPLIT
        cell = np.floor(x * (k / h)).astype(np.int64)
        cell -= cell.min(axis=0) - k          # k empty layers of cells around: no bounds checks
        dims = cell.max(axis=0) + k + 1
        key = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
        self.order = np.argsort(key, kind="stable")
        self.xs = [np.ascontiguousarray(x[self.order, a]) for a in range(3)]
        self.h = h
        key = key[self.order]
        start = np.zeros(int(np.prod(dims)) + 1, dtype=np.int64)
        np.cumsum(np.bincount(key, minlength=int(np.prod(dims))), out=start[1:])
        n = len(x)
        lo = [np.arange(1, n + 1)]                # own run: after i, to the end of cell cz + k
        hi = [start[key + k + 1]]
        for a in range(0, k + 1):
            for b in range(-k, k + 1):
                if a == 0 and b <= 0:
                    continue
                base = key + (a * dims[1] + b) * dims[2]
                lo.append(start[base - k])
                hi.append(start[base + k + 1])
        self.lo = np.stack(lo, axis=1)            # (n, runs)
        self.hi = np.maximum(np.stack(hi, axis=1), self.lo)
        self.count = self.hi - self.lo
        self.total = int(self.count.sum())        # candidate pairs

    def chunks(self):
        """(i, j, d, r2) per chunk of particles, in sorted indices, for the pairs i < j with
        r < h: d = (dx, dy, dz) of x_i - x_j as three arrays, r2 = |x_i - x_j|^2."""
        per = self.count.sum(axis=1)
        cum = np.cumsum(per)
        edges = [0]
        while edges[-1] < len(per):   # chunks of about CANDIDATE_BUDGET candidates, at least one particle
            done = cum[edges[-1] - 1] if edges[-1] else 0
            edges.append(max(int(np.searchsorted(cum, done + CANDIDATE_BUDGET, side="right")), edges[-1] + 1))
        h2 = self.h * self.h
        for s, e in zip(edges[:-1], edges[1:]):
            cnt = self.count[s:e].reshape(-1)
            total = int(cnt.sum())
            if not total:
                continue
            first = np.cumsum(cnt) - cnt
            j = np.repeat(self.lo[s:e].reshape(-1) - first, cnt) + np.arange(total)
            r2 = np.zeros(total)
            d = []
            for a in range(3):            # 1-D gathers: several times faster than x[j] of (n, 3)
                da = np.repeat(self.xs[a][s:e], per[s:e]) - self.xs[a].take(j)
                r2 += da * da
                d.append(da)
            keep = np.flatnonzero(r2 < h2)
            i = np.repeat(np.arange(s, e), per[s:e]).take(keep)
            yield i, j.take(keep), [da.take(keep) for da in d], r2.take(keep)


def _both(i, j, wi, wj, n):
    """Per-particle sums: wi added to particle i, wj to particle j, for every pair."""
    return np.bincount(i, weights=wi, minlength=n) + np.bincount(j, weights=wj, minlength=n)


def evaluate(positions, velocities, params, alive=None, walls=None):
    """Müller 2003 with a cell list; the same terms and keys as `glsph.reference.oracle.evaluate`,
    `walls` included (the static wall field of glsph.model.walls, sampled at the particles)."""
    alive = alive_mask(alive, positions)
    x, v = xyz(positions)[alive], xyz(velocities)[alive]
    n, m, h = len(x), params.mass, params.h
    kc = kernel_constants(h)
    cells = CellList(x, h)
    vs = [np.ascontiguousarray(v[cells.order, a]) for a in range(3)]
    kept = [] if cells.total <= KEEP_BUDGET else None

    w_rho = density_kernel(params)[0]
    rho = np.full(n, m * w_rho(kc, 0.0))                    # the self term
    for i, j, d, r2 in cells.chunks():
        w = m * w_rho(kc, r2)
        rho += _both(i, j, w, w, n)
        if kept is not None:
            kept.append((i, j, d, r2))
    xs = np.stack(cells.xs, axis=1)                          # positions in cell order
    if walls is not None:
        rho += sample(walls[..., 3], xs, params)
    p = pressure(rho, params)
    inv = 1.0 / rho

    fp, fv, cn = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    surf = params.surface_tension > 0
    grad_p, rep = grad_pressure(params), short_range(params)
    cl = m * inv * lapl_poly6(kc, 0.0) if surf else None      # the self term
    for i, j, d, r2 in (kept if kept is not None else cells.chunks()):
        r = np.sqrt(r2)
        ri, rj = inv.take(i), inv.take(j)
        # pressure: A = -m p_ij grad W_p(r_ij); i gets A/rho_j, j gets -A/rho_i
        s = -m * pair_pressure(p.take(i), p.take(j), rep, kc, r2) * grad_p(kc, r)
        lv = params.viscosity * m * lapl_visc(kc, r)
        for a in range(3):
            A = s * d[a]
            fp[:, a] += _both(i, j, A * rj, -A * ri, n)
            dv = lv * (vs[a].take(j) - vs[a].take(i))
            fv[:, a] += _both(i, j, dv * rj, -dv * ri, n)
        if surf:
            g = m * grad_poly6(kc, r2)
            for a in range(3):
                G = g * d[a]
                cn[:, a] += _both(i, j, G * rj, -G * ri, n)
            lc = m * lapl_poly6(kc, r2)
            cl += _both(i, j, lc * rj, lc * ri, n)

    if walls is not None:
        wf, wv = wall_forces(walls, xs, np.stack(vs, axis=1), rho, params)
        fp, fv = fp + wf, fv + wv
        if params.wall_force == "solid":     # the cells' density: exact sums at their centres
            fp = fp + solid_force(None, walls, xs, rho, params)
    fs = surface(cn, cl, params)
    back = np.empty(n, dtype=np.int64)                        # from cell order back to particle order
    back[cells.order] = np.arange(n)
    return pack(alive, rho[back], fp[back], fv[back], fs[back], params)


def neighbour_counts(positions, h, alive=None):
    """Neighbours within r < h of each alive particle (itself not counted)."""
    alive = alive_mask(alive, positions)
    x = np.asarray(positions, dtype=np.float64)[alive, :3]
    cells = CellList(x, h)
    count = np.zeros(len(x), dtype=np.int64)
    for i, j, _, _ in cells.chunks():
        count += np.bincount(i, minlength=len(x)) + np.bincount(j, minlength=len(x))
    out = np.empty_like(count)
    out[cells.order] = count                      # back from cell order to particle order
    return out


def step(positions, velocities, alive, params, obstacles=(), prev_positions=None, time=0.0,
         emit_times=None, walls=None):
    """One step: cell-list forces, then `glsph.reference.motion.integrate` (same integrator, emission,
    collisions). Returns dict(position, velocity, alive, density) like `oracle.step`."""
    alive = alive_mask(alive, positions)
    ev = evaluate(positions, velocities, params, alive=alive, walls=walls)
    x, v, new_alive = integrate(positions, velocities, alive, ev["acceleration"], params,
                                obstacles, prev_positions, time, emit_times)
    return dict(position=x, velocity=v, alive=new_alive, density=ev["density"])
