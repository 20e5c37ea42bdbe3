"""Text and the colour bar, drawn into the finished frame with pillow.

They are a few hundred pixels and some digits: composing them on the CPU after
readback is simpler than a GPU text path and costs well under a millisecond.
Positions come from the text's bounding box, so bitmap and FreeType default
fonts both work.
"""
from __future__ import annotations

from functools import cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .colormap import lookup

INK = (20, 20, 20)


@cache
def _font():
    return ImageFont.load_default()


def text(image: Image.Image, xy, message: str, align: str = "left"):
    """`message` with its top at xy[1]; its left (align="left") or right edge at xy[0]."""
    draw = ImageDraw.Draw(image)
    font = _font()
    left, top, right, _ = draw.textbbox((0, 0), message, font=font)
    x = xy[0] - (right - left) if align == "right" else xy[0]
    draw.text((x - left, xy[1] - top), message, fill=INK, font=font)


def text_height(image: Image.Image) -> int:
    draw = ImageDraw.Draw(image)
    _, top, _, bottom = draw.textbbox((0, 0), "0.9g", font=_font())
    return bottom - top


def colorbar(image: Image.Image, box: tuple, value_range: tuple, label: str):
    """A vertical bar in box = (x0, y0, x1, y1), high values on top, the range's ends to
    its left and the quantity above it. Skipped where the box cannot hold legible text."""
    x0, y0, x1, y1 = box
    line = text_height(image)
    if x1 - x0 < 4 or y1 - y0 < 3 * line or y0 < 2 * line:
        return
    column = (lookup(np.linspace(1.0, 0.0, y1 - y0)) * 255 + 0.5).astype(np.uint8)
    image.paste(Image.fromarray(np.repeat(column[:, None, :], x1 - x0, axis=1), "RGB"), (x0, y0))
    ImageDraw.Draw(image).rectangle((x0 - 1, y0 - 1, x1, y1), outline=INK)
    lo, hi = value_range
    text(image, (x0 - 4, y0), f"{hi:.3g}", align="right")
    text(image, (x0 - 4, y1 - line), f"{lo:.3g}", align="right")
    text(image, (x1, y0 - line - 6), label, align="right")
