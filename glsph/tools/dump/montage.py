"""The dump's pictures: one channel of an atlas as the GPU holds it, every slice's
tile outlined and labelled, texels in no slice hatched, with a colour bar."""
from __future__ import annotations

import numpy as np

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
    from ...render.colormap import VIRIDIS
    # in float64: a float32 field near its limit (a blown-up state) would overflow hi - lo
    t = (np.nan_to_num(np.asarray(values, np.float64), nan=0.0, posinf=hi, neginf=lo) - lo) / (hi - lo)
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
    from ...render.overlay import text, text_height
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


def channel_montages(writer, name, images, index, offsets, table, shapes, comps, steps_before, diff=False):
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
