"""The solid cells' blocks (wall_force = "solid"): each box face's solid cells in squares of
block_cells cells along the face, all the depth. The wall reach pass (glsph/passes/wall_reach.py)
finds the blocks the liquid comes within h of, and the solid pass draws only those."""
from __future__ import annotations

import numpy as np

# A block is a square of at least MIN_BLOCK_CELLS field cells along its face (all its depth):
# smaller blocks draw fewer idle cells in the solid pass, at one more draw each in both passes.
# It is never narrower than a kernel (2h), so that a kernel overlaps at most two along an axis.
MIN_BLOCK_CELLS = 16


def block_cells(params) -> int:
    """A block's edge in field cells: MIN_BLOCK_CELLS, or 2h if that is wider."""
    return max(MIN_BLOCK_CELLS, int(np.ceil(2 * params.h / params.dx)))


def box_face(params, centres) -> np.ndarray:
    """The box face (0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+) each margin centre lies farthest
    beyond. The liquid, inside the box, reaches such a cell only from within h of every face it
    lies beyond, so of this one."""
    c = np.asarray(centres, np.float64)
    beyond = np.stack([-c, c - np.asarray(params.domain)], axis=-1).reshape(len(c), 6)
    return np.argmax(beyond, axis=1)


def reach_blocks(params, face, cells) -> tuple:
    """The solid cells' blocks, for cells (i, j, k) of the given faces sorted by
    block_order: (face, tile u, tile v) of each non-empty block (u, v: in_plane_axes; tile t
    holds the field cells t b .. (t + 1) b - 1 along its axis, b = block_cells), and each
    cell's block index."""
    starts, index = np.unique(block_key(params, np.asarray(face), np.asarray(cells, int)), return_inverse=True)
    n = tiles(params)
    return [(int(s) // (n * n), int(s) // n % n, int(s) % n) for s in starts], index


def tiles(params) -> int:
    """Blocks along a face's edge: the field grid's largest edge in block_cells."""
    return -(-max(params.field_grid) // block_cells(params))


def block_key(params, face, cells) -> np.ndarray:
    """Each cell's block as one integer, ordered by face, then tile along u, then along v."""
    n_tiles, b = tiles(params), block_cells(params)
    key = np.zeros(len(face), np.int64)
    for f in range(6):
        on = face == f
        u, v = in_plane_axes(f)
        key[on] = (f * n_tiles + cells[on, u] // b) * n_tiles + cells[on, v] // b
    return key


def block_order(params, face, cells) -> np.ndarray:
    """The order that puts each block's cells together and, within a block, in k order (each
    slice group draws one run of every block)."""
    cells = np.asarray(cells, int)
    return np.lexsort((cells[:, 0], cells[:, 1], cells[:, 2], block_key(params, np.asarray(face), cells)))


def in_plane_axes(face: int) -> tuple:
    """The two axes along a box face, in increasing order."""
    return tuple(a for a in range(3) if a != face // 2)


def reach_map(params, face, cells) -> np.ndarray:
    """(6, n, n) float32, n the field grid's largest edge: for face f, 1 at the field cells
    (u, v) of its two in-plane axes whose centre lies, in the plane, within h + dx/sqrt(2) of
    a solid cell of f (cells: their (i, j, k)), else 0. A particle within h of such a cell has
    its own cell's centre there, so a particle whose cell reads 0 reaches none of f's cells:
    under a cup's base, where no cell is solid, the liquid in the cup reaches no floor."""
    n = max(params.field_grid)
    out = np.zeros((6, n, n), np.float32)
    r = params.h / params.dx + 0.5 ** 0.5
    reach = int(np.floor(r))
    offsets = [(du, dv) for du in range(-reach, reach + 1) for dv in range(-reach, reach + 1)
               if du * du + dv * dv <= r * r]
    cells, face = np.asarray(cells, int), np.asarray(face)
    for f in range(6):
        a, b = in_plane_axes(f)
        foot = np.zeros((n + 2 * reach, n + 2 * reach), bool)
        foot[cells[face == f, a] + reach, cells[face == f, b] + reach] = True
        grown = np.zeros((n, n), bool)
        for du, dv in offsets:
            grown |= foot[reach + du:reach + du + n, reach + dv:reach + dv + n]
        out[f] = grown
    return out


def particle_cells(params, positions) -> np.ndarray:
    """(N, 3) the field cell (i, j, k) each position lies in, clamped to the field grid."""
    cell = np.floor(np.asarray(positions, np.float64)[:, :3] / params.dx).astype(int) + params.field_margin
    return np.clip(cell, 0, np.asarray(params.field_grid) - 1)


def tile_span(params, along) -> tuple:
    """(lo, hi), per in-plane axis, of the tiles holding a cell whose centre lies within h of
    `along` (positions along the face, (N, 2) in metres): a superset, from the cells' indices."""
    u, b = np.asarray(along, np.float64) / params.dx + params.field_margin - 0.5, block_cells(params)
    lo = np.floor((u - params.h / params.dx) / b).astype(int)
    hi = np.floor((u + params.h / params.dx) / b).astype(int)
    return np.clip(lo, 0, tiles(params) - 1), np.clip(hi, 0, tiles(params) - 1)


def group_runs(k, block, n_blocks, slices_per_group, groups, reach) -> list:
    """Per slice group, the runs (first, count, block) of the cells (sorted by block, then by
    slice k) whose slice is within `reach` slices of the group's: the others' sprites would be
    clipped whole. Cells of block n_blocks (the obstacles', in no reach query) run as None."""
    starts = np.searchsorted(block, np.arange(n_blocks + 2))
    out = []
    for g in range(groups):
        lo = g * slices_per_group - reach
        hi = lo + slices_per_group - 1 + 2 * reach
        runs = []
        for b, (s, e) in enumerate(zip(starts[:-1], starts[1:])):
            first = s + np.searchsorted(k[s:e], lo, side="left")
            end = s + np.searchsorted(k[s:e], hi, side="right")
            if end > first:
                runs.append((int(first), int(end - first), b if b < n_blocks else None))
        out.append(runs)
    return out
