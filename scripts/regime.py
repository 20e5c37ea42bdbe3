#!/usr/bin/env python3
"""Where particles pair, and the grid's force error, against the kernel radius h.

    python3 scripts/regime.py           # 34 min on llvmpipe, 2 cores shared with four other runs

Study 1: the dam break's model on a column 8 x 16 x 8 spacings at rest in a closed box,
h = 2.0, 2.4, 3.0, 3.5, 4.0 spacings at 4-5.25 cells per h, settled 0.05 s from the
lattice then free (0.2 s on the GPU, 0.05 s by the direct sums): the fraction paired,
kinetic energy, the top's drift, stand-off and ms per step. Study 2: at h = 2.4 spacings
the GPU's force and density error against the direct sums on a 12^3 column settled by
the direct sums, at 3.2, 4, 4.8, 6.4 and 8 cells per h (glsph.tools.validation.regime).
Prints both as markdown and draws docs/images/regime.png.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from glsph.tools.validation import regime as R  # noqa: E402


def log(message):
    print(message, file=sys.stderr, flush=True)


def paired_at(r, t):
    """The run's paired fraction at its first sample at or after t (to set the GPU beside
    the direct sums' shorter run)."""
    at = np.flatnonzero(r["t"] >= t - 1e-9)
    return f"{100 * r['paired_curve'][at[0]]:.1f}%" if t > 0 and len(at) else "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-free", type=float, default=0.2, help="GPU free run after settling, s")
    ap.add_argument("--t-free-direct", type=float, default=0.05, help="direct sums' free run, s (0: none)")
    ap.add_argument("--t-settle", type=float, default=0.05)
    ap.add_argument("--h", type=float, nargs="*", default=list(R.H_OVER_S), help="h in spacings")
    ap.add_argument("--no-accuracy", action="store_true", help="study 1 only (no figure)")
    ap.add_argument("--repulsion", type=float, default=0.0,
                    help="study 1's short-range part (Params.repulsion; default 0, Müller's pair force)")
    ap.add_argument("--methods", nargs="+", default=["gpu", "direct"], choices=["gpu", "direct"])
    ap.add_argument("--out", default=str(ROOT / "docs" / "images" / "regime.png"))
    args = ap.parse_args()

    rows = []
    for method, t_free in (("gpu", args.t_free), ("direct", args.t_free_direct)):
        if t_free <= 0 or method not in args.methods:
            continue
        for k in args.h:
            r = R.run_pairing(k, method, t_settle=args.t_settle, t_free=t_free, repulsion=args.repulsion)
            log(f"  {method} h = {k:g} s: paired {r['paired']:.3f}, {r['ms_per_step']:.0f} ms/step")
            rows.append(r)
    print(f"Study 1: a {R.COLUMN} column at rest, settled {args.t_settle:g} s, then free "
          f"({args.t_free:g} s GPU, {args.t_free_direct:g} s direct sums), repulsion {args.repulsion:g}\n")
    print("| h / s | method | cells per h | grid | dt (ms) | paired (settled) | paired (end) | KE (g a) | "
          "top drift (s) | stand-off x / z / floor (s) | on a face | ms/step | paired at the direct sums' end |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["h_over_s"], r["method"] != "gpu")):
        so = r["stand_off"]
        print(f"| {r['h_over_s']:g} | {r['method']} | {r['cells_per_h']:.2f} | {'x'.join(map(str, r['grid']))} | "
              f"{1e3 * r['dt']:.4f} | {100 * r['paired_start']:.1f}% | {100 * r['paired']:.1f}% | "
              f"{r['kinetic_end']:.2e} | {r['top_drift']:+.2f} | {so['x']:.2f} / {so['z']:.2f} / {so['floor']:.2f} | "
              f"{so['on_face']} | {r['ms_per_step']:.0f} | {paired_at(r, args.t_free_direct)} |")
    for method in ("gpu", "direct"):
        sel = [r for r in rows if r["method"] == method]
        if sel:
            onset = R.measured_onset([r["h_over_s"] for r in sel], [r["paired"] for r in sel])
            where = f"h = {onset:g} s" if onset is not None else f"not within h = {min(args.h):g}-{max(args.h):g} s"
            print(f"\npairing begins ({method}, over {100 * R.PAIRED_ONSET:g}% paired at the end): {where}")

    if args.no_accuracy:
        return
    log("study 2: settling the 12^3 column by the direct sums")
    state = R.accuracy_state(free_steps=20)
    errs = R.run_accuracy(state, log=log)
    print(f"\nStudy 2: h = {R.ACCURACY_H:g} s, {state.note} then 20 free steps "
          f"({errs[0]['count']} particles, {errs[0]['wall_particles']} within h/4 of a wall)\n")
    print("| cells per h | grid | force rms (g) | force p99 (g) | rms at walls (g) | rms inside (g) | net (g) | "
          "density rms (% rho_0) | density p99 (% rho_0) | direct sums' force (g rms) | ms/step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in errs:
        print(f"| {r['cells_per_h']:.1f} | {'x'.join(map(str, r['grid']))} | {r['total_g_rms']:.3f} | "
              f"{r['total_g_p99']:.3f} | {r['total_g_rms_wall']:.3f} | {r['total_g_rms_inside']:.3f} | "
              f"{r['total_net_g']:.3f} | {100 * r['density_rms']:.3f} | {100 * r['density_p99']:.3f} | "
              f"{r['total_ref_g_rms']:.2f} | {r['ms_per_step']:.0f} |")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    R.plot_regime(rows, errs, args.out)
    log(f"wrote {args.out}")


if __name__ == "__main__":
    main()
