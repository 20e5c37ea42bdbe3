"""Extraction by scikit-image's marching cubes, where that optional extra is installed.

`pip install glsph[mesh]`. Over the cup render it extracts 2.5x faster than
tetra.py's numpy marching tetrahedra and makes a third of the triangles (a
cube's surface in at most five triangles where the six tetrahedra may need
twelve) for the same enclosed volume; README "Surface mesh export" has the
numbers. Its
Lewiner variant resolves the ambiguous cube faces consistently, so the surface
is closed where the grid's outer layer lies below the level, as tetra.py makes
sure for both.
"""
from __future__ import annotations

import numpy as np

from ..model.errors import ParameterError


def available() -> bool:
    try:
        import skimage.measure  # noqa: F401
    except ImportError:
        return False
    return True


def extract_skimage(field: np.ndarray, level: float, origin, cell: float):
    """As tetra.extract: float32 vertices (V, 3), int32 faces (F, 3) counter-clockwise
    seen from outside, float32 unit normals (V, 3) from the field's gradient."""
    from skimage.measure import marching_cubes
    if not level > 0.0:
        raise ParameterError(f"mesh level = {level!r} must be > 0: the field is 0 outside the liquid")
    f = np.array(field, np.float32)
    f[[0, -1]] = f[:, [0, -1]] = f[:, :, [0, -1]] = 0.0     # below the level: the surface closes
    if not (f > level).any():
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros((0, 3), np.float32)
    # (i, j, k) axis order, so vertex coordinates come out as (x, y, z)
    vertices, faces, normals, _ = marching_cubes(np.ascontiguousarray(f.transpose(2, 1, 0)), level,
                                                 spacing=(cell, cell, cell), gradient_direction="descent",
                                                 allow_degenerate=False)
    vertices = vertices + np.asarray(origin) + 0.5 * cell
    # its winding is clockwise seen along the descent normals: reverse it
    return vertices.astype(np.float32), np.ascontiguousarray(faces[:, ::-1], dtype=np.int32), normals.astype(np.float32)
