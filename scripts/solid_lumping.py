"""A speed lever measured and not kept: lumping the frozen solid's cells (wall_force = "solid").

The solid pass draws one sprite per solid cell of the margin. Lumping the cells `depth` or
more layers beyond their box face four to one along the face (the group's first cell
holds the group's mass) would cut the sprites, but it moves the solid's push: near the
wall the solid's pressure k (D - rho_0) is a small difference that the liquid's own
lattice makes vary from cell to cell. This prints, per lumping depth, the sprites within
reach and the change of the push on every particle against the model's cells, by the
float64 direct sums over the cells (as glsph.reference.solid.solid_force), in g, on the
scenes' settled starts or on checkpoints. The solid pass's time for each depth was
measured in a scratch build (docs/bench.md, "Speed levers tried").

    python3 scripts/solid_lumping.py [--scenes tank dambreak CHECKPOINT.npz] [--depths 0 1 2 3]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from glsph.model.kernels import kernel_constants  # noqa: E402
from glsph.model.reach import box_face, in_plane_axes  # noqa: E402
from glsph.model.walls import cell_centres, wall_field  # noqa: E402
from glsph.reference.pairs import accumulate  # noqa: E402
from glsph.reference.solid import cell_density, solid_pairs, weights  # noqa: E402
from glsph.reference.sph import density_kernel  # noqa: E402


def state(name: str):
    """(params, alive positions, obstacles) of a built-in scene's start or a checkpoint."""
    import glsph
    if name.endswith(".npz"):
        sim = glsph.Simulation.load_checkpoint(name)
        particles = sim.read_particles()
        out = sim.params, particles["position"][particles["alive"]], sim.obstacles
        sim.release()
        return out
    from glsph.sim.scenes import load_scene
    scene = load_scene(name)
    return scene.params, scene.position[scene.alive], scene.obstacles


def lumped(params, solid, depth) -> np.ndarray:
    """The mass in cells per solid cell within h of the box: cells `depth` or more layers
    beyond their face lumped two by two along it onto the group's first (along u, then v)."""
    c = cell_centres(params).reshape(solid.shape + (3,))
    beyond = np.maximum(np.maximum(-c, c - np.asarray(params.domain)), 0.0)
    k, j, i = np.nonzero(solid & (np.linalg.norm(beyond, axis=-1) < params.h))
    cells = np.column_stack([i, j, k])
    face = box_face(params, c[k, j, i])
    n, m = max(params.field_grid), params.field_margin
    group, along = np.zeros(len(cells), np.int64), np.zeros((len(cells), 2), np.int64)
    for f in range(6):
        on, a = face == f, f // 2
        along[on] = cells[on][:, list(in_plane_axes(f))]
        layer = m - 1 - cells[on, a] if f % 2 == 0 else cells[on, a] - m - params.grid[a]
        g = np.where((layer >= depth)[:, None], along[on] // 2, along[on])
        group[on] = ((((f * n + cells[on, a]) * n + g[:, 0]) * n + g[:, 1]) << 1) + (layer >= depth)
    order = np.lexsort((along[:, 1], along[:, 0], group))
    first = np.ones(len(order), bool)
    first[1:] = group[order][1:] != group[order][:-1]
    out, keep = np.zeros(solid.shape), order[first]
    out[k[keep], j[keep], i[keep]] = np.diff(np.append(np.nonzero(first)[0], len(order)))
    return out


def push(walls, mass, x, params) -> np.ndarray:
    """The solid's acceleration on particles x (rho = 1) with these cell masses (in cells)."""
    w_all = walls.copy()
    w_all[..., 5] = mass > 0
    pairs = solid_pairs(x, w_all, params)
    w = weights(cell_density(w_all, params, pairs), w_all, params) * mass.reshape(-1)
    kc, grad_w = kernel_constants(params.h), density_kernel(params)[1]
    acc = np.zeros((len(x), 3))
    for i, f, rv, r2 in pairs:
        accumulate(i, (w[f] * grad_w(kc, r2))[:, None] * rv, len(x), acc)
    return acc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="+", default=["tank", "dambreak"], help="scene names or checkpoints")
    ap.add_argument("--depths", nargs="+", type=int, default=[0, 1, 2, 3])
    args = ap.parse_args(argv)
    print("| scene | lumped from layer | sprites in reach | change of the solid's push: RMS / p99 / max (g) |")
    print("|---|---|---|---|")
    for name in args.scenes:
        p, x, obstacles = state(name)
        walls = wall_field(p, obstacles)
        solid, label = walls[..., 5] > 0, Path(name).name
        base_mass = lumped(p, solid, 10 ** 6)
        base = push(walls, base_mass, x, p)
        print(f"| {label} | none (the model) | {int((base_mass > 0).sum())} | 0 |")
        for depth in args.depths:
            mass = lumped(p, solid, depth)
            d = np.linalg.norm(push(walls, mass, x, p) - base, axis=1) / 9.81
            print(f"| {label} | {depth} | {int((mass > 0).sum())} | {np.sqrt(np.mean(d * d)):.4f} / "
                  f"{np.percentile(d, 99):.3f} / {d.max():.3f} |", flush=True)


if __name__ == "__main__":
    main()
