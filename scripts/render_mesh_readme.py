"""Render docs/mesh.md's surface-mesh picture: the cup drawn from its exported mesh.

    python3 scripts/render_mesh_readme.py       # docs/images/cup_mesh.png

Three 480x360 panels side by side: at t = 1.1 s (733 steps, the jet still
falling into a filling cup) the screen-space surface style and the mesh
style, then the mesh style at t = 3.0 s (2000 steps, settled). The mesh is
glsph.mesh.surface_mesh_of(sim) on its defaults (--method picks the extraction), the one
`--export mesh` writes.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from glsph import Simulation  # noqa: E402
from glsph.mesh import surface_mesh_of  # noqa: E402
from glsph.render import Camera, Renderer  # noqa: E402


def panel(sim, style, size, camera, method):
    renderer = Renderer(sim.ctx, size, sim.params, sim.scene.obstacles, camera, style)
    mesh = surface_mesh_of(sim, method=method) if style == "mesh" else None
    label = "mesh" if style == "mesh" else "screen-space surface"
    image = renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                            caption=f"cup  t = {sim.time:.2f} s  {label}", mesh=mesh)
    renderer.release()
    return np.asarray(image), (len(mesh[1]) if mesh is not None else 0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", default="733,2000", help="the two step counts, comma-separated")
    parser.add_argument("--panel", default="480x360", help="size of one panel, WxH")
    parser.add_argument("--method", default="auto", choices=("auto", "tetra", "skimage"),
                        help="the extraction (glsph.mesh.MeshSettings.method)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "cup_mesh.png")
    args = parser.parse_args(argv)
    size = tuple(int(c) for c in args.panel.split("x"))
    first, second = (int(s) for s in args.steps.split(","))
    sim = Simulation.from_scene("cup")
    camera = Camera.from_scene(sim.scene.camera, sim.params.domain)
    start = time.perf_counter()
    sim.step(first)
    panels = [panel(sim, "surface", size, camera, args.method), panel(sim, "mesh", size, camera, args.method)]
    sim.step(second - first)
    panels.append(panel(sim, "mesh", size, camera, args.method))
    print(f"{second} steps and three panels in {time.perf_counter() - start:.1f} s; "
          f"mesh triangles {panels[1][1]} and {panels[2][1]}", file=sys.stderr)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.hstack([p[0] for p in panels])).save(args.out, optimize=True)
    print(f"wrote {args.out} ({args.out.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
