"""The configurations `glsph bench` measures: a Case is one state, grid, kernel
radius, particle count and set of Params knobs; sweep() groups them."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .. import accuracy
from ...model.errors import ParameterError
from ...model.params import Params

# the paper as published = its scheme (scheme="paper": p(x_c) in the force field, no work
# skipped) with its own summands: the particle's own splat left in, trilinear sampling and
# Müller's spiky gradient
PAPER_SUMMANDS = {"self_correction": False, "sampling": "exact", "pressure_kernel": "spiky"}
# The knobs tried at every grid of the Pareto sweep: Params fields and values. A new knob is
# one more entry (a field this Params lacks is reported as skipped, not an error).
KNOBS = ([dict(sampling=s, pressure_kernel=k) for s in ("cubic", "exact", "hardware")
          for k in ("wendland", "spiky")]
         + [dict(precision="float16"), dict(self_correction=False),
            dict(sampling="exact", pressure_kernel="spiky", self_correction=False)])
QUICK_KNOBS = [dict(), dict(sampling="exact", pressure_kernel="spiky"), dict(sampling="cubic", pressure_kernel="spiky"),
               dict(sampling="exact", pressure_kernel="wendland"), dict(self_correction=False)]
BLOCK_SPACING = 0.04           # 2448 particles: 17 x 12 x 12 at 0.04 (0.68 x 0.48 x 0.48)
H_REGIME_SPACINGS = 2.3        # the small-kernel regime: h = 2.3 spacings, about 46 neighbours


@dataclass(frozen=True)
class Case:
    """One configuration; knobs = ((Params field, value), ...) over the state's own params."""
    state: str
    n: int = 32
    h: float | None = None
    count: int | None = None
    scheme: str = "glsph"      # "paper": Kolb & Cuntz's scheme (glsph.model.params.SCHEMES)
    knobs: tuple = ()

    @property
    def physical(self) -> tuple:
        """What the float64 reference and the CPU baseline depend on."""
        return self.state, self.count, self.h


def case(state, n=32, h=None, count=None, scheme="glsph", **knobs) -> Case:
    return Case(state, n, h, count, scheme, tuple(sorted(knobs.items())))


def sweep(quick: bool) -> dict:
    """Groups of cases (a case in several groups is measured once)."""
    grids = (16, 32, 64) if quick else (16, 32, 64, 128)
    small_h = round(H_REGIME_SPACINGS * BLOCK_SPACING, 6)
    groups = {"grid": [case("cup", n) for n in grids],
              "accuracy": [case(s, n) for s in accuracy.STATES for n in (32, 64)]}
    if quick:
        groups["pareto"] = ([case("cup", n, **k) for n in (32, 64) for k in QUICK_KNOBS]
                            + [case("cup", n, scheme="paper") for n in (32, 64)])
        groups["h"] = [case("cup", 32, h=h) for h in (0.1, 0.2, 0.3)]
        groups["count"] = [case("block", 32, count=c) for c in (2448, 10108)]
        groups["regimes"] = [case("block", 32, count=2448), case("block", 32, h=small_h, count=2448)]
        return groups
    groups["pareto"] = ([case("cup", n, **k) for n in (16, 32, 64) for k in KNOBS]
                        + [case("cup", n, scheme="paper") for n in (16, 32, 64)]
                        + [case("cup", 128), case("cup", 128, sampling="exact", pressure_kernel="spiky")])
    groups["paper_scheme"] = [case("cup", n, scheme="paper", **PAPER_SUMMANDS) for n in (16, 32, 64)]
    groups["states"] = ([case(s, n, **k) for s in ("tank", "cloud") for n in (16, 32, 64)
                         for k in (dict(), dict(sampling="exact", pressure_kernel="spiky"), dict(self_correction=False))]
                        + [case(s, 32, precision="float16") for s in ("tank", "cloud")]
                        + [case(s, n, scheme="paper") for s in ("tank", "cloud") for n in (32, 64)])
    groups["h"] = [case("cup", 32, h=h) for h in (0.0625, 0.08, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3, 0.4)]
    groups["count"] = [case("block", 32, count=c) for c in (600, 1200, 2448, 5000, 10108, 20000, 50000)]
    groups["regimes"] = ([case("block", n, count=2448) for n in (16, 32, 64)]
                         + [case("block", n, h=small_h, count=2448) for n in (32, 64)]
                         + [case("block", n, count=10108) for n in (16, 32, 64)]
                         + [case("block", 32, count=10108, scheme="paper")])   # the scheme's gain
    return groups


def case_params(case: Case, state) -> Params:
    """The Params of a case on a state (glsph.tools.accuracy.State)."""
    changes = {"grid": accuracy.grid_at(state.params, case.n)}
    if case.h is not None:
        changes["h"] = case.h
    fields = {f.name for f in dataclasses.fields(Params)}
    unknown = sorted(k for k, _ in case.knobs if k not in fields)
    if unknown:
        raise ParameterError(f"this Params has no field {', '.join(unknown)}")
    changes.update(dict(case.knobs))
    return state.params.replace(**changes)
