"""The walls at work: a column at rest, the settled dam-break start, no-slip friction.

Bounds come from the runs of scripts/validate_walls.py (docs/validation.md,
sections 1 and 4). The settled dam break's front against Martin & Moyce is
tests/tools/test_validation.py's (one run of the scene serves both checks).
"""
import numpy as np
import pytest

from glsph import ParameterError, Params
from glsph.reference import oracle
from glsph.tools import validation as V
from glsph.sim.scenes import build_scene, load_scene
from glsph.tools.validation.rest import (cup_stand_off, direct_density, paired, rest_column_spec, run_rest,
                                        stand_off)
from glsph.model.walls import wall_field
from glsph.tools.validation.dambreak import gate_spec


def shipped():
    sc = load_scene("dambreak")
    return sc, sc.position[:, :3].copy()


def test_the_settled_state_is_the_scene_start():
    """The scene starts from the column settled behind the gate: the lattice's particles,
    at rest, none beyond the gate at x = a, and moved off the lattice (it is not the
    lattice under another name)."""
    sc, x = shipped()
    spec = V.dambreak_spec()
    spec["block"][0].pop("settled")
    lattice = build_scene(spec).position
    a, s, _ = V.dambreak_geometry(sc)
    assert len(x) == len(lattice) and sc.params.walls
    assert np.abs(sc.velocity).max() == 0.0
    assert x[:, 0].max() <= a + 1e-6
    moved = np.linalg.norm(x - lattice, axis=1)
    assert np.median(moved) > 0.01 * s
    # settled: the column still stands about 2a high (it sinks to 1.4 a without walls)
    assert np.percentile(x[:, 1], 99.5) / a > 1.85
    # and not paired: with poly6 for the density and its gradient 89% of the particles
    # settled within half a spacing of another (76-99% of the interior, GPU and direct
    # sums alike); with Wendland C2 for both, 1.7%
    assert paired(x, np.ones(len(x), bool), s) < 0.05


def test_paired_counts_particles_closer_than_half_a_spacing():
    s = 0.01
    g = (np.arange(6) + 0.5) * s
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    alive = np.ones(len(x), bool)
    assert paired(x, alive, s) == 0.0
    y = x.copy()
    y[1] = y[0] + [0.0, 0.0, 0.4 * s]          # one pair 0.4 spacings apart: both count
    y[10] = y[20] + [0.3 * s, 0.0, 0.0]
    assert paired(y, alive, s) == pytest.approx(4 / len(x))
    alive[20] = False                           # a dead partner pairs nobody
    assert paired(y, alive, s) == pytest.approx(2 / (len(x) - 1))


def test_stand_off_reads_a_lattice_and_the_particles_on_a_face():
    """A lattice whose first layer is half a spacing off every wall reads 0.5 from each;
    particles moved onto a face (a side, the floor; the open top does not count) are
    counted there and pull that wall's median down."""
    p = Params(grid=(8, 20, 8), domain=(0.1, 0.25, 0.1), h=0.03)
    s = 0.0125
    g = (np.arange(8) + 0.5) * s
    x = np.stack(np.meshgrid(g, (np.arange(10) + 0.5) * s, g, indexing="ij"), axis=-1).reshape(-1, 3)
    alive = np.ones(len(x), bool)
    so = stand_off(x, alive, p, s)
    assert so == {"x": pytest.approx(0.5), "z": pytest.approx(0.5), "floor": pytest.approx(0.5), "on_face": 0}
    y = x.copy()
    floor = np.nonzero(x[:, 1] < s)[0][:40]          # 40 of the 64 floor-layer particles
    y[floor, 1] = 0.0
    y[-1, 0] = 0.1                        # one onto the far x wall
    so = stand_off(y, alive, p, s)
    assert so["on_face"] == 41 and so["floor"] == 0.0 and so["x"] == pytest.approx(0.5)
    alive[floor] = False                  # the dead are not counted
    assert stand_off(y, alive, p, s)["on_face"] == 1


def test_cup_stand_off_reads_rings_and_the_particles_on_the_wall():
    """Rings of particles half a spacing inside the cup's wall and above its base read 0.5;
    rings moved onto the wall are counted there, with their own density."""
    from glsph.model.obstacles import cup
    wall, base = cup()
    s = 0.02
    rings = []
    for k in range(3):                                  # radii r_in - (k + 1/2) s
        r = wall.r_in - (k + 0.5) * s
        phi = np.linspace(0, 2 * np.pi, int(2 * np.pi * r / s), endpoint=False)
        for y in base.y1 + (np.arange(4) + 0.5) * s:
            rings.append(np.c_[0.5 + r * np.cos(phi), np.full_like(phi, y), 0.5 + r * np.sin(phi)])
    x = np.concatenate(rings)
    alive, rho = np.ones(len(x), bool), np.full(len(x), 1.02)
    so = cup_stand_off(x, alive, rho, 1.0, wall, base, s)
    assert so["wall"] == pytest.approx(0.5) and so["base"] == pytest.approx(0.5) and so["on_wall"] == 0
    r = np.hypot(x[:, 0] - 0.5, x[:, 2] - 0.5)
    first = np.abs(r - (wall.r_in - 0.5 * s)) < 1e-9
    x[first, 0] = 0.5 + (x[first, 0] - 0.5) * wall.r_in / r[first]
    x[first, 2] = 0.5 + (x[first, 2] - 0.5) * wall.r_in / r[first]
    rho[first] = 1.01
    so = cup_stand_off(x, alive, rho, 1.0, wall, base, s)
    assert so["on_wall"] == first.sum() and so["wall"] == 0.0
    assert so["rho_at_wall"] == pytest.approx(1.01) and so["rho_inner"] == pytest.approx(1.02)


def test_column_at_rest_stays_at_rest(ctx):
    """The settled column in its closed box, walls on, 0.1 s on the GPU. Measured
    (docs/validation.md): kinetic energy 3.9e-5 to 1.2e-4 g a per unit mass up to
    0.1 s. Wendland's pressure gradient on poly6's density (kernels that do not
    match) reaches 1.0e-3 by 0.08 s from a state settled the same way, Müller's spiky 5.7e-3,
    and the wall force of before 0.2-0.9 g a: the bound 5e-4 g a is 4 times the
    measurement and fails for each of them. Density next to the walls: the goal,
    within 2% of rho_0, as the grid reads it (measured 0.5% over) and as the direct
    sums read the end state (0.6% under, 1.5% with the plain splat before the splat
    filter). No particle ends on a face (the walls before: 98). The first layer stands
    0.48 spacings off the x walls, 0.36 off the z walls and 0.24 off the floor, the
    solid being layers of the spacing (wall_layers; 0.34, 0.38 and 0.25 with the plain
    splat); with the continuum wall the column settled 0.22, 0.21 and 0.14 off, which
    the bounds 0.3 and 0.2 fail. Under 5% of the particles are paired (measured 2.7%)."""
    x = build_scene(rest_column_spec()).position[:, :3]      # the column settled on the grid before
    r = run_rest(0.1, "gpu", every=0.02, state=(np.clip(x, 0, [0.1, 0.25, 0.075]), np.zeros_like(x)))
    assert r["kinetic"][-1] < 5e-4, r["kinetic"]
    assert np.all(np.abs(r["rho_wall"] - 1.0) < 0.02), r["rho_wall"]
    assert abs(r["rho_wall_direct"] - 1.0) < 0.02, r["rho_wall_direct"]
    assert r["top"][-1] > 1.85
    so = r["stand_off"]
    assert so["x"] > 0.3 and so["z"] > 0.3 and so["floor"] > 0.2 and so["on_face"] < 10, so
    assert r["paired"] < 0.05, r["paired"]


def test_the_direct_reading_of_a_rest_run_is_the_direct_sums_density():
    """run_rest's rho_wall_direct is the direct sums' density of the end state: on a
    direct-sum run it is the run's own last reading, one step of motion apart
    (measured 4e-4); and direct_density reads the positions it is given (the state
    squeezed 3% in y reads denser by more than 2%)."""
    r = run_rest(0.005, "direct", every=0.005, width=0.05)
    assert abs(r["rho_wall_direct"] - r["rho_wall"][-1]) < 2e-3
    assert abs(r["rho_mean_direct"] - r["rho_mean"][-1]) < 2e-3
    x = r["final"]["position"][:, :3] * [1.0, 0.97, 1.0]
    assert direct_density(rest_column_spec(0.05), x).mean() > r["rho_mean_direct"] + 0.02


def test_no_slip_walls_drag_and_slip_walls_do_not():
    """A layer sliding along the floor at uniform velocity: slip walls exert no viscous
    force on it (Müller's viscosity sees no velocity difference), no-slip walls pull it
    back, -mu v L_w, and only near the floor (within h plus the two cells the cubic
    sampling stencil reaches)."""
    p = Params.create(n=16, h=0.2, mass=0.05 ** 3, viscosity=0.1, walls=True)
    W = wall_field(p)
    g = (np.arange(20) + 0.5) * 0.05
    x = np.stack(np.meshgrid(g, [0.025, 0.075, 0.45], g, indexing="ij"), -1).reshape(-1, 3)
    v = np.tile([1.0, 0.0, 0.0], (len(x), 1))
    slip = oracle.evaluate(x, v, p, walls=W)["viscosity_force"]
    noslip = oracle.evaluate(x, v, p.replace(no_slip="all"), walls=W)["viscosity_force"]
    assert np.abs(slip).max() < 1e-9
    reach = p.h + 2 * p.dx
    inner = (np.minimum(x[:, [0, 2]], 1.0 - x[:, [0, 2]]) > reach).all(axis=1)   # no side wall in reach
    near = inner & (x[:, 1] < p.h)
    assert near.sum() > 50
    assert np.all(noslip[near, 0] < 0) and np.abs(noslip[inner & ~near]).max() < 1e-9
    np.testing.assert_allclose(noslip[:, 1:], 0.0, atol=1e-12)


@pytest.mark.parametrize("density_kernel", ["poly6", "wendland"])
def test_skin_friction_is_the_stress_rho_cf_v2_on_the_floor(density_kernel):
    """A layer sliding along the floor at uniform speed U with a skin friction c_f: the
    particles' friction forces times their volumes add up, per floor area, to the stress
    -rho c_f U^2 (A_w integrates to one through the depth), found from the forces alone;
    the side walls (no_slip = "floor") and the liquid above h feel none."""
    cf, U, s = 0.004, 2.0, 0.05
    p = Params.create(n=16, h=0.2, mass=s ** 3, viscosity=0.1, walls=True, no_slip="floor",
                      skin_friction=cf, density_kernel=density_kernel)
    W = wall_field(p)
    g = (np.arange(20) + 0.5) * s
    x = np.stack(np.meshgrid(g, g[:8], g, indexing="ij"), -1).reshape(-1, 3)    # 0.4 deep = 2 h
    v = np.tile([U, 0.0, 0.0], (len(x), 1))
    out = oracle.evaluate(x, v, p, walls=W)
    slip = oracle.evaluate(x, v, p.replace(no_slip="none", skin_friction=0.0), walls=W)
    friction = out["viscosity_force"] - slip["viscosity_force"]
    volume = p.mass / out["density"]
    reach = p.h + 2 * p.dx
    inner = (np.minimum(x[:, [0, 2]], 1.0 - x[:, [0, 2]]) > reach).all(axis=1)
    columns = len(np.unique(x[inner][:, [0, 2]], axis=0))
    stress = np.sum(volume[inner] * friction[inner, 0]) / (columns * s * s)
    rho = np.mean(out["density"][inner & (x[:, 1] < p.h)])
    assert stress == pytest.approx(-rho * cf * U * U, rel=0.03)
    np.testing.assert_allclose(friction[:, 1:], 0.0, atol=1e-12)
    above = inner & (x[:, 1] > reach)
    assert np.abs(friction[above]).max() < 1e-9 and above.sum() > 20
    # the side walls give none: a column next to x = 0 feels the same as an inner one
    row = np.isclose(x[:, 2], g[9])
    edge, middle = row & np.isclose(x[:, 0], g[0]), row & np.isclose(x[:, 0], g[9])
    np.testing.assert_allclose(friction[edge, 0] / out["density"][edge],
                               friction[middle, 0] / out["density"][middle], rtol=1e-6, atol=1e-12)
    assert friction[edge, 0].min() < -0.1


def test_skin_friction_needs_no_slip_walls():
    with pytest.raises(ParameterError, match="skin_friction = 0.004 is the no-slip walls' friction"):
        Params(skin_friction=0.004)
    with pytest.raises(ParameterError, match=r"skin_friction = -1(\.0)? must be >= 0"):
        Params(skin_friction=-1.0, no_slip="floor")


def test_rest_column_box_is_the_column():
    spec = rest_column_spec(0.05)
    assert spec["params"]["domain"][0] == pytest.approx(0.05)
    assert spec["block"][0]["hi"][1] == pytest.approx(0.1)
    with pytest.raises(ValueError):
        rest_column_spec(0.03)


def test_the_gate_box_takes_the_tank_grid():
    """gate_spec cuts the whole tank's grid at the gate (the scene grid's 480 cells over
    15 a are 32 behind it), and a grid that puts no whole multiple of 4 cells behind the
    gate is refused by name (320 cells: 21.3)."""
    spec = V.dambreak_spec(16)
    gate = gate_spec(spec, grid=list(V.DAMBREAK_GRID))
    assert gate["params"]["grid"] == [32, 80, 24] and gate["params"]["domain"][0] == pytest.approx(0.1)
    assert build_scene(gate).params.grid == (32, 80, 24)
    with pytest.raises(ParameterError, match="grid nx = 320"):
        gate_spec(spec, grid=[320, 56, 16], domain=[1.5, 0.2625, 0.075])


def test_the_walls_report_tables_and_draws_the_dam_break_runs(tmp_path):
    """walls_dambreak_table on fronts made from the data itself: a run 0.1 a ahead of the
    data everywhere reads rms 0.10, mean +0.10, max 0.10; against direct-sum runs on the
    data it reads rms, max and mean 0.10 a, one line for each pair of SAME_MODEL present;
    and the figure is written."""
    from glsph.tools.validation.report import walls_dambreak_table
    from glsph.tools.validation.plots import plot_walls_dambreak
    T_data, Z_data = V.martin_moyce()
    T = np.union1d(np.linspace(0.0, 9.3, 187), T_data)        # the data's times among the samples
    Z = np.interp(T, T_data, Z_data, left=1.0)

    def run(offset):
        return {"T": T, "Z": Z + offset, "L": 1.5, "a": 0.1, "g": 9.81, "ms_per_step": 10.0}

    table = walls_dambreak_table({"gpu": run(0.1), "direct": run(0.0), "direct_own": run(0.0)})
    rows = [line for line in table.splitlines() if line.startswith("| glsph") or line.startswith("| direct")]
    assert len(rows) == 3
    cells = [c.strip() for c in rows[0].split("|")]
    assert cells[4:7] == ["0.10", "+0.10", "0.10"], cells
    assert table.count("rms 0.10 a, max 0.10 a, mean +0.10 a.") == 2      # gpu vs direct and vs direct_own
    path = tmp_path / "starts.png"
    plot_walls_dambreak({"gpu": run(0.1), "direct": run(0.0)}, path, "test")
    assert path.stat().st_size > 1000
