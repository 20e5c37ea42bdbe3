"""Render the README's images: one frame of the cup scene in each style.

    python3 scripts/render_readme.py            # docs/images/cup_{particles,surface,both}.png

after --steps (default 733: t = 1.1 s at the cup's dt = 0.0015, the jet still falling into a filling
cup) at 480x360 per panel, so `both` is 960x360. The PNGs stay lossless RGB
(a 256-colour palette would make them 3x smaller but bands the colour bar and
the shading) and are written with pillow's slowest, smallest compression.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph import Simulation  # noqa: E402
from glsph.render import Camera, Renderer  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=733)
    parser.add_argument("--panel", default="480x360", help="size of one panel, WxH")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images")
    args = parser.parse_args(argv)
    width, height = (int(c) for c in args.panel.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)

    sim = Simulation.from_scene("cup")
    start = time.perf_counter()
    sim.step(args.steps)
    sim.ctx.finish()
    print(f"{args.steps} steps in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    camera = Camera.from_scene(sim.scene.camera, sim.params.domain)
    for style, size in (("particles", (width, height)), ("surface", (width, height)), ("both", (2 * width, height))):
        renderer = Renderer(sim.ctx, size, sim.params, sim.scene.obstacles, camera, style)
        image = renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                                caption=f"cup  t = {sim.time:.2f} s")
        renderer.release()
        path = args.out / f"cup_{style}.png"
        image.save(path, optimize=True)
        print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} "
              f"({path.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
