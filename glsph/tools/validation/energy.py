"""4. Where the column at rest gets its energy: direct sums with an energy account.

The column of `rest.run_rest`, stepped by float64 direct sums (glsph.reference's kernels,
sampling and cell list) in variants of the pressure force, with every force split into
the part that is the exact gradient of a conserved energy and the rest, whose work is
summed. The conserved energy per unit mass is

    E = KE + PE + c U + E_solid,   U = <u(rho_i)>,  u(rho) = k (ln(rho/rho_0) + rho_0/rho - 1)

(u' = p / rho^2 for p = k (rho - rho_0)), c = 1/2 for Müller's form (its symmetric pair force
is, to second order, the gradient of half the internal energy) and 1 for the consistent
form -m (p_i/rho_i^2 + p_j/rho_j^2). The energy-consistent forces are then
-c m (p_i/rho_i^2 + p_j/rho_j^2) grad W_poly6 (poly6: the density's kernel) between
particles and -c (p_i/rho_i^2) grad S(D_w) at a wall (the exact gradient of the sampled wall
density). So E(t) - E(0) = W_wall + W_dev + W_visc + W_coll up to the integrator's error:
the work of the wall force beyond its potential part, of the pair force beyond the
consistent one (form and kernel), of the viscosity, and of the collisions.

The solid's own pressure energy (`solid` = True) treats the field margin's cells outside
the box as frozen liquid at rest density: E_w = rho_0 dx^3 sum_c u(D[c]) with D[c] = D_w[c] +
the liquid's splat m W_poly6, and its exact gradient as the force on the liquid.
"""
from __future__ import annotations

import numpy as np

from ...model.kernels import kernel_constants
from ...model.walls import wall_field
from ...reference import solid, sph
from ...reference.baseline import CellList
from ...reference.pairs import accumulate
from ...reference.sampling import sample, sample_gradient
from ...sim.scenes import build_scene
from .rest import near_wall, rest_column_spec

FORMS = ("muller", "consistent")
KERNELS = ("wendland", "poly6")
COLUMNS = ("t", "ke", "pe", "ui", "e_solid", "energy", "rho_wall", "rho_wall_max", "top", "collisions",
           "w_wall", "w_dev", "w_visc", "w_coll")


def _scatter(out, i, j, vec):
    """out[i] += vec, out[j] -= vec: both ends of a pair (np.bincount)."""
    accumulate(i, vec, len(out), out)
    accumulate(j, -vec, len(out), out)


class EnergyLab:
    """The column at rest by direct sums, with the force variants and the energy account:
    the shipped settled state for width 0.1 m, the lattice otherwise.

    form "muller" | "consistent", kernel the pressure gradient's ("wendland" | "poly6"),
    wallscale the wall force's strength (1 = the model's -(p_i/rho_i^2) G, 0.5 = the
    energy-consistent half with Müller's form), wallgrad "field" (the wall field's G) or
    "exact" (grad S(D_w)), solid: the solid's pressure energy on, its cells of mass rho_0 dx^3;
    other keywords are Params overrides (viscosity=...)."""

    def __init__(self, width=0.1, form="muller", kernel="wendland", wallscale=1.0, wallgrad="field",
                 solid=False, **overrides):
        if form not in FORMS or kernel not in KERNELS or wallgrad not in ("field", "exact"):
            raise ValueError(f"form {form!r}, kernel {kernel!r}, wallgrad {wallgrad!r}: "
                             f"one of {FORMS}, {KERNELS}, ('field', 'exact')")
        if not isinstance(solid, bool):     # a number here was once the cell's mass: refuse, not ignore, it
            raise ValueError(f"solid = {solid!r}: True or False")
        # the whole wall field's G: wallscale and solid choose the wall force here; the lab's
        # density is poly6's, so the walls' D_w must be too; its solid is the continuum the
        # account was made for (the scene's layers, Params.wall_layers, came after it)
        sc = build_scene(rest_column_spec(width), **{"wall_force": "gradient", "density_kernel": "poly6",
                                                     "wall_layers": False, "repulsion": 0.0, **overrides})
        self.p = p = sc.params
        self.x = np.array(sc.position[:, :3], np.float64)
        self.v = np.array(sc.velocity[:, :3], np.float64)
        self.kc, self.m, self.width = kernel_constants(p.h), p.mass, width
        self.spacing = float(sc.spec["block"][0]["spacing"])
        self.form, self.kernel, self.wallscale, self.wallgrad, self.solid = form, kernel, wallscale, wallgrad, solid
        self.c = 0.5 if form == "muller" else 1.0
        self.walls = wall_field(p)
        self.g = np.asarray(p.gravity, np.float64)
        self.ga = float(np.linalg.norm(self.g)) * width
        self.t = 0.0
        self.reset_account()

    def reset_account(self):
        self.collisions, self.w_wall, self.w_dev, self.w_visc, self.w_coll = 0, 0.0, 0.0, 0.0, 0.0

    def _grad(self, r, r2):
        if self.kernel == "poly6":
            return sph.grad_poly6(self.kc, r2)
        return sph.grad_wendland(self.kc, r)

    def _pairs(self, cells, xs, vs, n):
        """Density and the pair forces (pressure, its consistent part, viscosity), in the
        cell list's order."""
        p, kc, m = self.p, self.kc, self.m
        pairs = list(cells.chunks())
        rho = np.full(n, m * sph.w_poly6(kc, 0.0))
        for i, j, _, r2 in pairs:
            w = m * sph.w_poly6(kc, r2)
            rho += np.bincount(i, w, n) + np.bincount(j, w, n)
        rho += sample(self.walls[..., 3], xs, p)
        pr = sph.pressure(rho, p)
        q = pr / rho ** 2
        acc_p, acc_c, acc_v = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        for i, j, d, r2 in pairs:
            r = np.sqrt(r2)
            dvec = np.stack(d, axis=1)
            if self.form == "muller":
                coef = -m * 0.5 * (pr[i] + pr[j]) / (rho[i] * rho[j])
            else:
                coef = -m * (q[i] + q[j])
            _scatter(acc_p, i, j, (coef * self._grad(r, r2))[:, None] * dvec)
            cons = -self.c * m * (q[i] + q[j]) * sph.grad_poly6(kc, r2)
            _scatter(acc_c, i, j, cons[:, None] * dvec)
            if p.viscosity > 0:
                lv = (p.viscosity * m * sph.lapl_visc(kc, r) / (rho[i] * rho[j]))[:, None]
                _scatter(acc_v, i, j, lv * (vs[j] - vs[i]))
        return rho, pr, acc_p, acc_c, acc_v

    def _solid(self, xs, n):
        """The solid's pressure energy E_w per unit mass of liquid and its force (sorted order)."""
        if not self.solid:
            return 0.0, np.zeros((n, 3))
        p = self.p                          # its solid_cell_mass: rho_0 dx^3
        pairs = solid.solid_pairs(xs, self.walls, p)
        D = solid.cell_density(self.walls, p, pairs)
        acc = solid.solid_force(D, self.walls, xs, np.ones(n), p, pairs=pairs)
        return solid.energy(D, self.walls, p) / (n * self.m), acc

    def fields(self):
        """Everything a step and a sample need, in the particles' own order."""
        p, n = self.p, len(self.x)
        cells = CellList(self.x, p.h)
        order = cells.order
        xs, vs = self.x[order], self.v[order]
        rho, pr, acc_p, acc_c, acc_v = self._pairs(cells, xs, vs, n)
        q = (pr / rho ** 2)[:, None]
        G = sample(self.walls[..., 0:3], xs, p) if self.wallgrad == "field" else None
        grad_dw = sample_gradient(self.walls[..., 3], xs, p)
        acc_w = -self.wallscale * q * (grad_dw if G is None else G)
        pot_w = -self.c * q * grad_dw
        e_solid, acc_s = self._solid(xs, n)
        back = np.empty(n, np.int64)
        back[order] = np.arange(n)
        out = dict(rho=rho, acc=acc_p + acc_v + acc_w + acc_s + self.g, cons=acc_c + pot_w + acc_s + self.g,
                   dev=acc_p - acc_c, wall=acc_w - pot_w, visc=acc_v)
        out = {key: val[back] for key, val in out.items()}
        out["e_solid"] = e_solid
        return out

    def step(self):
        """Symplectic Euler and the box's collisions, as the model's step, with the work of
        each non-potential force at the step's mean velocity."""
        p, dt = self.p, self.p.dt
        F = self.fields()
        v0, self.v = self.v, self.v + dt * F["acc"]
        vm = 0.5 * (v0 + self.v)
        work = {key: dt * np.mean(np.einsum("ij,ij->i", vm, F[key])) for key in ("wall", "dev", "visc")}
        self.w_wall += work["wall"]
        self.w_dev += work["dev"]
        self.w_visc += work["visc"]
        xn = self.x + dt * self.v
        L = np.asarray(p.domain)
        hit = ((xn < 0) | (xn > L)).any(axis=1)
        if hit.any():
            self.collisions += int(hit.sum())
            xc = np.clip(xn, 0.0, L)
            vc = self.v.copy()
            flip = ((xn < 0) & (vc < 0)) | ((xn > L) & (vc > 0))
            vc[flip] *= -p.restitution
            # the kinetic energy the bounce takes, and to first order the potential energy
            # of the move back into the box, -a_cons . dx
            dke = 0.5 * np.sum(vc[hit] ** 2 - self.v[hit] ** 2)
            dpe = -np.sum(np.einsum("ij,ij->i", F["cons"], xc - xn)[hit])
            self.w_coll += (dke + dpe) / len(xn)
            xn, self.v = xc, vc
        self.x = xn
        self.t += dt

    def settle(self, t_settle, tau=0.01, every=10):
        """Damped settling (velocities times exp(-every dt / tau) every `every` steps, as
        validation.core.settle), then released at t = 0 with zero velocity and a fresh account."""
        fac = float(np.exp(-every * self.p.dt / tau))
        for s in range(int(round(t_settle / self.p.dt))):
            self.step()
            if (s + 1) % every == 0:
                self.v *= fac
        self.v[:] = 0.0
        self.t = 0.0
        self.reset_account()

    def sample(self):
        """One row of COLUMNS: energies and works per unit mass in g a."""
        F = self.fields()
        ga = self.ga
        ke = 0.5 * np.mean(np.sum(self.v ** 2, axis=1)) / ga
        pe = -np.mean(self.x @ self.g) / ga
        ui = np.mean(sph.internal_energy(F["rho"], self.p)) / ga
        es = F["e_solid"] / ga
        rho = F["rho"] / self.p.rest_density
        wall = near_wall(self.x, self.p, self.spacing)
        return (self.t, ke, pe, ui, es, ke + pe + self.c * ui + es, rho[wall].mean(), rho[wall].max(),
                np.percentile(self.x[:, 1], 99.5) / self.width, self.collisions,
                self.w_wall / ga, self.w_dev / ga, self.w_visc / ga, self.w_coll / ga)


def run_energy(t_end, every=0.025, t_settle=0.0, progress=None, **options):
    """The column by EnergyLab(**options), settled t_settle first (0: the shipped state),
    sampled every `every` s to t_end. Returns the COLUMNS as arrays, the steps per sample,
    the step dt and the options; progress(row) is called after each sample."""
    lab = EnergyLab(**options)
    if t_settle > 0:
        lab.settle(t_settle)
    chunk = max(1, int(round(every / lab.p.dt)))
    rows = [lab.sample()]
    while lab.t < t_end - 0.5 * chunk * lab.p.dt:     # the last sample may fall a rounding short
        for _ in range(chunk):
            lab.step()
        rows.append(lab.sample())
        if progress:
            progress(rows[-1])
    out = dict(zip(COLUMNS, np.array(rows, dtype=np.float64).T))
    return {**out, "dt": lab.p.dt, "options": options, "t_settle": t_settle}


def balance(result):
    """The account at the end: the change of the conserved energy, the sum of the works
    and what is left (the integrator's error, if the account is complete)."""
    dE = result["energy"][-1] - result["energy"][0]
    works = sum(result[k][-1] - result[k][0] for k in ("w_wall", "w_dev", "w_visc", "w_coll"))
    return dict(d_energy=float(dE), works=float(works), residual=float(dE - works))


# ---------------------------------------------------------------- the findings' cases

# name: (label, t_end, t_settle, sample every, EnergyLab options); "settled" = 0.2 s of damped
# settling by the same options, then release; otherwise the shipped settled state.
CASES = {
    "A": ("the model before (Müller, Wendland, full wall), visc 0", 0.125, 0.0, 0.025, dict(viscosity=0.0)),
    "A_s": ("the model before, visc 0.001, settled", 0.35, 0.2, 0.05, {}),
    "Cs": ("consistent form, poly6, exact-gradient wall, visc 0", 0.125, 0.0, 0.025,
           dict(form="consistent", kernel="poly6", wallgrad="exact", viscosity=0.0)),
    "Hsp6": ("Müller, poly6, half wall (energy-consistent), visc 0", 0.125, 0.0, 0.025,
             dict(kernel="poly6", wallscale=0.5, wallgrad="exact", viscosity=0.0)),
    "HS1_s": ("Hsp6 + the solid's pressure energy (the solid walls with poly6), visc 0.001, settled", 0.35, 0.2,
              0.05, dict(kernel="poly6", wallscale=0.5, wallgrad="exact", solid=True)),
}
CASE_COLORS = {"A": (214, 96, 20), "A_s": (240, 170, 120), "Cs": (150, 150, 150), "Hsp6": (30, 110, 200),
               "HS1_s": (40, 150, 60)}


def run_case(name, scale=1.0, progress=None):
    """One of CASES, its run time and settling both times `scale` (< 1 for a quick look)."""
    label, t_end, t_settle, every, options = CASES[name]
    r = run_energy(t_end * scale, every, t_settle * scale, progress, **options)
    return {**r, "name": name, "label": label}


def energy_table(results):
    """The markdown table of docs/validation.md: kinetic energy at the samples, the account
    over the run (all in g a) and the collisions per step."""
    lines = ["| case | setting | KE/(g a) at t (s) | E end - start | W_wall | W_dev | W_visc | W_coll | "
             "residual | collisions / step | rho next to walls (mean, max) | top / a |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        b = balance(r)
        w = {k: r[k][-1] - r[k][0] for k in ("w_wall", "w_dev", "w_visc", "w_coll")}
        ke = ", ".join(f"{t:.3g}: {e:.2e}" for t, e in zip(r["t"][1:], r["ke"][1:]))
        steps = max(1, int(round(r["t"][-1] / r["dt"])))
        lines.append(f"| {r['name']} | {r['label']} | {ke} | {b['d_energy']:+.4f} | {w['w_wall']:+.4f} | "
                     f"{w['w_dev']:+.4f} | {w['w_visc']:+.4f} | {w['w_coll']:+.4f} | {b['residual']:+.4f} | "
                     f"{r['collisions'][-1] / steps:.0f} | {r['rho_wall'][-1]:.4f}, {r['rho_wall_max'][-1]:.3f} | "
                     f"{r['top'][-1]:.3f} |")
    return "\n".join(lines)


def plot_energy(results, path):
    """Kinetic energy over time of each case, log scale, with the goal 1e-4 g a."""
    from ..plot import Axes, limits
    from .plots import image, legend
    img = image(900, 560)
    t_hi = max(r["t"][-1] for r in results)
    ke = [e for r in results for e in r["ke"] if e > 0] + [1e-4]
    ax = Axes(img, (90, 60, 860, 480), (0, t_hi), limits(ke, True), xlog=False, ylog=True,
              title="Column at rest, direct sums: kinetic energy by wall and pressure force",
              xlabel="t (s) after release", ylabel="0.5 <v^2> / (g a)")
    ax.line([(0, 1e-4), (t_hi, 1e-4)], (170, 170, 170), 1)
    for r in results:
        ax.line([(t, e) for t, e in zip(r["t"], r["ke"]) if e > 0], CASE_COLORS.get(r["name"], (20, 20, 20)), 2)
    # the plot's font has no ü
    legend(ax, 110, 80, [(f"{r['name']}: {r['label']}".replace("ü", "ue"), CASE_COLORS.get(r["name"], (20, 20, 20)), "line")
                         for r in results])
    img.save(path)
