"""The renderer on synthetic state textures, and the files glsph writes.

`ctx` is the session's shared context (tests/conftest.py).

Everything here runs without a Simulation: particle state textures are made
with the layout of CONVENTIONS.md (RGBA32F, particle p at texel (p % W, p // W),
position.w = alive, velocity.w = density), so the renderer is checked on its own.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from glsph.render import export, frames
from glsph.model.obstacles import Annulus, cup
from glsph.model.params import Params
from glsph.render import Camera, Renderer
from glsph.render.colormap import VIRIDIS, lookup
from glsph.render.scenery import annulus_triangles

# Big particles (spacing 0.1, radius 0.05) so a few of them cover many pixels of a small image.
PARAMS = Params(mass=1e-3)
CAMERA = Camera(eye=(0.5, 0.5, 2.5), target=(0.5, 0.5, 0.5), fov=40.0)
SIZE = (96, 72)


def state_textures(ctx, position, speed=None, alive=None, density=None):
    n = len(position)
    width = math.ceil(math.sqrt(n))
    height = math.ceil(n / width)
    pos = np.zeros((width * height, 4), np.float32)
    vel = np.zeros((width * height, 4), np.float32)
    pos[:n, :3] = position
    pos[:n, 3] = 1.0 if alive is None else alive
    if speed is not None:
        vel[:n, 0] = speed
    vel[:n, 3] = 1.0 if density is None else density
    return (ctx.texture((width, height), 4, pos.tobytes(), dtype="f4"),
            ctx.texture((width, height), 4, vel.tobytes(), dtype="f4"), n)


def render(ctx, state, style="particles", obstacles=(), size=SIZE, camera=CAMERA, **kw):
    renderer = Renderer(ctx, size, PARAMS, obstacles, camera, style, **kw)
    assert ctx.error == "GL_NO_ERROR"
    image = renderer.render(*state)
    assert ctx.error == "GL_NO_ERROR"
    renderer.release()
    return np.asarray(image)


def ball(n=400, center=(0.5, 0.5, 0.5), radius=0.25, seed=3):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(n, 3))
    points *= radius * rng.uniform(0, 1, (n, 1)) ** (1 / 3) / np.linalg.norm(points, axis=1, keepdims=True)
    return points + center


def differing(a, b, threshold=24):
    return float((np.abs(a.astype(int) - b.astype(int)).max(axis=2) > threshold).mean())


@pytest.mark.parametrize("style", ["particles", "surface", "both"])
def test_a_ball_of_particles_is_visible_and_dead_particles_draw_nothing(ctx, style):
    points = ball()
    image = render(ctx, state_textures(ctx, points, speed=np.linspace(0, 4, len(points))), style)
    empty = render(ctx, state_textures(ctx, points, alive=np.zeros(len(points))), style)
    assert image.shape == (SIZE[1], SIZE[0], 3) and image.dtype == np.uint8
    assert differing(image, empty) > 0.03
    # the background render: no liquid pixel differs from the scene without particles at all
    nothing = render(ctx, state_textures(ctx, points[:1], alive=np.zeros(1)), style)
    assert np.array_equal(empty, nothing)


def test_the_nearer_sphere_hides_the_farther_one_in_either_draw_order(ctx):
    near, far = (0.5, 0.5, 0.9), (0.5, 0.5, 0.2)
    fast, slow = 10.0, 0.0                       # colour map ends: yellow and dark purple
    centre = (SIZE[1] // 2, SIZE[0] // 2)
    for order in ([near, far], [far, near]):
        speeds = [fast if p is near else slow for p in order]
        image = render(ctx, state_textures(ctx, np.array(order), speed=speeds), color_range=(0.0, 1.0))
        r, g, b = image[centre].astype(int)
        assert r > b and g > b, f"expected the near, yellow sphere at the centre, got {(r, g, b)}"


def test_an_obstacle_in_front_tints_but_does_not_hide_the_liquid(ctx):
    # camera looking down into a cup from above: the liquid inside stays visible
    camera = Camera(eye=(0.5, 1.6, 1.4), target=(0.5, 0.2, 0.5), fov=40.0)
    points = ball(300, center=(0.5, 0.15, 0.5), radius=0.12)
    with_cup = render(ctx, state_textures(ctx, points), obstacles=cup(), camera=camera)
    empty_cup = render(ctx, state_textures(ctx, points, alive=np.zeros(len(points))), obstacles=cup(), camera=camera)
    assert differing(with_cup, empty_cup) > 0.02


def test_density_colouring_reads_velocity_w(ctx):
    # two spheres side by side; only their densities differ: low is purple, high is yellow
    left, right = (0.35, 0.5, 0.5), (0.65, 0.5, 0.5)
    image = render(ctx, state_textures(ctx, np.array([left, right]), density=[0.5, 1.5]), color="density")
    row = image[SIZE[1] // 2].astype(int)
    low, high = row[: SIZE[0] // 2], row[SIZE[0] // 2:]
    assert (low[:, 2] - low[:, 1]).max() > 40          # a bluish purple pixel on the left
    assert (high[:, 1] - high[:, 2]).max() > 80        # a yellow pixel on the right


def test_odd_width_side_by_side_keeps_the_requested_size(ctx):
    image = render(ctx, state_textures(ctx, ball(50)), "both", size=(97, 40))
    assert image.shape == (40, 97, 3)


def test_camera_view_and_projection():
    view = CAMERA.view()
    assert np.allclose(view @ [*CAMERA.eye, 1.0], [0, 0, 0, 1])
    target = view @ [*CAMERA.target, 1.0]
    assert np.allclose(target[:2], 0) and target[2] == pytest.approx(-2.0)
    proj = CAMERA.projection(4 / 3)
    assert proj[1, 1] == pytest.approx(1 / math.tan(math.radians(20)))
    # a narrower picture keeps the 4:3 horizontal extent
    assert CAMERA.projection(2 / 3)[0, 0] == pytest.approx(proj[0, 0])
    with pytest.raises(Exception, match="eye"):
        Camera(eye=(1, 2), target=(0, 0, 0))
    scene = {"eye": [0.5, 1.0, 2.0], "target": [0.5, 0.3, 0.5], "fov": 40.0}
    assert Camera.from_scene(scene, (1, 1, 1), eye=(2, 2, 2)) == Camera((2, 2, 2), (0.5, 0.3, 0.5), 40.0)
    assert Camera.from_scene(None, (1, 1, 1)).target == (0.5, 0.3, 0.5)


def test_colormap_ends_are_the_table_ends():
    assert np.allclose(lookup([0.0, 1.0, -3.0, 7.0]), VIRIDIS[[0, -1, 0, -1]])


@pytest.mark.parametrize("annulus", [Annulus((0.5, 0.4), 0.26, 0.32, 0.0, 0.5), Annulus((0.2, 0.3), 0.0, 0.1, 0.1, 0.2)])
def test_obstacle_mesh_is_closed_outward_and_has_the_solid_volume(annulus):
    rows = annulus_triangles(annulus).astype(np.float64)
    a, b, c = rows[0::3, :3], rows[1::3, :3], rows[2::3, :3]
    area_vectors = 0.5 * np.cross(b - a, c - a)
    assert np.allclose(area_vectors.sum(axis=0), 0, atol=1e-5)          # closed
    volume = np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0                # > 0 only if wound outward
    exact = math.pi * (annulus.r_out ** 2 - annulus.r_in ** 2) * (annulus.y1 - annulus.y0)
    assert volume == pytest.approx(exact, rel=0.01)


# ---- files ----

def read_ply(path):
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[0] == "ply" and header[1] == "format binary_little_endian 1.0"
    count = int(next(line.split()[2] for line in header if line.startswith("element vertex")))
    names = [line.split()[2] for line in header if line.startswith("property float")]
    table = np.frombuffer(data[end:], dtype=[(name, "<f4") for name in names])
    assert len(table) == count
    return table


def read_vtk(path):
    data = path.read_bytes()
    cursor = 0

    def line():
        nonlocal cursor
        while data[cursor:cursor + 1] == b"\n":
            cursor += 1
        end = data.index(b"\n", cursor)
        text, cursor = data[cursor:end].decode("ascii"), end + 1
        return text.split()

    def array(count, dtype):
        nonlocal cursor
        size = count * np.dtype(dtype).itemsize
        values, cursor = np.frombuffer(data[cursor:cursor + size], dtype), cursor + size
        return values

    assert line()[:2] == ["#", "vtk"]
    line()
    assert line() == ["BINARY"] and line() == ["DATASET", "POLYDATA"]
    _, n, _ = line()
    n = int(n)
    points = array(3 * n, ">f4").reshape(n, 3)
    _, cells, size = line()
    vertices = array(int(size), ">i4").reshape(int(cells), 2)
    assert line() == ["POINT_DATA", str(n)] and line() == ["VECTORS", "velocity", "float"]
    velocity = array(3 * n, ">f4").reshape(n, 3)
    assert line() == ["SCALARS", "density", "float", "1"] and line() == ["LOOKUP_TABLE", "default"]
    density = array(n, ">f4")
    return points, vertices, velocity, density


def particles(n=50, seed=5):
    rng = np.random.default_rng(seed)
    return {"position": rng.random((n, 3), np.float32), "velocity": rng.normal(size=(n, 3)).astype(np.float32),
            "density": rng.random(n, np.float32), "alive": rng.random(n) < 0.7}


def test_ply_reopens_with_the_same_numbers(tmp_path):
    p = particles()
    export.write_ply(tmp_path / "a.ply", p)
    table = read_ply(tmp_path / "a.ply")
    alive = p["alive"]
    got = np.column_stack([table[name] for name in export.PLY_FIELDS])
    want = np.column_stack([p["position"][alive], p["velocity"][alive], p["density"][alive]])
    assert np.array_equal(got, want)


def test_vtk_reopens_with_the_same_numbers(tmp_path):
    p = particles()
    export.write_vtk(tmp_path / "a.vtk", p)
    points, vertices, velocity, density = read_vtk(tmp_path / "a.vtk")
    alive = p["alive"]
    assert np.array_equal(points, p["position"][alive])
    assert np.array_equal(velocity, p["velocity"][alive])
    assert np.array_equal(density, p["density"][alive])
    assert np.array_equal(vertices, np.column_stack([np.ones(alive.sum()), np.arange(alive.sum())]))


def test_atomic_writes_leave_only_the_final_files(tmp_path):
    frames.write_atomic(tmp_path / "x.bin", b"abc")
    log = frames.FrameLog(tmp_path, {"scene": "s", "params": {"grid": [4, 4, 4]}})
    for i in range(3):
        log.add({"index": i, "time": 0.1 * i})
    log.truncate(1)
    log.write()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames.json", "x.bin"]
    data = json.loads((tmp_path / "frames.json").read_text())
    assert data["params"]["grid"] == [4, 4, 4] and [f["index"] for f in data["frames"]] == [0, 1]
    assert frames.FrameLog.read(tmp_path).frames == data["frames"]
