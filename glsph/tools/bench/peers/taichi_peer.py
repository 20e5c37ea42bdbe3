"""The model of peers/model.py in Taichi: a counting-sort neighbour grid of cells >= h,
rebuilt every step, the particles gathered in cell order for the neighbour sweeps, float32.

Written for this benchmark as a Taichi user would write it: one kernel per stage (bin,
prefix sum, scatter, gather, density, force, integrate), no precomputed neighbour lists, so
a step costs what a step of a moving liquid costs.
"""
from __future__ import annotations

import numpy as np

from .model import PeerModel

_ARCH = None


def init(device: str = "cpu", threads: int = 2) -> str:
    """ti.init once per process ("cpu" with `threads` threads, or "cuda"); the arch in use."""
    global _ARCH
    import taichi as ti
    if _ARCH is None:
        if device == "cuda":
            ti.init(arch=ti.cuda, default_fp=ti.f32, offline_cache=True, log_level=ti.WARN)
        else:
            ti.init(arch=ti.cpu, cpu_max_num_threads=threads, default_fp=ti.f32, offline_cache=True,
                    log_level=ti.WARN)
        _ARCH = device
    return _ARCH


def make(model: PeerModel, x, v, device="cpu", threads=2):
    init(device, threads)
    return _make_class()(model, x, v)


def _make_class():
    """The peer's class, defined on first use.

    Long: Taichi's kernels are methods of one data-oriented class, defined inside this function
    so that glsph imports without the optional extra (taichi is imported only here)."""
    import taichi as ti

    @ti.data_oriented
    class TaichiPeer:
        name = "taichi"

        def __init__(self, model: PeerModel, x, v):
            n = len(x)
            self.model, self.n = model, n
            self.G = model.cells
            self.ncell = self.G[0] * self.G[1] * self.G[2]
            self.edge = tuple(L / g for L, g in zip(model.domain, self.G))
            vec = ti.types.vector(3, ti.f32)
            self.x, self.v, self.a = (ti.Vector.field(3, ti.f32, n) for _ in range(3))
            self.xs, self.vs = ti.Vector.field(3, ti.f32, n), ti.Vector.field(3, ti.f32, n)
            self.rho_s, self.p_s = ti.field(ti.f32, n), ti.field(ti.f32, n)
            self.cell, self.order = ti.field(ti.i32, n), ti.field(ti.i32, n)
            self.count, self.cursor = ti.field(ti.i32, self.ncell), ti.field(ti.i32, self.ncell)
            self.start = ti.field(ti.i32, self.ncell + 1)
            self.vec = vec
            self.x.from_numpy(np.asarray(x, np.float32)[:, :3])
            self.v.from_numpy(np.asarray(v, np.float32)[:, :3])

        # ------------------------------------------------ the neighbour grid
        @ti.func
        def cell_of(self, p):
            c = ti.Vector([0, 0, 0])
            for a in ti.static(range(3)):
                c[a] = ti.min(ti.max(int(p[a] / self.edge[a]), 0), self.G[a] - 1)
            return c

        @ti.func
        def flat(self, c):
            return (c[0] * self.G[1] + c[1]) * self.G[2] + c[2]

        @ti.kernel
        def bin(self):
            for c in self.count:
                self.count[c] = 0
            for i in self.x:
                c = self.flat(self.cell_of(self.x[i]))
                self.cell[i] = c
                ti.atomic_add(self.count[c], 1)

        @ti.kernel
        def prefix(self):
            ti.loop_config(serialize=True)      # a few thousand cells at most: serial is cheapest
            for c in range(self.ncell):
                self.start[c + 1] = self.start[c] + self.count[c]
                self.cursor[c] = self.start[c]

        @ti.kernel
        def scatter(self):
            for i in self.x:
                self.order[ti.atomic_add(self.cursor[self.cell[i]], 1)] = i
            for k in self.order:
                self.xs[k] = self.x[self.order[k]]
                self.vs[k] = self.v[self.order[k]]

        # ------------------------------------------------ the model
        @ti.func
        def w_density(self, r2):
            out = 0.0
            if ti.static(self.model.density_kernel == 0):
                q = self.model.h * self.model.h - r2
                out = self.model.poly6 * q * q * q
            else:
                q = ti.sqrt(r2) / self.model.h
                out = self.model.wendland * (1.0 - q) ** 4 * (1.0 + 4.0 * q)
            return out

        @ti.func
        def grad_pressure(self, r2):
            """The radial factor of grad W_p (times r_vec)."""
            out = 0.0
            if ti.static(self.model.pressure_kernel == 0):
                r = ti.sqrt(r2)
                if r > 0:
                    out = self.model.spiky_grad * (self.model.h - r) ** 2 / r
            elif ti.static(self.model.pressure_kernel == 1):
                out = self.model.wendland_grad * (1.0 - ti.sqrt(r2) / self.model.h) ** 3
            else:
                out = self.model.poly6_grad * (self.model.h * self.model.h - r2) ** 2
            return out

        @ti.kernel
        def density(self):
            for k in self.xs:
                xi = self.xs[k]
                ci = self.cell_of(xi)
                rho = 0.0
                for o in ti.grouped(ti.ndrange((-1, 2), (-1, 2), (-1, 2))):
                    c = ci + o
                    if 0 <= c[0] < self.G[0] and 0 <= c[1] < self.G[1] and 0 <= c[2] < self.G[2]:
                        f = self.flat(c)
                        for kk in range(self.start[f], self.start[f + 1]):
                            d = xi - self.xs[kk]
                            r2 = d.dot(d)
                            if r2 < self.model.h * self.model.h:
                                rho += self.model.mass * self.w_density(r2)
                self.rho_s[k] = rho
                p = self.model.gas_constant * (rho - self.model.rest_density)
                if ti.static(self.model.clamp):
                    p = ti.max(p, 0.0)
                self.p_s[k] = p

        @ti.kernel
        def force(self):
            g = ti.Vector(self.model.gravity)
            for k in self.xs:
                xi, vi, pi, rhoi = self.xs[k], self.vs[k], self.p_s[k], self.rho_s[k]
                ci = self.cell_of(xi)
                fp = ti.Vector([0.0, 0.0, 0.0])
                fv = ti.Vector([0.0, 0.0, 0.0])
                for o in ti.grouped(ti.ndrange((-1, 2), (-1, 2), (-1, 2))):
                    c = ci + o
                    if 0 <= c[0] < self.G[0] and 0 <= c[1] < self.G[1] and 0 <= c[2] < self.G[2]:
                        f = self.flat(c)
                        for kk in range(self.start[f], self.start[f + 1]):
                            d = xi - self.xs[kk]
                            r2 = d.dot(d)
                            if r2 < self.model.h * self.model.h:
                                rhoj = self.rho_s[kk]
                                fp += (-self.model.mass * (pi + self.p_s[kk]) / (2.0 * rhoj) * self.grad_pressure(r2)) * d
                                fv += (self.model.viscosity * self.model.mass * self.model.visc_lapl * (self.model.h - ti.sqrt(r2)) / rhoj) * \
                                    (self.vs[kk] - vi)
                self.a[self.order[k]] = (fp + fv) / rhoi + g

        @ti.kernel
        def integrate(self):
            for i in self.x:
                v = self.v[i] + self.model.dt * self.a[i]
                x = self.x[i] + self.model.dt * v
                for a in ti.static(range(3)):
                    if x[a] < 0.0:
                        x[a] = 0.0
                        if v[a] < 0.0:
                            v[a] = -self.model.restitution * v[a]
                    if x[a] > self.model.domain[a]:
                        x[a] = self.model.domain[a]
                        if v[a] > 0.0:
                            v[a] = -self.model.restitution * v[a]
                self.x[i], self.v[i] = x, v

        # ------------------------------------------------ the peer's interface
        def step(self):
            self.bin()
            self.prefix()
            self.scatter()
            self.density()
            self.force()
            self.integrate()

        def sync(self):
            ti.sync()

        def read(self):
            """(x, v) as float64 numpy."""
            return self.x.to_numpy().astype(np.float64), self.v.to_numpy().astype(np.float64)

    return TaichiPeer
