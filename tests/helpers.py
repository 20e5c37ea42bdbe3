"""Small shared pieces of the tests: GPU fixtures, and the kernels and sampling rules of
CONVENTIONS.md written out independently of the oracle, for the oracle tests."""
import math

import numpy as np

import glsph
from glsph import Params
from glsph.model.params import PLAIN_MODEL


def rel_err(got, want):
    """max |got - want| / max |want|: one number per field, scale-free."""
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return float(np.abs(got - want).max() / max(np.abs(want).max(), 1e-300))


def rel_l2(got, want):
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return float(np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-300))


def cloud_params(n=32, **kw):
    """A unit box with h = 0.2 and O(1) fields: about 600 particles at density ~1."""
    base = dict(h=0.2, mass=1.0 / 600 * 0.125, rest_density=1.0, gas_constant=20.0,
                viscosity=0.05, surface_tension=0.02, surface_threshold=0.5, dt=0.001, **PLAIN_MODEL)
    base.update(kw)
    return Params.create(n=n, **base)


def cloud(rng, count=600, lo=0.25, hi=0.75):
    x = rng.uniform(lo, hi, (count, 3))
    v = rng.normal(0.0, 0.3, (count, 3))
    return x, v


def make_sim(params, x, v=None, **kw):
    return glsph.Simulation(params, x, v, **kw)


# ---------------------------------------------------------------- independent kernels and sampling (CONVENTIONS.md), for the oracle tests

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


SAMPLING_KERNELS = [("exact", "spiky"), ("cubic", "wendland"), ("cubic6", "wendland")]   # (sampling, pressure_kernel) pairs to test


def keys_ref(s):
    """Keys' six-point kernel u(s) of CONVENTIONS.md 'Sampling', for 0 <= s < 3."""
    if s < 1:
        return 4 / 3 * s ** 3 - 7 / 3 * s ** 2 + 1
    if s < 2:
        return -7 / 12 * s ** 3 + 3 * s ** 2 - 59 / 12 * s + 5 / 2
    return 1 / 12 * s ** 3 - 2 / 3 * s ** 2 + 7 / 4 * s - 3 / 2


STENCIL_LOW = {"exact": 0, "hardware": 0, "cubic": -1, "cubic6": -2}   # the lowest cell from i0


def axis_weights_ref(f, sampling):
    """Per-axis stencil weights: trilinear (1 - f, f), Catmull-Rom's four or Keys' six."""
    if sampling == "cubic6":
        return [np.vectorize(keys_ref)(np.abs(f - k)) for k in range(-2, 4)]
    if sampling != "cubic":
        return [1 - f, f]
    return [(-f + 2 * f * f - f ** 3) / 2, (2 - 5 * f * f + 3 * f ** 3) / 2,
            (f + 4 * f * f - 3 * f ** 3) / 2, (f ** 3 - f * f) / 2]


def stencil_ref(P, p):
    """CONVENTIONS.md 'Sampling', one point, plain loops: [(weight, (i, j, k))]
    over the stencil's cells, indices clamped to the field grid."""
    low = STENCIL_LOW[p.sampling]
    lo, wts = [], []
    for a in range(3):
        u = P[a] / p.dx - 0.5 + p.field_margin
        i0 = math.floor(u)
        w = axis_weights_ref(u - i0, p.sampling)
        # a cubic stencil is kept on the grid as a whole, trilinear clamps per cell
        lo.append(min(max(i0 + low, 0), p.field_grid[a] - len(w)) if low else i0)
        wts.append(w)
    out = []
    for offs in np.ndindex(*(len(w) for w in wts)):
        wgt = wts[0][offs[0]] * wts[1][offs[1]] * wts[2][offs[2]]
        idx = tuple(min(max(lo[a] + offs[a], 0), p.field_grid[a] - 1) for a in range(3))
        out.append((wgt, idx))
    return out


def sample_ref(field, P, p):
    """The field sampled at P by the spec's stencil (trilinear, cubic or cubic6, as p says)."""
    return sum(w * field[i[2], i[1], i[0]] for w, i in stencil_ref(P, p))


def corners_ref(P, p):
    """[(weight, centre of the clamped cell)] over the stencil of P."""
    return [(w, (np.array(i) - p.field_margin + 0.5) * p.dx) for w, i in stencil_ref(P, p)]


def centres(p):
    nx, ny, nz = p.field_grid
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return (np.stack([i, j, k], axis=-1) - p.field_margin + 0.5) * p.dx   # (nz, ny, nx, 3)


def rel(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


def plain_params(**kw):
    """Params on Müller's model with nothing added (PLAIN_MODEL): the oracle's hand-worked
    cases and independent kernels are written for it; a field given here wins."""
    return Params.create(**{**PLAIN_MODEL, **kw})
