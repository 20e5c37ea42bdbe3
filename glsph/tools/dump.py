"""Shader debugging dumps: every intermediate texture of one step, on disk.

`dump(sim, DIR)` (also `glsph dump SCENE --step K --out DIR`)
runs the passes of the next step one at a time and writes, for every pass
that ran:

- each attachment of its atlas as `.npy`, exactly as the GPU holds it (the
  tiled atlas, GL's row 0 first), and the reassembled field `[z, y, x(, c)]`;
- a PNG montage per texture channel: the four attachments as the GPU holds
  them, every slice's tile outlined and labelled `k=`, texels that belong to
  no slice hatched, a colour bar with the value range;
- both (or, for Verlet, all three) particle state sets as `.npy` rows, and
  which one is current;
- with `oracle=True`: glsph.reference.oracle's float64 field for each GPU field, the
  difference as `.npy` and PNG, and a table of max and relative errors per
  field, component and slice with the worst cells named (errors.md, and in
  the manifest);
- `manifest.json`, last: the layout, where each slice lives, the channel
  meanings, the cell centres, the parameters, the GL renderer and, for every
  file, what it holds.

The layout is never assumed: the atlas's own `layout.assemble` is run on a
probe (every texel holding its own index), which says for each cell of the
field which texel it comes from; the manifest's slice table is read off it.

Every file is written under a temporary name and renamed. While a dump is
being written, DIR holds `dump.incomplete`, a journal of the files written so
far; `manifest.json` is written last and the journal then removed. So a
folder with `manifest.json` and no journal is a complete dump, and a new dump
into a folder that holds an old (or interrupted) one first removes exactly
that dump's files. A non-empty folder holding no dump is refused.

`dump_on_failure(sim, DIR, reason)` is for the health check: it dumps the
failing state's fields and state sets with the reason in the manifest, and
never raises; `failure_hook(DIR)` makes it a `Simulation.failure_hooks` entry.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from ..model.errors import GlsphError, ParameterError
from ..model.params import FIELD_MARGIN

FORMAT = "glsph-dump"
VERSION = 1
MANIFEST = "manifest.json"
JOURNAL = "dump.incomplete"
PASSES = ("density", "color", "force", "integrate")
PREREQUISITES = {"density": (), "color": ("density",), "force": ("density",),
                 "integrate": ("density", "color", "force")}
FIELD_PASSES = ("density", "color", "force")
WRITTEN_BY = {"pressure_weights": "force"}   # fields named otherwise than the pass that writes them

# The field components of each pass's atlas: short names (for files and tables) and meanings.
COMPONENTS = {
    "density": (("density", "D[c] = sum_j m W_poly6(|x_c - P_j|)"),),
    "color": (("grad_x", "x of grad c: sum_j m/rho_j grad W_poly6(x_c - P_j)"),
              ("grad_y", "y of grad c"),
              ("grad_z", "z of grad c"),
              ("lapl", "lapl c: sum_j m/rho_j lapl W_poly6(|x_c - P_j|)")),
    "force": (("x", "x of F: sum_j -m (p(c) + p_j)/(2 rho_j) grad W_spiky(x_c - P_j) "
                    "+ mu m v_j/rho_j lapl W_visc(|x_c - P_j|); p(c) = 0 with split_pressure"),
              ("y", "y of F (as x)"),
              ("z", "z of F (as x)"),
              ("w", "sum_j m/rho_j lapl W_visc(|x_c - P_j|) (the integrate pass subtracts mu v_i times it)")),
    # written by the force pass too, with split_pressure (the integrate pass subtracts p_i times it)
    "pressure_weights": (("x", "x of A: sum_j m/(2 rho_j) grad W_spiky(x_c - P_j)"),
                         ("y", "y of A"),
                         ("z", "z of A"),
                         ("w", "unused (0)")),
}


# ---------------------------------------------------------------- the layout, probed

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


# ---------------------------------------------------------------- files

def _plain_name(name: str) -> bool:
    return bool(name) and "/" not in name and "\\" not in name and name not in (".", "..")


def _previous_dump(directory: Path):
    """The files of an old dump in directory (complete or interrupted), or None if it holds none."""
    names, found = set(), False
    manifest, journal = directory / MANIFEST, directory / JOURNAL
    if manifest.is_file():
        try:
            data = json.loads(manifest.read_text())
        except (OSError, ValueError):
            data = None
        if isinstance(data, dict) and data.get("format") == FORMAT:
            names |= set(data.get("files", {})) | {MANIFEST}
            found = True
    if journal.is_file():
        names |= {line.strip() for line in journal.read_text().splitlines()[1:] if line.strip()}
        names |= {JOURNAL}
        found = True
    return {n for n in names if _plain_name(n)} if found else None


class Writer:
    """Writes one dump into a folder: atomic files, a journal while incomplete, manifest last."""

    def __init__(self, directory):
        self.directory = Path(directory)
        self.files: dict[str, dict] = {}
        self.bytes = 0
        self.directory.mkdir(parents=True, exist_ok=True)
        entries = {e for e in os.listdir(self.directory)}
        if entries:
            old = _previous_dump(self.directory)
            if old is None:
                raise ParameterError(f"dump folder {self.directory} is not empty and holds no glsph dump "
                                     f"(no {MANIFEST} or {JOURNAL}): give an empty or new folder")
            # the journal first, so that a dump interrupted while clearing is still recognised
            self._write_journal(old)
            (self.directory / MANIFEST).unlink(missing_ok=True)
            for name in old - {JOURNAL}:
                (self.directory / name).unlink(missing_ok=True)
                for tmp in self.directory.glob(f".{name}.*.tmp"):
                    tmp.unlink(missing_ok=True)
        self._write_journal(set())

    def _write_journal(self, names):
        text = "glsph dump in progress (or interrupted): the files written so far\n" + \
               "".join(f"{n}\n" for n in sorted(names))
        self._atomic(JOURNAL, text.encode())

    def _atomic(self, name: str, data: bytes):
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=self.directory)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.chmod(tmp, 0o644)   # mkstemp makes it private; a dump is an ordinary output
            os.replace(tmp, self.directory / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def _add(self, name: str, data: bytes, info: dict):
        if name in self.files:
            raise GlsphError(f"dump file {name} written twice")
        # pass_ names the field's pass; a field the pass writes beside its own is filed under it
        info = {("pass" if key == "pass_" else key): (WRITTEN_BY.get(value, value) if key == "pass_" else value)
                for key, value in info.items()}
        with open(self.directory / JOURNAL, "a") as journal:   # named before it exists
            journal.write(name + "\n")
        self._atomic(name, data)
        self.files[name] = info
        self.bytes += len(data)

    def npy(self, name: str, array, holds: str, **info):
        import io
        array = np.ascontiguousarray(array)
        buf = io.BytesIO()
        np.save(buf, array, allow_pickle=False)
        self._add(name, buf.getvalue(), {"holds": holds, "shape": list(array.shape),
                                         "dtype": str(array.dtype), **info})

    def png(self, name: str, image, holds: str, **info):
        import io
        buf = io.BytesIO()
        image.save(buf, format="PNG", compress_level=3)
        self._add(name, buf.getvalue(), {"holds": holds, "size": list(image.size), **info})

    def text(self, name: str, text: str, holds: str, **info):
        self._add(name, text.encode(), {"holds": holds, **info})

    def finish(self, manifest: dict):
        manifest["files"] = self.files
        self._atomic(MANIFEST, (json.dumps(_jsonable(manifest), indent=1, allow_nan=False) + "\n").encode())
        (self.directory / JOURNAL).unlink()


def _jsonable(value):
    """Plain JSON: numpy scalars to Python, non-finite floats to strings ("nan", "inf")."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if np.isfinite(value) else str(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def load_manifest(directory) -> dict:
    """The manifest of a complete dump; GlsphError for an incomplete or missing one."""
    directory = Path(directory)
    if (directory / JOURNAL).exists():
        raise GlsphError(f"{directory} holds an incomplete dump ({JOURNAL} is still there)")
    try:
        data = json.loads((directory / MANIFEST).read_text())
    except FileNotFoundError:
        raise GlsphError(f"{directory} holds no dump ({MANIFEST} missing)") from None
    if data.get("format") != FORMAT:
        raise GlsphError(f"{directory / MANIFEST} is not a glsph dump manifest")
    return data


# ---------------------------------------------------------------- montages

# coolwarm at five stops: signed fields, white at zero
DIVERGING = np.array([(0.230, 0.299, 0.754), (0.552, 0.690, 0.996), (0.866, 0.865, 0.865),
                      (0.956, 0.604, 0.486), (0.706, 0.016, 0.150)])
NONFINITE_RGB = (255, 0, 255)     # NaN and inf texels: magenta, in neither colour map
PANEL = 384                       # attachment panels are scaled up to about this many pixels


def _stops(stops, t):
    x = np.clip(t, 0.0, 1.0) * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[..., None]
    return (1 - f) * stops[i] + f * stops[i + 1]


def value_range(arrays):
    """(lo, hi, signed) for the colour map: symmetric about 0 when the values change sign."""
    finite = [a[np.isfinite(a)] for a in arrays]
    finite = [f for f in finite if f.size]
    if not finite:
        return 0.0, 1.0, False
    lo, hi = min(float(f.min()) for f in finite), max(float(f.max()) for f in finite)
    if lo < 0 < hi:
        m = max(-lo, hi)
        return -m, m, True
    if lo == hi:
        return (lo - 1.0, hi + 1.0, False) if lo == 0 else (min(lo, 0.0), max(hi, 0.0), False)
    return lo, hi, False


def colorize(values, lo, hi, signed):
    from ..render.colormap import VIRIDIS
    t = (np.nan_to_num(values, nan=0.0, posinf=hi, neginf=lo) - lo) / (hi - lo)
    rgb = _stops(DIVERGING if signed else VIRIDIS.astype(np.float64), t)
    out = (rgb * 255 + 0.5).astype(np.uint8)
    out[~np.isfinite(values)] = NONFINITE_RGB
    return out


def montage(images, tiles, title: str, subtitle: str, label: str):
    """One channel of an atlas as the GPU holds it.

    images: the channel in each attachment, (H, W) arrays, GL row 0 first; tiles: per
    attachment a list of (x0, y0, w, h, text) rectangles that hold a slice. The
    attachments are drawn 2 x 2, y up, each tile outlined and labelled, texels in no
    tile hatched, with a colour bar of the range."""
    from PIL import Image, ImageDraw
    from ..render.overlay import text, text_height
    lo, hi, signed = value_range(images)
    h, w = images[0].shape
    scale = max(1, PANEL // max(h, w))
    pw, ph = w * scale, h * scale
    probe = Image.new("RGB", (8, 8))
    line = text_height(probe) + 4
    margin, gap, bar = 10, 14, 16
    cols = 2 if len(images) > 1 else 1
    rows = -(-len(images) // cols)
    top = margin + 3 * line
    width = margin + cols * pw + (cols - 1) * gap + gap + bar + 70
    height = top + rows * (ph + line) + (rows - 1) * gap + margin + line
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    text(image, (margin, margin), title)
    text(image, (margin, margin + line), subtitle)
    text(image, (margin, margin + 2 * line), "tiles outlined and labelled k = slice; texels in no slice "
                                             "hatched; magenta = NaN/inf; y up (GL row 0 at the bottom)")
    for a, values in enumerate(images):
        x0 = margin + (a % cols) * (pw + gap)
        y0 = top + (a // cols) * (ph + line + gap)
        text(image, (x0, y0), f"attachment {a}")
        y0 += line
        rgb = colorize(values, lo, hi, signed)
        covered = np.zeros((h, w), bool)
        for tx, ty, tw, th, _ in tiles[a]:
            covered[ty:ty + th, tx:tx + tw] = True
        rgb[~covered] = (rgb[~covered] * 0.5 + 100).astype(np.uint8)
        rgb = np.repeat(np.repeat(rgb[::-1], scale, axis=0), scale, axis=1)    # y up
        outside = np.repeat(np.repeat(~covered[::-1], scale, axis=0), scale, axis=1)
        yy, xx = np.mgrid[0:ph, 0:pw]
        rgb[outside & ((xx + yy) % 8 < 2)] = (90, 90, 90)                     # hatched: in no slice
        image.paste(Image.fromarray(np.ascontiguousarray(rgb), "RGB"), (x0, y0))
        draw.rectangle((x0 - 1, y0 - 1, x0 + pw, y0 + ph), outline=(20, 20, 20))
        for tx, ty, tw, th, name in tiles[a]:
            left, upper = x0 + tx * scale, y0 + (h - ty - th) * scale
            draw.rectangle((left, upper, left + tw * scale - 1, upper + th * scale - 1), outline=(255, 255, 255))
            if tw * scale >= 28 and th * scale >= line + 2:
                draw.rectangle((left + 1, upper + 1, left + 6 * len(name) + 4, upper + line - 1), fill=(0, 0, 0))
                box = draw.textbbox((0, 0), name)
                draw.text((left + 3 - box[0], upper + 2 - box[1]), name, fill=(255, 255, 255))
    # colour bar, high values on top
    bx0, by0 = margin + cols * pw + (cols - 1) * gap + gap, top + line
    by1 = top + rows * (ph + line) + (rows - 1) * gap
    ramp = np.linspace(hi, lo, max(2, by1 - by0))[:, None]
    column = colorize(np.repeat(ramp, bar, axis=1), lo, hi, signed)
    image.paste(Image.fromarray(column, "RGB"), (bx0, by0))
    draw.rectangle((bx0 - 1, by0 - 1, bx0 + bar, by0 + len(ramp)), outline=(20, 20, 20))
    text(image, (bx0 + bar + 4, by0), f"{hi:.4g}")
    text(image, (bx0 + bar + 4, by0 + len(ramp) - line + 4), f"{lo:.4g}")
    if signed:
        text(image, (bx0 + bar + 4, by0 + len(ramp) // 2 - line // 2), "0")
    text(image, (bx0, top), label)
    return image


# ---------------------------------------------------------------- comparing with the oracle

def field_errors(gpu, want, index, shapes, offsets, names, worst=5):
    """Max and relative errors of a GPU field against the oracle's, overall, per component
    and per slice, the worst cells named with the texel that holds them. Relative = max
    |gpu - oracle| / max |oracle| of the whole field (of the component, for a component's
    row), also for a slice's row, so that empty slices do not read as large errors."""
    g = np.asarray(gpu, np.float64)
    o = np.asarray(want, np.float64)
    if g.ndim == 3:
        g, o, idx = g[..., None], o[..., None], index[..., None]
    else:
        idx = index
    d = g - o
    ad = np.where(np.isfinite(d), np.abs(d), np.inf)

    def cell(flat):
        k, j, i, c = np.unravel_index(flat, ad.shape)
        a, y, x, ch = decode(idx[k, j, i, c], shapes, offsets)
        return {"cell": [int(i), int(j), int(k)], "component": names[c], "texel": {
            "attachment": int(a), "x": int(x), "y": int(y), "channel": int(ch)},
            "gpu": float(g[k, j, i, c]), "oracle": float(o[k, j, i, c]), "error": float(d[k, j, i, c])}

    def summary(err, ref, flat_of):
        scale = float(np.abs(ref).max()) if ref.size else 0.0
        top = float(err.max())
        return {"max_abs_error": top, "max_abs_oracle": scale,
                "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                "worst": cell(flat_of(int(np.argmax(err))))}

    flat = ad.reshape(-1)
    order = np.argsort(flat)[::-1][:worst]
    out = summary(ad, o, lambda f: f)
    out["worst_cells"] = [cell(int(f)) for f in order]
    out["components"] = {}
    for c, name in enumerate(names):
        sub = ad[..., c]
        out["components"][name] = summary(sub, o[..., c],
                                          lambda f, c=c: np.ravel_multi_index(np.unravel_index(f, sub.shape) + (c,), ad.shape))
    scale = out["max_abs_oracle"]
    per_slice = []
    for k in range(ad.shape[0]):
        sub = ad[k]
        top = float(sub.max())
        f = int(np.argmax(sub))
        per_slice.append({"k": k, "max_abs_error": top,
                          "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                          "worst": cell(np.ravel_multi_index((k,) + np.unravel_index(f, sub.shape), ad.shape))})
    out["slices"] = per_slice
    return out


def state_errors(gpu_pos, gpu_vel, before_pos, want):
    """One integrate pass against oracle.step: position relative to the largest oracle
    displacement (comparing with |x| would hide errors), velocity to the largest oracle
    speed, velocity.w to the largest density; the worst particles named."""
    rows = {}
    disp = np.abs(want["position"] - before_pos[:, :3])
    for key, got, ref, scale_of in (
            ("position", gpu_pos[:, :3], want["position"], disp),
            ("velocity", gpu_vel[:, :3], want["velocity"], np.abs(want["velocity"])),
            ("density", gpu_vel[:, 3:4], want["density"][:, None], np.abs(want["density"])[:, None])):
        err = np.abs(np.asarray(got, np.float64) - ref)
        err = np.where(np.isfinite(err), err, np.inf).max(axis=1)
        scale = float(scale_of.max()) if scale_of.size else 0.0
        top = float(err.max()) if err.size else 0.0
        worst = [{"particle": int(p), "gpu": np.asarray(got[p], np.float64).tolist(),
                  "oracle": np.asarray(ref[p], np.float64).tolist(), "error": float(err[p])}
                 for p in np.argsort(err)[::-1][:3]]
        rows[key] = {"max_abs_error": top, "scale": scale,
                     "relative": top / scale if scale > 0 else (0.0 if top == 0 else float("inf")),
                     "worst_particles": worst}
    alive_gpu = gpu_pos[:, 3] > 0.5
    rows["alive_mismatches"] = int((alive_gpu != want["alive"]).sum())
    return rows


def _g(x):
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def _v(x):
    return f"{x:.7g}" if isinstance(x, float) else str(x)


def errors_markdown(header: str, fields: dict, integrate: dict | None) -> str:
    out = [f"# Oracle comparison: {header}", "",
           "Relative error = max |gpu - oracle| / max |oracle| over the whole field (or component). "
           "A slice's relative error uses its whole field's max |oracle|, so empty slices stay small. "
           "Colour and force are compared on the GPU's own density field (each pass on its own inputs). "
           "Cell (i, j, k) is field[k, j, i]; texel (attachment, x, y, channel) is where the GPU holds it.", "",
           "| field | component | max abs error | max abs oracle | relative | worst cell (i, j, k) "
           "| texel (att, x, y, ch) | gpu | oracle |", "|---|---|---|---|---|---|---|---|---|"]
    for name, e in fields.items():
        rows = [("all", e)] + (list(e["components"].items()) if len(e["components"]) > 1 else [])
        for comp, r in rows:
            w = r["worst"]
            t = w["texel"]
            out.append(f"| {name} | {comp if comp != 'all' else '**all**'} | {_g(r['max_abs_error'])} "
                       f"| {_g(r['max_abs_oracle'])} | {_g(r['relative'])} | {tuple(w['cell'])} {w['component']} "
                       f"| ({t['attachment']}, {t['x']}, {t['y']}, {t['channel']}) | {_v(w['gpu'])} | {_v(w['oracle'])} |")
    if integrate is not None:
        out += ["", "## Integrate (the state it wrote against glsph.reference.oracle.step)", "",
                "| quantity | max abs error | scale | relative | worst particle | gpu | oracle |",
                "|---|---|---|---|---|---|---|"]
        for key in ("position", "velocity", "density"):
            r = integrate[key]
            w = r["worst_particles"][0] if r["worst_particles"] else None
            where = (f"{w['particle']} | {[float(f'{v:.7g}') for v in w['gpu']]} | "
                     f"{[float(f'{v:.7g}') for v in w['oracle']]}") if w else "- | - | -"
            out.append(f"| {key} | {_g(r['max_abs_error'])} | {_g(r['scale'])} | {_g(r['relative'])} | {where} |")
        out.append(f"\nAlive flags that differ: {integrate['alive_mismatches']}.")
    for name, e in fields.items():
        out += ["", f"## {name}, per slice", "", "| k | max abs error | relative | worst cell (i, j, k) | gpu | oracle |",
                "|---|---|---|---|---|---|"]
        for s in e["slices"]:
            w = s["worst"]
            where = (f"{tuple(w['cell'])} {w['component']} | {_v(w['gpu'])} | {_v(w['oracle'])}"
                     if s["max_abs_error"] != 0 else "- | - | -")
            out.append(f"| {s['k']} | {_g(s['max_abs_error'])} | {_g(s['relative'])} | {where} |")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- the dump

def plan(passes, has_surface_tension: bool) -> tuple[list, list]:
    """(passes that run, in step order; those of them not asked for).

    The passes run as the step runs them: density alone, or the step's field passes
    (density, [color], force: glsph.passes.fields, which may fuse colour and force
    into one draw), or the whole step. So asking for force runs density, colour
    (with surface tension) and force, and every pass that ran is dumped."""
    if passes is None:
        asked = list(PASSES)
    else:
        asked = [p.strip() for p in passes.split(",")] if isinstance(passes, str) else list(passes)
        bad = [p for p in asked if p not in PASSES]
        if bad or not asked:
            raise ParameterError(f"passes: {bad[0] if bad else 'nothing'!r} is not a pass; "
                                 f"choose from {', '.join(PASSES)}")
        if "color" in asked and not has_surface_tension:
            raise ParameterError("passes: color runs only with surface tension (surface_tension > 0 "
                                 "in the parameters); this simulation has none")
    last = max(PASSES.index(p) for p in asked)
    if last >= PASSES.index("color"):      # colour and force run together (glsph.passes.fields)
        last = max(last, PASSES.index("force"))
    run = [p for p in PASSES[:last + 1] if p != "color" or has_surface_tension]
    return run, [p for p in run if p not in asked]


def _run_fields(sim, run) -> dict:
    """The field passes from the current state: density alone, or all of them through
    sim.read_fields() (whole fields: the step itself may compute colour and force only at
    the cells its particles sample, Params.mask_cells)."""
    from .. import passes as gpu
    if "force" in run:
        return {name: field for name, field in sim.read_fields().items() if field is not None}
    gpu.density(sim.pipeline)
    return {"density": sim.pipeline.density_atlas.read()}


def _programs(pipe) -> list:
    """The shader programs the pipeline has built so far (vertex, fragment and the pass's
    own #defines; the pipeline adds the scene's common ones): which .glsl files made the
    textures of this dump."""
    out = []
    for key in getattr(pipe, "cache", {}):
        if isinstance(key, tuple) and len(key) == 3:
            vertex, fragment, defines = key
            out.append({"vertex": vertex, "fragment": fragment,
                        "pass_defines": {str(k): v for k, v in defines}})
    return out


def _atlas(pipe, name):
    return {"density": pipe.density_atlas, "color": pipe.color_atlas, "force": pipe.force_atlas,
            "pressure_weights": pipe.weight_atlas}[name]


def _download_sets(state):
    return [state.download(which=s) for s in state.sets]


def _emit_times(state):
    if getattr(state, "emit_time", None) is None:
        return None
    return np.frombuffer(state.emit_time.read(), dtype=np.float32)[:state.count].copy()


def _set_roles(state, steps_done):
    n, c = len(state.sets), state.current_index
    roles = []
    for s in range(n):
        back = (c - s) % n
        after = steps_done - back
        roles.append({"set": s, "current": s == c,
                      "holds": (f"the state after {after} steps" if after >= 0 else
                                "no step has written it yet (zeros, or the Verlet start set)")})
    return roles


def dump(sim, directory, passes=None, oracle=False, reason=None, _best_effort=False) -> Path:
    """Run the next step's passes on `sim` as the step runs them and write their targets
    to `directory`.

    passes: names or a comma-separated string out of density, color, force, integrate
    (default: all the step runs); passes that run with them are dumped too (see plan).
    Without integrate the simulation's state is left as it was; with it, sim has done
    one more step. oracle: also write glsph.reference.oracle's fields, the differences and an
    error table. reason: a note for the manifest (the health check's). Returns the
    folder. (_best_effort: record a failing pass in the manifest and go on.)"""
    from .. import __version__
    from ..gpu.context import limits
    clock = time.perf_counter
    t_start = clock()
    timing = {"passes": 0.0, "readback": 0.0, "oracle": 0.0, "montages": 0.0}
    pipe, state, params = sim.pipeline, sim.state, sim.params
    run, added = plan(passes, pipe.has_surface_tension)
    writer = Writer(directory)
    steps_before, time_before = sim.steps_done, sim.time
    current_before = state.current_index
    inputs = _download_sets(state)
    x4, v4 = inputs[current_before]
    alive = x4[:, 3] > 0.5
    emit = _emit_times(state)
    failures = {}

    t = clock()
    dt_step = getattr(sim, "dt", params.dt)    # the step's dt (adaptive_dt may lower it)
    fields, raws, maps, atlases = {}, {}, {}, {}
    try:
        fields = _run_fields(sim, run)
    except Exception as exc:
        if not _best_effort:
            raise
        failures["fields"] = f"{type(exc).__name__}: {exc}"
    timing["passes"] = clock() - t
    for name in list(fields):
        t = clock()
        try:
            atlas = _atlas(pipe, name)
            raws[name] = atlas.read_textures()
            timing["readback"] += clock() - t
            index, offsets = texel_map(atlas.layout, [r.shape for r in raws[name]], fields[name].shape)
            flat = np.concatenate([r.reshape(-1) for r in raws[name]])
            if not np.array_equal(flat[index], fields[name], equal_nan=True):
                raise GlsphError(f"{name}: the probed texel map does not reproduce the field read back")
            maps[name] = (index, offsets, slice_table(index, [r.shape for r in raws[name]], offsets))
            atlases[name] = atlas
        except Exception as exc:
            if not _best_effort:
                raise
            failures[name] = f"{type(exc).__name__}: {exc}"
            fields.pop(name)
            raws.pop(name, None)

    step_fields = {}
    if "integrate" in run:
        t = clock()
        sim.step(1)      # the core's own step: its field passes, integrate, swap
        timing["passes"] += clock() - t
        t = clock()
        for name, atlas in atlases.items():
            step_fields[name] = atlas.read()   # integrate writes only the state: these are what it sampled
        timing["readback"] += clock() - t
    t = clock()
    outputs = _download_sets(state)
    timing["readback"] += clock() - t

    # ---- oracle ----
    reference, errors, integrate_errors, oracle_step = {}, {}, None, None
    if oracle:
        from ..reference import oracle as ref
        t = clock()
        D = fields.get("density")
        walls = sim.pipeline.walls          # the static wall field, when params.walls
        for name in fields:
            if name == "density":
                # with walls the GPU's density pass starts from the walls' density
                reference[name] = ref.density(x4, alive, params) + (walls[..., 3] if walls is not None else 0.0)
            elif name == "color":
                reference[name] = ref.color(x4, alive, D, params)
            elif name == "pressure_weights":
                reference[name] = ref.pressure_weights(x4, alive, D, params)
            else:
                reference[name] = ref.force(x4, v4, alive, D, params)
            index, offsets, _ = maps[name]
            names = [c[0] for c in COMPONENTS[name]]
            errors[name] = field_errors(fields[name], reference[name], index,
                                        [r.shape for r in raws[name]], offsets, names)
        if "integrate" in run:
            prev = inputs[(current_before - 1) % len(inputs)][0] if params.integrator == "verlet" else None
            step_params = params if dt_step == params.dt else params.replace(dt=dt_step)
            oracle_step = ref.step(x4, v4, alive, step_params, sim.obstacles, prev_positions=prev,
                                   time=time_before, emit_times=emit, walls=walls)
            out_pos, out_vel = outputs[state.current_index]
            integrate_errors = state_errors(out_pos, out_vel, x4, oracle_step)
        timing["oracle"] = clock() - t

    # ---- files: the state first (in a failure dump it matters most) ----
    for s, (pos, vel) in enumerate(outputs):
        role = _set_roles(state, sim.steps_done)[s]
        for what, rows, meaning in (("position", pos, "xyz, w = alive flag (1 alive, 0 not)"),
                                    ("velocity", vel, "xyz, w = density rho_i of the step that wrote it")):
            writer.npy(f"state_set{s}_{what}.npy", rows, f"state set {s} ({'current; ' if role['current'] else ''}"
                       f"{role['holds']}) {what}: row p = particle p = texel (p % W, p // W); {meaning}",
                       kind="state", set=s)
    if emit is not None:
        writer.npy("state_emit_time.npy", emit, "emission time of each particle (inf: never; -inf: alive from "
                   "the start)", kind="state")
    atlas_info = {}
    for name, field in fields.items():
        atlas = atlases[name]
        index, offsets, table = maps[name]
        comps = COMPONENTS[name]
        shapes = [r.shape for r in raws[name]]
        for a, raw in enumerate(raws[name]):
            writer.npy(f"{name}_attachment{a}.npy", raw, f"attachment {a} of the {name} atlas exactly as "
                       "the GPU holds it: [y, x, channel], row 0 = GL's bottom row", pass_=name, kind="atlas")
        writer.npy(f"{name}_field.npy", field, f"the {name} field reassembled, [z, y, x" +
                   (", component]" if field.ndim == 4 else "]") + " = cell (i, j, k) at [k, j, i]",
                   pass_=name, kind="field", components=[c[0] for c in comps])
        if table is None:
            writer.npy(f"{name}_index.npy", index, "for each cell of the field, the flat index of its texel "
                       "in the attachments laid end to end (the layout is not one rectangle per slice)",
                       pass_=name, kind="layout")
        covered = np.zeros(offsets[-1], bool)
        covered[index.reshape(-1)] = True
        flat = np.concatenate([r.reshape(-1) for r in raws[name]])
        outside = ~covered & (flat != 0)
        atlas_info[name] = {
            "layout": atlas.layout.describe(), "gpu_dtype": getattr(atlas, "dtype", None),
            "texture_shapes": [list(s) for s in shapes],
            "components": [{"name": c[0], "meaning": c[1]} for c in comps],
            "slices": table, "slices_note": ("cell (i, j) of slice k, component c is texel (x0 + i, y0 + j), "
                                             "channel `channel` of attachment `attachment`: "
                                             f"{name}_attachment<a>.npy[y0 + j, x0 + i, channel]"),
            "min_finite": float(field[np.isfinite(field)].min()) if np.isfinite(field).any() else None,
            "max_finite": float(field[np.isfinite(field)].max()) if np.isfinite(field).any() else None,
            "nonfinite_cells": int((~np.isfinite(field)).sum()),
            "nonzero_texels_outside_slices": int(outside.sum()),
        }
        if name in step_fields:
            atlas_info[name]["step"] = _step_field(writer, name, step_fields[name], field)
        t = clock()
        _montages(writer, name, raws[name], index, offsets, table, shapes, comps, steps_before)
        if name in reference:
            diff = np.asarray(field, np.float64) - reference[name]
            writer.npy(f"{name}_oracle.npy", reference[name], f"glsph.reference.oracle's float64 {name} field, "
                       "same indexing as the field", pass_=name, kind="oracle")
            writer.npy(f"{name}_diff.npy", diff, f"{name} field minus the oracle's (float64)", pass_=name,
                       kind="difference")
            diff_atlas = np.zeros(offsets[-1])
            diff_atlas[index.reshape(-1)] = diff.reshape(-1)
            images = [diff_atlas[offsets[a]:offsets[a + 1]].reshape(shapes[a]) for a in range(len(shapes))]
            _montages(writer, name, images, index, offsets, table, shapes, comps, steps_before, diff=True)
        timing["montages"] += clock() - t

    if oracle_step is not None:
        writer.npy("integrate_oracle_position.npy", oracle_step["position"], "glsph.reference.oracle.step's positions "
                   "from the same input state (compare with the current state set)", pass_="integrate", kind="oracle")
        writer.npy("integrate_oracle_velocity.npy", np.column_stack([oracle_step["velocity"], oracle_step["density"]]),
                   "glsph.reference.oracle.step's velocity xyz and density rho_i (the GPU's velocity.w)",
                   pass_="integrate", kind="oracle")
    header = f"step {steps_before + 1} (from the state after {steps_before} steps)"
    if oracle:
        writer.text("errors.md", errors_markdown(header, errors, integrate_errors),
                    "the oracle comparison as markdown tables (the same numbers as the manifest's errors)",
                    kind="table")

    ctx = sim.ctx
    manifest = {
        "format": FORMAT, "version": VERSION, "glsph": __version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "reason": reason,
        "scene": getattr(sim.scene, "name", None),
        "step": {"dumped": steps_before + 1, "steps_before": steps_before, "time_before": time_before,
                 "steps_after": sim.steps_done, "time_after": sim.time, "dt": dt_step},
        "passes": {"ran": run, "added_as_prerequisites": added, "failed": failures,
                   "note": ("the passes ran as the step runs them (with integrate: sim.step(1); colour and "
                            "force: glsph.passes.fields, which may fuse them into one draw) from the state "
                            "after steps_before steps; the field atlases were read afterwards (integrate "
                            "writes only the next state set)"),
                   "programs": _programs(pipe)},
        "gl": limits(ctx),
        "params": params.to_dict(),
        "grid": {"shape": "fields are [z, y, x] = [k, j, i] (a 4th axis: components)",
                 "cells": list(params.field_grid), "dx": params.dx, "domain": list(params.domain),
                 "margin": FIELD_MARGIN, "cell_centre": "((i, j, k) - margin + 0.5) dx",
                 "cell_centre": "cell (i, j, k) has its centre at ((i + 0.5) dx, (j + 0.5) dx, (k + 0.5) dx)"},
        "atlases": atlas_info,
        "state": {"count": state.count, "width": state.width, "height": state.height,
                  "sets": _set_roles(state, sim.steps_done), "current_index": state.current_index,
                  "input_set": current_before,
                  "particle": "particle p = row p of every state .npy = texel (p % width, p // width)"},
    }
    if oracle:
        manifest["oracle"] = {
            "what": "glsph.reference.oracle's float64 grid twin; colour and force computed from the GPU's density "
                    "field, so each pass is judged on its own inputs; integrate against oracle.step",
            "relative_error": "max |gpu - oracle| / max |oracle| of the whole field (component)",
            "errors": errors, "integrate": integrate_errors}
    timing["total"] = clock() - t_start
    manifest["timing_s"] = timing
    manifest["bytes"] = writer.bytes
    writer.finish(manifest)
    return writer.directory


def _step_field(writer, name, got, whole) -> dict:
    """What the step's own field pass left in the atlas, against the whole field: the same,
    or (Params.mask_cells) only the cells its particles sample, then also written."""
    if np.array_equal(got, whole, equal_nan=True):
        return {"identical_to_field": True}
    cells = got != 0 if got.ndim == 3 else (got != 0).any(axis=-1)
    differ = np.abs(np.asarray(got, np.float64) - whole)
    differ = differ if differ.ndim == 3 else differ.max(axis=-1)
    writer.npy(f"{name}_step_field.npy", got, f"the {name} field as the step's own pass left it (the integrate "
               "pass sampled this one): only some cells computed, the others 0", pass_=name, kind="field")
    return {"identical_to_field": False, "cells_computed": int(cells.sum()), "cells": int(cells.size),
            "max_difference_where_computed": float(differ[cells].max()) if cells.any() else 0.0}


def _montages(writer, name, images, index, offsets, table, shapes, comps, steps_before, diff=False):
    """One montage per texture channel of an atlas (or of the difference scattered into it)."""
    channels = shapes[0][2] if len(shapes[0]) > 2 else 1
    if table is None:   # no rectangles: tiles from the probed map are not drawn, only the values
        table = []
    ny, nx = index.shape[1], index.shape[2]
    for ch in range(channels):
        tiles = [[] for _ in shapes]
        held = {}
        for entry in table:
            if entry["channel"] == ch:
                tiles[entry["attachment"]].append((entry["x0"], entry["y0"], nx, ny, f"k={entry['k']}"))
                held.setdefault(entry["component"], []).append(entry["k"])
        what = "; ".join(f"{comps[c][0]} of slices {_ranges(ks)}" for c, ks in sorted(held.items())) or "nothing"
        planes = [np.asarray(img)[..., ch] if np.asarray(img).ndim == 3 else np.asarray(img) for img in images]
        kind = "GPU minus oracle" if diff else "as on the GPU"
        title = f"{name} atlas, channel {ch}, {kind}: step {steps_before + 1} (from the state after {steps_before} steps)"
        label = "gpu - oracle" if diff else ", ".join(comps[c][0] for c in sorted(held)) or name
        image = montage(planes, tiles, title, f"channel {ch} holds {what}", label)
        file = f"{name}_diff_ch{ch}.png" if diff else f"{name}_ch{ch}.png"
        lo, hi, _ = value_range(planes)
        writer.png(file, image, f"montage of channel {ch} of the {name} atlas ({kind}): {what}",
                   pass_=name, kind="montage-difference" if diff else "montage", channel=ch,
                   colour_range=[lo, hi])


def _ranges(ks):
    ks = sorted(ks)
    if len(ks) > 2 and ks == list(range(ks[0], ks[-1] + 1)):
        return f"{ks[0]}-{ks[-1]}"
    if len(ks) > 2 and len({b - a for a, b in zip(ks, ks[1:])}) == 1:
        return f"{ks[0]}, {ks[1]}, ... {ks[-1]}"
    return ", ".join(map(str, ks))


def dump_on_failure(sim, directory, reason: str):
    """For the health check: dump the fields of the current (failing) state and all state
    sets, with `reason` in the manifest. No integrate pass (it would overwrite the set that
    holds the state before the failure) and no oracle. Never raises: a failed dump must not
    hide the failure it reports; returns the folder, or None (with a warning) if it failed."""
    try:
        passes = [p for p in FIELD_PASSES if p != "color" or sim.pipeline.has_surface_tension]
        return dump(sim, directory, passes=passes, oracle=False, reason=reason, _best_effort=True)
    except Exception as exc:   # noqa: BLE001 (reporting a failure must not raise another)
        warnings.warn(f"glsph: the dump of the failure ({reason}) to {directory} failed: {exc}")
        return None


def failure_hook(directory):
    """A Simulation.failure_hooks entry: dump_on_failure into `directory` when a health
    check fails (`sim.failure_hooks.append(failure_hook("glsph-failure"))`)."""
    def hook(sim, message):
        dump_on_failure(sim, directory, message)
    return hook


# ---------------------------------------------------------------- glsph dump

def _pass_list(text: str) -> list:
    asked = [p.strip() for p in text.split(",")]
    bad = [p for p in asked if p not in PASSES]
    if bad:
        raise argparse.ArgumentTypeError(f"{bad[0]!r} is not a pass; give a comma-separated list of "
                                         f"{', '.join(PASSES)}")
    return asked


def _steps(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {text!r}")
    return int(text)


def add_parser(subparsers):
    p = subparsers.add_parser(
        "dump", help="write every intermediate texture of one step, for shader debugging",
        description="Run SCENE for K steps, then the next step's passes one at a time, and write into DIR "
                    "each pass's atlas attachments (.npy, as on the GPU), the reassembled fields, a PNG "
                    "montage per channel, all particle state sets and manifest.json (written last; see "
                    "docs/dump.md).")
    p.add_argument("scene", metavar="SCENE", help="a built-in scene (see `glsph scenes`) or a TOML scene file")
    p.add_argument("--step", type=_steps, required=True, metavar="K",
                   help="steps to run first; the dump shows step K+1, computed from the state after K steps")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output folder: new, empty, or holding an earlier dump (which is replaced)")
    p.add_argument("--passes", type=_pass_list, metavar="LIST",
                   help=f"comma-separated passes out of {','.join(PASSES)} (default: all the step runs); "
                        "their prerequisites run and are dumped too; without integrate the state stays at step K")
    p.add_argument("--oracle", action="store_true",
                   help="also write glsph.reference.oracle's float64 fields, the differences and errors.md")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter; the value is TOML (repeatable): --set n=16 --set h=0.15")
    return p


def run(args) -> int:
    from ..model.inputs import parse_override
    from ..sim.simulation import Simulation
    overrides = dict(parse_override(text) for text in args.set)
    sim = Simulation.from_scene(args.scene, **overrides)
    plan(args.passes, sim.pipeline.has_surface_tension)     # refuse bad passes before stepping
    t = time.perf_counter()
    sim.step(args.step)
    stepping = time.perf_counter() - t
    directory = dump(sim, args.out, passes=args.passes, oracle=args.oracle)
    manifest = load_manifest(directory)
    alive = int((sim.state.download()[0][:, 3] > 0.5).sum())
    print(f"wrote the dump of step {args.step + 1} of {args.scene} ({alive} of {sim.count} particles alive, "
          f"passes {', '.join(manifest['passes']['ran'])}) to {directory}: {len(manifest['files'])} files, "
          f"{manifest['bytes'] / 1e6:.1f} MB in {manifest['timing_s']['total']:.2f} s "
          f"(after {args.step} steps in {stepping:.2f} s)")
    if args.oracle:
        parts = [f"{name} {_g(e['relative'])}" for name, e in manifest["oracle"]["errors"].items()]
        integ = manifest["oracle"]["integrate"]
        if integ:
            parts += [f"integrate {k} {_g(integ[k]['relative'])}" for k in ("position", "velocity")]
        print(f"relative errors against the oracle: {', '.join(parts)} (tables in {directory / 'errors.md'})")
    sys.stdout.flush()
    return 0
