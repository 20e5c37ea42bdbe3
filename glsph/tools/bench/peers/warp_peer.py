"""The model of peers/model.py in NVIDIA Warp: Warp's own hash grid (wp.HashGrid, cells of
edge h, rebuilt every step) for the neighbours, float32, the sweeps in the grid's cell order.

Written for this benchmark as a Warp user would write it: one kernel for the density, one for
the forces, one to integrate and collide.
"""
from __future__ import annotations

import numpy as np

from .model import PeerModel

_KERNELS = None


def init(device="cpu"):
    import warp as wp
    wp.config.quiet = True
    wp.init()
    return device


def _kernels():
    """The three kernels and their two kernel functions, compiled on first use.

    Long: defined inside this function so that glsph imports without the optional extra
    (warp is imported only here); one place, as the module's one model."""
    global _KERNELS
    if _KERNELS is not None:
        return _KERNELS
    import warp as wp

    @wp.func
    def w_density(r2: float, h: float, poly6: float, wendland: float, kind: int):
        if kind == 0:
            q = h * h - r2
            return poly6 * q * q * q
        q = wp.sqrt(r2) / h
        return wendland * wp.pow(1.0 - q, 4.0) * (1.0 + 4.0 * q)

    @wp.func
    def grad_pressure(r2: float, h: float, spiky: float, wendland: float, poly6: float, kind: int):
        if kind == 0:
            r = wp.sqrt(r2)
            if r > 0.0:
                return spiky * (h - r) * (h - r) / r
            return 0.0
        if kind == 1:
            q = 1.0 - wp.sqrt(r2) / h
            return wendland * q * q * q
        q = h * h - r2
        return poly6 * q * q

    @wp.kernel
    def density(grid: wp.uint64, x: wp.array(dtype=wp.vec3), rho: wp.array(dtype=float),
                p: wp.array(dtype=float), h: float, mass: float, poly6: float, wendland: float, kind: int,
                k_gas: float, rho0: float, clamp: int):
        i = wp.hash_grid_point_id(grid, wp.tid())
        xi = x[i]
        s = float(0.0)
        for j in wp.hash_grid_query(grid, xi, h):
            d = xi - x[j]
            r2 = wp.dot(d, d)
            if r2 < h * h:
                s += mass * w_density(r2, h, poly6, wendland, kind)
        rho[i] = s
        pi = k_gas * (s - rho0)
        if clamp == 1:
            pi = wp.max(pi, 0.0)
        p[i] = pi

    @wp.kernel
    def force(grid: wp.uint64, x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3),
              rho: wp.array(dtype=float), p: wp.array(dtype=float), a: wp.array(dtype=wp.vec3),
              h: float, mass: float, mu: float, visc: float, spiky: float, wendland: float, poly6: float,
              kind: int, g: wp.vec3):
        i = wp.hash_grid_point_id(grid, wp.tid())
        xi, vi, pi = x[i], v[i], p[i]
        fp = wp.vec3()
        fv = wp.vec3()
        for j in wp.hash_grid_query(grid, xi, h):
            d = xi - x[j]
            r2 = wp.dot(d, d)
            if r2 < h * h:
                fp += (-mass * (pi + p[j]) / (2.0 * rho[j]) * grad_pressure(r2, h, spiky, wendland, poly6, kind)) * d
                fv += (mu * mass * visc * (h - wp.sqrt(r2)) / rho[j]) * (v[j] - vi)
        a[i] = (fp + fv) / rho[i] + g

    @wp.kernel
    def integrate(x: wp.array(dtype=wp.vec3), v: wp.array(dtype=wp.vec3), a: wp.array(dtype=wp.vec3),
                  dt: float, e: float, box: wp.vec3):
        i = wp.tid()
        vn = v[i] + dt * a[i]
        xn = x[i] + dt * vn
        for c in range(3):
            if xn[c] < 0.0:
                xn[c] = 0.0
                if vn[c] < 0.0:
                    vn[c] = -e * vn[c]
            if xn[c] > box[c]:
                xn[c] = box[c]
                if vn[c] > 0.0:
                    vn[c] = -e * vn[c]
        x[i] = xn
        v[i] = vn

    _KERNELS = (density, force, integrate)
    return _KERNELS


class WarpPeer:
    name = "warp"

    def __init__(self, model: PeerModel, x, v, device="cpu"):
        import warp as wp
        init(device)
        self.wp, self.model, self.device, self.n = wp, model, device, len(x)
        self.kernels = _kernels()
        self.x = wp.array(np.asarray(x, np.float32)[:, :3], dtype=wp.vec3, device=device)
        self.v = wp.array(np.asarray(v, np.float32)[:, :3], dtype=wp.vec3, device=device)
        self.a = wp.zeros(self.n, dtype=wp.vec3, device=device)
        self.rho = wp.zeros(self.n, dtype=float, device=device)
        self.p = wp.zeros(self.n, dtype=float, device=device)
        dims = [max(1, int(np.ceil(L / model.h))) for L in model.domain]
        self.grid = wp.HashGrid(*dims, device=device)

    def step(self):
        wp, m = self.wp, self.model
        density, force, integrate = self.kernels
        self.grid.build(self.x, m.h)
        wp.launch(density, self.n, device=self.device,
                  inputs=[self.grid.id, self.x, self.rho, self.p, m.h, m.mass, m.poly6, m.wendland,
                          m.density_kernel, m.gas_constant, m.rest_density, m.clamp])
        wp.launch(force, self.n, device=self.device,
                  inputs=[self.grid.id, self.x, self.v, self.rho, self.p, self.a, m.h, m.mass, m.viscosity,
                          m.visc_lapl, m.spiky_grad, m.wendland_grad, m.poly6_grad, m.pressure_kernel,
                          wp.vec3(*m.gravity)])
        wp.launch(integrate, self.n, device=self.device,
                  inputs=[self.x, self.v, self.a, m.dt, m.restitution, wp.vec3(*m.domain)])

    def sync(self):
        self.wp.synchronize_device(self.device)

    def read(self):
        return self.x.numpy().astype(np.float64), self.v.numpy().astype(np.float64)


def make(model: PeerModel, x, v, device="cpu", threads=2):
    return WarpPeer(model, x, v, device)
