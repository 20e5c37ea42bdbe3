"""The input layer (glsph/model/inputs.py) and every bad input the CLI used to crash on,
or run with silently: each gives one `glsph: error:` line naming the key, the
value and what was expected (and for TOML the file and line), or a warning
that frames.json keeps."""
import json
import math
import time

import numpy as np
import pytest

from glsph import GlsphWarning, ParameterError, Params, cli
from glsph.model import inputs
from glsph.sim import resources
from glsph.model.errors import ResourceError
from glsph.sim.scenes import load_scene

TANK = "[params]\nn = 16\nh = 0.2\ndt = 0.0015\n[[block]]\nlo = [0, 0, 0]\nhi = [1, 0.3, 1]\nspacing = 0.0834\n"
TINY = ["--size", "48x36", "--no-gif", "--set", "n=16", "--set", "h=0.2"]


def main(capsys, *argv):
    """Run the glsph command in this process: (exit status, stderr lines)."""
    rc = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err.strip().splitlines()


def one_error(capsys, *argv):
    rc, lines = main(capsys, *argv)
    assert rc == 1 and lines and lines[-1].startswith("glsph: error: "), lines
    return lines[-1]


# ---- one rule per kind of value ----

@pytest.mark.parametrize("value", ["abc", "000", [0, "x", 0], [0, 1], [0, 1, 2, 3], [0, math.nan, 0],
                                   [0, 10 ** 400, 0], {"x": 1}, None, [True, 0, 0], np.zeros((3, 1))])
def test_vector_refuses(value):
    with pytest.raises(ParameterError, match=r"^gravity = .*: expected 3 finite numbers"):
        inputs.vector("gravity", value)


def test_vector_accepts_lists_tuples_and_arrays():
    assert inputs.vector("v", [1, 2.5, -3]) == (1.0, 2.5, -3.0)
    assert inputs.vector("v", np.array([1.0, 2.0])  , 2) == (1.0, 2.0)
    assert inputs.vector("grid", (4, 8.0, 12), integer=True) == (4, 8, 12)
    with pytest.raises(ParameterError, match="3 integers"):
        inputs.vector("grid", (4, 8.5, 12), integer=True)


@pytest.mark.parametrize("value", [True, "1", None, math.inf, math.nan, 10 ** 400, -1.0, 2.5, [1]])
def test_number_refuses(value):
    with pytest.raises(ParameterError, match=r"^count = .*: expected an integer in \[0, 10\]"):
        inputs.number("count", value, 0, 10, integer=True)


def test_tables_and_arrays_of_tables_are_told_apart():
    with pytest.raises(ParameterError, match=r"single table \[block\].*write|written \[\[block\]\]"):
        inputs.tables(inputs.Key("block"), {"lo": [0, 0, 0]})
    with pytest.raises(ParameterError, match=r"array of tables \[\[emitter\]\].*written \[emitter\]"):
        inputs.table(inputs.Key("emitter"), [{"radius": 1}])


def test_particle_arrays():
    assert inputs.particle_array("position", [[0, 0, 0]]).dtype == np.float64
    for bad, words in ((np.zeros((4, 2)), r"shape \(N, 3\)"), ([["a", "b", "c"]], "shape"),
                       ([[0, 0], [0, 0, 0]], "shape"), ([[0, np.inf, 0]], "not finite")):
        with pytest.raises(ParameterError, match=words):
            inputs.particle_array("position", bad)
    with pytest.raises(ParameterError, match="2 booleans"):
        inputs.flags("alive", [0, 2], 2)


def test_a_toml_error_names_file_and_line(tmp_path):
    path = tmp_path / "s.toml"
    text = TANK.replace("n = 16\n", 'n = 16\ngravity = "000"\n')
    path.write_text(text)
    line = text.splitlines().index('gravity = "000"') + 1
    with pytest.raises(ParameterError, match=rf"^{path}:{line}: gravity = '000': expected 3 finite numbers"):
        load_scene(path)
    text = TANK + "[[block]]\nlo = [0, 0, 0]\nhi = [1, 0.3, 1]\nspacing = -1\n"
    path.write_text(text)
    line = text.splitlines().index("spacing = -1") + 1
    with pytest.raises(ParameterError, match=rf"^{path}:{line}: \[\[block\]\] 2 spacing = -1"):
        load_scene(path)


# ---- the cases that used to crash or run silently ----

@pytest.mark.parametrize("setting, words", [
    ('domain="abc"', "domain = 'abc'"),
    ('gravity=[0,"x",0]', "gravity = (0, 'x', 0)"),
    ('gravity="000"', "gravity = '000'"),          # read char by char, it was gravity (0, 0, 0)
    ("n=1e400", "n = inf"),
])
def test_bad_set_values(capsys, tmp_path, setting, words):
    line = one_error(capsys, "render", "cup", "--out", tmp_path, "--set", setting)
    assert words in line and "expected" in line


@pytest.mark.parametrize("body, at, words", [
    (TANK.replace("[[block]]", "[block]"), "[block]", ["[[block]]"]),
    ("[params]\nn = 16\n[[emitter]]\nradius = 0.1\n", "[[emitter]]", ["[emitter]"]),
    (TANK + '[obstacle]\ntype = "cup"\n', "[obstacle]", ["[[obstacle]]"]),
    (TANK.replace("0.0834", "1e-6"), "spacing = 1e-6", ["spacing", "particles"]),
    (TANK.replace("dt = 0.0015\n", "").replace("0.0834", "1e200"), "spacing = 1e200",
     ["spacing = 1e+200", "1e+100"]),          # cubed for the mass: it overflowed
    (TANK + '[[obstacle]]\ntype = "cone"\n', 'type = "cone"', ["type = 'cone'", '"cup" or "annulus"']),
])
def test_bad_scene_files(capsys, tmp_path, body, at, words):
    """`at` is the line the error must point to."""
    path = tmp_path / "s.toml"
    path.write_text(body)
    start = time.monotonic()
    line = one_error(capsys, "render", path, "--out", tmp_path / "out")
    assert time.monotonic() - start < 5
    assert f"s.toml:{body.splitlines().index(at) + 1}: " in line, line
    for word in words:
        assert word in line, line
    assert not (tmp_path / "out").exists()


def test_particles_inside_an_obstacle_are_reported(capsys, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TANK + '[[obstacle]]\ntype = "annulus"\ncenter = [0.5, 0.5]\nr_in = 0.0\n'
                           'r_out = 0.2\ny0 = 0.0\ny1 = 0.2\n')
    with pytest.warns(GlsphWarning, match=r"particle\(s\) start inside obstacle 1"):
        rc, _ = main(capsys, "render", path, "--out", tmp_path / "out", "--frames", 1, *TINY)
    assert rc == 0
    warnings = json.loads((tmp_path / "out" / "frames.json").read_text())["warnings"]
    assert len(warnings) == 1 and "inside obstacle 1" in warnings[0]


def test_dt_far_over_the_bound_is_refused_unless_forced(capsys, tmp_path):
    line = one_error(capsys, "render", "tank", "--out", tmp_path / "a", "--set", "dt=5", *TINY)
    assert "dt = 5" in line and "stability bound" in line and "--force" in line
    assert not list((tmp_path).glob("a/frame_*"))
    with pytest.warns(GlsphWarning, match="exceeds the stability bound"):
        rc, _ = main(capsys, "render", "tank", "--out", tmp_path / "b", "--set", "dt=0.02", "--force",
                     "--frames", 1, *TINY)
    assert rc == 0
    log = json.loads((tmp_path / "b" / "frames.json").read_text())
    assert any("exceeds the stability bound" in w for w in log["warnings"])


def test_one_frame_reports_no_steps(capsys, tmp_path):
    rc, lines = main(capsys, "render", "tank", "--out", tmp_path, "--frames", 1, *TINY)
    assert rc == 0
    assert any("(0 steps in all)" in line for line in lines), lines


# ---- resources: refused within a second, with the estimate ----

@pytest.mark.parametrize("limit", [[], ["--max-memory", "16G"]])
@pytest.mark.parametrize("n", [512, 1024])
def test_an_oversized_grid_is_refused_within_a_second(capsys, tmp_path, n, limit):
    """The cup at 512^3 needs about 50 GiB (its wall field most), at 1024^3
    over 300 GiB: refused before anything is allocated, on a machine of any size
    with --max-memory 16G."""
    if not limit and n == 512 and (resources.host_available() or 0) > 64 * 2 ** 30:
        pytest.skip("this machine holds the 512^3 cup; the --max-memory case covers it")
    start = time.monotonic()
    line = one_error(capsys, "render", "cup", "--out", tmp_path, "--set", f"n={n}", *limit)
    assert time.monotonic() - start < 1.0
    for words in ("GiB", "GPU textures", "ms/step"):
        assert words in line
    assert not list(tmp_path.iterdir())


def test_max_memory_and_info(capsys, tmp_path):
    line = one_error(capsys, "render", "tank", "--out", tmp_path, "--max-memory", "1M", *TINY)
    assert "--max-memory" in line and "MiB" in line
    assert cli.main(["info", "tank", "--set", "n=16", "--set", "h=0.2"]) == 0
    out = capsys.readouterr().out
    tank = load_scene("tank", n=16, h=0.2)
    est = resources.estimate(tank.params, len(tank.position))
    assert f"GPU total: {resources.size_text(est.gpu_bytes)}" in out and "fits: yes" in out
    reached = resources.reached_solid_cells(tank.params, tank.position)
    assert reached > 0 and f"solid cells within h of the start's particles: {reached}" in out
    line = one_error(capsys, "info", "tank", "--set", "n=16", "--set", "h=0.2", "--max-memory", "1K")
    assert "more than --max-memory" in line


@pytest.mark.parametrize("scene", ["tank", "drop"])
def test_estimate_counts_what_the_pipeline_allocates(ctx, scene):
    """Every atlas the pipeline creates: the estimate's size and bytes equal the
    live textures' (the drop has the colour atlas, the tank the wall field)."""
    from glsph import Simulation
    sim = Simulation.from_scene(scene)
    pipe, est = sim.pipeline, sim.estimate
    atlases = {"density atlas": pipe.density_atlas, "force atlas": pipe.force_atlas,
               "pressure weights atlas": pipe.weight_atlas, "color atlas": pipe.color_atlas}
    for name, atlas in atlases.items():
        if atlas is None:
            assert name not in est.textures
            continue
        assert est.textures[name] == atlas.layout.size, name
        nbytes = sum(t.width * t.height * t.components * int(t.dtype[1]) for t in atlas.textures)
        assert est.gpu[name] == nbytes, name
    if pipe.wall_atlas is not None:
        live = sum(t.width * t.height * t.components * 4 for a in (pipe.wall_atlas, pipe.density_base)
                   for t in a.textures)
        assert est.gpu["wall field"] == live
    sim.release()


def test_time_estimate_against_the_runs_it_was_fitted_to():
    """The fit reproduces runs of `python3 scripts/time_estimate.py` (2026-12-24) within 1.5x:
    paper-cup after 1500 steps (2400 particles) at 32^3 and 64^3, the tank (864 particles,
    20 889 solid cells within h) and the cup after its pour (800, 19 234)."""
    runs = ((load_scene("paper-cup").params, 2400, 0, 66.0), (load_scene("paper-cup", n=64).params, 2400, 0, 138.5),
            (load_scene("tank").params, 864, 20889, 86.9), (load_scene("cup").params, 800, 19234, 46.8))
    for params, count, cells, ms in runs:
        assert 1 / 1.5 < resources.ms_per_step(params, count, cells) / ms < 1.5, (params.grid, count, cells)


def _solid_cells_by_brute_force(params, positions, obstacles=()):
    """Every field cell: solid (beyond a face or inside an obstacle) and within h of a particle."""
    m, dx = params.field_margin, params.dx
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in params.field_grid], indexing="ij"), -1).reshape(-1, 3)
    centres = (idx - m + 0.5) * dx
    solid = ~np.all((idx >= m) & (idx < m + np.asarray(params.grid)), axis=1)
    for ob in obstacles:
        solid |= ~solid & ob.contains(centres)
    near = np.zeros(len(idx), bool)
    for p in np.asarray(positions, float):
        near |= np.sum((centres - p) ** 2, axis=1) < params.h ** 2
    return int(np.sum(solid & near))


def test_the_time_estimate_counts_the_solid_cells_the_liquid_reaches():
    """The solid pass draws a sprite per solid cell within h of the liquid, so a liquid on the
    floor costs more than its particles: the count matches a brute-force one over the whole
    field (a particle on the floor, one in a corner, one by a cup's wall, one in mid-box) and
    is 0 where no particle comes within h of a solid, or without the solid walls."""
    from glsph.model.obstacles import cup
    p = Params.create(n=16, h=0.2)
    obstacles = cup(center=(0.5, 0.5), r_in=0.2, r_out=0.26, height=0.5, base=0.05)
    pts = np.array([[0.5, 0.03, 0.3], [0.05, 0.9, 0.04], [0.5, 0.3, 0.75], [0.45, 0.6, 0.5]])
    for chosen in ([0], [1], [2], [0, 1, 2, 3]):
        got = resources.reached_solid_cells(p, pts[chosen], obstacles)
        assert got == _solid_cells_by_brute_force(p, pts[chosen], obstacles) > 0, chosen
    assert resources.reached_solid_cells(p, pts[[3]], ()) == 0
    assert resources.reached_solid_cells(p.replace(walls=False), pts, obstacles) == 0
    tank = load_scene("tank")
    est = resources.estimate(tank.params, len(tank.position), positions=tank.position)
    assert est.solid_sprites > 5 * len(tank.position)
    assert est.ms_per_step > 2 * resources.ms_per_step(tank.params, len(tank.position))


def test_context_limits_refuse_with_the_numbers():
    est = resources.estimate(Params.create(n=256, h=0.05), 1000)
    with pytest.raises(ResourceError, match=r"atlas texture would be \d+x\d+ texels, over the context.s GL_MAX_TEXTURE_SIZE 1024"):
        resources.check(est, {"GL_MAX_TEXTURE_SIZE": 1024, "GL_POINT_SIZE_RANGE": (1, 255)}, None)
    with pytest.raises(ResourceError, match="more than --max-memory"):
        resources.check(est, {"GL_MAX_TEXTURE_SIZE": 16384, "GL_POINT_SIZE_RANGE": (1, 255)}, 2 ** 20)
    assert resources.parse_size("1.5G") == int(1.5 * 2 ** 30)
    with pytest.raises(ParameterError, match="--max-memory"):
        resources.parse_size("lots")


def test_repulsion_is_refused_by_name_out_of_range_or_without_a_kernel_to_reach_a_spacing():
    from glsph.model.kernels import repulsion_constants
    with pytest.raises(ParameterError, match=r"repulsion = 0.5: expected a finite number in \[0, 0.01\]"):
        Params.create(n=32, repulsion=0.5)
    wide = Params.create(n=32, h=0.08, mass=0.001)              # spacing 0.1, wider than h
    with pytest.raises(ParameterError, match="repulsion = 0.0001 needs h = 0.08 wider than the particles' spacing"):
        repulsion_constants(wide)
    assert repulsion_constants(wide.replace(repulsion=0.0))[0] == 0.0   # Müller's pair force needs no spacing


def test_a_particle_on_an_obstacles_face_is_not_inside_it():
    """The collision puts a particle on a face and a checkpoint stores it in float32, a few
    1e-9 on either side: loading it back must not warn that it starts inside (the cup's
    resume did); a particle 4e-4 inside is still reported."""
    from glsph.model.obstacles import Annulus
    wall = Annulus((0.5, 0.5), 0.26, 0.32, 0.0, 0.5)
    on = np.array([[0.5, 0.25, 0.5 + 0.26 + 4e-9], [0.5, 0.25, 0.5 + 0.32 - 4e-9], [0.5, 0.5 - 4e-9, 0.8]])
    assert wall.contains(on).all() and not wall.contains(on, 5e-7).any()
    assert wall.contains(np.array([[0.5, 0.25, 0.5 + 0.26 + 4e-4]]), 5e-7).all()
