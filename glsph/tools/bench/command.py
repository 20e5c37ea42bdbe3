"""`glsph bench` and scripts/bench.py: the command line of the benchmark."""
from __future__ import annotations

import sys
from pathlib import Path

from ...model.errors import GlsphError, ParameterError
from ..commands import Parser
from .measure import Settings, run
from .plots import rebuild
from .sweep import sweep


DESCRIPTION = ("Measure ms per step (wall clock and per pass by GL timer queries) and the error against "
               "Müller's float64 direct sums (force per mass in g, density against rho_0, near walls and "
               "inside) over a sweep of grids, knobs, kernel radii and particle counts, beside a plain-numpy "
               "cell-list baseline; write DIR/results.csv, results.md, bench_pareto.png, bench_figure4.png.")


def add_parser(subparsers):
    return _options(subparsers.add_parser("bench", help="time per step against error; the paper's Figure 4",
                                           description=DESCRIPTION))


def _options(p):
    p.add_argument("--quick", action="store_true", help="a small sweep (a few minutes on llvmpipe, 2 cores; the "
                   "first run also builds the direct-sum states)")
    p.add_argument("--out", type=Path, default=Path("bench"), metavar="DIR",
                   help="output folder (default ./bench); the direct-sum states are cached there")
    p.add_argument("--budget", type=float, metavar="SECONDS",
                   help="wall-clock timing per configuration (default 6, --quick 2)")
    p.add_argument("--no-baseline", action="store_true", help="skip the numpy baseline")
    p.add_argument("--report-only", action="store_true",
                   help="measure nothing: rewrite results.md and the plots from DIR/results.csv")
    p.add_argument("--only", metavar="GROUPS", help="comma-separated groups of the sweep to run: grid, pareto, "
                   "accuracy, paper_scheme, states, h, count, regimes (e.g. --only accuracy,pareto)")
    peers = p.add_argument_group("peers (needs pip install -e .[peers]; writes DIR/peers.md and peers.json)")
    peers.add_argument("--peers", action="store_true", help="instead of the sweep: glsph at each grid beside "
                       "Taichi and Warp on the same blocks, h = 0.2 and h = 2.4 spacings, in one run")
    peers.add_argument("--large", action="store_true", help="with --peers: the 50176-particle block too "
                       "(minutes per step for the direct sums and the CPU peers)")
    peers.add_argument("--device", choices=("cpu", "cuda"), default="cpu",
                       help="with --peers: the peers' device (glsph runs on whatever EGL gives)")
    peers.add_argument("--rounds", type=int, default=3, help="with --peers: timing rounds (default 3)")
    peers.add_argument("--max-pairs", type=float, metavar="PAIRS", help="with --peers: skip glsph's grids past "
                       "this many particle-cell pairs within h (default 8e8: seconds per step on llvmpipe)")
    return p


def prefix_is_peers(args) -> bool:
    return getattr(args, "command_prefix", "").endswith("peers.py")


def run_peers(args) -> int:
    from .peers.run import COUNTS, LARGE, QUICK_GRIDS, PeerSettings, run as run_peer_bench
    settings = PeerSettings(out=args.out, device=args.device, rounds=args.rounds)
    if args.max_pairs:
        settings.max_pairs = args.max_pairs
    if args.quick:
        settings.counts, settings.grids, settings.rounds, settings.steps = (2448,), dict(QUICK_GRIDS), 2, 3
    if args.large:
        settings.counts = tuple(settings.counts) + (LARGE,)
    flags = ["" if prefix_is_peers(args) else "--peers", "--quick" if args.quick else "", "--large" if args.large else "", f"--out {args.out}",
             f"--device {args.device}" if args.device != "cpu" else "",
             f"--rounds {args.rounds}" if args.rounds != 3 else "",
             f"--max-pairs {args.max_pairs:g}" if args.max_pairs else ""]
    prefix = getattr(args, "command_prefix", "glsph bench")
    run_peer_bench(settings, command=prefix + " " + " ".join(f for f in flags if f))
    return 0


def run_command(args) -> int:
    if args.peers:
        return run_peers(args)
    if args.report_only:
        rebuild(args.out)
        return 0
    settings = Settings(out=args.out, baseline=not args.no_baseline,
                        budget_s=args.budget or (2.0 if args.quick else 6.0))
    if args.quick:
        settings.max_steps, settings.min_steps = 12, 4
        settings.baseline_budget_s = 1.0
    flags = [("--quick" if args.quick else ""), f"--out {args.out}", (f"--budget {args.budget:g}" if args.budget else ""),
             ("--no-baseline" if args.no_baseline else "")]
    groups = sweep(args.quick)
    if args.only:
        wanted = [g.strip() for g in args.only.split(",") if g.strip()]
        unknown = sorted(set(wanted) - set(groups))
        if unknown:
            raise ParameterError(f"--only: unknown group(s) {unknown}; this sweep has {sorted(groups)}")
        groups = {g: groups[g] for g in wanted}
        flags.append(f"--only {','.join(wanted)}")
    prefix = getattr(args, "command_prefix", "glsph bench")
    run(groups, settings, command=prefix + " " + " ".join(f for f in flags if f))
    return 0


def main(argv=None, prog="scripts/bench.py") -> int:
    """scripts/bench.py (and scripts/peers.py): the same command without the console entry
    point, and the same one-line errors."""
    args = _options(Parser(prog=prog, description=DESCRIPTION)).parse_args(argv)
    args.command_prefix = "python3 " + prog
    try:
        return run_command(args)
    except GlsphError as exc:
        print(f"glsph: error: {exc}", file=sys.stderr)
        return 1
