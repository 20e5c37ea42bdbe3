"""glsph's surface mesh against splashsurf's on the same particles, side by side in one run.

    python3 scripts/splashsurf_compare.py [--cup cup] [--states states.npz] [--repeats 5]

Three states: the cup during the pour (step 400, t = 0.6 s), the cup settled (step 2640,
the last frame of `glsph render cup`, t = 3.96 s) and the dam break's surge (step 950,
t = 0.1425 s, T = t sqrt(2 g / a) = 2). They are simulated once and kept in --states, so a
second run only reconstructs. Each state is meshed by glsph (surface_mesh_of: the GPU splat,
its readback and the extraction; marching tetrahedra, and scikit-image's marching cubes where
installed) and by pysplashsurf's reconstruction_pipeline three ways: its defaults (kernel
support 4 r, cube 0.5 r, nothing after marching cubes), with the smoothing its authors
recommend (weighted Laplacian smoothing, 25 iterations, normals 10, mesh cleanup), and
matched to glsph's field (support 3 s, cube 0.5 s). splashsurf's particle radius r is half
the spacing s: its particle's volume is the cube (2 r)^3, m / rho_0 (a lattice at that
spacing then reads rho_0 in its densities). Its iso level is 0.6.

Printed per state and mesher: the enclosed volume over N m / rho_0 (signed: an enclosed
bubble counts against it), whether the mesh is closed and consistently oriented, its
connected pieces (shells: the liquid, drops, bubbles), the triangles, the median seconds per
frame over --repeats, and the spread of the mean curvature times the spacing s over the top
of the liquid: the area-weighted standard deviation over the vertices whose normal is within
25 degrees of up and that lie above the middle of the liquid's height. On the settled cup
that is its free surface, flat at rest, so the spread is the mesh's roughness; elsewhere it
is mostly the flow's own shape.
"""
import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # this checkout's glsph, not an installed one

import numpy as np  # noqa: E402

import glsph  # noqa: E402
from glsph.mesh import closed_and_oriented, enclosed_volume, library, spacing, surface_mesh_of  # noqa: E402
from glsph.mesh.measure import vertex_mean_curvature  # noqa: E402
from glsph.model.errors import GlsphWarning  # noqa: E402
from glsph.sim.scenes import load_scene  # noqa: E402

DAMBREAK_SURGE = 950        # steps of 1.5e-4 s: T = 2, the front about 2 a out from the wall
CUP_POUR, CUP_SETTLED = 400, 2640
TOP_COS = np.cos(np.radians(25.0))


def capture(cup: str, path: Path):
    """Simulate the three states and store their alive particles' positions."""
    states = {}
    for scene, marks in ((cup, {"pour": CUP_POUR, "settled": CUP_SETTLED}), ("dambreak", {"surge": DAMBREAK_SURGE})):
        sim = glsph.Simulation.from_scene(scene)
        for label, step in marks.items():
            t0 = time.perf_counter()
            sim.step(step - sim.steps_done)
            sim.check_health()
            r = sim.read_particles()
            states[f"{scene}/{label}"] = r["position"][r["alive"]].astype(np.float64)
            print(f"{scene} {label}: step {step}, t = {sim.time:.4f} s, {r['alive'].sum()} particles "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
        sim.release()
    np.savez_compressed(path, **states)


def top_curvature_spread(v, f, s) -> float:
    """Area-weighted standard deviation of H s over the liquid's upward-facing upper part;
    weighted, so that a sliver triangle's vertex counts by its area, as the picture does."""
    v = np.asarray(v, np.float64)
    f = np.asarray(f, np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)                      # twice the area along the face normal
    normal = np.zeros_like(v)
    for k in range(3):
        np.add.at(normal, f[:, k], cross)
    weight = np.linalg.norm(normal, axis=1)
    normal /= np.maximum(weight[:, None], 1e-300)
    mid = 0.5 * (v[:, 1].min() + v[:, 1].max())
    top = (normal[:, 1] > TOP_COS) & (v[:, 1] > mid)
    if not top.any():
        return float("nan")
    h = vertex_mean_curvature(v, f)[top] * s
    w = weight[top]
    mean = np.average(h, weights=w)
    return float(np.sqrt(np.average((h - mean) ** 2, weights=w)))


def shells(f) -> int:
    """Connected pieces of the mesh."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    f = np.asarray(f, np.int64)
    n = int(f.max()) + 1 if len(f) else 0
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return int(connected_components(graph, directed=False)[0]) if n else 0


def glsph_mesher(method):
    def run(sim, x, s):
        v, f, _ = surface_mesh_of(sim, method=method)
        return v, f
    return run


RADIUS = 0.5            # splashsurf's particle radius / s: its particle volume is (2 r)^3 = m / rho_0
SMOOTHED = dict(mesh_cleanup=True, mesh_smoothing_weights=True, mesh_smoothing_iters=25, normals_smoothing_iters=10,
                compute_normals=True)


def splashsurf_mesher(smoothing_length=2.0, cube_size=0.5, **extra):
    """In multiples of its particle radius; its kernel's support is twice the smoothing length."""
    import pysplashsurf

    def run(sim, x, s):
        mesh, _ = pysplashsurf.reconstruction_pipeline(
            x, particle_radius=RADIUS * s, rest_density=sim.params.rest_density, smoothing_length=smoothing_length,
            cube_size=cube_size, iso_surface_threshold=0.6, **extra)
        return np.asarray(mesh.mesh.vertices), np.asarray(mesh.mesh.triangles)
    return run


def splashsurf_densities(x, s, rest_density):
    """The 10th, 50th and 90th percentiles of splashsurf's per-particle densities / rho_0
    (its defaults' kernel): what it weighs each particle's volume by."""
    import pysplashsurf
    _, reconstruction = pysplashsurf.reconstruction_pipeline(
        x, particle_radius=RADIUS * s, rest_density=rest_density, smoothing_length=2.0, cube_size=0.5,
        iso_surface_threshold=0.6)
    return np.percentile(np.asarray(reconstruction.particle_densities) / rest_density, [10, 50, 90])


def meshers():
    out = {"glsph tetra": glsph_mesher("tetra")}
    if library.available():
        out["glsph skimage"] = glsph_mesher("skimage")
    out["splashsurf"] = splashsurf_mesher()
    out["splashsurf smoothed"] = splashsurf_mesher(**SMOOTHED)
    # glsph's defaults: support 3 s, cells of s / 2
    out["splashsurf as glsph"] = splashsurf_mesher(smoothing_length=1.5 / RADIUS, cube_size=0.5 / RADIUS)
    return out


def measure(states, repeats: int):
    rows, densities = [], {}
    for name, x in states.items():
        scene = load_scene(name.split("/")[0])
        with warnings.catch_warnings():      # the state's particles on the cup's faces: no matter to a mesh
            warnings.simplefilter("ignore", GlsphWarning)
            sim = glsph.Simulation(scene.params, x, obstacles=scene.obstacles, warn_dt=False)
        s = spacing(sim.params)
        volume = len(x) * sim.params.mass / sim.params.rest_density
        for label, mesher in meshers().items():
            mesher(sim, x, s)                           # warm: shaders compiled, threads started
            seconds = []
            for _ in range(repeats):
                sim.ctx.finish()
                t0 = time.perf_counter()
                v, f = mesher(sim, x, s)
                seconds.append(time.perf_counter() - t0)
            rows.append((name, len(x), label, enclosed_volume(v, f) / volume, closed_and_oriented(f), shells(f),
                         len(f), statistics.median(seconds), top_curvature_spread(v, f, s)))
            print(f"  {name} {label}: {rows[-1][-2]:.3f} s", file=sys.stderr, flush=True)
        densities[name] = splashsurf_densities(x, s, sim.params.rest_density)
        sim.release()
    return rows, densities


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cup", default="cup", help="the cup scene to pour (default cup)")
    parser.add_argument("--states", type=Path, default=Path("splashsurf_states.npz"),
                        help="the simulated states: read if present, else simulated and written")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if not args.states.is_file():
        capture(args.cup, args.states)
    with np.load(args.states) as data:
        states = {k: data[k] for k in data.files}
    rows, densities = measure(states, args.repeats)
    print(f"median of {args.repeats} per frame; H s spread: area-weighted std of mean curvature x spacing over "
          "the top surface")
    print("| state | particles | mesher | volume / (N m / rho_0) | closed | shells | triangles | s / frame | "
          "H s spread |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, n, label, vol, closed, pieces, tris, sec, spread in rows:
        print(f"| {name} | {n} | {label} | {vol:.3f} | {'yes' if closed else 'no'} | {pieces} | {tris} | "
              f"{sec:.3f} | {spread:.3f} |")
    print("\nsplashsurf's particle densities / rho_0 (10th, 50th, 90th percentile)")
    print("| state | p10 | median | p90 |\n|---|---|---|---|")
    for name, (p10, p50, p90) in densities.items():
        print(f"| {name} | {p10:.2f} | {p50:.2f} | {p90:.2f} |")


if __name__ == "__main__":
    main()
