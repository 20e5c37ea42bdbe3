"""What the surface mesh adds to a frame of `glsph render cup`, side by side in one run.

    python3 scripts/mesh_bench.py [--frames 80] [--scene cup]

The render job's default settings (33 steps a frame, 640x480, particles):
each frame is simulated, rendered and written as PNG exactly as `glsph render`
does, then its mesh is made (the surface field pass + marching tetrahedra)
and written as PLY, each part timed with the GPU finished. The table gives the
mean per frame over the pour, the fall into the cup and the settled liquid,
and the mesh's share of the frame: `--export mesh` costs mesh / (frame) more.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import numpy as np  # noqa: E402

import glsph  # noqa: E402
from glsph import cli, frames  # noqa: E402
from glsph.mesh import write_mesh_ply  # noqa: E402
from glsph.render.job import RenderJob, RenderSettings  # noqa: E402


def timed_frames(scene: str, count: int, out: Path):
    sim = glsph.Simulation.from_scene(scene)
    steps = max(1, round(cli.DEFAULT_FRAME_INTERVAL / sim.params.dt))
    settings = RenderSettings(frames=count, steps_per_frame=steps, size=cli.DEFAULT_SIZE, style="particles",
                              color="speed", color_range=None, camera=dict(sim.scene.camera), export=None,
                              checkpoint_every=cli.DEFAULT_CHECKPOINT_EVERY)
    job = RenderJob.start(sim, settings, out, scene)
    rows = []
    for index in range(count):
        t0 = time.perf_counter()
        sim.step(index * steps - sim.steps_done)
        sim.ctx.finish()
        t1 = time.perf_counter()
        image = job.renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                                    caption=f"{scene}  t = {sim.time:.3f} s")
        frames.write_png(out / frames.FRAME_PATTERN.format(index), image)
        t2 = time.perf_counter()
        vertices, faces, normals = sim.surface_mesh()
        t3 = time.perf_counter()
        write_mesh_ply(out / frames.SURFACE_PATTERN.format(index), vertices, faces, normals)
        t4 = time.perf_counter()
        rows.append((index, t1 - t0, t2 - t1, t3 - t2, t4 - t3, len(faces)))
    job.release()
    sim.release()
    return steps, np.array(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=cli.DEFAULT_FRAMES)
    parser.add_argument("--scene", default="cup")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        steps, rows = timed_frames(args.scene, args.frames, Path(tmp))
    print(f"{args.scene}: {args.frames} frames of {steps} steps at {cli.DEFAULT_SIZE[0]}x{cli.DEFAULT_SIZE[1]}; "
          "mean seconds per frame")
    print("| frames | simulate | render + PNG | frame | mesh (field + extraction) | PLY | mesh + PLY / frame | triangles |")
    print("|---|---|---|---|---|---|---|---|")
    thirds = np.array_split(rows[1:], 3)          # frame 0 is the state before any step
    for part in thirds + [rows[1:]]:
        sim_s, render_s, mesh_s, ply_s = (part[:, c].mean() for c in (1, 2, 3, 4))
        frame_s = sim_s + render_s
        label = f"{int(part[0, 0])}-{int(part[-1, 0])}" + (" (all)" if len(part) == len(rows) - 1 else "")
        print(f"| {label} | {sim_s:.3f} | {render_s:.3f} | {frame_s:.3f} | {mesh_s:.3f} | {ply_s:.3f} | "
              f"{(mesh_s + ply_s) / frame_s:.1%} | {int(part[:, 5].mean())} |")


if __name__ == "__main__":
    main()
