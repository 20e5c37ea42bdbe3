"""Which surface field: the smoothed indicator's kernel support and level, measured.

    python3 scripts/mesh_study.py [--checkpoint cup2000.npz]

Two states: the cup scene settled (2000 steps on its defaults, about 75 s on
llvmpipe; --checkpoint loads or saves that state) and a lattice ball of 917
particles at rest density. For each field setting it prints the cup mesh's
enclosed volume against N m / rho_0, the ball's mean curvature radius and
volume against the particles' volume-equivalent radius (3 N m / (4 pi rho_0))^(1/3),
and the cup mesh's triangles and time (field pass + extraction). Extraction
is tetra.py's marching tetrahedra except in the row that names skimage.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import numpy as np  # noqa: E402

import glsph  # noqa: E402
from glsph.mesh import (closed_and_oriented, enclosed_volume, library, mean_curvature_radius,  # noqa: E402
                        surface_mesh_of)

VARIANTS = [dict(radius=r, level=level) for r in (2.0, 2.5, 3.0, 3.5, 4.0) for level in (0.3, 0.4, 0.5)] + [
    dict(radius=3.0, level=0.4, weights="density"), dict(radius=3.0, level=0.4, cell=1 / 3),
    dict(radius=3.0, level=0.4, cell=0.75), dict(radius=3.0, level=0.4, method="skimage")]


def settled_cup(checkpoint):
    if checkpoint and Path(checkpoint).is_file():
        return glsph.Simulation.load_checkpoint(checkpoint)
    sim = glsph.Simulation.from_scene("cup")
    sim.step(2000)
    if checkpoint:
        sim.save_checkpoint(checkpoint)
    return sim


def lattice_ball(spacing=0.02, radius_in_spacings=6):
    g = np.arange(-radius_in_spacings - 2, radius_in_spacings + 3) * spacing
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x = x[np.linalg.norm(x, axis=1) <= radius_in_spacings * spacing] + 0.5
    params = glsph.Params.create(n=16, h=0.15, mass=spacing ** 3, rest_density=1.0, gas_constant=1.0, dt=1e-4)
    return glsph.Simulation(params, x, warn_dt=False)


def volume_of(sim):
    return sim.count * sim.params.mass / sim.params.rest_density


def row(cup, ball, variant):
    variant = {"method": "tetra", **variant}         # the numpy extraction unless the row says otherwise
    surface_mesh_of(cup, **variant)                 # compile the variant first
    t0 = time.perf_counter()
    v, f, _ = surface_mesh_of(cup, **variant)
    ms = 1e3 * (time.perf_counter() - t0)
    bv, bf, _ = surface_mesh_of(ball, **variant)
    assert closed_and_oriented(f) and closed_and_oriented(bf)
    r_eq = (3 * volume_of(ball) / (4 * np.pi)) ** (1 / 3)
    name = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in variant.items()
                     if (k, v) != ("method", "tetra"))
    return (f"| {name} | {enclosed_volume(v, f) / volume_of(cup) - 1:+.1%} | "
            f"{mean_curvature_radius(bv, bf) / r_eq - 1:+.1%} | {enclosed_volume(bv, bf) / volume_of(ball) - 1:+.1%} | "
            f"{len(f)} | {ms:.0f} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", help="the settled cup: loaded if it exists, else computed and saved here")
    args = parser.parse_args()
    cup, ball = settled_cup(args.checkpoint), lattice_ball()
    print(f"settled cup: {cup.count} particles after {cup.steps_done} steps; ball: {ball.count} particles")
    print("| field (radius, cell in spacings) | cup volume vs N m/rho_0 | ball curvature radius vs R_eq "
          "| ball volume | cup triangles | cup ms |")
    print("|---|---|---|---|---|---|")
    for variant in VARIANTS:
        if variant.get("method") == "skimage" and not library.available():
            continue
        print(row(cup, ball, variant), flush=True)


if __name__ == "__main__":
    main()
