"""`glsph dump SCENE --step K --out DIR`: the dump from the command line."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ...model.inputs import parse_override
from .driver import dump, plan
from .files import load_manifest
from .layout import PASSES
from .oracle_errors import brief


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
    from ...sim.simulation import Simulation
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
        parts = [f"{name} {brief(e['relative'])}" for name, e in manifest["oracle"]["errors"].items()]
        integ = manifest["oracle"]["integrate"]
        if integ:
            parts += [f"integrate {k} {brief(integ[k]['relative'])}" for k in ("position", "velocity")]
        print(f"relative errors against the oracle: {', '.join(parts)} (tables in {directory / 'errors.md'})")
    sys.stdout.flush()
    return 0
