"""Tests of the float64 oracle (glsph/reference/oracle.py) against hand-worked values and
independent brute-force implementations written here from the kernels and
rules of CONVENTIONS.md, never through the oracle's own helpers."""
import math

import numpy as np
import pytest

from glsph.reference import oracle
from glsph.model.obstacles import Annulus
from glsph.model.params import FIELD_MARGIN, Params


# ---------------------------------------------------------------- independent kernels (CONVENTIONS.md)

def W(r, h):
    return 315 / (64 * math.pi * h ** 9) * (h * h - r * r) ** 3 if r <= h else 0.0


def gradW(rv, h):
    r = np.linalg.norm(rv)
    return -945 / (32 * math.pi * h ** 9) * (h * h - r * r) ** 2 * np.asarray(rv) if r <= h else np.zeros(3)


def laplW(r, h):
    return -945 / (32 * math.pi * h ** 9) * (h * h - r * r) * (3 * h * h - 7 * r * r) if r <= h else 0.0


def grad_spiky(rv, h):
    r = np.linalg.norm(rv)
    if r == 0 or r > h:
        return np.zeros(3)
    return -45 / (math.pi * h ** 6) * (h - r) ** 2 * np.asarray(rv) / r


def grad_wendland(rv, h):
    """d/dr of 21/(2 pi h^3) (1 - q)^4 (1 + 4q) is -210/(pi h^5) q (1 - q)^3 h, along r/|r|."""
    r = np.linalg.norm(rv)
    return -210 / (math.pi * h ** 5) * (1 - r / h) ** 3 * np.asarray(rv) if r <= h else np.zeros(3)


def grad_pk(p):
    return grad_wendland if p.pressure_kernel == "wendland" else grad_spiky


def lapl_visc(r, h):
    return 45 / (math.pi * h ** 6) * (h - r) if r <= h else 0.0


def brute_direct(x, v, p):
    """Müller 2003 by a plain double loop."""
    n, h, m = len(x), p.h, p.mass
    rho = np.array([sum(m * W(np.linalg.norm(x[i] - x[j]), h) for j in range(n)) for i in range(n)])
    pr = p.gas_constant * (rho - p.rest_density)
    out = {k: np.zeros((n, 3)) for k in ("pressure_force", "viscosity_force", "surface_force")}
    for i in range(n):
        cn, cl = np.zeros(3), 0.0
        for j in range(n):
            rv = x[i] - x[j]
            r = np.linalg.norm(rv)
            out["pressure_force"][i] += -m * (pr[i] + pr[j]) / (2 * rho[j]) * grad_pk(p)(rv, h)
            out["viscosity_force"][i] += p.viscosity * m * (v[j] - v[i]) / rho[j] * lapl_visc(r, h)
            cn += m / rho[j] * gradW(rv, h)
            cl += m / rho[j] * laplW(r, h)
        if p.surface_tension > 0 and np.linalg.norm(cn) > p.surface_threshold:
            out["surface_force"][i] = -p.surface_tension * cl * cn / np.linalg.norm(cn)
    out["density"] = rho
    out["acceleration"] = (sum(out[k] for k in ("pressure_force", "viscosity_force", "surface_force"))
                           / rho[:, None] + np.array(p.gravity))
    return out


def axis_weights_ref(f, cubic):
    """Per-axis stencil weights: trilinear (1 - f, f) or Catmull-Rom's four."""
    if not cubic:
        return [1 - f, f]
    return [(-f + 2 * f * f - f ** 3) / 2, (2 - 5 * f * f + 3 * f ** 3) / 2,
            (f + 4 * f * f - 3 * f ** 3) / 2, (f ** 3 - f * f) / 2]


def stencil_ref(P, p):
    """CONVENTIONS.md 'Sampling', one point, plain loops: [(weight, (i, j, k))]
    over the stencil's cells, indices clamped to the field grid."""
    cubic = p.sampling == "cubic"
    lo, wts = [], []
    for a in range(3):
        u = P[a] / p.dx - 0.5 + FIELD_MARGIN
        i0 = math.floor(u)
        # the cubic stencil is kept on the grid as a whole, trilinear clamps per cell
        lo.append(min(max(i0 - 1, 0), p.field_grid[a] - 4) if cubic else i0)
        wts.append(axis_weights_ref(u - i0, cubic))
    out = []
    for offs in np.ndindex(*(len(w) for w in wts)):
        wgt = wts[0][offs[0]] * wts[1][offs[1]] * wts[2][offs[2]]
        idx = tuple(min(max(lo[a] + offs[a], 0), p.field_grid[a] - 1) for a in range(3))
        out.append((wgt, idx))
    return out


def sample_ref(field, P, p):
    """The field sampled at P by the spec's stencil (trilinear or cubic, as p says)."""
    return sum(w * field[i[2], i[1], i[0]] for w, i in stencil_ref(P, p))


def corners_ref(P, p):
    """[(weight, centre of the clamped cell)] over the stencil of P."""
    return [(w, (np.array(i) - FIELD_MARGIN + 0.5) * p.dx) for w, i in stencil_ref(P, p)]


def centres(p):
    nx, ny, nz = p.field_grid
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return (np.stack([i, j, k], axis=-1) - FIELD_MARGIN + 0.5) * p.dx   # (nz, ny, nx, 3)


def rel(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


# ---------------------------------------------------------------- direct sums

def test_single_particle_direct():
    p = Params.create(n=16, h=0.2, mass=0.01, surface_tension=1.0, surface_threshold=0.0)
    out = oracle.evaluate([[0.4, 0.5, 0.6]], [[1.0, -2.0, 3.0]], p)
    assert 315 / (64 * math.pi * 0.2 ** 3) == pytest.approx(195.83518388260555, rel=1e-14)
    assert out["density"][0] == pytest.approx(0.01 * 195.83518388260555, rel=1e-13)
    for key in ("pressure_force", "viscosity_force", "surface_force"):
        np.testing.assert_array_equal(out[key], np.zeros((1, 3)))
    np.testing.assert_allclose(out["acceleration"], [[0.0, -9.81, 0.0]], rtol=0, atol=1e-12)


def test_two_particles_hand_worked():
    h, m, k, rho0, mu, sigma, r = 0.2, 0.01, 3.0, 1.0, 0.1, 0.7, 0.125
    p = Params.create(n=16, h=h, mass=m, gas_constant=k, rest_density=rho0, viscosity=mu,
                      surface_tension=sigma, surface_threshold=0.0, gravity=(0.0, -1.0, 0.0),
                      pressure_kernel="spiky")
    x = np.array([[0.375, 0.5, 0.5], [0.5, 0.5, 0.5]])
    v = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.5]])
    out = oracle.evaluate(x, v, p)

    pi = math.pi
    rho = m * (315 / (64 * pi * h ** 9)) * ((h * h) ** 3 + (h * h - r * r) ** 3)
    pres = k * (rho - rho0)
    spiky = 45 / (pi * h ** 6) * (h - r) ** 2            # |grad W_spiky|
    fp0 = np.array([-m * (2 * pres) / (2 * rho) * spiky, 0, 0])    # r_vec = (-r, 0, 0): grad = +spiky x
    fv0 = mu * m * (v[1] - v[0]) / rho * 45 / (pi * h ** 6) * (h - r)
    n0 = m / rho * 945 / (32 * pi * h ** 9) * (h * h - r * r) ** 2 * r     # along +x
    lap = m / rho * -945 / (32 * pi * h ** 9) * (3 * h ** 4 + (h * h - r * r) * (3 * h * h - 7 * r * r))
    fs0 = np.array([-sigma * lap, 0, 0]) * np.sign(n0)
    acc0 = (fp0 + fv0 + fs0) / rho + np.array([0, -1.0, 0])

    # the numbers written out: m W(0) (1 + (0.024375/0.04)^3) = 0.0195835 (1 + 0.609375^3)
    assert rho == pytest.approx(1.9583518 * 1.2262834, rel=1e-6)
    np.testing.assert_allclose(out["density"], [rho, rho], rtol=1e-13)
    np.testing.assert_allclose(out["pressure_force"][0], fp0, rtol=1e-12)
    np.testing.assert_allclose(out["pressure_force"][1], -fp0, rtol=1e-12)   # equal and opposite
    np.testing.assert_allclose(out["viscosity_force"][0], fv0, rtol=1e-12)
    np.testing.assert_allclose(out["viscosity_force"][1], -fv0, rtol=1e-12)
    np.testing.assert_allclose(out["surface_force"][0], fs0, rtol=1e-12)
    np.testing.assert_allclose(out["surface_force"][1], -fs0, rtol=1e-12)
    np.testing.assert_allclose(out["acceleration"][0], acc0, rtol=1e-12)
    assert fp0[0] < 0 and fs0[0] > 0     # compressed pair repels; surface tension pulls together
    # Wendland C2: |grad W| = 210/(pi h^5) (1 - r/h)^3 r, the same pair
    wend = oracle.evaluate(x, v, p.replace(pressure_kernel="wendland"))
    grad = 210 / (pi * h ** 5) * (1 - r / h) ** 3 * r
    np.testing.assert_allclose(wend["pressure_force"][0], [-m * pres / rho * grad, 0, 0], rtol=1e-12)
    np.testing.assert_allclose(wend["viscosity_force"], out["viscosity_force"], rtol=1e-14)


def test_two_particles_beyond_h_do_not_interact():
    p = Params.create(n=16, h=0.2, mass=0.01, surface_tension=1.0, surface_threshold=0.0)
    x = np.array([[0.3, 0.5, 0.5], [0.3, 0.5, 0.7001]])
    out = oracle.evaluate(x, [[0, 0, 0], [0, 0, 1.0]], p)
    np.testing.assert_allclose(out["density"], 0.01 * 315 / (64 * math.pi * 0.2 ** 3), rtol=1e-13)
    for key in ("pressure_force", "viscosity_force", "surface_force"):
        np.testing.assert_array_equal(out[key], 0.0)


def test_clamp_pressure_cuts_suction():
    h, m, r = 0.2, 0.01, 0.125
    base = Params.create(n=16, h=h, mass=m, gas_constant=3.0, rest_density=3.0,   # rho 2.40 < rho_0
                         pressure_kernel="spiky")
    x = np.array([[0.375, 0.5, 0.5], [0.5, 0.5, 0.5], [0.5, 0.5, 0.6]])
    free = oracle.evaluate(x[:2], np.zeros((2, 3)), base)
    spiky = 45 / (math.pi * h ** 6) * (h - r) ** 2
    rho = m * 315 / (64 * math.pi * h ** 9) * (h ** 6 + (h * h - r * r) ** 3)
    assert free["pressure_force"][0, 0] == pytest.approx(-m * 3.0 * (rho - 3.0) / rho * spiky, rel=1e-12)
    clamped = oracle.evaluate(x[:2], np.zeros((2, 3)), base.replace(clamp_pressure=True))
    np.testing.assert_array_equal(clamped["pressure_force"], 0.0)
    # in a compressed cluster the clamp changes nothing
    dense = base.replace(rest_density=0.5)
    a = oracle.evaluate(x, np.zeros((3, 3)), dense)
    b = oracle.evaluate(x, np.zeros((3, 3)), dense.replace(clamp_pressure=True))
    assert np.all(a["density"] > 0.5)
    np.testing.assert_allclose(a["pressure_force"], b["pressure_force"], rtol=1e-14)
    assert np.abs(a["pressure_force"]).max() > 0


def test_direct_matches_double_loop(monkeypatch):
    monkeypatch.setattr(oracle, "_PAIR_BUDGET", 50)      # many chunks of 2 rows
    rng = np.random.default_rng(123)
    x = rng.uniform(0.3, 0.6, (25, 3))
    v = rng.normal(0, 1, (25, 3))
    p = Params.create(n=16, h=0.2, mass=0.002, surface_tension=0.3, surface_threshold=0.5)
    got, want = oracle.evaluate(x.astype(np.float32), v, p), brute_direct(x.astype(np.float32).astype(float), v, p)
    assert np.count_nonzero(np.linalg.norm(want["surface_force"], axis=1)) > 0
    for key in want:
        np.testing.assert_allclose(got[key], want[key], rtol=1e-10, atol=1e-12 * np.abs(want[key]).max())


# ---------------------------------------------------------------- grid fields against brute force

SCHEMES = [("exact", "spiky"), ("cubic", "wendland")]   # (sampling, pressure_kernel)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("self_correction, clamp, split", [
    (False, False, False), (True, False, False), (True, True, False), (False, False, True), (True, True, True)])
def test_grid_fields_match_brute_force(monkeypatch, self_correction, clamp, split, scheme):
    monkeypatch.setattr(oracle, "_PAIR_BUDGET", 200)      # exercise the chunking
    # non-cubic grid, so that the [k, j, i] order and the per-axis sizes are tested;
    # cells far from particles have D < rho_0, so a pressure clamp matters
    extra = {"clamp_pressure": True} if clamp else {}
    p = Params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, mass=0.003, gas_constant=2.0,
               rest_density=1.0, viscosity=0.3, self_correction=self_correction, split_pressure=split,
               sampling=scheme[0], pressure_kernel=scheme[1], **extra)
    rng = np.random.default_rng(123)
    x = rng.uniform(0, 1, (12, 3)) * np.array(p.domain)
    x[0] = (0.01, 0.74, 0.5)          # near faces: clamped sampling, clipped splats
    x[1] = (0.49, 0.02, 0.995)
    v = rng.normal(0, 1, (12, 3))
    c = centres(p)
    h, m = p.h, p.mass

    def pres(d):
        return max(p.gas_constant * (d - p.rest_density), 0.0) if clamp else p.gas_constant * (d - p.rest_density)

    D = np.zeros(c.shape[:3])
    for idx in np.ndindex(D.shape):
        D[idx] = sum(m * W(np.linalg.norm(c[idx] - xj), h) for xj in x)
    rho = []
    for xj in x:
        rj = sample_ref(D, xj, p)
        if self_correction:
            rj += m * W(0, h) - sum(w * m * W(np.linalg.norm(cc - xj), h) for w, cc in corners_ref(xj, p))
        rho.append(rj)
    C = np.zeros(c.shape[:3] + (4,))
    Fp, Fv, Fw = np.zeros(c.shape[:3] + (3,)), np.zeros(c.shape[:3] + (3,)), np.zeros(c.shape[:3])
    A = np.zeros(c.shape[:3] + (4,))
    for idx in np.ndindex(D.shape):
        pc = 0.0 if split else pres(D[idx])     # split: p_i joins at the particle, through A
        for xj, vj, rj in zip(x, v, rho):
            rv = c[idx] - xj
            r = np.linalg.norm(rv)
            C[idx][:3] += m / rj * gradW(rv, h)
            C[idx][3] += m / rj * laplW(r, h)
            Fp[idx] += -m * (pc + pres(rj)) / (2 * rj) * grad_pk(p)(rv, h)
            Fv[idx] += p.viscosity * m * vj / rj * lapl_visc(r, h)
            Fw[idx] += m / rj * lapl_visc(r, h)
            A[idx][:3] += m / (2 * rj) * grad_pk(p)(rv, h)

    D_o = oracle.density(x, None, p)
    assert D_o.shape == (20, 16, 12) == tuple(reversed(p.field_grid))
    np.testing.assert_allclose(D_o, D, rtol=1e-12, atol=1e-12 * D.max())
    np.testing.assert_allclose(oracle.particle_density(D_o, x, p), rho, rtol=1e-12)
    np.testing.assert_allclose(oracle.color(x, None, D_o, p), C, rtol=1e-10, atol=1e-10 * np.abs(C).max())
    tol = dict(rtol=1e-10, atol=1e-10 * np.abs(Fp).max())
    np.testing.assert_allclose(oracle.force(x, v, None, D_o, p), np.concatenate([Fp + Fv, Fw[..., None]], -1), **tol)
    np.testing.assert_allclose(oracle.force(x, v, None, D_o, p, part="pressure")[..., :3], Fp, **tol)
    np.testing.assert_allclose(oracle.force(x, v, None, D_o, p, part="viscosity"), np.concatenate([Fv, Fw[..., None]], -1), **tol)
    if split:
        np.testing.assert_allclose(oracle.pressure_weights(x, None, D_o, p), A, rtol=1e-10, atol=1e-10 * np.abs(A).max())


@pytest.mark.parametrize("scheme", SCHEMES + [("cubic", "spiky")])
@pytest.mark.parametrize("split", [False, True])
def test_grid_per_particle_terms_by_hand(split, scheme):
    """evaluate_grid's per-particle assembly, from the hand-sampled brute-force fields."""
    # eps > 0: an isolated particle's |n| is rounding noise, whose direction means nothing
    p = Params(grid=(8, 8, 8), domain=(1, 1, 1), h=0.25, mass=0.01, gas_constant=2.0, viscosity=0.2,
               surface_tension=0.5, surface_threshold=1e-6, self_correction=True, split_pressure=split,
               sampling=scheme[0], pressure_kernel=scheme[1])
    rng = np.random.default_rng(123)
    x, v = rng.uniform(0.3, 0.7, (10, 3)), rng.normal(0, 1, (10, 3))
    x[0] = (0.01, 0.5, 0.97)                    # clamped corners
    D = oracle.density(x, None, p)              # the fields themselves are tested above
    C = oracle.color(x, None, D, p)
    Fp = oracle.force(x, v, None, D, p, part="pressure")
    Fv = oracle.force(x, v, None, D, p, part="viscosity")
    out = oracle.evaluate_grid(x, v, p)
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
    base = Params.create(n=16, h=0.2, mass=2e-4)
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
    p = Params.create(n=32, h=0.2, self_correction=self_correction)
    want = oracle.evaluate(x, np.zeros_like(x), p)["density"]
    got = oracle.particle_density(oracle.density(x, None, p), x, p)
    err = rel(got, want)
    assert err < 0.01, f"density relative L2 error at 32^3, h = 0.2, 2400 particles: {err:.4%}"


# ---------------------------------------------------------------- sampling

@pytest.mark.parametrize("sampling", ["exact", "cubic"])
def test_sampling_reproduces_linear_fields_in_the_whole_domain(sampling):
    """With the field's margin a point anywhere in the domain, faces and corners
    included, has its whole stencil on real cells: linear fields come out exact."""
    p = Params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling=sampling)
    c = centres(p)
    coef = np.array([0.7, -1.3, 2.9])
    field = 0.25 + c @ coef
    rng = np.random.default_rng(123)
    L = np.array(p.domain)
    pts = rng.uniform(0, 1, (200, 3)) * L
    pts[:8] = np.array(list(np.ndindex(2, 2, 2))) * L        # the eight corners of the domain
    np.testing.assert_allclose(oracle.sample(field, pts, p), 0.25 + pts @ coef, rtol=1e-12)
    # 4 channels at once, each its own linear function
    field4 = np.stack([field, 2 * field, -field, field + 1], axis=-1)
    p32 = pts.astype(np.float32)                  # float32 input is taken as it is, in float64
    want = 0.25 + p32.astype(np.float64) @ coef
    np.testing.assert_allclose(oracle.sample(field4, p32, p),
                               np.stack([want, 2 * want, -want, want + 1], -1), rtol=1e-12)
    # and a general (non-linear) field against the loop implementation of the spec
    rnd = rng.normal(size=field.shape)
    np.testing.assert_allclose(oracle.sample(rnd, pts[:20], p), [sample_ref(rnd, q, p) for q in pts[:20]],
                               rtol=1e-12)


def test_cubic_sampling_reproduces_quadratics_and_trilinear_does_not():
    p = Params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling="cubic")
    c = centres(p)
    field = (c ** 2) @ np.array([1.0, -2.0, 0.5]) + c[..., 0] * c[..., 1]
    pts = np.random.default_rng(123).uniform(0, 1, (100, 3)) * np.array(p.domain)
    want = (pts ** 2) @ np.array([1.0, -2.0, 0.5]) + pts[:, 0] * pts[:, 1]
    np.testing.assert_allclose(oracle.sample(field, pts, p), want, rtol=1e-12, atol=1e-12)
    tri = oracle.sample(field, pts, p.replace(sampling="exact"))
    assert np.abs(tri - want).max() > 1e-3 * p.dx, "trilinear has an O(dx^2) error on a quadratic"


def test_sampling_clamps_beyond_the_margin():
    """Trilinear clamps each index; a point this far out is already outside the domain."""
    p = Params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling="exact")
    coef = np.array([0.7, -1.3, 2.9])
    field = 0.25 + centres(p) @ coef
    dx, L = p.dx, np.array(p.domain)
    first, last = (0.5 - FIELD_MARGIN) * dx, L + (FIELD_MARGIN - 0.5) * dx   # outermost field centres
    cases = [  # point, the point whose linear value the clamped sample must give
        ((-1.2 * dx, 0.3, 0.4), (-1.2 * dx, 0.3, 0.4)),      # inside the margin: not clamped
        ((-3.0 * dx, 0.3, 0.4), (first, 0.3, 0.4)),          # beyond it: the outermost cell
        ((0.3, 0.3, L[2] + 2.2 * dx), (0.3, 0.3, last[2])),
    ]
    pts = np.array([c[0] for c in cases])
    want = 0.25 + np.array([c[1] for c in cases]) @ coef
    np.testing.assert_allclose(oracle.sample(field, pts, p), want, rtol=1e-13)


# ---------------------------------------------------------------- self correction

@pytest.mark.parametrize("pos", [(0.4137, 0.5521, 0.4689), (0.012, 0.5, 0.993)])
def test_self_correction_single_particle(pos):
    h, m = 0.2, 0.01
    on = Params.create(n=16, h=h, mass=m, gas_constant=5.0, viscosity=0.3, self_correction=True)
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


# ---------------------------------------------------------------- collisions

E = 0.5


def collide1(x, v, obstacles=(), params=None):
    params = params or Params.create(n=16, h=0.2, restitution=E)
    xs, vs = oracle.collide(np.array([x], float), np.array([v], float), params, obstacles)
    return xs[0], vs[0]


WALL = Annulus((0.5, 0.5), r_in=0.25, r_out=0.375, y0=0.125, y1=0.625)


@pytest.mark.parametrize("x, v, x_want, v_want", [
    # top face: depth 0.025 beats outer/inner 0.0625; vy -2 reflected to +1
    ((0.8125, 0.6, 0.5), (0.1, -2.0, 0.3), (0.8125, 0.625, 0.5), (0.1, 1.0, 0.3)),
    # top face, moving out already: only the position changes
    ((0.8125, 0.6, 0.5), (0.1, 1.0, 0.3), (0.8125, 0.625, 0.5), (0.1, 1.0, 0.3)),
    # bottom face
    ((0.5, 0.15, 0.8125), (0.0, 2.0, 0.0), (0.5, 0.125, 0.8125), (0.0, -1.0, 0.0)),
    # outer face at rho = 0.36 in direction (0.6, 0, 0.8): v.n = -0.6
    ((0.716, 0.4, 0.788), (-1.0, 0.0, 0.0), (0.725, 0.4, 0.8), (-0.46, 0.0, 0.72)),
    # inner face at rho = 0.26 in direction -z: normal +z
    ((0.5, 0.4, 0.24), (0.0, 0.0, -1.0), (0.5, 0.4, 0.25), (0.0, 0.0, 0.5)),
    # inner face at rho = 0.26 in direction (0.6, 0, -0.8): normal (-0.6, 0, 0.8), v.n = -0.6
    ((0.656, 0.4, 0.292), (1.0, 0.0, 0.0), (0.65, 0.4, 0.3), (0.46, 0.0, 0.72)),
    # not strictly inside: in the hole, on the inner face, on the top face, outside
    ((0.5, 0.4, 0.4), (0.0, -1.0, 0.0), (0.5, 0.4, 0.4), (0.0, -1.0, 0.0)),
    ((0.75, 0.4, 0.5), (1.0, 0.0, 0.0), (0.75, 0.4, 0.5), (1.0, 0.0, 0.0)),
    ((0.8125, 0.625, 0.5), (0.0, -1.0, 0.0), (0.8125, 0.625, 0.5), (0.0, -1.0, 0.0)),
    ((0.95, 0.4, 0.5), (-1.0, 0.0, 0.0), (0.95, 0.4, 0.5), (-1.0, 0.0, 0.0)),
])
def test_collide_annulus_faces(x, v, x_want, v_want):
    xs, vs = collide1(x, v, [WALL])
    np.testing.assert_allclose(xs, x_want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(vs, v_want, rtol=1e-13, atol=1e-15)


def test_collide_disc_on_axis_and_ties():
    disc = Annulus((0.5, 0.5), r_in=0.0, r_out=0.125, y0=0.0, y1=0.5)
    # rho = 0: outer face (0.125 < 0.25) in the +x direction
    xs, vs = collide1((0.5, 0.25, 0.5), (-1.0, 0.0, 0.5), [disc])
    np.testing.assert_allclose(xs, (0.625, 0.25, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.5, 0.0, 0.5), rtol=1e-15)
    # off axis, top face; no inner face in a disc even close to the axis
    xs, vs = collide1((0.501, 0.49, 0.5), (0.0, -1.0, 0.0), [disc])
    np.testing.assert_allclose(xs, (0.501, 0.5, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, 0.5, 0.0), rtol=1e-15)
    # tie between top and bottom (0.25 each, exact): the first in the order, top, wins
    wide = Annulus((0.5, 0.5), r_in=0.0, r_out=0.5, y0=0.0, y1=0.5)
    xs, vs = collide1((0.5, 0.25, 0.5), (0.0, 0.0, 0.0), [wide])
    np.testing.assert_allclose(xs, (0.5, 0.5, 0.5), rtol=1e-15)


def test_collide_order_obstacles_then_box():
    a1 = Annulus((0.5, 0.5), 0.0, 0.25, 0.5, 0.6)
    a2 = Annulus((0.5, 0.5), 0.0, 0.25, 0.55, 0.7)
    # a1 first: top of a1 (y 0.6, vy -1 -> 0.5), now inside a2: its bottom (y 0.55, vy 0.5 -> -0.25)
    xs, vs = collide1((0.5, 0.58, 0.6), (0.0, -1.0, 0.0), [a1, a2])
    np.testing.assert_allclose(xs, (0.5, 0.55, 0.6), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, -0.25, 0.0), rtol=1e-15)
    # a2 first: bottom of a2 (moving away, v kept), then inside a1: its top wins (vy -1 -> 0.5)
    xs, vs = collide1((0.5, 0.58, 0.6), (0.0, -1.0, 0.0), [a2, a1])
    np.testing.assert_allclose(xs, (0.5, 0.6, 0.6), rtol=1e-15)
    np.testing.assert_allclose(vs, (0.0, 0.5, 0.0), rtol=1e-15)
    # an obstacle pushing past the wall: the box comes after and clamps it back
    post = Annulus((0.9, 0.5), 0.0, 0.25, 0.0, 1.0)
    xs, vs = collide1((0.95, 0.5, 0.5), (-1.0, 0.0, 0.0), [post])
    np.testing.assert_allclose(xs, (1.0, 0.5, 0.5), rtol=1e-15)
    np.testing.assert_allclose(vs, (-0.25, 0.0, 0.0), rtol=1e-15)


@pytest.mark.parametrize("x, v, x_want, v_want", [
    ((-0.1, 0.25, 2.5), (-1.0, 2.0, 3.0), (0.0, 0.25, 2.0), (0.5, 2.0, -1.5)),
    ((1.5, -0.5, 1.0), (2.0, -4.0, 0.0), (1.0, 0.0, 1.0), (-1.0, 2.0, 0.0)),
    ((0.5, 0.6, -1.0), (0.0, -1.0, 1.0), (0.5, 0.5, 0.0), (0.0, -1.0, 1.0)),   # already moving back in
    ((-0.1, -0.2, -0.3), (-1.0, -1.0, -1.0), (0.0, 0.0, 0.0), (0.5, 0.5, 0.5)),  # corners
    ((1.1, 0.6, 2.1), (1.0, 1.0, 1.0), (1.0, 0.5, 2.0), (-0.5, -0.5, -0.5)),
    ((0.0, 0.5, 2.0), (-1.0, 1.0, 1.0), (0.0, 0.5, 2.0), (-1.0, 1.0, 1.0)),     # on the faces: nothing
])
def test_collide_box(x, v, x_want, v_want):
    p = Params(grid=(16, 8, 32), domain=(1.0, 0.5, 2.0), h=0.2, restitution=E)
    xs, vs = collide1(x, v, params=p)
    np.testing.assert_array_equal(xs, x_want)
    np.testing.assert_array_equal(vs, v_want)


# ---------------------------------------------------------------- integration

def test_symplectic_euler_constant_acceleration():
    p = Params.create(n=16, h=0.2, dt=0.01)
    x, v = np.array([[0.5, 0.5, 0.5]]), np.array([[0.5, 1.0, 0.0]])
    a = np.array([[0.0, -10.0, 3.0]])
    x1, v1, al = oracle.integrate(x, v, [True], a, p)
    np.testing.assert_allclose(v1, [[0.5, 0.9, 0.03]], rtol=1e-14)
    np.testing.assert_allclose(x1, [[0.505, 0.509, 0.5003]], rtol=1e-14)
    assert al.tolist() == [True]
    for _ in range(9):
        x1, v1, _ = oracle.integrate(x1, v1, [True], a, p)
    # x_n = x0 + n dt v0 + dt^2 a n (n + 1) / 2, v_n = v0 + n dt a
    np.testing.assert_allclose(x1, x + 0.1 * v + 1e-4 * a * 55, rtol=1e-13)
    np.testing.assert_allclose(v1, v + 0.1 * a, rtol=1e-13, atol=1e-14)


def test_verlet_first_step_and_after():
    p = Params.create(n=16, h=0.2, dt=0.01, integrator="verlet")
    x0, v0 = np.array([[0.5, 0.5, 0.5]]), np.array([[0.5, 1.0, 0.0]])
    a = np.array([[0.0, -10.0, 3.0]])
    x1, v1, _ = oracle.integrate(x0, v0, [True], a, p)          # x_prev = x - dt v
    np.testing.assert_allclose(x1, [[0.505, 0.509, 0.5003]], rtol=1e-14)   # x + dt v + dt^2 a
    np.testing.assert_allclose(v1, [[0.5, 0.9, 0.03]], rtol=1e-12)         # (x' - x)/dt
    xs = [x0, x1]
    for _ in range(9):
        xn, vn, _ = oracle.integrate(xs[-1], v1, [True], a, p, prev_positions=xs[-2])
        xs.append(xn)
    # constant a: the same closed form as above
    np.testing.assert_allclose(xs[-1], x0 + 0.1 * v0 + 1e-4 * a * 55, rtol=1e-12)
    np.testing.assert_allclose(vn, v0 + 0.1 * a, rtol=1e-9)
    # (N, 4) previous state: a particle not alive there takes the first-step rule
    x = np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    v = np.array([[0.5, 1.0, 0.0], [0.5, 1.0, 0.0]])
    prev = np.array([[0.5, 0.5, 0.5, 1.0], [0.1, 0.1, 0.1, 0.0]])
    xn, vn, _ = oracle.integrate(x, v, [True, True], np.zeros((2, 3)), p, prev_positions=prev)
    np.testing.assert_allclose(xn, [[0.5, 0.5, 0.5], [0.505, 0.51, 0.5]], rtol=1e-14)
    np.testing.assert_allclose(vn, [[0, 0, 0], [0.5, 1.0, 0.0]], rtol=1e-12, atol=1e-12)


def test_verlet_collision_uses_the_position_velocity():
    p = Params.create(n=16, h=0.2, dt=0.01, integrator="verlet", restitution=E)
    x, v = np.array([[0.5, 0.001, 0.5]]), np.array([[0.0, -1.0, 0.0]])
    xn, vn, _ = oracle.integrate(x, v, [True], np.zeros((1, 3)), p)   # x' y = -0.009
    np.testing.assert_allclose(xn, [[0.5, 0.0, 0.5]], atol=1e-15)
    np.testing.assert_allclose(vn, [[0.0, 0.5, 0.0]], rtol=1e-12)


def test_emission_and_inactive_particles():
    p = Params.create(n=16, h=0.2, dt=0.01)
    x = np.array([[0.5, 0.5, 0.5], [0.2, 0.3, 0.4], [0.6, 0.7, 0.8], [0.1, 0.1, 0.1]])
    v = np.array([[1.0, 0.0, 0.0], [0.0, -3.0, 0.0], [0.0, 0.0, 2.0], [1.0, 1.0, 1.0]])
    a = np.full((4, 3), 100.0)
    emit = np.array([0.0, 0.005, 0.01, 0.5])     # 0.01 <= t + dt exactly: emitted
    xn, vn, al = oracle.integrate(x, v, [True, False, False, False], a, p, time=0.0, emit_times=emit)
    assert al.tolist() == [True, True, True, False]
    np.testing.assert_allclose(xn[0], [0.5 + 0.01 * 2.0, 0.5 + 0.01 * 1.0, 0.5 + 0.01 * 1.0], rtol=1e-14)
    np.testing.assert_array_equal(xn[1:], x[1:])     # emitted or not, not integrated this step
    np.testing.assert_array_equal(vn[1:], v[1:])
    # the next step moves the emitted ones; the last is due at 0.5
    xn2, _, al2 = oracle.integrate(xn, vn, al, a, p, time=0.01, emit_times=emit)
    assert al2.tolist() == [True, True, True, False]
    assert not np.allclose(xn2[1], x[1]) and np.array_equal(xn2[3], x[3])
    _, _, al3 = oracle.integrate(x, v, [True, False, False, False], a, p, time=0.49, emit_times=emit)
    assert al3.tolist() == [True, True, True, True]


def test_step_single_particle_free_fall_and_density():
    p = Params.create(n=16, h=0.2, dt=0.01, mass=0.01, self_correction=True)
    x = np.array([[0.4, 0.6, 0.5], [0.9, 0.9, 0.9]])
    v = np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    W0 = 315 / (64 * math.pi * 0.2 ** 3)
    for direct in (True, False):
        out = oracle.step(x, v, [True, False], p, emit_times=[0.0, 0.005], direct=direct)
        np.testing.assert_allclose(out["velocity"][0], [0.1, -0.0981, 0.0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out["position"][0], [0.401, 0.6 - 0.000981, 0.5], rtol=1e-9)
        assert out["density"][0] == pytest.approx(0.01 * W0, rel=1e-12)
        assert out["density"][1] == 0.0 and out["alive"].tolist() == [True, True]
        np.testing.assert_array_equal(out["position"][1], x[1])


# ---------------------------------------------------------------- inactive particles contribute nothing

def test_inactive_particles_change_nothing():
    rng = np.random.default_rng(123)
    p = Params.create(n=16, h=0.2, mass=5e-4, surface_tension=0.5, surface_threshold=0.1)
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
