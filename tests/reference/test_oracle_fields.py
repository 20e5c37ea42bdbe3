"""The float64 oracle's direct sums, grid fields and sampling (glsph/reference/) against
hand-worked values and independent brute-force implementations written from the kernels
and rules of CONVENTIONS.md (tests/helpers.py), never through the oracle's own helpers."""
import math

import numpy as np
import pytest

from glsph.reference import oracle, pairs
from tests.helpers import plain_params
from tests.helpers import (SAMPLING_KERNELS, W, centres, corners_ref, grad_pk, gradW, lapl_visc, laplW,
                           sample_ref)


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


# ---------------------------------------------------------------- direct sums

def test_single_particle_direct():
    p = plain_params(n=16, h=0.2, mass=0.01, surface_tension=1.0, surface_threshold=0.0)
    out = oracle.evaluate([[0.4, 0.5, 0.6]], [[1.0, -2.0, 3.0]], p)
    assert 315 / (64 * math.pi * 0.2 ** 3) == pytest.approx(195.83518388260555, rel=1e-14)
    assert out["density"][0] == pytest.approx(0.01 * 195.83518388260555, rel=1e-13)
    for key in ("pressure_force", "viscosity_force", "surface_force"):
        np.testing.assert_array_equal(out[key], np.zeros((1, 3)))
    np.testing.assert_allclose(out["acceleration"], [[0.0, -9.81, 0.0]], rtol=0, atol=1e-12)


def test_two_particles_hand_worked():
    h, m, k, rho0, mu, sigma, r = 0.2, 0.01, 3.0, 1.0, 0.1, 0.7, 0.125
    p = plain_params(n=16, h=h, mass=m, gas_constant=k, rest_density=rho0, viscosity=mu,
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
    p = plain_params(n=16, h=0.2, mass=0.01, surface_tension=1.0, surface_threshold=0.0)
    x = np.array([[0.3, 0.5, 0.5], [0.3, 0.5, 0.7001]])
    out = oracle.evaluate(x, [[0, 0, 0], [0, 0, 1.0]], p)
    np.testing.assert_allclose(out["density"], 0.01 * 315 / (64 * math.pi * 0.2 ** 3), rtol=1e-13)
    for key in ("pressure_force", "viscosity_force", "surface_force"):
        np.testing.assert_array_equal(out[key], 0.0)


def test_clamp_pressure_cuts_suction():
    h, m, r = 0.2, 0.01, 0.125
    base = plain_params(n=16, h=h, mass=m, gas_constant=3.0, rest_density=3.0,   # rho 2.40 < rho_0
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
    monkeypatch.setattr(pairs, "PAIR_BUDGET", 50)      # many chunks of 2 rows
    rng = np.random.default_rng(123)
    x = rng.uniform(0.3, 0.6, (25, 3))
    v = rng.normal(0, 1, (25, 3))
    p = plain_params(n=16, h=0.2, mass=0.002, surface_tension=0.3, surface_threshold=0.5)
    got, want = oracle.evaluate(x.astype(np.float32), v, p), brute_direct(x.astype(np.float32).astype(float), v, p)
    assert np.count_nonzero(np.linalg.norm(want["surface_force"], axis=1)) > 0
    for key in want:
        np.testing.assert_allclose(got[key], want[key], rtol=1e-10, atol=1e-12 * np.abs(want[key]).max())


# ---------------------------------------------------------------- grid fields against brute force

@pytest.mark.parametrize("kernels", SAMPLING_KERNELS)
@pytest.mark.parametrize("self_correction, clamp, scheme", [
    (False, False, "paper"), (True, False, "paper"), (True, True, "paper"), (False, False, "glsph"),
    (True, True, "glsph")])
def test_grid_fields_match_brute_force(monkeypatch, self_correction, clamp, scheme, kernels):
    monkeypatch.setattr(pairs, "PAIR_BUDGET", 200)      # exercise the chunking
    # non-cubic grid, so that the [k, j, i] order and the per-axis sizes are tested;
    # cells far from particles have D < rho_0, so a pressure clamp matters
    extra = {"clamp_pressure": True} if clamp else {}
    p = plain_params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, mass=0.003, gas_constant=2.0,
               rest_density=1.0, viscosity=0.3, self_correction=self_correction,
               sampling=kernels[0], pressure_kernel=kernels[1], **extra)
    split = scheme == "glsph"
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
    m2 = 2 * p.field_margin                   # the sampling's margin: 2 cells (4 for cubic6)
    assert D_o.shape == (16 + m2, 12 + m2, 8 + m2) == tuple(reversed(p.field_grid))
    np.testing.assert_allclose(D_o, D, rtol=1e-12, atol=1e-12 * D.max())
    np.testing.assert_allclose(oracle.particle_density(D_o, x, p), rho, rtol=1e-12)
    np.testing.assert_allclose(oracle.color(x, None, D_o, p), C, rtol=1e-10, atol=1e-10 * np.abs(C).max())
    tol = dict(rtol=1e-10, atol=1e-10 * np.abs(Fp).max())
    F = {part: oracle.force(x, v, None, D_o, p, part=part, scheme=scheme) for part in ("all", "pressure", "viscosity")}
    np.testing.assert_allclose(F["all"], np.concatenate([Fp + Fv, Fw[..., None]], -1), **tol)
    np.testing.assert_allclose(F["pressure"][..., :3], Fp, **tol)
    np.testing.assert_allclose(F["viscosity"], np.concatenate([Fv, Fw[..., None]], -1), **tol)
    if split:
        np.testing.assert_allclose(oracle.pressure_weights(x, None, D_o, p), A, rtol=1e-10, atol=1e-10 * np.abs(A).max())


def test_unknown_scheme_is_refused():
    p = plain_params(n=16, h=0.2)
    x = np.full((1, 3), 0.5)
    with pytest.raises(ValueError, match="scheme"):
        oracle.force(x, x, None, oracle.density(x, None, p), p, scheme="split")


# ---------------------------------------------------------------- sampling

@pytest.mark.parametrize("sampling", ["exact", "cubic"])
def test_sampling_reproduces_linear_fields_in_the_whole_domain(sampling):
    """With the field's margin a point anywhere in the domain, faces and corners
    included, has its whole stencil on real cells: linear fields come out exact."""
    p = plain_params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling=sampling)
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
    p = plain_params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling="cubic")
    c = centres(p)
    field = (c ** 2) @ np.array([1.0, -2.0, 0.5]) + c[..., 0] * c[..., 1]
    pts = np.random.default_rng(123).uniform(0, 1, (100, 3)) * np.array(p.domain)
    want = (pts ** 2) @ np.array([1.0, -2.0, 0.5]) + pts[:, 0] * pts[:, 1]
    np.testing.assert_allclose(oracle.sample(field, pts, p), want, rtol=1e-12, atol=1e-12)
    tri = oracle.sample(field, pts, p.replace(sampling="exact"))
    assert np.abs(tri - want).max() > 1e-3 * p.dx, "trilinear has an O(dx^2) error on a quadratic"


def test_sampling_clamps_beyond_the_margin():
    """Trilinear clamps each index; a point this far out is already outside the domain."""
    p = plain_params(grid=(8, 12, 16), domain=(0.5, 0.75, 1.0), h=0.15, sampling="exact")
    coef = np.array([0.7, -1.3, 2.9])
    field = 0.25 + centres(p) @ coef
    dx, L = p.dx, np.array(p.domain)
    first, last = (0.5 - p.field_margin) * dx, L + (p.field_margin - 0.5) * dx   # outermost field centres
    cases = [  # point, the point whose linear value the clamped sample must give
        ((-1.2 * dx, 0.3, 0.4), (-1.2 * dx, 0.3, 0.4)),      # inside the margin: not clamped
        ((-3.0 * dx, 0.3, 0.4), (first, 0.3, 0.4)),          # beyond it: the outermost cell
        ((0.3, 0.3, L[2] + 2.2 * dx), (0.3, 0.3, last[2])),
    ]
    pts = np.array([c[0] for c in cases])
    want = 0.25 + np.array([c[1] for c in cases]) @ coef
    np.testing.assert_allclose(oracle.sample(field, pts, p), want, rtol=1e-13)


@pytest.mark.parametrize("sampling", ["exact", "cubic", "cubic6"])
def test_sample_gradient_is_the_derivative_of_the_sampling(sampling):
    """grad S(P) against central differences of S itself (the energy lab's exact wall
    gradient); a wrong derivative weight is off by O(1), the differences by 1e-8."""
    from glsph.reference.sampling import sample, sample_gradient
    p = plain_params(n=16, h=0.2, sampling=sampling)
    rng = np.random.default_rng(3)
    field = rng.normal(size=p.field_grid[::-1])
    x = rng.uniform(0.05, 0.95, (20, 3))
    e = 1e-6
    numeric = np.stack([(sample(field, x + e * d, p) - sample(field, x - e * d, p)) / (2 * e) for d in np.eye(3)], 1)
    got = sample_gradient(field, x, p)
    assert np.abs(got - numeric).max() < 1e-6 * np.abs(numeric).max()
