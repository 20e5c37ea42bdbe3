"""SliceAtlas: a 3D field stored as slices in four 2D float textures (MRT).

Slice k of the nz slices lives in attachment k % 4, in tile k // 4; tiles of
nx x ny texels are laid out in a near-square grid (CONVENTIONS.md). Drawing
into tile g of all four attachments at once writes slices 4g .. 4g+3, which
is what one splat draw per slice group does.

A scalar field can be packed (pack = 4): each texel's four channels hold four
consecutive slices, so slice k is channel k % 4 of attachment (k // 4) % 4 in
tile k // 16, and one draw writes 16 slices. pack = 1 is the layout above.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.errors import ParameterError

ATTACHMENTS = 4


class TileLayout:
    """Where each slice of an (nx, ny, nz) grid sits in the atlas textures."""

    def __init__(self, grid, pack: int = 1):
        self.nx, self.ny, self.nz = grid
        if self.nz % ATTACHMENTS:
            raise ParameterError(f"grid nz = {self.nz} must be a multiple of {ATTACHMENTS}")
        if pack not in (1, 4):
            raise ValueError(f"pack must be 1 or 4, got {pack}")
        self.pack = pack
        self.slices_per_tile = ATTACHMENTS * pack
        self.tiles = math.ceil(self.nz / self.slices_per_tile)
        self.cols = math.ceil(math.sqrt(self.tiles))
        self.rows = math.ceil(self.tiles / self.cols)
        self.size = (self.cols * self.nx, self.rows * self.ny)   # (width, height) of each texture

    def tile_origin(self, tile: int) -> tuple[int, int]:
        return (tile % self.cols) * self.nx, (tile // self.cols) * self.ny

    def slice_location(self, k: int) -> tuple[int, int, int]:
        """(attachment, x0, y0) of slice k."""
        x0, y0 = self.tile_origin(k // self.slices_per_tile)
        return (k // self.pack) % ATTACHMENTS, x0, y0

    def slice_channel(self, k: int):
        """The channel that holds slice k when packed, else None (all channels)."""
        return k % self.pack if self.pack > 1 else None

    def _cells(self, k):
        a, x0, y0 = self.slice_location(k)
        rows, cols = slice(y0, y0 + self.ny), slice(x0, x0 + self.nx)
        c = self.slice_channel(k)
        return a, (rows, cols) if c is None else (rows, cols, c)

    def assemble(self, textures: list[np.ndarray]) -> np.ndarray:
        """Four atlas images (H, W[, C]) -> field (nz, ny, nx[, C]) indexed [z, y, x];
        a packed atlas gives (nz, ny, nx)."""
        extra = textures[0].shape[2:] if self.pack == 1 else ()
        field = np.empty((self.nz, self.ny, self.nx) + extra, dtype=textures[0].dtype)
        for k in range(self.nz):
            a, where = self._cells(k)
            field[k] = textures[a][where]
        return field

    def scatter(self, field: np.ndarray) -> list[np.ndarray]:
        """The inverse of assemble: a field -> four atlas images (unused texels zero)."""
        w, h = self.size
        channels = field.shape[3:] if self.pack == 1 else (self.pack,)
        images = [np.zeros((h, w) + channels, dtype=field.dtype) for _ in range(ATTACHMENTS)]
        for k in range(self.nz):
            a, where = self._cells(k)
            images[a][where] = field[k]
        return images

    def describe(self) -> dict:
        return {"grid": [self.nx, self.ny, self.nz], "tiles": self.tiles, "cols": self.cols,
                "rows": self.rows, "texture_size": list(self.size), "attachments": ATTACHMENTS,
                "pack": self.pack, "slices_per_tile": self.slices_per_tile,
                "slice_k": ("attachment k % 4, tile k // 4" if self.pack == 1 else
                            "channel k % 4 of attachment (k // 4) % 4, tile k // 16")}


class SliceAtlas:
    """Four float textures + the framebuffer that binds them as MRT attachments."""

    def __init__(self, ctx, grid, components: int, dtype: str = "f4", linear: bool = False,
                 name: str = "field", pack: int = 1, depth=None):
        import moderngl
        self.ctx = ctx
        self.name = name
        self.layout = TileLayout(grid, pack)
        self.components = components * pack
        self.dtype = dtype
        self.textures = [ctx.texture(self.layout.size, self.components, dtype=dtype) for _ in range(ATTACHMENTS)]
        filt = moderngl.LINEAR if linear else moderngl.NEAREST
        for tex in self.textures:
            tex.filter = (filt, filt)
            tex.repeat_x = tex.repeat_y = False
        # an optional depth attachment is a read-only cell mask (the mask pass)
        self.fbo = ctx.framebuffer(color_attachments=self.textures, depth_attachment=depth)
        self.fbo.depth_mask = False

    def clear(self):
        self.ctx.scissor = None  # a clear obeys the scissor box: clear everything
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)

    def write(self, field: np.ndarray):
        """Upload a field (nz, ny, nx[, C]) through the layout (static atlases)."""
        for tex, image in zip(self.textures, self.layout.scatter(field)):
            tex.write(np.ascontiguousarray(image, dtype=np.float32 if self.dtype == "f4" else np.float16).tobytes())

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
        return field[..., 0] if field.ndim == 4 and field.shape[3] == 1 else field

    def release(self):
        self.fbo.release()
        for tex in self.textures:
            tex.release()


class FusedAtlases:
    """Several atlases of one layout bound as one framebuffer (up to eight
    attachments), so one splat draw writes all of them."""

    def __init__(self, ctx, atlases, name, depth=None):
        self.ctx = ctx
        self.atlases = list(atlases)
        self.layout = self.atlases[0].layout
        self.name = name
        self.fbo = ctx.framebuffer(color_attachments=[t for a in self.atlases for t in a.textures],
                                   depth_attachment=depth)
        self.fbo.depth_mask = False

    def clear(self):
        self.ctx.scissor = None
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)

    def release(self):
        self.fbo.release()
