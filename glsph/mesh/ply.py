"""The surface mesh as binary little-endian PLY: vertices with normals, triangles.

Blender, MeshLab, ParaView, meshio, trimesh and VTK read it. The header is a
few lines of text and the body two raw arrays, so numpy writes it directly;
the file appears whole or not at all (glsph.model.files.write_atomic).
"""
from __future__ import annotations

import numpy as np

from ..model.files import write_atomic

VERTEX = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")])
FACE = np.dtype([("count", "u1"), ("index", "<i4", (3,))])      # packed: 13 bytes a face


def mesh_ply_bytes(vertices, faces, normals, comment: str = "glsph surface") -> bytes:
    vertices, faces, normals = (np.asarray(a) for a in (vertices, faces, normals))
    comment = " ".join(str(comment).split())     # one header line
    header = ["ply", "format binary_little_endian 1.0", f"comment {comment}",
              f"element vertex {len(vertices)}"]
    header += [f"property float {name}" for name in VERTEX.names]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    body_v = np.empty(len(vertices), VERTEX)
    for axis, name in enumerate("xyz"):
        body_v[name] = vertices[:, axis]
        body_v["n" + name] = normals[:, axis]
    body_f = np.empty(len(faces), FACE)
    body_f["count"] = 3
    body_f["index"] = faces
    return ("\n".join(header) + "\n").encode("ascii") + body_v.tobytes() + body_f.tobytes()


def write_mesh_ply(path, vertices, faces, normals, comment: str = "glsph surface"):
    write_atomic(path, mesh_ply_bytes(vertices, faces, normals, comment))
