"""Particle files for other tools: binary PLY (Blender, MeshLab, ParaView) and
legacy VTK POLYDATA (ParaView, VisIt), written by hand.

Both formats are a short text header and raw arrays, so numpy writes them in a
few lines; a library (plyfile, meshio, pyvista) would add a dependency for no
gain. Only alive particles are written, with position, velocity and density.
PLY is binary little-endian; legacy VTK binary is big-endian by definition.
Each file is written atomically (glsph.model.files.write_atomic).
"""
from __future__ import annotations

import numpy as np

from ..model.errors import ParameterError
from ..model.files import write_atomic

FORMATS = ("ply", "vtk")
PLY_FIELDS = ("x", "y", "z", "vx", "vy", "vz", "density")


def _alive_columns(particles: dict):
    alive = np.asarray(particles["alive"], bool)
    position = np.asarray(particles["position"], np.float32)[alive]
    velocity = np.asarray(particles["velocity"], np.float32)[alive]
    density = np.asarray(particles["density"], np.float32)[alive]
    return position, velocity, density


def write_ply(path, particles: dict, comment: str = "glsph particles"):
    position, velocity, density = _alive_columns(particles)
    header = ["ply", "format binary_little_endian 1.0", f"comment {comment}",
              f"element vertex {len(position)}"]
    header += [f"property float {name}" for name in PLY_FIELDS] + ["end_header"]
    body = np.column_stack([position, velocity, density]).astype("<f4")
    write_atomic(path, ("\n".join(header) + "\n").encode("ascii") + body.tobytes())


def write_vtk(path, particles: dict, title: str = "glsph particles"):
    position, velocity, density = _alive_columns(particles)
    n = len(position)
    # every point is also a vertex cell, so ParaView shows the points without a filter
    cells = np.column_stack([np.ones(n, np.int32), np.arange(n, dtype=np.int32)]).astype(">i4")
    parts = [
        f"# vtk DataFile Version 3.0\n{title[:255]}\nBINARY\nDATASET POLYDATA\nPOINTS {n} float\n".encode(),
        position.astype(">f4").tobytes(),
        f"\nVERTICES {n} {2 * n}\n".encode(), cells.tobytes(),
        f"\nPOINT_DATA {n}\nVECTORS velocity float\n".encode(), velocity.astype(">f4").tobytes(),
        b"\nSCALARS density float 1\nLOOKUP_TABLE default\n", density.astype(">f4").tobytes(), b"\n",
    ]
    write_atomic(path, b"".join(parts))


WRITERS = {"ply": write_ply, "vtk": write_vtk}


def write(fmt: str, path, particles: dict, comment: str):
    if fmt not in WRITERS:
        raise ParameterError(f"export format {fmt!r} must be one of {', '.join(FORMATS)}")
    WRITERS[fmt](path, particles, comment)
