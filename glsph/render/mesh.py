"""The mesh style: the liquid's surface mesh (glsph.mesh) drawn as triangles.

Where the screen-space surface (surface.py) reconstructs only the layer the
camera sees, the mesh is the whole closed surface from the field the PLY
export writes, so what is drawn is what Blender or ParaView get. Each frame
uploads the mesh into buffers that grow as needed and draws it once, opaque
and depth-tested, with the water colours of the surface style.
"""
from __future__ import annotations

import moderngl
import numpy as np

from ..gpu.shaders import set_uniforms
from .programs import load

WATER = dict(water_color=(0.16, 0.42, 0.72), sky_horizon=(0.85, 0.9, 0.95), sky_zenith=(0.35, 0.55, 0.85))


class LiquidMesh:
    def __init__(self, ctx, cache: dict, **shared):
        self.ctx = ctx
        self.program = load(ctx, "render_mesh.vert", "render_liquid_mesh.frag", cache)
        set_uniforms(self.program, **shared, **WATER)
        self._vertices = self._indices = self._vao = None

    def _upload(self, rows: np.ndarray, faces: np.ndarray):
        data, index = rows.tobytes(), faces.tobytes()
        if self._vertices is None or self._vertices.size < len(data) or self._indices.size < len(index):
            self.release()
            self._vertices = self.ctx.buffer(reserve=max(len(data), 1 << 16))
            self._indices = self.ctx.buffer(reserve=max(len(index), 1 << 16))
            self._vao = self.ctx.vertex_array(self.program, [(self._vertices, "3f 3f", "in_position", "in_normal")],
                                              index_buffer=self._indices, index_element_size=4)
        self._vertices.write(data)
        self._indices.write(index)

    def draw(self, vertices, faces, normals):
        if not len(faces):
            return
        rows = np.ascontiguousarray(np.column_stack([vertices, normals]), dtype=np.float32)
        self._upload(rows, np.ascontiguousarray(faces, dtype=np.uint32))
        self.ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.cull_face = "back"      # closed and wound outwards: back faces are hidden anyway
        self._vao.render(moderngl.TRIANGLES, vertices=3 * len(faces))

    def release(self):
        for obj in (self._vao, self._vertices, self._indices):
            if obj is not None:
                obj.release()
        self._vertices = self._indices = self._vao = None
