"""The `glsph` command line: render image sequences, list scenes, show the GL context.

Subcommands live in COMMANDS, each a pair of functions: add_parser(subparsers)
creates its argparse parser, run(args) does the work and returns the exit
code. A new subcommand (bench, dump, stress, ...) is one more entry.

Every failure glsph expects (a GlsphError, a bad argument, a missing file)
ends with exit status 1 or 2 and one `glsph: error: ...` line on stderr, no
traceback; Ctrl-C during a render stops after the current frame (status 130)
and says how to resume.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from pathlib import Path
from typing import Callable, NamedTuple

from .tools import bench, compare, dump, stress
from .tools.commands import Parser
from .model.inputs import parse_override
from .model.errors import GlsphError, ParameterError

# Default length of `glsph render`: frames 1/20 s of simulated time apart, so the GIF
# plays in real time at 20 fps, and 60 of them: 3 s, the cup's 1.3 s pour, its fall into
# the cup and the slosh after it. The cup's kinetic energy per mass decays smoothly from
# 5.7 J/kg in the falling jet (0.25 s) to 0.12 at 2.5 s, 0.080 at 3 s and 0.052 at 4 s: a
# fourth second shows more of the same slosh for a third more of the main job's time.
DEFAULT_FRAMES = 60
DEFAULT_FRAME_INTERVAL = 0.05       # simulated seconds between frames
DEFAULT_SIZE = (640, 480)
DEFAULT_CHECKPOINT_EVERY = 10
DT_REFUSE_FACTOR = 10.0     # a render with dt over this many times the CFL bound needs --force


class Command(NamedTuple):
    add_parser: Callable   # add_parser(subparsers) -> argparse.ArgumentParser
    run: Callable          # run(args) -> int


# ---- argument types ----

def _numbers(text: str, count: int, what: str) -> tuple:
    try:
        values = tuple(float(c) for c in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{what} must be {count} comma-separated numbers, got {text!r}")
    return values


def vec3(text):
    return _numbers(text, 3, "a point")


def value_range(text):
    return _numbers(text, 2, "a range")


def image_size(text: str) -> tuple:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT in pixels, e.g. 640x480, got {text!r}")
    return int(parts[0]), int(parts[1])


def memory_size(text: str) -> int:
    from .sim.resources import parse_size
    try:
        return parse_size(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--max-memory = ")) from None


def add_run_limits(p):
    """--set and --max-memory: shared by render and info."""
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter; the value is TOML (repeatable): --set h=0.15 --set n=64")
    p.add_argument("--max-memory", type=memory_size, metavar="SIZE",
                   help="refuse a run whose estimated GPU + host memory exceeds SIZE (8G, 512M); default: "
                        "the memory available (GPU textures included on llvmpipe)")


def export_list(text: str) -> list:
    """--export's value: one name or several joined by commas (usd,mesh)."""
    from .render.job import EXPORTS
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in EXPORTS]
    if not names or unknown:
        raise argparse.ArgumentTypeError(f"must be one of {', '.join(EXPORTS)} (or several joined by commas), "
                                         f"got {text!r}")
    return names


def positive_int(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return int(text)


# ---- glsph render ----

RENDER_OPTIONS = ("frames", "steps_per_frame", "size", "style", "color", "color_range", "export",
                  "checkpoint_every")


def add_render_parser(subparsers):
    from .render import STYLES
    from .render.job import EXPORTS
    from .render.colormap import QUANTITIES
    p = subparsers.add_parser(
        "render", help="simulate a scene and write a PNG sequence, a GIF and frames.json",
        description="Simulate SCENE and write DIR/frame_NNNNN.png, DIR/SCENE.gif and DIR/frames.json "
                    "(parameters, simulated time of each frame), and on request DIR/SCENE.mp4 (--video) and "
                    "DIR/SCENE.usdc (--export usd). A checkpoint is kept in DIR so that "
                    "--resume can continue an interrupted run with identical frames.")
    p.add_argument("scene", nargs="?", metavar="SCENE",
                   help="a built-in scene (see `glsph scenes`) or a TOML scene file; optional with --resume")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder (created if needed)")
    p.add_argument("--frames", type=positive_int, metavar="N", help=f"frames to write (default {DEFAULT_FRAMES})")
    p.add_argument("--steps-per-frame", type=positive_int, metavar="K",
                   help=f"simulation steps between frames (default: {DEFAULT_FRAME_INTERVAL:g} s of simulated "
                        "time, 33 steps at the cup's dt = 0.0015)")
    p.add_argument("--size", type=image_size, metavar="WxH",
                   help=f"image size in pixels (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
    p.add_argument("--style", choices=STYLES, help="particles, the free surface, both side by side, or the "
                                                   "surface mesh (glsph.mesh) (default particles)")
    p.add_argument("--color", choices=sorted(QUANTITIES), help="what colours the particles (default speed)")
    p.add_argument("--color-range", type=value_range, metavar="LO,HI",
                   help="values at the ends of the colour bar (default: speed 0 to free fall over the domain "
                        "height, density 0.5 to 1.5 rest densities)")
    p.add_argument("--camera-eye", type=vec3, metavar="X,Y,Z", help="camera position (default: the scene's)")
    p.add_argument("--camera-target", type=vec3, metavar="X,Y,Z", help="point looked at (default: the scene's)")
    p.add_argument("--camera-fov", type=float, metavar="DEG", help="vertical field of view for a 4:3 image")
    add_run_limits(p)
    p.add_argument("--force", action="store_true",
                   help=f"run even with dt over {DT_REFUSE_FACTOR:g}x the stability bound")
    p.add_argument("--export", type=export_list, action="extend", metavar="FORMAT",
                   help="also write each frame's particles as PLY or legacy VTK, or (mesh) its liquid surface "
                        "as DIR/surface_NNNNN.ply; usd: one animated DIR/SCENE.usdc of the particles, camera and "
                        "obstacles, and with mesh the surface too (needs glsph[usd]); repeatable: --export "
                        f"usd --export mesh (one of {', '.join(EXPORTS)})")
    p.add_argument("--checkpoint-every", type=positive_int, metavar="N",
                   help=f"checkpoint every N frames (default {DEFAULT_CHECKPOINT_EVERY}; also at the end and on Ctrl-C)")
    p.add_argument("--resume", action="store_true", help="continue from DIR's checkpoint; --frames may grow")
    p.add_argument("--gif", action=argparse.BooleanOptionalAction, default=True,
                   help="write the animated DIR/SCENE.gif (e.g. cup.gif) at the end (default on)")
    p.add_argument("--video", action="store_true",
                   help="also write DIR/SCENE.mp4 (H.264) at the frame rate of the simulated time, at the end "
                        "(needs glsph[video]: imageio-ffmpeg, which brings its own ffmpeg)")
    return p


def _camera(args, scene_camera: dict) -> dict:
    camera = dict(scene_camera)
    for key, value in (("eye", args.camera_eye), ("target", args.camera_target), ("fov", args.camera_fov)):
        if value is not None:
            camera[key] = value
    return {k: (list(v) if isinstance(v, (tuple, list)) else v) for k, v in camera.items()}


def _check_dt(scene, force: bool):
    """Refuse a fixed dt far over the CFL bound: its frames would be meaningless."""
    from .sim.timestep import scene_bound
    p = scene.params
    if p.adaptive_dt or force:
        return
    moving = scene.velocity[scene.alive] if scene.alive.any() else scene.velocity
    bound, limits = scene_bound(p, moving)
    if p.dt > DT_REFUSE_FACTOR * bound:
        raise ParameterError(
            f"dt = {p.dt:g} is {p.dt / bound:.3g}x the stability bound {bound:.3g} s "
            f"({', '.join(f'{k} {v:.3g}' for k, v in limits.items())}); refused above {DT_REFUSE_FACTOR:g}x: "
            f"lower dt, set adaptive_dt=true, or pass --force")


def _new_job(args):
    from .sim import resources
    from .render.job import RenderJob, RenderSettings
    from .sim.scenes import load_scene
    from .sim.simulation import Simulation
    if args.scene is None:
        raise ParameterError("render needs a SCENE (a built-in name or a TOML file) unless --resume is given")
    overrides = dict(parse_override(text) for text in args.set)
    scene = load_scene(args.scene, **overrides)
    _check_dt(scene, args.force)
    # refuse what cannot fit before the GL context starts (Simulation checks the rest)
    resources.check_memory(resources.estimate(scene.params, len(scene.position), scene.emit_time is not None),
                           None, args.max_memory)
    sim = Simulation.from_scene(scene, max_memory=args.max_memory)
    steps = args.steps_per_frame or max(1, round(DEFAULT_FRAME_INTERVAL / sim.params.dt))
    settings = RenderSettings(
        frames=args.frames or DEFAULT_FRAMES, steps_per_frame=steps, size=args.size or DEFAULT_SIZE,
        style=args.style or "particles", color=args.color or "speed", color_range=args.color_range,
        camera=_camera(args, sim.scene.camera), export=args.export,
        checkpoint_every=args.checkpoint_every or DEFAULT_CHECKPOINT_EVERY)
    return RenderJob.start(sim, settings, args.out, args.scene)


def _resumed_job(args):
    from .render.job import RenderJob, export_names
    if args.set or args.force:
        raise ParameterError("--set and --force cannot be combined with --resume: the checkpoint fixes "
                             "the parameters")
    job = RenderJob.resume(args.out, args.frames)
    stored, header = job.settings, job.log.header
    given = dict(vars(args), export=export_names(args.export))
    mismatched = [name for name in RENDER_OPTIONS[1:]
                  if given[name] is not None and given[name] != getattr(stored, name)]
    if _camera(args, stored.camera) != stored.camera:
        mismatched.append("camera")
    if args.scene is not None and args.scene not in (header["source"], header["scene"]):
        job.release()
        raise ParameterError(f"--resume: {args.out} holds a render of {header['source']!r}, not {args.scene!r}")
    if mismatched:
        job.release()
        flags = ", ".join("--" + name.replace("_", "-") for name in mismatched)
        raise ParameterError(f"--resume: {flags} must match the run in {args.out}; a resumed run keeps its "
                             "settings (only --frames may change)")
    return job


def run_render(args) -> int:
    from .render import video
    from .render.progress import Progress
    job = _resumed_job(args) if args.resume else _new_job(args)
    make_video = args.video and video.available()
    if args.video and not make_video:       # told before the frames, not after minutes of them
        print(f"glsph: {video.missing_message()}", file=sys.stderr)
    if os.environ.get("GLSPH_DEBUG", "") not in ("", "0"):    # debug mode: a failing state is dumped
        job.sim.failure_hooks.append(dump.failure_hook(os.environ.get("GLSPH_DUMP_DIR", "glsph-failure")))
    s = job.settings
    if job.first_frame >= s.frames:
        print(f"glsph: {args.out} already holds all {s.frames} frames", file=sys.stderr)
        try:
            if make_video:          # a finished run's frames, encoded now
                print(f"wrote {job.write_video()}")
        finally:
            job.release()
        return 0

    def request_stop(signum, frame):
        if job.stop_requested:              # a second Ctrl-C aborts at once
            raise KeyboardInterrupt
        job.stop_requested = True
        print("\nglsph: stopping after this frame (Ctrl-C again to abort)", file=sys.stderr, flush=True)

    progress = Progress(s.frames, job.first_frame)
    previous = signal.signal(signal.SIGINT, request_stop)
    try:
        completed = job.run(progress)
    except BaseException:
        job.release()
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
        progress.close()
    _report_timing(job)
    if not completed:
        scene = args.scene or job.log.header["source"]
        print(f"glsph: stopped after {job.last_frame + 1} of {s.frames} frames (checkpoint saved); continue with:\n"
              f"  glsph render {scene} --out {args.out} --resume", file=sys.stderr)
        job.release()
        return 130
    try:
        made = [job.write_gif().name] if args.gif else []
        if make_video:
            made.append(job.write_video().name)
        if job.usd is not None:
            made.append(job.usd.path.name)
    finally:
        job.release()
    print(f"wrote {s.frames} frames to {args.out} ({', '.join(made + ['frames.json'])})")
    return 0


def _report_timing(job):
    from .render.progress import duration
    s, t = job.settings, job.timing
    rendered = job.last_frame + 1 - job.first_frame
    if not rendered:
        return
    # the steps actually run: frame 0 takes none, a resumed run skips those before its checkpoint
    per_step = f", {1000 * t['simulation'] / t['steps']:.1f} ms/step" if t["steps"] else ""
    total = duration(sum(t[k] for k in ("simulation", "rendering", "output")))
    print(f"glsph: {rendered} frames at {s.size[0]}x{s.size[1]} in {total}: "
          f"simulation {t['simulation'] / rendered:.3f} s/frame ({t['steps']} steps in all{per_step}), "
          f"rendering {t['rendering'] / rendered:.3f} s/frame, output {t['output'] / rendered:.3f} s/frame",
          file=sys.stderr)


# ---- glsph scenes / glsph info ----

def add_scenes_parser(subparsers):
    return subparsers.add_parser("scenes", help="list the built-in scenes",
                                 description="List the built-in scenes with a one-line description each.")


def run_scenes(args) -> int:
    from .sim.scenes import describe
    scenes = describe()
    width = max(len(name) for name in scenes)
    for name, text in scenes.items():
        print(f"{name.ljust(width)}  {text}")
    return 0


def add_info_parser(subparsers):
    p = subparsers.add_parser("info", help="show the OpenGL renderer and limits, and what a scene would need",
                              description="Create the headless context and print what glsph will run on "
                                          "(llvmpipe means software rendering on the CPU). With SCENE, also "
                                          "the scene's estimated memory and time per step, and whether it fits.")
    p.add_argument("scene", nargs="?", metavar="SCENE", help="a built-in scene or a TOML scene file")
    add_run_limits(p)
    return p


def run_info(args) -> int:
    from . import __version__
    from .sim import resources
    from .gpu.context import get_context, limits
    ctx = get_context()
    print(f"glsph {__version__}")
    for key, value in limits(ctx).items():
        print(f"{key}: {value}")
    if args.scene is None:
        if args.set:
            raise ParameterError("--set needs a SCENE")
        return 0
    from .model import resolution
    from .sim.scenes import load_scene
    scene = load_scene(args.scene, **dict(parse_override(text) for text in args.set))
    est = resources.estimate(scene.params, len(scene.position), scene.emit_time is not None,
                             positions=scene.position[scene.alive], obstacles=scene.obstacles)
    print(f"scene: {scene.name}")
    for line in resolution.describe(scene.params) + est.lines():
        print(line)
    available = resources.host_available()
    if available is not None:
        print(f"memory available: {resources.size_text(available)} (MemAvailable)")
    resources.check(est, ctx.info, args.max_memory)     # refused: the error line, exit status 1
    print("fits: yes")
    return 0


COMMANDS = [
    Command(add_render_parser, run_render),
    Command(add_scenes_parser, run_scenes),
    Command(add_info_parser, run_info),
    Command(dump.add_parser, dump.run),
    Command(bench.add_parser, bench.run_command),
    Command(stress.add_parser, stress.run_command),
    Command(compare.add_parser, compare.run_command),
]


def build_parser() -> Parser:
    parser = Parser(prog="glsph", description="SPH liquids on the GPU through OpenGL splatting (Kolb & Cuntz 2005).")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(subparsers).set_defaults(run=command.run)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except GlsphError as exc:
        print(f"glsph: error: {exc}", file=sys.stderr)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"glsph: error: {where}{exc.strerror or exc}", file=sys.stderr)
    except KeyboardInterrupt:
        print("\nglsph: interrupted", file=sys.stderr)
        return 130
    return 1


if __name__ == "__main__":
    sys.exit(main())
