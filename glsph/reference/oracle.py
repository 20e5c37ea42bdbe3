"""The float64 numpy oracle: the reference every GPU result is tested against.

Two paths, both in float64, both following CONVENTIONS.md to the letter:

- `evaluate` (glsph/reference/direct.py) is Müller, Charypar & Gross (2003) by
  direct summation over all pairs: the physics the grid only approximates.
- The grid twin (glsph/reference/grid.py) mirrors the GPU passes of Kolb & Cuntz
  (2005) one for one and under the same names: `density`, `color`, `force`,
  `pressure_weights`, read back at particles by `sample`, `particle_density`,
  `particle_color`, `particle_forces`, combined by `evaluate_grid`; `solid` is the
  twin of the solid pass (glsph/reference/solid.py, wall_force = "solid"). It approaches
  `evaluate` as the grid is refined.

`collide`, `integrate` and `step` (glsph/reference/motion.py) complete one
simulation step. The kernels and the per-particle rules both paths share are in
glsph/reference/sph.py, the stencil in sampling.py. The oracle samples with the
stencil `sampling` names (trilinear for "exact" and "hardware", Catmull-Rom for
"cubic"); "hardware" and `precision` only change the GPU's rounding, not the
mathematics. The grid path's pressure form is its `scheme` argument ("glsph",
the default: p_i at the particle; "paper": p(x_c) in the force field).

Arrays: positions and velocities are (N, 3) (a 4th column is accepted and
ignored, except that `alive=None` then reads it as the alive flag, as in the
GPU's position texture); `alive` is an (N,) bool mask. Float32 input is
converted to float64 on entry.

This module is the oracle's one entry point: it only gathers those names.
"""
from .direct import evaluate
from .grid import (color, density, evaluate_grid, force, particle_color, particle_density,
                   particle_forces, pressure_weights)
from .motion import collide, integrate, step
from .sampling import sample
from .solid import reached, solid, solid_force
from .sph import wall_forces

__all__ = ["evaluate", "density", "color", "force", "pressure_weights", "sample", "particle_density",
           "particle_color", "particle_forces", "evaluate_grid", "wall_forces", "solid", "solid_force", "reached", "collide", "integrate",
           "step"]
