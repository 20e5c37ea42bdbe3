"""The prose of docs/validation.md: where glsph, the direct sums, the data and the theory
disagree, and why, written around the numbers of the runs (glsph.tools.validation.runs)."""
from __future__ import annotations

import math

import numpy as np

from .runs import db_label, pct


def dambreak_discussion(db):
    runs, e = db["runs"], db["errors"]
    Td, Zd = db["data"]

    def at(key, T):
        return float(np.interp(T, runs[key]["T"], runs[key]["Z"]))

    T0, T1 = 2.3, 3.3
    speed = {k: (at(k, T1) - at(k, T0)) / (T1 - T0) for k in ("coarse", "fine", "direct", "direct_fine")
             if k in runs and runs[k]["T"][-1] >= T1 and e[k]["T_wall"] >= T1}
    data_speed = (np.interp(T1, Td, Zd) - np.interp(T0, Td, Zd)) / (T1 - T0)
    c = runs["coarse"]
    vd = db["vs_direct"]
    side = lambda x: "ahead of" if x > 0 else "behind"      # noqa: E731 (the sign of a front error)
    model = e["direct"]
    out = ["**Where glsph and the data disagree, and why.**", "",
           f"- On half the scene's grid (h = {c['h_over_dx']:.1f} dx) glsph's front is {vd['coarse']['rms']:.2f} a rms "
           f"from the direct sums of the same scene and {side(e['coarse']['mean'])} the data by "
           f"{abs(e['coarse']['mean']):.2f} a on average; on the scene's, twice the resolution (h = "
           f"{runs['fine']['h_over_dx']:.1f} dx), it is {vd['fine']['rms']:.2f} a rms from the direct sums. Where that "
           "is small against the error to the data, what is left is the model's, not the grid's.",
           f"- The model (direct sums) runs {side(model['mean'])} the data by {abs(model['mean']):.2f} a on "
           f"average ({model['err'][-1]:+.2f} a at T = {model['T'][-1]:.1f})"
           + (f"; with 16 particles across a instead of 12: {e['direct_fine']['mean']:+.2f} a on average, "
              f"rms {e['direct_fine']['rms']:.2f} a" if "direct_fine" in e else "")]
    out[-1] += (f". Its viscosity is 1000 times water's (Re = sqrt(g a) a / nu = "
                f"{math.sqrt(9.81 * c['a']) * c['a'] / c['viscosity']:.0f}) and its walls have no friction.")
    if speed:
        out.append(f"- Front speed dZ/dT between T = {T0} and {T1}: the data {data_speed:.2f}; " +
                   ", ".join(f"{db_label(k, runs[k])} {v:.2f}" for k, v in speed.items()) +
                   ". Shallow-water theory on a frictionless floor (Ritter) gives 2; the experiment's floor "
                   "has friction, this model's walls have none.")
    out.append("- The scene runs with the wall field on, from its column settled behind the gate with the walls "
               "(glsph/data/dambreak_settled.npz): section 4 has the walls' own runs (scripts/validate_walls.py), "
               "a column at rest, the slip and no-slip floors, and where the column at rest gains energy.")
    out.append(f"- Method settings of these runs: self_correction {c['self_correction']}, splat_filter "
               f"{c.get('splat_filter', False)}, sampling "
               f"{c['sampling']}, {c['precision']} fields. A run is repeatable: the same run twice on llvmpipe "
               "gives the same front to the bit.")
    return out + [""]


def tank_discussion(tk):
    t, d, nw, deep, dd = tk["tank"], tk["tank_direct"], tk["tank_nowalls"], tk["deep"], tk["deep_direct"]
    return ["**Where glsph and hydrostatics disagree, and why.**", "",
            "- Müller's pressure force, -sum m (p_i + p_j) / (2 rho_j) grad W, is -grad p / 2 in the bulk "
            "(the p_i part sums to zero there, the p_j part is half the usual SPH gradient; on a lattice at "
            "h = 2.4 spacings it is 0.47 grad p). A liquid at rest therefore carries its weight at "
            "p_i = k (rho_i - rho_0) = 2 rho_0 g (H - y): the model's pressure variable is twice the "
            f"hydrostatic pressure (deep pool, bulk: p_i is off the line by {pct(deep['p_bulk'])} rms, p_i / 2 by "
            f"{pct(deep['p_half_bulk'])}), and the liquid is compressed twice as much as the equation of state "
            "says. The halved pressure is the mechanical one, and it matches the weight of the liquid above to "
            f"{pct(deep['p_half_weight'])} rms in the bulk ({pct(dd['p_half_weight'])} with direct sums).",
            f"- Without the wall field (walls off) the floor's kernels are half empty: the pool falls to "
            f"{nw['top_over_H']:.2f} H, {pct(nw['floor_sheet'])} of the particles lie flat on the floor and the "
            f"actual density within h of it is {nw['rho_actual_floor']:.2f} rho_0 while SPH reads "
            f"{nw['rho_sph_floor']:.2f}. With the wall field the pool stands at {t['top_over_H']:.2f} H and the "
            f"floor layer reads {t['rho_sph_floor']:.3f} (actual {t['rho_actual_floor']:.3f}).",
            f"- The free surface is the other half-empty boundary: its top h reads low, so with clamp_pressure it "
            "carries no pressure (p_i = 0 in the top bins of the plots) and is squeezed until its SPH density "
            f"reaches rest: the pool's top is at {t['top_over_H']:.2f} H (tank) and {deep['top_over_H']:.2f} H "
            "(deep). The tank scene is only 1.5 h deep, so it has no bulk at all: every layer is within h of the "
            "floor or the surface.",
            f"- glsph and the direct sums differ most at the floor (p_i / 2 at the floor "
            f"{pct(t['p_floor'], True)} and {pct(d['p_floor'], True)} of rho_0 g H; deep "
            f"{pct(deep['p_floor'], True)} and {pct(dd['p_floor'], True)}), where the direct-sum run keeps "
            f"a few particles flat on the floor ({pct(dd['floor_sheet'])} in the deep pool). Neither run is "
            f"fully at rest: v_rms at the end {t['v_rms'][-1]:.3f} / {d['v_rms'][-1]:.3f} m/s (tank) and "
            f"{deep['v_rms'][-1]:.3f} / {dd['v_rms'][-1]:.3f} m/s (deep), against sqrt(g H) = "
            f"{math.sqrt(9.81 * deep['H']):.1f} m/s.", ""]


def _after_swing(g, d):
    a, b = (g.get("fit_late") or {}).get("period"), (d.get("fit_late") or {}).get("period")
    if not (a and b):
        return ""
    return (f" After it glsph rings at {1e3 * a:.1f} ms against {1e3 * b:.1f} ms for the direct sums "
            f"({100 * (a / b - 1):+.0f}%), as if its surface tension were {(b / a) ** 2:.1f} sigma.")


def _late_verdict(d, ray):
    f = d.get("fit_late") or {}
    if not f.get("period"):
        return ""
    q = f["period"] / ray
    return (f": the direct sums ring at {q:.2f} times Rayleigh's period, an effective surface tension of "
            f"{1 / q ** 2:.2f} sigma")


def drop_discussion(dr):
    g, d, s = dr["gpu"], dr["direct"], dr["still"]
    ray = g["rayleigh"][4]["damped_period"]

    def per(r, key):
        f = r.get(key) or {}
        return "-" if not f.get("period") else f"{f['period'] / ray:.2f} (r2 {f['r2']:.2f})"

    rounded = 1e3 * g["t"][int(np.argmax(g["sphericity"]))]
    further = "further than" if g["a4"].max() > d["a4"].max() else "less far than"
    out = ["**Where glsph and the theory disagree, and why.**", "",
           f"- Surface tension rounds the cube within about {rounded:.0f} ms (sphericity {g['sphericity'][0]:.2f} to "
           f"{g['sphericity'].max():.2f}); without it the sphericity only creeps from {s['sphericity'][0]:.3f} to "
           f"{s['sphericity'][-1]:.3f} in {1e3 * s['t'][-1]:.0f} ms (the lattice's outer layer relaxes). The drop "
           "then rings in l = 4: a4 changes sign each half period.",
           f"- Period over Rayleigh's l = 4 period, fitted from {1e3 * g['t_skip']:.0f} ms / from "
           f"{1e3 * g['t_late']:.0f} ms on: direct sums {per(d, 'fit')} / {per(d, 'fit_late')}; glsph "
           f"{per(g, 'fit')} / {per(g, 'fit_late')}. The first swing is large (a4 from {d['a4'][0]:+.2f} to "
           f"{d['a4'].max():+.2f} with direct sums), beyond Rayleigh's small-amplitude theory, and slower. The "
           "ringing after it is small, and there the model's period is the test of Müller's surface force "
           "-sigma lapl(c) n/|n|, a curvature estimate with a kernel a third of the drop's radius acting on "
           "the outer layer only (|n| > eps)" + _late_verdict(d, ray) + ".",
           f"- glsph's first swing goes {further} the direct sums' (a4 up to "
           f"{g['a4'].max():+.2f} against {d['a4'].max():+.2f}; sphericity down to "
           f"{g['sphericity'][g['t'] > 0.02].min():.2f}): the colour field's Laplacian is the "
           f"most grid-sensitive term (h = {g['h_over_dx']:.0f} dx here)." + _after_swing(g, d),
           f"- Up to {int(g['spray'].max())} particles ({100 * g['spray'].max() / g['count']:.0f}%; direct sums "
           f"{int(d['spray'].max())}) are flung off the corners and edges as spray in the first collapse; "
           "sphericity is measured on the rest."]
    return out + [""]
