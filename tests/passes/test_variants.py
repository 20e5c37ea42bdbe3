"""The paper's scheme and glsph's compute the same model.

The "paper" scheme (one density slice per channel, sprites of the kernel's full
size, every slice group drawn, every cell shaded, p(x_c) in the force field) and
the "glsph" scheme (packed density, sized sprites, culled slabs, masked cells,
p_i applied at the particle) are run on the same particles. What only the layout
and the skipping change is equal to float32 rounding: the density and colour
fields, the viscosity weights F.w, rho_i and the viscous force. The pressure
force differs by the form of Müller's -(p_i + p_j) term (p(x_c) against p_i, an
interpolation error of p over one cell). On these soft clouds (gas_constant 20)
the two differ by 0.05-0.08 g RMS, held here to 0.15 g, the 32^3 accuracy goal:
the check is that both schemes run the same model, not that the paper's form is
accurate (on the settled cup and tank at 32^3 it is 0.74 g RMS off the direct sums, against
glsph's 0.10: docs/bench.md). Each scheme also matches its own float64 twin
(tests/passes/test_gpu_fields.py, tests/passes/test_gpu_particles.py).
"""
import numpy as np
import pytest

from glsph.passes import step
from tests.helpers import cloud, cloud_params, make_sim, rel_err

TOL = 2e-6   # reordered float32 sums: a few ulps of the largest cell
G_RMS = 0.15  # the 32^3 force accuracy goal, in units of |g|


def sparse_cloud(rng):
    """A thin slab near the floor plus a few drops high up: most slice groups empty."""
    slab = rng.uniform((0.1, 0.05, 0.1), (0.9, 0.2, 0.35), (400, 3))
    drops = rng.uniform((0.3, 0.6, 0.6), (0.7, 0.9, 0.7), (20, 3))
    x = np.r_[slab, drops]
    return x, rng.normal(0, 0.3, x.shape)


def run(params, x, v, scheme):
    sim = make_sim(params, x, v, scheme=scheme)
    fields = sim.read_fields()
    terms = sim.evaluate()
    sim.step(2)
    after = sim.read_particles()
    sim.release()
    return fields, terms, after


@pytest.mark.parametrize("surface_tension", [0.0, 0.02])
@pytest.mark.parametrize("scene", ["cloud", "sparse"])
def test_the_two_schemes_agree(ctx, rng, scene, surface_tension):
    x, v = cloud(rng) if scene == "cloud" else sparse_cloud(rng)
    params = cloud_params(n=32, surface_tension=surface_tension)
    paper_f, paper_t, paper_s = run(params, x, v, "paper")
    got_f, got_t, got_s = run(params, x, v, "glsph")
    assert paper_f["pressure_weights"] is None and got_f["pressure_weights"] is not None
    errors = {"density field": rel_err(got_f["density"], paper_f["density"]),
              "F.w": rel_err(got_f["force"][..., 3], paper_f["force"][..., 3])}
    if surface_tension:
        errors["color field"] = rel_err(got_f["color"], paper_f["color"])
    errors.update({k: rel_err(got_t[k], paper_t[k]) for k in ("density", "viscosity_force", "surface_force")})
    bad = {k: e for k, e in errors.items() if not e < TOL}
    assert not bad, f"{scene}: {bad}"
    g = np.linalg.norm(params.gravity)
    rms = np.sqrt(np.mean(np.sum((got_t["acceleration"] - paper_t["acceleration"]) ** 2, axis=1))) / g
    print(f"{scene}, sigma {surface_tension}: acceleration differs by {rms:.3g} g RMS between the schemes")
    assert rms < G_RMS
    assert rms > 1e-6, "the schemes' pressure forms should differ: is the paper's p(x_c) really used?"
    step_rms = np.sqrt(np.mean(np.sum((got_s["position"] - paper_s["position"]) ** 2, axis=1)))
    assert step_rms < G_RMS * g * (2 * params.dt) ** 2, f"{scene}: 2 steps apart by {step_rms:.3g}"


def test_culling_really_skips_empty_groups(ctx, rng):
    """The culled force field is zero in empty groups and equal elsewhere; the
    occlusion queries of the density pass say which groups were empty."""
    x, v = sparse_cloud(rng)
    sim = make_sim(cloud_params(n=32), x, v)
    sim.read_fields()
    hit = [q.samples > 0 for q in sim.pipeline.slab_queries()]
    per_draw = sim.pipeline.density_atlas.layout.slices_per_tile      # 16: packed density
    z_groups = set((x[:, 2] / sim.params.dx + sim.params.field_margin).astype(int) // per_draw)
    assert sum(hit) < len(hit), "the sparse cloud should leave some groups empty"
    assert all(hit[g] for g in z_groups), "a group holding particles was marked empty"


@pytest.mark.parametrize("term", ["viscosity", "surface_tension"])
def test_compiled_out_terms_equal_zero_coefficient(ctx, rng, term):
    """viscosity = 0 (or sigma = 0) compiles the term out; the result equals the
    full shader evaluated with a vanishing coefficient."""
    x, v = cloud(rng)
    tiny = cloud_params(n=32, **{term: 1e-30})   # compiled in, contributes nothing
    zero = cloud_params(n=32, **{term: 0.0})
    a = make_sim(tiny, x, v).evaluate()
    b = make_sim(zero, x, v).evaluate()
    for k in ("density", "pressure_force", "acceleration"):
        assert rel_err(b[k], a[k]) < TOL, k


@pytest.mark.parametrize("sampling", ["exact", "cubic", "cubic6"])
def test_mask_shades_only_sampled_cells(ctx, rng, sampling):
    """With the mask the force pass leaves every cell no particle samples at
    zero, and the sampled cells (the stencil: 2, 4 or 6 per axis) hold the full
    field's values."""
    x, v = sparse_cloud(rng)
    sim = make_sim(cloud_params(n=32, surface_tension=0.0, sampling=sampling), x, v)
    full = sim.read_fields()["force"]                 # read_fields never masks
    step.run_fields(sim.pipeline)                      # the step's own passes: masked
    masked = sim.pipeline.force_atlas.read()
    n = sim.params.field_grid[0]
    width = {"cubic": 4, "cubic6": 6}.get(sampling, 2)
    lo = np.floor(x / sim.params.dx - 0.5 + sim.params.field_margin).astype(int) - (width // 2 - 1)
    sampled = np.zeros((n, n, n), bool)
    for c in np.ndindex(width, width, width):
        idx = np.clip(lo + c, 0, n - 1)
        sampled[idx[:, 2], idx[:, 1], idx[:, 0]] = True
    # the mask works per (x, y) column of a 4-slice group, so some unsampled cells are shaded too
    assert rel_err(masked[sampled], full[sampled]) < TOL
    shaded = np.abs(masked).max(axis=-1) > 0
    assert shaded.sum() < 0.5 * (np.abs(full).max(axis=-1) > 0).sum(), "the mask skipped too little"
    column = np.repeat(sampled.reshape(n // 4, 4, n, n).any(axis=1), 4, axis=0)
    assert not (shaded & ~column).any(), "a cell outside every sampled column was shaded"
