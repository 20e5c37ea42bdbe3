"""Render the README's images and the cup beside the paper's cup.

    python3 scripts/render_readme.py     # docs/images/cup_{particles,surface,both}.png, cup_vs_paper.png

cup_*.png: the `cup` scene at t = 1.1 s (--time; the jet still falling into a filling cup) in each
style, 480x360 per panel (`both` is 960x360). cup_vs_paper.png: `cup` (top row) and `paper-cup`
(bottom row) at the same simulated times (--times), each as particles and as the surface. The
PNGs stay lossless RGB (a 256-colour palette bands the colour bar and the shading) and are written
with pillow's slowest, smallest compression.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PIL import Image  # noqa: E402

from glsph import Simulation  # noqa: E402
from glsph.render import Camera, Renderer  # noqa: E402


def advance(sim, t):
    sim.step(max(0, round((t - sim.time) / sim.params.dt)))


def picture(sim, style, size):
    camera = Camera.from_scene(sim.scene.camera, sim.params.domain)
    renderer = Renderer(sim.ctx, size, sim.params, sim.scene.obstacles, camera, style)
    try:
        return renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                               caption=f"{sim.scene.name}  t = {sim.time:.2f} s")
    finally:
        renderer.release()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--time", type=float, default=1.1, help="the README's frame (simulated s)")
    parser.add_argument("--times", type=float, nargs="+", default=[1.1, 4.0], help="the comparison's times")
    parser.add_argument("--panel", default="480x360", help="size of one panel, WxH")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images")
    args = parser.parse_args(argv)
    width, height = (int(c) for c in args.panel.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)
    times = sorted(set(args.times) | {args.time})
    rows = []
    for name in ("cup", "paper-cup"):
        sim = Simulation.from_scene(name)
        start, row = time.perf_counter(), []
        for t in times:
            advance(sim, t)
            if name == "cup" and t == args.time:
                for style, size in (("particles", (width, height)), ("surface", (width, height)),
                                    ("both", (2 * width, height))):
                    path = args.out / f"cup_{style}.png"
                    picture(sim, style, size).save(path, optimize=True)
                    print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
            if t in args.times:
                row.append(picture(sim, "both", (2 * width, height)))
        print(f"{name}: {sim.steps_done} steps in {time.perf_counter() - start:.0f} s", file=sys.stderr)
        sim.release()
        rows.append(row)
    sheet = Image.new("RGB", (2 * width * len(args.times), height * len(rows)))
    for r, row in enumerate(rows):
        for c, image in enumerate(row):
            sheet.paste(image, (2 * width * c, height * r))
    path = args.out / "cup_vs_paper.png"
    sheet.save(path, optimize=True)
    print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


if __name__ == "__main__":
    main()
