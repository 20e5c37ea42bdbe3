"""The float64 oracle's per-particle terms (glsph/reference/grid.py, direct.py): assembled
by hand from the sampled fields, converging to the direct sums, the self correction, and
particles not alive; the reference kernels are tests/helpers.py's, not the oracle's."""
import math

import numpy as np
import pytest

from glsph.reference import oracle
from tests.helpers import plain_params
from tests.helpers import (SAMPLING_KERNELS, W, corners_ref, grad_pk, gradW, laplW, rel, sample_ref,
                           stencil_ref)


# ---------------------------------------------------------------- per-particle terms

@pytest.mark.parametrize("kernels", SAMPLING_KERNELS + [("cubic", "spiky")])
@pytest.mark.parametrize("scheme", ["paper", "glsph"])
def test_grid_per_particle_terms_by_hand(scheme, kernels):
    """evaluate_grid's per-particle assembly, from the hand-sampled brute-force fields."""
    # eps > 0: an isolated particle's |n| is rounding noise, whose direction means nothing
    p = plain_params(grid=(8, 8, 8), domain=(1, 1, 1), h=0.25, mass=0.01, gas_constant=2.0, viscosity=0.2,
               surface_tension=0.5, surface_threshold=1e-6, self_correction=True,
               sampling=kernels[0], pressure_kernel=kernels[1])
    split = scheme == "glsph"
    rng = np.random.default_rng(123)
    x, v = rng.uniform(0.3, 0.7, (10, 3)), rng.normal(0, 1, (10, 3))
    x[0] = (0.01, 0.5, 0.97)                    # clamped corners
    D = oracle.density(x, None, p)              # the fields are tested in test_oracle_fields.py
    C = oracle.color(x, None, D, p)
    Fp = oracle.force(x, v, None, D, p, part="pressure", scheme=scheme)
    Fv = oracle.force(x, v, None, D, p, part="viscosity", scheme=scheme)
    out = oracle.evaluate_grid(x, v, p, scheme=scheme)
    h, m, kgas = p.h, p.mass, p.gas_constant
    want = {k: [] for k in out}
    for i in range(len(x)):
        cor = corners_ref(x[i], p)
        rho = sample_ref(D, x[i], p) + m * W(0, h) - sum(w * m * W(np.linalg.norm(cc - x[i]), h) for w, cc in cor)
        pi_ = kgas * (rho - p.rest_density)
        # p(c) is the raw cell value; split: p_i through A, and in the own splat
        p_cells = [pi_ if split else kgas * (D[k[2], k[1], k[0]] - p.rest_density) for _, k in stencil_ref(x[i], p)]
        fp = sample_ref(Fp, x[i], p)[:3] - sum(
            w * -m * (pc + pi_) / (2 * rho) * grad_pk(p)(cc - x[i], h) for (w, cc), pc in zip(cor, p_cells))
        if split:
            fp -= pi_ * sample_ref(oracle.pressure_weights(x, None, D, p), x[i], p)[:3]
        fvs = sample_ref(Fv, x[i], p)
        fv = fvs[:3] - p.viscosity * v[i] * fvs[3]
        cs = sample_ref(C, x[i], p)
        n = cs[:3] - sum(w * m / rho * gradW(cc - x[i], h) for w, cc in cor)
        L = cs[3] + m / rho * laplW(0, h) - sum(w * m / rho * laplW(np.linalg.norm(cc - x[i]), h) for w, cc in cor)
        fs = -p.surface_tension * L * n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-6 else np.zeros(3)
        for key, val in (("density", rho), ("pressure_force", fp), ("viscosity_force", fv),
                         ("surface_force", fs), ("acceleration", (fp + fv + fs) / rho + np.array(p.gravity))):
            want[key].append(val)
    for key, val in want.items():
        val = np.array(val)
        np.testing.assert_allclose(out[key], val, rtol=1e-9, atol=1e-11 * np.abs(val).max(), err_msg=key)
    assert np.count_nonzero(np.linalg.norm(want["surface_force"], axis=1)) >= 5


# ---------------------------------------------------------------- convergence to the direct sums

def test_grid_converges_to_direct_on_random_cloud():
    rng = np.random.default_rng(123)
    x = rng.uniform(0.25, 0.75, (300, 3))
    v = rng.normal(0, 0.1, (300, 3))
    base = plain_params(n=16, h=0.2, mass=2e-4)
    direct = oracle.evaluate(x, v, base)
    # density: second order in dx (trilinear sampling of a smooth field)
    err = {}
    for n in (16, 32, 64):
        p = base.replace(n=n)
        err[n] = rel(oracle.particle_density(oracle.density(x, None, p), x, p), direct["density"])
    msg = f"density relative L2 error grid vs direct by n: {err}"
    assert err[16] > err[32] > err[64], msg
    assert err[16] / err[32] > 3 and err[32] / err[64] > 3 and err[64] < 0.005, msg
    # forces: with the self term removed they converge too (uncorrected, the
    # interpolated self term of the spiky gradient is an O(1) bias that stays)
    errs = {}
    for n in (16, 32, 64):
        grid = oracle.evaluate_grid(x, v, base.replace(n=n, self_correction=True))
        errs[n] = {k: rel(grid[k], direct[k]) for k in ("pressure_force", "viscosity_force", "acceleration")}
    msg = f"relative L2 errors grid (self-corrected) vs direct by n: {errs}"
    for key in errs[16]:
        assert errs[16][key] > errs[32][key] > errs[64][key], msg
    assert errs[64]["pressure_force"] < 0.1 and errs[64]["viscosity_force"] < 0.01, msg


def jittered_lattice(rng, m=4.3e-5):
    s = m ** (1 / 3)                               # spacing of rest density 1
    g = np.stack(np.meshgrid(np.arange(12), np.arange(20), np.arange(10), indexing="ij"), -1).reshape(-1, 3)
    return 0.3 + (g + rng.uniform(-0.2, 0.2, g.shape)) * s


@pytest.mark.parametrize("self_correction", [False, True])
def test_density_error_at_32_on_jittered_lattice(self_correction):
    rng = np.random.default_rng(123)
    x = jittered_lattice(rng)
    assert len(x) == 2400
    p = plain_params(n=32, h=0.2, self_correction=self_correction)
    want = oracle.evaluate(x, np.zeros_like(x), p)["density"]
    got = oracle.particle_density(oracle.density(x, None, p), x, p)
    err = rel(got, want)
    assert err < 0.01, f"density relative L2 error at 32^3, h = 0.2, 2400 particles: {err:.4%}"


# ---------------------------------------------------------------- self correction

@pytest.mark.parametrize("pos", [(0.4137, 0.5521, 0.4689), (0.012, 0.5, 0.993)])
def test_self_correction_single_particle(pos):
    h, m = 0.2, 0.01
    on = plain_params(n=16, h=h, mass=m, gas_constant=5.0, viscosity=0.3, self_correction=True)
    off = on.replace(self_correction=False)
    x, v = np.array([pos]), np.array([[0.5, -1.0, 2.0]])
    W0 = 315 / (64 * math.pi * h ** 3)
    lapl0 = -945 / (32 * math.pi * h ** 9) * 3 * h ** 4
    D = oracle.density(x, None, on)
    assert oracle.particle_density(D, x, on)[0] == pytest.approx(m * W0, rel=1e-12)
    assert oracle.particle_density(D, x, off)[0] != pytest.approx(m * W0, rel=1e-4)   # the correction does something

    got_on, got_off = oracle.evaluate_grid(x, v, on), oracle.evaluate_grid(x, v, off)
    scale = np.linalg.norm(got_off["pressure_force"])
    assert scale > 1e-3 * m * 5.0 * m * W0 * 45 / (math.pi * h ** 5)    # uncorrected self force is real
    assert np.linalg.norm(got_on["pressure_force"]) < 1e-10 * scale
    # the viscosity self terms cancel between F.xyz and F.w without any correction
    for got in (got_on, got_off):
        np.testing.assert_allclose(got["viscosity_force"], 0.0, atol=1e-12)
    np.testing.assert_allclose(got_on["acceleration"], [on.gravity], atol=1e-9)

    sig = on.replace(surface_tension=1.0)
    C = oracle.color(x, None, D, sig)
    cs = oracle.particle_color(C, D, x, [m * W0], sig)
    assert np.linalg.norm(cs[0, :3]) < 1e-10 * np.linalg.norm(oracle.sample(C, x, sig)[0, :3])
    assert cs[0, 3] == pytest.approx(lapl0 / W0, rel=1e-12)


# ---------------------------------------------------------------- inactive particles contribute nothing

def test_inactive_particles_change_nothing():
    rng = np.random.default_rng(123)
    p = plain_params(n=16, h=0.2, mass=5e-4, surface_tension=0.5, surface_threshold=0.1)
    xa = rng.uniform(0.3, 0.7, (60, 3))
    va = rng.normal(0, 1, (60, 3))
    # ghosts on top of live particles, elsewhere, and outside the domain
    xg = np.concatenate([xa[:10] + 1e-3, rng.uniform(0, 1, (10, 3)), [[-0.5, 2.0, 0.5]]])
    vg = rng.normal(0, 5, xg.shape)
    x = np.concatenate([xg[:11], xa, xg[11:]])
    v = np.concatenate([vg[:11], va, vg[11:]])
    alive = np.zeros(len(x), bool)
    alive[11:71] = True

    D_a = oracle.density(xa, None, p)
    D = oracle.density(x, alive, p)
    assert D_a.max() > 0
    np.testing.assert_allclose(D, D_a, rtol=1e-13, atol=1e-13 * D_a.max())
    np.testing.assert_allclose(oracle.color(x, alive, D, p), oracle.color(xa, None, D_a, p), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(oracle.force(x, v, alive, D, p), oracle.force(xa, va, None, D_a, p), rtol=1e-12, atol=1e-10)
    for fn in (oracle.evaluate, oracle.evaluate_grid):
        full, ref = fn(x, v, p, alive=alive), fn(xa, va, p)
        for key in ref:
            np.testing.assert_allclose(full[key][alive], ref[key], rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(full[key][~alive], 0.0)
    # the alive flag in a 4-column position array (as read back from the GPU)
    x4 = np.concatenate([x, alive[:, None].astype(float)], axis=1)
    np.testing.assert_allclose(oracle.density(x4, None, p), D_a, rtol=1e-13, atol=1e-13 * D_a.max())
    out = oracle.step(x, v, alive, p)
    np.testing.assert_array_equal(out["position"][~alive], x[~alive])
    np.testing.assert_array_equal(out["velocity"][~alive], v[~alive])
