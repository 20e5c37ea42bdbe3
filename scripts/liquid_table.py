#!/usr/bin/env python3
"""Is it a liquid? The built-in scenes' table: paired, kinetic energy, the fastest particle over
the last second, the top's drift, the stand-off from the walls, ms per step and seconds per
simulated second (glsph.tools.validation.liquid), on the GPU and by the direct sums.

    python3 scripts/liquid_table.py [--scenes tank paper-tank cup paper-cup] [--t-end 2]
                                    [--direct] [--out liquid.json]
    python3 scripts/liquid_table.py --ring [--t-end 1.5] [--direct]

A second table follows the first: what the paired particles have that the others lack (how
many are under rest density, where the clamped pressure is 0; their neighbours within h).
--set FIELD=VALUE (repeatable) overrides a Params field in every run, e.g. --set
clamp_pressure=false.

--ring instead runs the tank with a ring standing through its pool (liquid.ring_in_tank): the
kinetic energy, fastest particle, top and pairing every 0.25 s, whether an obstacle's walls keep
the liquid's energy.

`paper-tank` is the tank in the paper's regime (h = 4 spacings on 32^3, the paper cup's model:
glsph.tools.accuracy.paper_tank_spec); the others are built-in scenes. --direct adds the same
run by the float64 direct sums (minutes per second of a 2400-particle scene)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from glsph.model.files import write_atomic  # noqa: E402
from glsph.model.errors import ParameterError  # noqa: E402
from glsph.model.inputs import parse_override  # noqa: E402
from glsph.tools.accuracy import paper_tank_spec  # noqa: E402
from glsph.tools.validation import liquid  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=["tank", "paper-tank", "cup", "paper-cup"])
    ap.add_argument("--t-end", type=float, help="simulated seconds per run (default 2, with --ring 1.5)")
    ap.add_argument("--direct", action="store_true", help="also run each scene by the direct sums")
    ap.add_argument("--out", help="write the rows as JSON here as well")
    ap.add_argument("--ring", action="store_true", help="the tank with a ring standing in its pool instead")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override a Params field in every run (a TOML value: false, 1e-3, [64, 64, 64])")
    args = ap.parse_args()
    try:
        overrides = dict(parse_override(text) for text in args.set)
    except ParameterError as e:
        raise SystemExit(f"liquid_table.py: {e}")
    if args.ring:
        return ring(args, 1.5 if args.t_end is None else args.t_end)
    t_end = 2.0 if args.t_end is None else args.t_end
    rows = []
    for name in args.scenes:
        scene = paper_tank_spec() if name == "paper-tank" else name
        for method in ("gpu", "direct") if args.direct else ("gpu",):
            rows.append(liquid.measure(scene, t_end, method, log=lambda m: print(m, file=sys.stderr), **overrides))
            print("\n".join(liquid.table(rows[-1:])[2:]), flush=True)
    print("\n".join(liquid.table(rows)))
    print()
    print("\n".join(liquid.cause_table(rows)))
    if args.out:
        write_atomic(Path(args.out), json.dumps(rows, indent=1, default=str).encode())


def ring(args, t_end):
    print("| method | t (s) | kinetic (J/kg) | fastest (m/s) | top (m) | paired |\n|---|---|---|---|---|---|")
    for method in ("gpu", "direct") if args.direct else ("gpu",):
        for r in liquid.ring_in_tank(t_end, method, log=lambda m: print(m, file=sys.stderr)):
            print(f"| {method} | {r['t']:.2f} | {r['kinetic']:.2g} | {r['fastest']:.2f} | {r['top']:.3f} | "
                  f"{r['paired']:.1%} |", flush=True)


if __name__ == "__main__":
    main()
