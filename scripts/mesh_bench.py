"""What the surface mesh adds to a frame of `glsph render cup`, side by side in one run.

    python3 scripts/mesh_bench.py [--frames 80] [--scene cup]

The render job's default settings (33 steps a frame, 640x480, particles):
each frame is simulated, rendered and written as PNG exactly as `glsph render`
does, then its surface field is splatted and read back, the mesh extracted by
both methods (numpy marching tetrahedra; scikit-image's marching cubes, where
installed) and written as PLY, each part timed with the GPU finished. The table
gives the mean per frame over the pour, the fall into the cup and the settled
liquid, and what `--export mesh` adds to a frame with each method.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import numpy as np  # noqa: E402

import glsph  # noqa: E402
from glsph import cli  # noqa: E402
from glsph.render import frames
from glsph.mesh import MeshSettings, SurfaceField, extractor, library, surface_field, write_mesh_ply  # noqa: E402
from glsph.render.job import RenderJob, RenderSettings  # noqa: E402


def timed_frames(scene: str, count: int, out: Path):
    sim = glsph.Simulation.from_scene(scene)
    steps = max(1, round(cli.DEFAULT_FRAME_INTERVAL / sim.params.dt))
    settings = RenderSettings(frames=count, steps_per_frame=steps, size=cli.DEFAULT_SIZE, style="particles",
                              color="speed", color_range=None, camera=dict(sim.scene.camera), export=None,
                              checkpoint_every=cli.DEFAULT_CHECKPOINT_EVERY)
    job = RenderJob.start(sim, settings, out, scene)
    rows = []
    field_pass, settings = SurfaceField(sim.ctx), MeshSettings()
    methods = ["tetra", "skimage"] if library.available() else ["tetra"]
    for index in range(count):
        t0 = time.perf_counter()
        sim.step(index * steps - sim.steps_done)
        sim.ctx.finish()
        t1 = time.perf_counter()
        image = job.renderer.render(sim.state.current.position, sim.state.current.velocity, sim.count,
                                    caption=f"{scene}  t = {sim.time:.3f} s")
        frames.write_png(out / frames.FRAME_PATTERN.format(index), image)
        t2 = time.perf_counter()
        field, grid = surface_field(sim, field_pass, settings)      # the readback of positions included
        row = [index, t1 - t0, t2 - t1, time.perf_counter() - t2]
        for method in methods:
            t3 = time.perf_counter()
            mesh = extractor(method)(field, settings.level, grid.origin, grid.cell) if field is not None else None
            t4 = time.perf_counter()
            if mesh is not None:
                write_mesh_ply(out / frames.SURFACE_PATTERN.format(index), *mesh)
            row += [t4 - t3, time.perf_counter() - t4, len(mesh[1]) if mesh is not None else 0]
        rows.append(row + [0.0] * (10 - len(row)))
    field_pass.release()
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
          "mean seconds per frame (skimage: 0 where scikit-image is not installed)")
    print("| frames | simulate | render + PNG | field pass | tetra: extract | PLY | triangles | added | "
          "skimage: extract | PLY | triangles | added |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for part in np.array_split(rows[1:], 3) + [rows[1:]]:       # frame 0 is the state before any step
        m = part.mean(axis=0)
        frame = m[1] + m[2]
        label = f"{int(part[0, 0])}-{int(part[-1, 0])}" + (" (all)" if len(part) == len(rows) - 1 else "")
        print(f"| {label} | {m[1]:.3f} | {m[2]:.3f} | {m[3]:.3f} | {m[4]:.3f} | {m[5]:.3f} | {int(m[6])} | "
              f"{(m[3] + m[4] + m[5]) / frame:.1%} | {m[7]:.3f} | {m[8]:.3f} | {int(m[9])} | "
              f"{(m[3] + m[7] + m[8]) / frame:.1%} |")


if __name__ == "__main__":
    main()
