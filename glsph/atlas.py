"""SliceAtlas: a 3D field stored as slices in four 2D float textures (MRT).

Slice k of the nz slices lives in attachment k % 4, in tile k // 4; tiles of
nx x ny texels are laid out in a near-square grid (CONVENTIONS.md). Drawing
into tile g of all four attachments at once writes slices 4g .. 4g+3, which
is what one splat draw per slice group does.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

ATTACHMENTS = 4


class TileLayout:
    """Where each slice of an (nx, ny, nz) grid sits in the atlas textures."""

    def __init__(self, grid):
        self.nx, self.ny, self.nz = grid
        if self.nz % ATTACHMENTS:
            raise ParameterError(f"grid nz = {self.nz} must be a multiple of {ATTACHMENTS}")
        self.tiles = self.nz // ATTACHMENTS
        self.cols = math.ceil(math.sqrt(self.tiles))
        self.rows = math.ceil(self.tiles / self.cols)
        self.size = (self.cols * self.nx, self.rows * self.ny)   # (width, height) of each texture

    def tile_origin(self, tile: int) -> tuple[int, int]:
        return (tile % self.cols) * self.nx, (tile // self.cols) * self.ny

    def slice_location(self, k: int) -> tuple[int, int, int]:
        """(attachment, x0, y0) of slice k."""
        x0, y0 = self.tile_origin(k // ATTACHMENTS)
        return k % ATTACHMENTS, x0, y0

    def assemble(self, textures: list[np.ndarray]) -> np.ndarray:
        """Four atlas images (H, W[, C]) -> field (nz, ny, nx[, C]) indexed [z, y, x]."""
        field = np.empty((self.nz, self.ny, self.nx) + textures[0].shape[2:], dtype=textures[0].dtype)
        for k in range(self.nz):
            a, x0, y0 = self.slice_location(k)
            field[k] = textures[a][y0:y0 + self.ny, x0:x0 + self.nx]
        return field

    def scatter(self, field: np.ndarray) -> list[np.ndarray]:
        """The inverse of assemble: a field -> four atlas images (unused texels zero)."""
        w, h = self.size
        images = [np.zeros((h, w) + field.shape[3:], dtype=field.dtype) for _ in range(ATTACHMENTS)]
        for k in range(self.nz):
            a, x0, y0 = self.slice_location(k)
            images[a][y0:y0 + self.ny, x0:x0 + self.nx] = field[k]
        return images

    def describe(self) -> dict:
        return {"grid": [self.nx, self.ny, self.nz], "tiles": self.tiles, "cols": self.cols,
                "rows": self.rows, "texture_size": list(self.size), "attachments": ATTACHMENTS}


class SliceAtlas:
    """Four float textures + the framebuffer that binds them as MRT attachments."""

    def __init__(self, ctx, grid, components: int, dtype: str = "f4", linear: bool = False, name: str = "field"):
        import moderngl
        self.ctx = ctx
        self.name = name
        self.layout = TileLayout(grid)
        self.components = components
        self.dtype = dtype
        self.textures = [ctx.texture(self.layout.size, components, dtype=dtype) for _ in range(ATTACHMENTS)]
        filt = moderngl.LINEAR if linear else moderngl.NEAREST
        for tex in self.textures:
            tex.filter = (filt, filt)
            tex.repeat_x = tex.repeat_y = False
        self.fbo = ctx.framebuffer(color_attachments=self.textures)

    def clear(self):
        self.ctx.scissor = None  # a clear obeys the scissor box: clear everything
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)

    def bind(self, first_unit: int):
        for a, tex in enumerate(self.textures):
            tex.use(location=first_unit + a)

    def read_textures(self) -> list[np.ndarray]:
        w, h = self.layout.size
        out = []
        for tex in self.textures:
            raw = np.frombuffer(tex.read(), dtype=np.float16 if self.dtype == "f2" else np.float32)
            out.append(raw.reshape(h, w, self.components).astype(np.float32))
        return out

    def read(self) -> np.ndarray:
        """The field as (nz, ny, nx) for one component, else (nz, ny, nx, C)."""
        field = self.layout.assemble(self.read_textures())
        return field[..., 0] if self.components == 1 else field

    def release(self):
        self.fbo.release()
        for tex in self.textures:
            tex.release()
