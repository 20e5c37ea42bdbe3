"""The sampling stencils' 1-D weights as CONVENTIONS.md 'Sampling' defines them, for the CPU's
users (the grid twin's sampling, the splat filter's table); the shaders have their own copy in
glsl/common.glsl.

Keys' six-point cubic convolution ("cubic6") is one cubic per piece of the distance s from a
node: s < 1, 1 <= s < 2, 2 <= s < 3 (highest power first). It reproduces cubics, so a field
is read to dx^4.
"""
from __future__ import annotations

import numpy as np

KEYS_PIECES = (np.array([4 / 3, -7 / 3, 0.0, 1.0]), np.array([-7 / 12, 3.0, -59 / 12, 2.5]),
               np.array([1 / 12, -2 / 3, 7 / 4, -1.5]))


def keys(s):
    """Keys' six-point kernel u(s) at distances s (cells, any sign), 0 from |s| = 3 on."""
    s = np.abs(np.asarray(s, dtype=np.float64))
    piece = np.minimum(s, 2.999999).astype(int)
    out = np.select([piece == k for k in range(3)], [np.polyval(c, s) for c in KEYS_PIECES])
    return np.where(s < 3.0, out, 0.0)


def keys_slope(s):
    """du/ds at distances s (cells, any sign)."""
    s = np.asarray(s, dtype=np.float64)
    a = np.abs(s)
    piece = np.minimum(a, 2.999999).astype(int)
    out = np.select([piece == k for k in range(3)], [np.polyval(np.polyder(c), a) for c in KEYS_PIECES])
    return np.where(a < 3.0, np.sign(s) * out, 0.0)
