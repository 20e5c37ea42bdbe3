"""The floor and the obstacles as triangle meshes, drawn around the liquid.

Each Annulus (glsph/model/obstacles.py) becomes a closed mesh: outer wall, inner wall
(when r_in > 0), top and bottom rings, every face wound counter-clockwise seen
from outside the solid. Closed and consistently wound, the cup can be drawn as
glass in two culled passes (inner faces, then outer faces) with no sorting. The
floor is a large quad a hair below y = 0, so a cup standing on y = 0 does not
z-fight with it.
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from ..gpu.shaders import set_uniforms
from .programs import load

SEGMENTS = 64           # around the axis: smooth silhouettes at 640x480, ~1k triangles a cup
FLOOR_EXTENT = 4.0      # floor half-size in domain sizes: reaches the fog before its edge shows


def annulus_triangles(annulus, segments: int = SEGMENTS) -> np.ndarray:
    """(T*3, 6) float32 rows x y z nx ny nz of the annulus' closed surface."""
    cx, cz = annulus.center
    angles = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    cos, sin = np.cos(angles), np.sin(angles)
    tris = []

    def point(r, y, k):
        return (cx + r * cos[k], y, cz + r * sin[k])

    def quad(a, b, c, d, normal_a, normal_b):
        # a-b on one edge of the strip, c-d on the other (same angles); normals per angle
        tris.append(((a, normal_a), (b, normal_b), (d, normal_b)))
        tris.append(((a, normal_a), (d, normal_b), (c, normal_a)))

    for k in range(segments):
        radial_a = (cos[k], 0.0, sin[k])
        radial_b = (cos[k + 1], 0.0, sin[k + 1])
        quad(point(annulus.r_out, annulus.y0, k), point(annulus.r_out, annulus.y0, k + 1),
             point(annulus.r_out, annulus.y1, k), point(annulus.r_out, annulus.y1, k + 1), radial_a, radial_b)
        if annulus.r_in > 0:
            inward_a, inward_b = tuple(-c for c in radial_a), tuple(-c for c in radial_b)
            quad(point(annulus.r_in, annulus.y0, k), point(annulus.r_in, annulus.y0, k + 1),
                 point(annulus.r_in, annulus.y1, k), point(annulus.r_in, annulus.y1, k + 1), inward_a, inward_b)
        for y, normal in ((annulus.y1, (0.0, 1.0, 0.0)), (annulus.y0, (0.0, -1.0, 0.0))):
            quad(point(annulus.r_in, y, k), point(annulus.r_in, y, k + 1),
                 point(annulus.r_out, y, k), point(annulus.r_out, y, k + 1), normal, normal)
    return _outward(tris)


def floor_triangles(domain) -> np.ndarray:
    lx, ly, lz = domain
    half = FLOOR_EXTENT * max(domain)
    y = -1e-3 * ly
    corners = [(0.5 * lx + sx * half, y, 0.5 * lz + sz * half) for sx, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    up = (0.0, 1.0, 0.0)
    tris = [((corners[0], up), (corners[1], up), (corners[2], up)),
            ((corners[0], up), (corners[2], up), (corners[3], up))]
    return _outward(tris)


def _outward(tris) -> np.ndarray:
    """Rows of the triangles, each wound counter-clockwise around its vertex normals."""
    rows = []
    for tri in tris:
        (a, na), (b, nb), (c, nc) = tri
        face = np.cross(np.subtract(b, a), np.subtract(c, a))
        if np.dot(face, np.add(np.add(na, nb), nc)) < 0:
            tri = (tri[0], tri[2], tri[1])
        rows.extend(p + n for p, n in tri)
    return np.asarray(rows, dtype=np.float32)


class Scenery:
    """Floor and obstacle meshes with their two programs."""

    def __init__(self, ctx, obstacles, domain, cache: dict, **shared):
        self.ctx = ctx
        self.floor_program = load(ctx, "render_mesh.vert", "render_floor.frag", cache)
        self.glass_program = load(ctx, "render_mesh.vert", "render_glass.frag", cache)
        size = max(domain)
        set_uniforms(self.floor_program, **shared, tile=0.1 * size,
                     floor_light=(0.78, 0.78, 0.76), floor_dark=(0.62, 0.62, 0.62),
                     fade_center=(0.5 * domain[0], 0.5 * domain[2]), fade_radii=(0.9 * size, 2.5 * size))
        set_uniforms(self.glass_program, **shared, glass_color=(0.75, 0.85, 0.95), glass_alpha=(0.12, 0.6))
        self._buffers = []
        self.floor = self._vertex_array(self.floor_program, floor_triangles(domain))
        cups = [annulus_triangles(a) for a in obstacles]
        self.glass = self._vertex_array(self.glass_program, np.concatenate(cups)) if cups else None

    def _vertex_array(self, program, rows):
        buffer = self.ctx.buffer(rows.tobytes())
        self._buffers.append(buffer)
        return self.ctx.vertex_array(program, [(buffer, "3f 3f", "in_position", "in_normal")])

    def draw_floor(self):
        self.ctx.enable_only(moderngl.DEPTH_TEST)
        self.floor.render(moderngl.TRIANGLES)

    def draw_glass(self, fbo):
        """Over whatever is in fbo: far faces first, then near faces, depth-tested, not
        written, so liquid inside the cup shows through the near wall."""
        if self.glass is None:
            return
        ctx = self.ctx
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        fbo.depth_mask = False
        for culled in ("front", "back"):
            ctx.cull_face = culled
            self.glass.render(moderngl.TRIANGLES)
        fbo.depth_mask = True
        ctx.cull_face = "back"

    def release(self):
        for obj in [self.floor, self.glass, *self._buffers]:
            if obj is not None:
                obj.release()
