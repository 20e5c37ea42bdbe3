"""The fields of a dump and where the GPU holds them: each pass's components, and
the texel of every cell, probed through the atlas's own layout."""
from __future__ import annotations

import numpy as np

from ...model.errors import GlsphError
from ...passes import FIELDS, step

PASSES = ("density", "color", "force", "integrate")
FIELD_PASSES = ("density", "color", "force")
# the pass that writes each field, from the step's declarations
WRITTEN_BY = {name: p.name for p in step.ALL for name in p.writes if name in FIELDS}

# The field components of each pass's atlas: short names (for files and tables) and meanings.
COMPONENTS = {
    "density": (("density", "D[c] = sum_j m W_poly6(|x_c - P_j|)"),),
    "color": (("grad_x", "x of grad c: sum_j m/rho_j grad W_poly6(x_c - P_j)"),
              ("grad_y", "y of grad c"),
              ("grad_z", "z of grad c"),
              ("lapl", "lapl c: sum_j m/rho_j lapl W_poly6(|x_c - P_j|)")),
    "force": (("x", "x of F: sum_j -m (p(c) + p_j)/(2 rho_j) grad W_spiky(x_c - P_j) "
                    "+ mu m v_j/rho_j lapl W_visc(|x_c - P_j|); p(c) = 0 in the glsph scheme"),
              ("y", "y of F (as x)"),
              ("z", "z of F (as x)"),
              ("w", "sum_j m/rho_j lapl W_visc(|x_c - P_j|) (the integrate pass subtracts mu v_i times it)")),
    # written by the force pass too, in the glsph scheme (the integrate pass subtracts p_i times it)
    "pressure_weights": (("x", "x of A: sum_j m/(2 rho_j) grad W_spiky(x_c - P_j)"),
                         ("y", "y of A"),
                         ("z", "z of A"),
                         ("w", "unused (0)")),
    # the solid pass (wall_force = "solid"): the integrate pass subtracts rho_i times it
    "solid": (("x", "x of S: sum over the solid cells s of M p(D[s])/D[s]^2 grad W_poly6(x_c - x_s)"),
              ("y", "y of S"),
              ("z", "z of S"),
              ("w", "unused (0)")),
}


def atlas_of(pipe, name):
    """The pipeline's atlas that holds the field `name` (its declaration says which)."""
    return getattr(pipe, FIELDS[name].atlas)


def texel_map(layout, shapes, field_shape):
    """For every cell of the field (field_shape, as atlas.read() gives it) the flat index
    of its texel in the attachments (shapes, as read_textures() gives them) laid end to end.

    Found by running layout.assemble on textures whose texels hold their own index, so
    it follows whatever layout the atlas uses."""
    sizes = [int(np.prod(s)) for s in shapes]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    probe = [np.arange(offsets[a], offsets[a + 1], dtype=np.float64).reshape(shapes[a])
             for a in range(len(shapes))]
    index = np.asarray(layout.assemble(probe))
    if index.size != int(np.prod(field_shape)):
        raise GlsphError(f"layout.assemble gives {index.shape} but the atlas reads as {tuple(field_shape)}")
    index = index.reshape(field_shape)
    if not (np.isfinite(index).all() and (index == np.round(index)).all()
            and index.min() >= 0 and index.max() < offsets[-1]):
        raise GlsphError("layout.assemble does not copy texels (the probe's indices came back changed)")
    return index.astype(np.int64), offsets


def decode(flat, shapes, offsets):
    """Flat texel indices -> (attachment, y, x, channel) arrays."""
    flat = np.asarray(flat, np.int64)
    a = np.searchsorted(offsets, flat, side="right") - 1
    rem = flat - offsets[a]
    width = np.array([s[1] for s in shapes])[a]
    chans = np.array([s[2] if len(s) > 2 else 1 for s in shapes])[a]
    return a, rem // (width * chans), (rem // chans) % width, rem % chans


def slice_table(index, shapes, offsets):
    """Where each (slice k, component) lives: a list of dicts with attachment, channel and
    the texel (x0, y0) of cell (0, 0): cell (i, j) is texel (x0 + i, y0 + j). None when some
    slice is not such a rectangle (the manifest then points at the full index map)."""
    idx = index if index.ndim == 4 else index[..., None]
    nz, ny, nx, ncomp = idx.shape
    jj, ii = np.mgrid[0:ny, 0:nx]
    table = []
    for k in range(nz):
        for c in range(ncomp):
            a, y, x, ch = decode(idx[k, :, :, c], shapes, offsets)
            x0, y0 = int(x[0, 0]), int(y[0, 0])
            if not ((a == a[0, 0]).all() and (ch == ch[0, 0]).all()
                    and (y - jj == y0).all() and (x - ii == x0).all()):
                return None
            table.append({"k": k, "component": c, "attachment": int(a[0, 0]), "channel": int(ch[0, 0]),
                          "x0": x0, "y0": y0})
    return table
