"""Validation against experiment and physics: the cases as functions.

The oracle shows that the GPU computes Müller's sums; these cases show how the
liquid behaves. Each `run_*` function runs a built-in scene and returns plain
numbers and curves (a dict of floats and numpy arrays); `report` runs the
sets of them (`runs`), draws (`plots`) and tabulates them for docs/validation.md
(`scripts/validate.py`, `scripts/validate_walls.py`), `tests/tools/test_validation.py`
runs short versions.

1. Dam break (`dambreak`): the surge front z/a of a collapsing column against
   T = t sqrt(2 g / a), compared with Martin & Moyce (1952), n^2 = 2, and with
   another particle method's front (Koshizuka & Oka's MPS, 1996).
2. Hydrostatic tank (`tank`, and a deeper variant `tank_spec(depth=...)`):
   pressure and density against height after settling, compared with
   rho_0 g (H - y) and with the weight of the liquid above each height.
3. Drop (`drop`): a cube of liquid in zero gravity; its sphericity over time
   and the period of its l = 4 oscillation against Rayleigh's.

Every case runs on the GPU (`method="gpu"`, glsph.Simulation) or, to separate
the grid's (the method's) error from the model's, on the CPU by Müller's
float64 direct sums without any grid: `"direct"` uses glsph.reference.baseline, whose
cell list visits exactly the pairs of glsph.reference.oracle.evaluate (tested equal),
and `"oracle"` glsph.reference.oracle.step(direct=True) itself, all N^2 pairs, which is
too slow for more than a short run.

Units are those of the scenes: metres, seconds, density in 1000 kg/m^3 (so a
pressure of 1 is 1 kPa and a surface tension of 1e-3 is 1 N/m).
"""

from .core import KOSHIZUKA_OKA_MPS, MARTIN_MOYCE, METHODS, Run, koshizuka_oka_mps, martin_moyce  # noqa: F401
from .dambreak import (DAMBREAK_COARSE_GRID, DAMBREAK_GRID, column_at_rest, dambreak_front,  # noqa: F401
                       dambreak_geometry, dambreak_spec, front_difference, front_error, initial_density, oracle_check,
                       release_delay, run_dambreak, time_scale)
from .tank import hydrostatic_errors, hydrostatic_profile, run_tank, tank_spec  # noqa: F401
from .drop import (K4_MEAN_SQUARE, cubic_harmonic, drop_shape, fibonacci_directions,  # noqa: F401
                   fit_oscillation, rayleigh, run_drop)
