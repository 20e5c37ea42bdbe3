"""The surface field pass: a smoothed indicator of the liquid splatted on the GPU.

    c(x) = sum_j V_j W(|x - P_j|, r_s),   W = 315 / (64 pi r_s^3) (1 - |r|^2 / r_s^2)^3

W is the poly6 shape with its own support r_s, normalised to unit integral,
so c is 1 inside liquid at rest and 0 outside, and its level set c = 1/2 lies
half a spacing beyond the outermost particles. The grid is the particles'
bounding box plus a margin of r_s + 2 cells, so c is exactly 0 on the grid's
outer layer and every level set is closed. The splat is the simulation's own
machinery (glsl/surface_field.vert/.frag): one draw of all particles as
points per 16 slices, additive blending into a packed four-attachment atlas.
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from ..gpu.atlas import SliceAtlas, TileLayout
from ..gpu.context import park_framebuffer
from ..model.errors import ParameterError
from ..gpu.shaders import build_program
from .settings import MeshSettings

GL_CLIP_DISTANCE0 = 0x3000
SLICES_PER_DRAW = 16
MARGIN_CELLS = 2             # beyond the kernel's reach: the outer layers are exactly 0
UNIT_POSITION, UNIT_VELOCITY = 0, 1


def spacing(params) -> float:
    """Edge of the cube one particle fills at rest density."""
    return (params.mass / params.rest_density) ** (1.0 / 3.0)


class SurfaceGrid:
    """The box the field is computed on: origin, cell edge, (nx, ny, nz)."""

    def __init__(self, lo, cell: float, shape):
        self.origin = np.asarray(lo, np.float64)
        self.cell = float(cell)
        self.shape = tuple(int(n) for n in shape)      # (nx, ny, nz)

    @classmethod
    def around(cls, points: np.ndarray, cell: float, radius: float, max_cells: int, max_texture: int):
        margin = radius + MARGIN_CELLS * cell
        lo = points.min(axis=0) - margin
        n = np.ceil((points.max(axis=0) + margin - lo) / cell).astype(int)
        n[2] = -(-n[2] // 4) * 4                         # the atlas stacks slices by fours
        cells = int(np.prod(n))
        if cells > max_cells:
            want = cell * (cells / max_cells) ** (1.0 / 3.0)
            raise ParameterError(
                f"mesh grid {n[0]}x{n[1]}x{n[2]} = {cells} cells exceeds max_cells = {max_cells}: "
                f"the liquid spans {np.ptp(points, axis=0).round(3).tolist()}; raise the mesh cell "
                f"to at least {want:.4g} (it must lie in [0.05, 2] spacings) or max_cells")
        grid = cls(lo, cell, n)
        size = TileLayout(grid.shape, pack=4).size
        if max(size) > max_texture:
            raise ParameterError(f"mesh grid {grid.shape} needs {size[0]}x{size[1]} textures, over "
                                 f"GL_MAX_TEXTURE_SIZE {max_texture}: raise the mesh cell")
        return grid

    def points(self, index: np.ndarray) -> np.ndarray:
        """World positions of grid points given as (..., 3) float (i, j, k) indices."""
        return self.origin + (index + 0.5) * self.cell


class SurfaceField:
    """Owns the compiled splat program; compute() makes one field for one state."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._cache = {}
        self._vaos = {}

    def _program(self, weights: str):
        defines = {"DENSITY_VOLUME": True} if weights == "density" else {}
        program = build_program(self.ctx, "surface_field.vert", "surface_field.frag", defines, self._cache)
        if id(program) not in self._vaos:
            self._vaos[id(program)] = self.ctx.vertex_array(program, [])
            program["u_position"].value = UNIT_POSITION
            if "u_velocity" in program:
                program["u_velocity"].value = UNIT_VELOCITY
        return program

    def compute(self, sim, settings: MeshSettings, alive_positions: np.ndarray):
        """(field (nz, ny, nx) float32 indexed [k, j, i], SurfaceGrid) for the current state."""
        p, s = sim.params, spacing(sim.params)
        cell, radius = settings.cell * s, settings.radius * s
        grid = SurfaceGrid.around(alive_positions, cell, radius, settings.max_cells,
                                  self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384))
        largest = (self.ctx.info.get("GL_POINT_SIZE_RANGE") or (1.0, 64.0))[1]
        if 2.0 * radius / cell + 1.0 > largest:
            raise ParameterError(f"mesh radius / cell = {radius / cell:g} needs sprites of "
                                 f"{2 * radius / cell + 1:g} px, over this context's {largest:g}: "
                                 f"radius / cell must be at most {(largest - 1) / 2:g}")
        program = self._program(settings.weights)
        for name, value in (("u_state_width", sim.state.width), ("u_origin", tuple(grid.origin)),
                            ("u_cell", cell), ("u_grid", grid.shape), ("u_radius_cells", radius / cell),
                            ("u_weight", 315.0 / (64.0 * math.pi * radius ** 3)),
                            ("u_inv_radius2", (cell / radius) ** 2), ("u_volume", p.mass / p.rest_density),
                            ("u_mass", p.mass)):
            if name in program:
                program[name].value = value
        atlas = SliceAtlas(self.ctx, grid.shape, 1, "f4", False, "surface field", pack=4)
        try:
            self._splat(program, atlas, sim)
            field = atlas.read()
        finally:
            park_framebuffer(self.ctx)      # the atlas' framebuffer must not stay bound
            atlas.release()
        return field, grid

    def _splat(self, program, atlas, sim):
        """One draw per 16 slices; GL state is put back to the defaults the other passes expect."""
        ctx, layout = self.ctx, atlas.layout
        atlas.clear()
        atlas.fbo.use()
        sim.state.current.position.use(location=UNIT_POSITION)
        sim.state.current.velocity.use(location=UNIT_VELOCITY)
        ctx.enable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.enable_direct(GL_CLIP_DISTANCE0)
        ctx.enable_direct(GL_CLIP_DISTANCE0 + 1)
        for group in range(layout.tiles):
            x0, y0 = layout.tile_origin(group)
            ctx.viewport = ctx.scissor = (x0, y0, layout.nx, layout.ny)   # wide points stay in the tile
            program["u_group"].value = group
            program["u_tile_origin"].value = (x0, y0)
            self._vaos[id(program)].render(moderngl.POINTS, vertices=sim.count)
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        ctx.disable_direct(GL_CLIP_DISTANCE0 + 1)
        ctx.disable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.scissor = None

    def release(self):
        for vao in self._vaos.values():
            vao.release()
        for program in self._cache.values():
            program.release()
        self._cache.clear()
        self._vaos.clear()
