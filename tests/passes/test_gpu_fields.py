"""Every GPU field against the oracle's grid twin, cell by cell.

Tolerance: float32 attachments, relative error (max |gpu - oracle| over the
field / max |oracle|) under FIELD_TOL. The oracle is float64 and independent
of the shaders, so a wrong kernel, layout or clip plane fails here.
"""
import numpy as np
import pytest

from glsph.reference import oracle
from glsph.gpu.atlas import TileLayout
from tests.helpers import cloud, cloud_params, make_sim, rel_err

FIELD_TOL = 2e-5


def oracle_fields(params, x, v, alive=None, scheme="glsph"):
    alive = np.ones(len(x), bool) if alive is None else alive
    D = oracle.density(x, alive, params)
    C = oracle.color(x, alive, D, params) if params.surface_tension > 0 else None
    F = oracle.force(x, v, alive, D, params, scheme=scheme)
    A = oracle.pressure_weights(x, alive, D, params) if scheme == "glsph" else None
    return D, C, F, A


def check_fields(sim, x, v, alive=None, tol=FIELD_TOL):
    got = sim.read_fields()
    D, C, F, A = oracle_fields(sim.params, x, v, alive, sim.pipeline.scheme.name)
    errors = {"density": rel_err(got["density"], D), "force": rel_err(got["force"], F)}
    if C is not None:
        errors["color"] = rel_err(got["color"], C)
    assert (got["pressure_weights"] is None) == (A is None)
    if A is not None:
        errors["pressure_weights"] = rel_err(got["pressure_weights"], A)
    assert all(e < tol for e in errors.values()), f"relative field errors {errors} (tolerance {tol})"
    print(f"fields {sim.params.grid} {sim.params.precision}: " + ", ".join(f"{k} {e:.2e}" for k, e in errors.items()))
    return errors


@pytest.mark.parametrize("n", [16, 32, 64])
def test_random_cloud_fields(ctx, rng, n):
    params = cloud_params(n=n)
    x, v = cloud(rng)
    check_fields(make_sim(params, x, v), x, v)


def test_one_particle(ctx):
    params = cloud_params()
    x = np.array([[0.41, 0.57, 0.5]])
    v = np.array([[0.3, -0.2, 0.1]])
    got = make_sim(params, x, v).read_fields()
    # the peak cell is the one nearest the particle and holds m W_poly6 of its distance
    D = got["density"]
    k, j, i = np.unravel_index(np.argmax(D), D.shape)
    c = (np.array([i, j, k]) - params.field_margin + 0.5) * params.dx
    r2 = ((c - x[0]) ** 2).sum()
    poly6 = 315 / (64 * np.pi * params.h ** 9)
    assert D[k, j, i] == pytest.approx(params.mass * poly6 * (params.h ** 2 - r2) ** 3, rel=1e-5)
    assert np.count_nonzero(D) > 0.9 * (4 / 3 * np.pi * (params.h / params.dx) ** 3)
    check_fields(make_sim(params, x, v), x, v)


def test_faces_corners_slice_and_tile_boundaries(ctx, rng):
    params = cloud_params(n=32)
    L, dx = 1.0, params.dx
    corners = np.array([[a, b, c] for a in (0, L) for b in (0, L) for c in (0, L)], float)
    faces = np.array([[0, 0.5, 0.5], [L, 0.3, 0.6], [0.5, 0, 0.4], [0.2, L, 0.5], [0.5, 0.5, 0], [0.6, 0.4, L]])
    # z exactly on cell faces, on slice-group borders (4 slices) and tile borders
    zs = np.array([4 * dx, 8 * dx, 3 * dx, 16 * dx, 0.5 * dx, 31.5 * dx])
    slabs = np.column_stack([rng.uniform(0.1, 0.9, len(zs)), rng.uniform(0.1, 0.9, len(zs)), zs])
    # x, y on tile edges of the atlas (x = 0 and x = L map to texel 0 and nx - 1)
    edges = np.array([[dx * 0.5, 0.5, 0.5], [L - dx * 0.5, 0.5, 0.52], [0.5, dx * 0.5, 0.48], [0.5, L - 1e-7, 0.5]])
    x = np.concatenate([corners, faces, slabs, edges])
    v = rng.normal(0, 0.3, x.shape)
    check_fields(make_sim(params, x, v), x, v)


def test_inactive_particles_contribute_nothing(ctx, rng):
    params = cloud_params(n=16)
    x, v = cloud(rng, 300)
    extra, extra_v = cloud(rng, 200, 0.0, 1.0)
    alive = np.r_[np.ones(300, bool), np.zeros(200, bool)]
    with_dead = make_sim(params, np.r_[x, extra], np.r_[v, extra_v], alive=alive).read_fields()
    only_alive = make_sim(params, x, v).read_fields()
    for name in ("density", "color", "force"):
        # the same sums in the same draw order: equal to the last bit
        assert np.array_equal(with_dead[name], only_alive[name]), name
    ev = make_sim(params, np.r_[x, extra], np.r_[v, extra_v], alive=alive).evaluate()
    assert not ev["density"][300:].any() and not ev["acceleration"][300:].any()


def test_hardware_sampling_and_self_correction_fields(ctx, rng):
    # the fields do not depend on the sampling mode, rho_j in the splats does;
    # the pressure kernel changes F and A
    x, v = cloud(rng, 400)
    for kw in ({"sampling": "hardware"}, {"self_correction": True}, {"sampling": "cubic"},
               {"sampling": "cubic", "pressure_kernel": "wendland"}):
        params = cloud_params(n=32, **kw)
        check_fields(make_sim(params, x, v), x, v)


@pytest.mark.parametrize("scheme", ["paper", "glsph"])
def test_both_schemes_fields(ctx, rng, scheme):
    """The paper's scheme: p(x_c) in the force field, one density slice per channel, full
    sprites, no culling or mask. glsph's: p_i left out of F and the weights A beside it."""
    x, v = cloud(rng, 400)
    errors = check_fields(make_sim(cloud_params(n=32), x, v, scheme=scheme), x, v)
    assert ("pressure_weights" in errors) == (scheme == "glsph")


def test_float16_attachments(ctx, rng):
    x, v = cloud(rng, 400)
    params = cloud_params(n=32, precision="float16")
    # half floats carry 11 significant bits and every cell sums hundreds of
    # splats in that precision: about 2% is what the paper's format gives
    errors = check_fields(make_sim(params, x, v), x, v, tol=5e-2)
    assert errors["density"] > 1e-5, "float16 should show its rounding; is the format really half?"


@pytest.mark.parametrize("broken", ["attachment", "tile"])
def test_wrong_layout_is_caught(ctx, rng, monkeypatch, broken):
    """Read the atlas with a wrong slice layout: the comparison must fail."""
    params = cloud_params(n=32)
    x, v = cloud(rng, 300)
    sim = make_sim(params, x, v)
    layout = sim.pipeline.layout
    good = TileLayout.slice_location

    def wrong(self, k):
        a, x0, y0 = good(self, k)
        if broken == "attachment":
            return 3 - a, x0, y0
        x0, y0 = self.tile_origin((k // 4 + 1) % self.tiles)
        return a, x0, y0

    monkeypatch.setattr(TileLayout, "slice_location", wrong)
    assert layout.tiles > 1
    with pytest.raises(AssertionError):
        check_fields(sim, x, v)


def test_non_cubic_grid_fields(ctx, rng):
    """A long tank: 64 x 16 x 24 cells; with the six-point stencil's margin of 4 cells the
    field is 72 x 24 x 32 (eight slice groups, tiles 72 x 24 in a 3 x 3 atlas)."""
    params = cloud_params(n=None, grid=(64, 16, 24), domain=(2.0, 0.5, 0.75), h=0.125,
                          mass=2e-4 * 0.125 ** 3 / 0.2 ** 3)
    x = rng.uniform((0.0, 0.0, 0.0), (2.0, 0.5, 0.75), (500, 3))
    v = rng.normal(0.0, 0.3, x.shape)
    sim = make_sim(params, x, v)
    assert sim.pipeline.layout.size == (3 * 72, 3 * 24)
    check_fields(sim, x, v)


def test_tile_layout_roundtrip(rng):
    for grid in ((16, 16, 16), (32, 32, 32), (64, 16, 24), (8, 12, 40)):
        layout = TileLayout(grid)
        assert layout.cols * layout.rows >= layout.tiles > (layout.cols - 1) * layout.rows
        field = rng.normal(size=grid[::-1] + (4,)).astype(np.float32)
        images = layout.scatter(field)
        assert np.array_equal(layout.assemble(images), field)
        # slice k is in attachment k % 4, tile k // 4, by the documented formula
        k = grid[2] - 1
        t = k // 4
        x0, y0 = (t % layout.cols) * grid[0], (t // layout.cols) * grid[1]
        assert np.array_equal(images[k % 4][y0:y0 + grid[1], x0:x0 + grid[0]], field[k])
