"""The GPU passes of a step: one module per pass, each declaring what it reads and
writes, its GLSL pair and its float64 twin (glsph.passes.declare); glsph.passes.step
lists them in order; glsph.passes.pipeline holds what they share on the GPU."""
from .declare import FIELDS, SCHEMES, Field, Pass, Scheme  # noqa: F401
from .pipeline import Pipeline  # noqa: F401
