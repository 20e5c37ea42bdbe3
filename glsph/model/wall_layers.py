"""`wall_layers`: the box's solid as the liquid's own lattice layers, not a continuum.

The wall field's D_w integrates the density kernel over the solid exactly, while
the liquid's own sum through the depth is a midpoint rule over its layers: a
lattice standing half a spacing off a face then reads its first layer 3.2% over
its interior (Wendland C2 at h = 2.4 spacings, by the direct sums), and a liquid
at rest thins out next to the wall and stands nearer to it. Taken as layers at
-(k + 1/2) s beyond the face, each smeared evenly over its plane, the solid is
the same midpoint rule as the liquid, and the lattice reads at the face what it
reads inside, to the in-plane lattice's error (tests/model/test_wall_layers.py).
"""
from __future__ import annotations

import numpy as np

from .kernels import cumulative_trapezoid, kernel_constants, plane_integral


def layer_profile(params, d, samples=20001):
    """Delta D(d): the solid beyond a box face as planes at -(k + 1/2) s (s = (m / rho_0)^(1/3))
    less the solid's continuum integral, at signed distances d from the face (d > 0 in the
    liquid); 0 for d >= h."""
    kc, h, rho0 = kernel_constants(params.h), params.h, params.rest_density
    s = (params.mass / rho0) ** (1.0 / 3.0)
    u = np.linspace(0.0, h, samples)
    plane = plane_integral(params.density_kernel, kc, h, u)
    w1 = lambda z: np.interp(np.abs(z), u, plane, right=0.0)          # noqa: E731
    d = np.asarray(d, dtype=float)
    layers = rho0 * s * sum(w1(d + (k + 0.5) * s) for k in range(int(np.ceil((h - d.min()) / s)) + 1))
    # the continuum: rho_0 int_d^inf w1(|z|) dz, which is f(d) for d >= 0 and rho_0 - f(-d) below
    tail = rho0 * cumulative_trapezoid(plane, u)
    f = lambda z: tail[-1] - np.interp(z, u, tail)                   # noqa: E731
    continuum = np.where(d >= 0, f(np.clip(d, 0, h)), rho0 - f(np.clip(-d, 0, h)))
    return layers - continuum


def _tables(params):
    """layer_profile and its slope tabulated from a margin cell's depth beyond a face to h."""
    reach = params.h + (params.field_margin + 1) * params.dx
    dd = np.linspace(-reach, params.h, 2001)
    prof = layer_profile(params, dd)
    return dd, prof, np.gradient(prof, dd)


def layer_correction(params, out, centres):
    """Add layer_profile's Delta D to D_w (out[..., 3]) and its gradient to G (out[..., 0:3])
    at every cell, for each of the box's six faces along its normal (an edge or a corner
    gets the sum of its faces')."""
    dd, prof, slope = _tables(params)
    shape = out.shape[:3]
    for axis, L in enumerate(params.domain):
        for d, sign in ((centres[:, axis], 1.0), (L - centres[:, axis], -1.0)):
            out[..., 3] += np.interp(d, dd, prof, right=0.0).reshape(shape)
            out[..., axis] += sign * np.interp(d, dd, slope, right=0.0).reshape(shape)


def obstacle_layers(params, signed, normal) -> np.ndarray:
    """(N, 5) the same correction for an obstacle's nearest face: Delta D at the signed
    distances (N,) from it (negative inside the solid) and its gradient along the face's
    outward normals (N, 3), in obstacle_field's columns (G, D_w, L_w)."""
    dd, prof, slope = _tables(params)
    out = np.zeros((len(signed), 5))
    out[:, :3] = np.interp(signed, dd, slope, right=0.0)[:, None] * normal
    out[:, 3] = np.interp(signed, dd, prof, right=0.0)
    return out
