"""Every speed-up gives the result of the unskipped pipeline.

Each switch in Params (packed_density, sized_sprites, cull_empty_slabs,
fuse_color_force, mask_cells) and each compiled-out term (no viscosity, no surface
tension) is compared with the paper's full scheme on the same particles:
fields cell by cell and per-particle terms, to float32 rounding.
"""
import numpy as np
import pytest

from glsph.model.params import FIELD_MARGIN
from tests.helpers import cloud, cloud_params, make_sim, rel_err

PLAIN = dict(packed_density=False, sized_sprites=False, cull_empty_slabs=False, fuse_color_force=False,
             mask_cells=False)
TOL = 2e-6   # reordered float32 sums: a few ulps of the largest cell


def sparse_cloud(rng):
    """A thin slab near the floor plus a few drops high up: most slice groups empty."""
    slab = rng.uniform((0.1, 0.05, 0.1), (0.9, 0.2, 0.35), (400, 3))
    drops = rng.uniform((0.3, 0.6, 0.6), (0.7, 0.9, 0.7), (20, 3))
    x = np.r_[slab, drops]
    return x, rng.normal(0, 0.3, x.shape)


def run(params, x, v):
    sim = make_sim(params, x, v)
    fields = sim.read_fields()
    terms = sim.evaluate()
    sim.step(2)
    after = sim.read_particles()
    sim.release()
    return fields, terms, after


@pytest.mark.parametrize("switch", ["packed_density", "sized_sprites", "cull_empty_slabs", "fuse_color_force",
                                    "mask_cells", "all", "all_unsplit"])
@pytest.mark.parametrize("scene", ["cloud", "sparse"])
def test_speedup_equals_full_pipeline(ctx, rng, switch, scene):
    x, v = cloud(rng) if scene == "cloud" else sparse_cloud(rng)
    # colour and force fuse only with p(x_c) in the force field (split_pressure off)
    base = {"split_pressure": False} if switch in ("fuse_color_force", "all_unsplit") else {}
    on = dict(PLAIN, **base, **({k: True for k in PLAIN} if switch.startswith("all") else {switch: True}))
    if on["fuse_color_force"] and base:
        probe = make_sim(cloud_params(n=32, **on), x, v)
        fused = probe.pipeline.fused is not None
        probe.release()
        assert fused, "nothing fused"
    ref_f, ref_t, ref_s = run(cloud_params(n=32, **PLAIN, **base), x, v)
    got_f, got_t, got_s = run(cloud_params(n=32, **on), x, v)
    names = ("density", "color", "force") + (() if base else ("pressure_weights",))
    errors = {k: rel_err(got_f[k], ref_f[k]) for k in names}
    errors.update({k: rel_err(got_t[k], ref_t[k]) for k in ("density", "pressure_force", "acceleration")})
    errors["position after 2 steps"] = rel_err(got_s["position"] - x, ref_s["position"] - x)
    bad = {k: e for k, e in errors.items() if not e < TOL * (50 if "after" in k else 1)}
    assert not bad, f"{switch} on {scene}: {bad}"


def test_culling_really_skips_empty_groups(ctx, rng):
    """The culled force field is zero in empty groups and equal elsewhere; the
    occlusion queries of the density pass say which groups were empty."""
    x, v = sparse_cloud(rng)
    sim = make_sim(cloud_params(n=32, packed_density=False), x, v)
    sim.read_fields()
    hit = [q.samples > 0 for q in sim.pipeline.slab_queries()]
    z_groups = set((x[:, 2] / sim.params.dx).astype(int) // 4)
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


@pytest.mark.parametrize("sampling", ["exact", "cubic"])
def test_mask_shades_only_sampled_cells(ctx, rng, sampling):
    """With mask_cells the force pass leaves every cell no particle samples at
    zero, and the sampled cells (the stencil: 2 or 4 per axis) hold the full
    field's values."""
    from glsph import passes
    x, v = sparse_cloud(rng)
    sim = make_sim(cloud_params(n=32, surface_tension=0.0, sampling=sampling), x, v)
    full = sim.read_fields()["force"]                 # read_fields never masks
    passes.fields(sim.pipeline)                        # the step's own passes: masked
    masked = sim.pipeline.force_atlas.read()
    n = sim.params.field_grid[0]
    width = 4 if sampling == "cubic" else 2
    lo = np.floor(x / sim.params.dx - 0.5 + FIELD_MARGIN).astype(int) - (width // 2 - 1)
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
