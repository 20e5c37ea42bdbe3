"""The surface mesh (glsph.mesh): the mesh measures on shapes with known answers,
the field pass against direct sums, closedness, volume and curvature of the
extracted surface, the PLY file in numpy and in real readers, and
`glsph render --export mesh`."""
import json

import numpy as np
import pytest

import glsph
from glsph.model.errors import ParameterError
from glsph.mesh import (MeshSettings, SurfaceField, closed_and_oriented, enclosed_volume, extract, extractor,
                        library, mean_curvature_radius, surface_field, surface_mesh_of,
                        write_mesh_ply)
from glsph.mesh import _FIELD_PASSES
from glsph.mesh.measure import area, total_mean_curvature, vertex_mean_curvature
from glsph.sim.scenes import load_scene

S = 0.02            # lattice spacing of the particle sphere
METHODS = ["tetra", "skimage"]


def need(method):
    if method == "skimage":
        pytest.importorskip("skimage")


def icosphere(radius, levels):
    """A sphere from a subdivided octahedron, faces wound counter-clockwise seen from outside."""
    v = [np.array(p, float) for p in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]
    faces = []
    for sx, sy, sz in np.ndindex(2, 2, 2):
        a, b, c = sx, 2 + sy, 4 + sz            # +-x, +-y, +-z
        faces.append((a, b, c) if (sx + sy + sz) % 2 == 0 else (a, c, b))
    for _ in range(levels):
        mid, out = {}, []

        def middle(i, j):
            key = (min(i, j), max(i, j))
            if key not in mid:
                v.append((v[i] + v[j]) / 2)
                mid[key] = len(v) - 1
            return mid[key]
        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        faces = out
    v = np.array(v)
    return radius * v / np.linalg.norm(v, axis=1, keepdims=True), np.array(faces)


def box_mesh(edge):
    corners = np.array(list(np.ndindex(2, 2, 2)), float) * edge       # corner (i, j, k) = index 4i + 2j + k
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return corners, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])


def test_measures_on_shapes_with_known_answers():
    v, f = icosphere(0.3, 4)
    assert closed_and_oriented(f)
    assert enclosed_volume(v, f) == pytest.approx(4 / 3 * np.pi * 0.3 ** 3, rel=0.01)
    assert mean_curvature_radius(v, f) == pytest.approx(0.3, rel=0.01)
    corners, box = box_mesh(0.5)
    assert closed_and_oriented(box)
    assert enclosed_volume(corners, box) == pytest.approx(0.125, rel=1e-12)
    assert area(corners, box) == pytest.approx(1.5, rel=1e-12)
    # Steiner: the edges carry the curvature, (1/2) 12 a pi/2 against the area 6 a^2
    assert mean_curvature_radius(corners, box) == pytest.approx(2 * 0.5 / np.pi, rel=1e-12)
    flipped = f.copy()
    flipped[7] = flipped[7, ::-1]
    assert not closed_and_oriented(flipped), "one face wound the wrong way"
    assert not closed_and_oriented(f[1:]), "a hole"


def test_vertex_mean_curvature_on_a_sphere_and_a_plane():
    v, f = icosphere(0.3, 4)
    h = vertex_mean_curvature(v, f)
    # 1/R at every vertex of six edges; the octahedron's six corners keep four, where an
    # estimate from the edges alone reads 1.5/R
    regular = np.bincount(f.ravel()) == 6
    assert (~regular).sum() == 6
    assert np.allclose(h[regular], 1 / 0.3, rtol=0.02)
    # its area-weighted sum is the total mean curvature (each vertex a third of its faces)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    third = np.bincount(f.ravel(), np.repeat(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1) / 3, 3), len(v))
    assert (h * third).sum() == pytest.approx(total_mean_curvature(v, f), rel=1e-12)
    # a flat square of the box's top: its inner vertices have no curvature; the box's
    # corners and edges carry all of it, positive (convex)
    corners, box = box_mesh(1.0)
    assert (vertex_mean_curvature(corners, box) > 0).all()
    grid = np.array([(x, y, 0.0) for y in range(3) for x in range(3)], float)
    quads = [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]
    flat = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    assert vertex_mean_curvature(grid, flat)[4] == 0.0


@pytest.mark.parametrize("method", METHODS)
def test_extraction_closes_a_field_that_fills_its_grid(method):
    need(method)
    field = np.ones((8, 9, 10))
    v, f, n = extractor(method)(field, 0.5, (0.0, 0.0, 0.0), 0.1)
    assert closed_and_oriented(f)
    # the outer layer is held at 0, so the surface cuts each edge into it half way: a box of
    # n - 2 cells a side, less the slivers the tetrahedra's diagonals cut off its edges
    assert enclosed_volume(v, f) == pytest.approx(0.8 * 0.7 * 0.6, rel=0.03)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)


@pytest.fixture(scope="module")
def sphere(ctx):
    """A lattice ball of particles at rest density, the scene's mass rho_0 S^3."""
    g = np.arange(-8, 9) * S
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x = x[np.linalg.norm(x, axis=1) <= 6 * S] + 0.5
    params = glsph.Params.create(n=16, h=0.15, mass=S ** 3, rest_density=1.0, gas_constant=1.0, dt=1e-4)
    sim = glsph.Simulation(params, x, warn_dt=False)
    yield sim, x
    sim.release()


def test_field_pass_equals_the_direct_sums(sphere):
    sim, x = sphere
    settings = MeshSettings(radius=2.5)
    field_pass = SurfaceField(sim.ctx)
    field, grid = surface_field(sim, field_pass, settings)
    field_pass.release()
    nx, ny, nz = grid.shape
    assert field.shape == (nz, ny, nx)
    r_s = settings.radius * S
    want = np.zeros(field.shape)
    for p in x:         # each particle over the cells of its kernel's bounding box
        lo = np.floor((p - r_s - grid.origin) / grid.cell - 0.5).astype(int)
        hi = np.ceil((p + r_s - grid.origin) / grid.cell - 0.5).astype(int) + 1
        k, j, i = np.meshgrid(*(np.arange(lo[a], hi[a]) for a in (2, 1, 0)), indexing="ij")
        q2 = ((grid.points(np.stack([i, j, k], -1).astype(float)) - p) ** 2).sum(axis=-1) / r_s ** 2
        want[lo[2]:hi[2], lo[1]:hi[1], lo[0]:hi[0]] += S ** 3 * 315 / (64 * np.pi * r_s ** 3) * np.maximum(1 - q2, 0) ** 3
    assert np.abs(field - want).max() < 1e-5 * want.max()
    assert want.max() == pytest.approx(1.0, abs=0.1), "a smoothed indicator: 1 inside"
    # the margin: the outer two layers are exactly empty
    assert not field[:2].any() and not field[-2:].any() and not field[:, :2].any() and not field[:, :, -2:].any()


@pytest.mark.parametrize("method", METHODS)
def test_sphere_mesh_is_closed_and_has_the_particles_radius(sphere, method):
    need(method)
    sim, x = sphere
    v, f, n = surface_mesh_of(sim, method=method)
    assert (v.dtype, f.dtype, n.dtype) == (np.float32, np.int32, np.float32)
    assert v.shape == n.shape and v.shape[1] == 3 and f.shape[1] == 3 and f.max() < len(v)
    assert closed_and_oriented(f)
    # the sphere's radius for a particle sphere: the ball holding the particles' volume N m / rho_0
    volume = len(x) * S ** 3
    r_eq = (3 * volume / (4 * np.pi)) ** (1 / 3)
    radius = mean_curvature_radius(v, f)
    print(f"{method}, {len(x)} particles: R_eq = {r_eq:.4f}, mean curvature radius {radius:.4f} "
          f"({radius / r_eq - 1:+.2%}), volume {enclosed_volume(v, f) / volume - 1:+.2%}")
    assert radius == pytest.approx(r_eq, rel=0.05)
    assert enclosed_volume(v, f) == pytest.approx(volume, rel=0.10)
    radial = (v - 0.5) / np.linalg.norm(v - 0.5, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", radial, n).min() > 0.8, "normals point outwards"
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)


def test_the_mesh_pass_leaves_the_simulation_as_it_was(ctx, rng):
    params = glsph.Params.create(n=16, h=0.2, mass=2e-4, rest_density=1.0, gas_constant=2.0, dt=1e-3)
    x = rng.uniform(0.3, 0.7, (300, 3))
    plain, meshed = glsph.Simulation(params, x, warn_dt=False), glsph.Simulation(params, x, warn_dt=False)
    for sim in (plain, meshed):
        sim.step(2)
    surface_mesh_of(meshed)
    for sim in (plain, meshed):
        sim.step(2)
    assert np.array_equal(plain.read_particles()["position"], meshed.read_particles()["position"])
    plain.release()
    field_pass = _FIELD_PASSES[meshed]
    assert field_pass._cache and field_pass._vaos
    meshed.release()                    # the mesh's field pass goes with the simulation's objects
    assert not field_pass._cache and not field_pass._vaos


def test_the_field_integrates_to_the_particles_volume(ctx, rng):
    """W has unit integral, so the field's sum is sum_j V_j: N m / rho_0, or with
    weights="density" sum_j m / rho_j from the densities the last step wrote."""
    params = glsph.Params.create(n=16, h=0.2, mass=2e-4, rest_density=1.0, gas_constant=2.0, dt=1e-3)
    sim = glsph.Simulation(params, rng.uniform(0.3, 0.7, (300, 3)), warn_dt=False)
    sim.step(1)
    rho = sim.read_particles()["density"].astype(float)
    field_pass = SurfaceField(ctx)
    for weights, want in (("rest", 300 * params.mass / params.rest_density), ("density", (params.mass / rho).sum())):
        field, grid = surface_field(sim, field_pass, weights=weights)
        assert field.sum() * grid.cell ** 3 == pytest.approx(want, rel=2e-3), weights
    assert abs((params.mass / rho).sum() / (300 * params.mass) - 1) > 0.05, "the two volumes differ"
    field_pass.release()
    sim.release()


def test_no_liquid_gives_an_empty_mesh(ctx):
    params = glsph.Params.create(n=16, h=0.2, mass=1e-4, rest_density=1.0, dt=1e-3)
    sim = glsph.Simulation(params, np.full((4, 3), 0.5), alive=np.zeros(4, bool), warn_dt=False)
    v, f, n = surface_mesh_of(sim)
    assert v.shape == n.shape == (0, 3) and f.shape == (0, 3) and f.dtype == np.int32
    sim.release()


def test_without_scikit_image_the_numpy_extraction_serves(monkeypatch):
    monkeypatch.setattr(library, "available", lambda: False)
    assert extractor("auto") is extract
    with pytest.raises(ParameterError, match=r"glsph\[mesh\]"):
        extractor("skimage")


def test_bad_settings_name_the_field_and_range(sphere):
    with pytest.raises(ParameterError, match=r"mesh cell = 5 must lie in \[0.05, 2\]"):
        MeshSettings(cell=5)
    with pytest.raises(ParameterError, match=r"mesh level"):
        MeshSettings(level=0.0)
    with pytest.raises(ParameterError, match=r"mesh method 'cubes' must be one of auto, tetra, skimage"):
        MeshSettings(method="cubes")
    with pytest.raises(ParameterError, match=r"radius / cell"):
        MeshSettings(cell=0.05, radius=4.0)
    with pytest.raises(ParameterError, match=r"exceeds max_cells = 1000.*raise the mesh cell"):
        surface_mesh_of(sphere[0], max_cells=1000)


@pytest.fixture(scope="module")
def cup_at_rest(ctx):
    """The paper cup's 2400 particles at rest in its cup: a lattice at the scene's
    spacing from the cup's floor up, the state the poured liquid settles to
    (tests/sim/test_cup.py checks the mesh of the poured and settled cup itself)."""
    scene = load_scene("paper-cup")
    wall, base = scene.obstacles
    s = (scene.params.mass / scene.params.rest_density) ** (1 / 3)
    g = np.arange(-9, 10) * s
    x = np.stack(np.meshgrid(g, np.arange(24) * s, g, indexing="ij"), -1).reshape(-1, 3)
    x = x[np.hypot(x[:, 0], x[:, 2]) <= wall.r_in - 0.5 * s]
    x = x[np.argsort(x[:, 1], kind="stable")][:2400] + (wall.center[0], base.y1 + 0.5 * s, wall.center[1])
    sim = glsph.Simulation(scene.params, x, obstacles=scene.obstacles, warn_dt=False)
    yield sim, surface_mesh_of(sim, method="tetra")
    sim.release()


@pytest.mark.parametrize("method", METHODS)
def test_cup_at_rest_is_closed_and_holds_the_particles_volume(cup_at_rest, method):
    need(method)
    sim = cup_at_rest[0]
    v, f, n = surface_mesh_of(sim, method=method)
    volume = sim.count * sim.params.mass / sim.params.rest_density
    print(f"{method}, cup at rest: {len(f)} triangles, volume {enclosed_volume(v, f) / volume - 1:+.2%} of N m / rho_0")
    assert closed_and_oriented(f)
    assert enclosed_volume(v, f) == pytest.approx(volume, rel=0.10)


# ---- the file ----

def parse_ply(path):
    """A reader that shares nothing with the writer: header lines, then the two tables."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[:2] == ["ply", "format binary_little_endian 1.0"]
    elements = [line.split() for line in header if line.startswith("element")]
    assert [e[1] for e in elements] == ["vertex", "face"]
    properties = [line.split()[1:] for line in header if line.startswith("property")]
    assert properties == [["float", c] for c in ("x", "y", "z", "nx", "ny", "nz")] + \
        [["list", "uchar", "int", "vertex_indices"]]
    nv, nf = int(elements[0][2]), int(elements[1][2])
    vertex = np.frombuffer(data, "<f4", count=6 * nv, offset=end).reshape(nv, 6)
    face = np.frombuffer(data, np.uint8, count=13 * nf, offset=end + 24 * nv).reshape(nf, 13)
    assert end + 24 * nv + 13 * nf == len(data), "nothing after the faces"
    assert (face[:, 0] == 3).all()
    return vertex[:, :3], np.ascontiguousarray(face[:, 1:]).view("<i4"), vertex[:, 3:]


@pytest.fixture(scope="module")
def ply(cup_at_rest, tmp_path_factory):
    mesh = cup_at_rest[1]
    path = tmp_path_factory.mktemp("ply") / "surface.ply"
    write_mesh_ply(path, *mesh, comment="the cup\nat rest")
    return path, mesh


def test_ply_round_trips_through_numpy(ply):
    path, (v, f, n) = ply
    got = parse_ply(path)
    for a, b in zip(got, (v, f, n)):
        assert np.array_equal(a, b)
    assert [p.name for p in path.parent.iterdir()] == ["surface.ply"], "no temporary file left"


def test_ply_in_meshio(ply):
    meshio = pytest.importorskip("meshio")
    path, (v, f, n) = ply
    mesh = meshio.read(path)
    assert np.array_equal(mesh.points, v)
    assert np.array_equal(mesh.cells_dict["triangle"], f)
    assert np.array_equal(np.column_stack([mesh.point_data[c] for c in ("nx", "ny", "nz")]), n)


def test_ply_in_trimesh(ply):
    trimesh = pytest.importorskip("trimesh")
    path, (v, f, n) = ply
    mesh = trimesh.load(path, process=False)
    assert np.array_equal(mesh.faces, f) and np.allclose(mesh.vertices, v)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(enclosed_volume(v, f), rel=1e-5)


def test_ply_in_vtk(ply):
    vtk = pytest.importorskip("vtkmodules.vtkIOPLY")
    path, (v, f, n) = ply
    reader = vtk.vtkPLYReader()
    reader.SetFileName(str(path))
    reader.Update()
    out = reader.GetOutput()
    assert (out.GetNumberOfPoints(), out.GetNumberOfPolys()) == (len(v), len(f))
    normals = out.GetPointData().GetNormals()
    assert normals is not None and normals.GetNumberOfTuples() == len(v)
    assert np.allclose(normals.GetTuple3(len(v) - 1), n[-1])


def test_render_exports_a_mesh_per_frame(tmp_path):
    from test_cli import SMALL, glsph as run_glsph
    out = tmp_path / "run"
    result = run_glsph("render", "tank", "--out", out, "--frames", 2, "--steps-per-frame", 3,
                       "--export", "mesh", *SMALL)
    assert result.returncode == 0, result.stderr
    log = json.loads((out / "frames.json").read_text())
    assert [frame["export"] for frame in log["frames"]] == ["surface_00000.ply", "surface_00001.ply"]
    assert not list(out.glob(".*.tmp"))
    v, f, n = parse_ply(out / "surface_00001.ply")
    assert len(f) > 100 and closed_and_oriented(f)
    lo, hi = v.min(axis=0), v.max(axis=0)
    assert hi[1] - lo[1] == pytest.approx(0.3, rel=0.2), "the tank's water is 0.3 deep"


def test_mesh_style_draws_the_mesh(sphere):
    from glsph.render import Renderer
    sim, _ = sphere
    renderer = Renderer(sim.ctx, (64, 48), sim.params, style="mesh")
    state = (sim.state.current.position, sim.state.current.velocity, sim.count)
    empty = np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros((0, 3), np.float32)
    with_liquid = np.asarray(renderer.render(*state, mesh=surface_mesh_of(sim)), float)
    without = np.asarray(renderer.render(*state, mesh=empty), float)
    with pytest.raises(ParameterError, match="mesh style needs"):
        renderer.render(*state)
    renderer.release()
    changed = np.abs(with_liquid - without).sum(axis=2) > 30
    # the ball at the domain's centre covers the middle of the default view, not its corners
    assert changed[15:20, 30:34].all() and not changed[:, :20].any() and not changed[30:].any()
    blue = with_liquid[changed]
    assert (blue[:, 2] > blue[:, 0]).mean() > 0.9, "water colours"
