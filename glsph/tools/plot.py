"""Small plots drawn with pillow (matplotlib is not a dependency): a panel
with linear or log axes, ticks, markers and lines, for the bench, stress and
validation reports."""
from __future__ import annotations

import functools
import math

INK, GRID_INK, PAPER_INK = (25, 25, 25), (225, 225, 225), (200, 30, 30)


@functools.cache
def font(size=13):
    from PIL import ImageFont
    try:
        return ImageFont.load_default(size=size)
    except TypeError:          # pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _linear_ticks(lo, hi, count=5):
    step = 10 ** math.floor(math.log10((hi - lo) / count))
    for m in (1, 2, 5, 10):
        if (hi - lo) / (m * step) <= count + 1:
            step *= m
            break
    return [t * step for t in range(math.ceil(lo / step), math.floor(hi / step) + 1)]


def _nice_ticks(lo, hi, log):
    if not log:
        return _linear_ticks(lo, hi)
    decades = math.log10(hi / lo)
    ticks = [m * 10.0 ** e for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
             for m in ((1, 2, 5) if decades < 2.5 else (1,)) if lo <= m * 10.0 ** e <= hi]
    return ticks if len(ticks) >= 3 else [t for t in _linear_ticks(lo, hi, 4) if t > 0]


def _tick_label(t):
    if t == 0:
        return "0"
    if abs(t) >= 1e6 or abs(t) < 1e-3:
        return f"{t:.0e}".replace("e+0", "e").replace("e-0", "e-")
    return str(int(t)) if t == int(t) else f"{t:.3g}"


def shape_marker(draw, px, py, shape, color, filled=True, r=5):
    """A marker drawn at pixel (px, py): o circle, s square, ^ triangle, x cross (filled:
    thick), else diamond."""
    fill = color if filled else (255, 255, 255)
    box = (px - r, py - r, px + r, py + r)
    if shape == "o":
        draw.ellipse(box, fill=fill, outline=color, width=2)
    elif shape == "s":
        draw.rectangle(box, fill=fill, outline=color, width=2)
    elif shape == "x":
        for a, b in (((px - r, py - r), (px + r, py + r)), ((px - r, py + r), (px + r, py - r))):
            draw.line([a, b], fill=color, width=3 if filled else 1)
    elif shape == "^":
        draw.polygon([(px, py - r - 1), (px - r - 1, py + r), (px + r + 1, py + r)], fill=fill, outline=color, width=2)
    else:   # diamond
        draw.polygon([(px, py - r - 2), (px + r + 2, py), (px, py + r + 2), (px - r - 2, py)], fill=fill,
                     outline=color, width=2)


class Axes:
    """A plot panel in box (x0, y0, x1, y1) of a pillow image, linear or log axes."""

    def __init__(self, image, box, xlim, ylim, xlog=True, ylog=True, title="", xlabel="", ylabel=""):
        from PIL import Image, ImageDraw
        self.image = image
        self.draw = ImageDraw.Draw(image)
        self.box, self.xlim, self.ylim, self.xlog, self.ylog = box, xlim, ylim, xlog, ylog
        x0, y0, x1, y1 = box
        d = self.draw
        for t in _nice_ticks(*xlim, xlog):
            px = self.px(t, ylim[0])[0]
            d.line((px, y0, px, y1), fill=GRID_INK)
            self.text((px, y1 + 6), _tick_label(t), anchor="ma")
        for t in _nice_ticks(*ylim, ylog):
            py = self.px(xlim[0], t)[1]
            d.line((x0, py, x1, py), fill=GRID_INK)
            self.text((x0 - 6, py), _tick_label(t), anchor="rm")
        d.rectangle(box, outline=INK)
        self.text(((x0 + x1) / 2, y0 - 12), title, anchor="md", size=15)
        self.text(((x0 + x1) / 2, y1 + 28), xlabel, anchor="ma")
        if ylabel:   # rotated, left of the tick labels
            label_font = font()
            left, top, right, bottom = d.textbbox((0, 0), ylabel, font=label_font)
            label = Image.new("RGB", (right - left + 4, bottom - top + 4), "white")
            ImageDraw.Draw(label).text((2 - left, 2 - top), ylabel, fill=INK, font=label_font)
            label = label.rotate(90, expand=True)
            image.paste(label, (x0 - 62 - label.width // 2, (y0 + y1) // 2 - label.height // 2))

    def _u(self, v, lim, log):
        if log:
            return (math.log10(v) - math.log10(lim[0])) / (math.log10(lim[1]) - math.log10(lim[0]))
        return (v - lim[0]) / (lim[1] - lim[0])

    def px(self, x, y):
        x0, y0, x1, y1 = self.box
        return (x0 + self._u(x, self.xlim, self.xlog) * (x1 - x0),
                y1 - self._u(y, self.ylim, self.ylog) * (y1 - y0))

    def text(self, xy, message, anchor="la", fill=INK, size=13):
        self.draw.text(xy, message, fill=fill, font=font(size), anchor=anchor)

    def marker(self, x, y, color, shape="o", filled=True, r=5):
        shape_marker(self.draw, *self.px(x, y), shape, color, filled, r)

    def line(self, points, color, width=2):
        if len(points) > 1:
            self.draw.line([self.px(x, y) for x, y in points], fill=color, width=width)


def limits(values, log, pad=0.08):
    """Axis limits around the values, padded; decades in log."""
    lo, hi = min(values), max(values)
    if log:
        lo, hi = math.log10(lo), math.log10(hi)
        span = max(hi - lo, 0.3)
        return 10 ** (lo - pad * span), 10 ** (hi + pad * span)
    span = max(hi - lo, 1e-9)
    return lo - pad * span, hi + pad * span
