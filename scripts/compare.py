#!/usr/bin/env python3
"""Run `glsph compare` on every scene and write docs/compare.md and docs/images/compare/.

    python3 scripts/compare.py                       # the scenes' default grids and lengths
    python3 scripts/compare.py --out /tmp/cmp --steps-scale 0.25    # a quicker look
    python3 scripts/compare.py --report-only     # compare.md again from images/compare/*_numbers.csv

The runs, curves, plots and numbers are glsph.tools.compare's, the summary
glsph.tools.compare_report's; this script only loops over the scenes.
"""
import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.tools import compare, compare_report  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="docs folder (default: the repository's)")
    p.add_argument("--steps-scale", type=float, default=1.0, help="scale every scene's default steps")
    p.add_argument("--grid", type=int, help="the GPU's grid for every scene (glsph compare --grid)")
    p.add_argument("--scenes", default=",".join(compare.SCENES), help="comma-separated scenes")
    p.add_argument("--report-only", action="store_true", help="run nothing: rewrite compare.md from the CSVs")
    p.add_argument("--command", help="the command line to state in compare.md (default: this one)")
    p.add_argument("--minutes", type=float, help="with --report-only: the runs' total time to state")
    args = p.parse_args(argv)
    images = args.out / "images" / "compare"
    start = time.perf_counter()
    results = {}
    for scene in args.scenes.split(","):
        if args.report_only:
            results[scene] = compare_report.read_numbers(images / f"{scene}_numbers.csv")
            continue
        steps = max(10, round(compare.DEFAULT_STEPS[scene] * args.steps_scale))
        results[scene] = compare.run(scene, images, steps, args.grid)
    elapsed = 60 * args.minutes if args.report_only and args.minutes else time.perf_counter() - start
    flags = " ".join(f for f in (f"--steps-scale {args.steps_scale:g}" if args.steps_scale != 1 else "",
                                 f"--grid {args.grid}" if args.grid else "") if f)
    from glsph.gpu.context import get_context
    info = (f"{get_context().info.get('GL_RENDERER', '?')}, {time.strftime('%Y-%m-%d')}, "
            f"{elapsed / 60:.1f} min in all")
    command = args.command or f"python3 scripts/compare.py {flags}".strip()
    text = compare_report.markdown(results, command, info, "images/compare")
    (args.out / "compare.md").write_text(text)
    print(f"wrote {args.out / 'compare.md'} and {images} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
