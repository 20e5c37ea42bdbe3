"""The GPU's error against Müller's direct sums on one accuracy state, at several grids.

    python3 scripts/state_error.py [--state dambreak] [--grids 32 64] [--cache DIR]
                                   [--samplings cubic6 cubic] [--plot PATH]

A state is one of glsph.tools.accuracy.STATES (the direct-sum runs are cached in DIR);
a grid n is glsph.tools.accuracy.grid_at's (the dam break: its scene's own 480x80x24 at 32,
6.4 cells per h; 240x40x12 at 16, 3.2 cells per h). Force per
mass in g, density against rho_0, overall and at the walls (glsph.tools.accuracy.metrics),
for each sampling (default: the state's own); --plot draws the force and density error
against cells per h, a line per sampling.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.tools import accuracy  # noqa: E402

GOAL_G, GOAL_DENSITY = 0.15, 0.001      # near rest, the bounds of tests/tools/test_accuracy.py at 32^3


def plot(rows, note, path):
    """Force (g RMS) and density (% rho_0 RMS) error against cells per h, a line per sampling."""
    from glsph.tools.plot import Axes, limits
    from glsph.tools.validation.plots import SAMPLING_NAMES, WALL_COLORS, image, legend
    img = image(1100, 460)
    colors = [WALL_COLORS["gpu"], WALL_COLORS["gpu_slip"], WALL_COLORS["gpu_noslip"], WALL_COLORS["direct"]]
    samplings = list(dict.fromkeys(r["sampling"] for r in rows))
    cs = [r["cells_per_h"] for r in rows]
    for panel, (key, scale, goal, title, ylabel) in enumerate((
            ("total_g_rms", 1.0, GOAL_G, f"force error, the {note} state", "|a_gpu - a_direct| / g, RMS"),
            ("density_rms", 100.0, 100 * GOAL_DENSITY, "density error", "|rho_gpu - rho_direct| / rho_0, % RMS"))):
        vals = [scale * r[key] for r in rows if r[key] > 0] + [goal]
        x0 = 90 + 540 * panel
        ax = Axes(img, (x0, 60, x0 + 430, 400), limits(cs, True), limits(vals, True), xlog=True, ylog=True,
                  title=title, xlabel="cells per h", ylabel=ylabel)
        for s, color in zip(samplings, colors):
            pts = sorted((r["cells_per_h"], scale * r[key]) for r in rows if r["sampling"] == s)
            ax.line(pts, color, 2)
            for x, y in pts:
                ax.marker(x, y, color, "o")
        ax.line([(min(cs), goal), (max(cs), goal)], (170, 170, 170), 1)
        legend(ax, x0 + 230, 80, [(SAMPLING_NAMES.get(s, s), c, "o") for s, c in zip(samplings, colors)]
               + [("the goal near rest", (170, 170, 170), "line")])
    img.save(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--state", default="dambreak", choices=accuracy.STATES)
    ap.add_argument("--grids", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--cache", default=None, help="where the direct-sum runs are kept")
    ap.add_argument("--samplings", nargs="+", default=None, help="Params.sampling values (default: the state's)")
    ap.add_argument("--plot", default=None, help="draw the errors against cells per h to this PNG")
    args = ap.parse_args(argv)
    state = accuracy.load_state(args.state, args.cache, lambda s: print(s, file=sys.stderr, flush=True))
    print(f"{state.note}\n")
    print("| grid | cells per h | sampling | force per mass, g RMS (at walls) | p99 | density error / rho_0 (at walls) |"
          " rho / rho_0 - 1, RMS (direct sums) |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for n in args.grids:
        p = accuracy.at_grid(state.params, n)
        for sampling in args.samplings or [p.sampling]:
            q = p.replace(sampling=sampling)
            m = accuracy.measure(state, q)      # the direct sums read the static wall field by it too
            rows.append({"cells_per_h": q.h / q.dx, "sampling": sampling, **m})
            grid = "x".join(str(c) for c in q.grid)
            print(f"| {grid} | {q.h / q.dx:.1f} | {sampling} | {m['total_g_rms']:.3f} ({m['total_g_rms_wall']:.3f}) | "
                  f"{m['total_g_p99']:.2f} | {m['density_rms']:.3%} ({m['density_rms_wall']:.3%}) | "
                  f"{m['compression_rms']:.1%} |", flush=True)
    if args.plot:
        plot(rows, state.name, args.plot)
        print(f"\nwrote {args.plot}", file=sys.stderr)


if __name__ == "__main__":
    main()
