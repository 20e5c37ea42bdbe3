"""glsph: SPH liquids on the GPU through OpenGL splatting.

A port of Kolb & Cuntz, "Dynamic Particle Coupling for GPU-based Fluid
Simulation" (2005), with the physics of Müller, Charypar & Gross (2003):
particles are coupled without neighbour search or sorting, by splatting each
particle's contribution as point sprites into a 3D grid held as slices in four
render targets, then sampling that grid back at the particles.
"""
from .model.errors import ContextError, GlsphError, GlsphWarning, ParameterError, ShaderError
from .sim.health import HealthError
from .model.params import Params
from .sim.simulation import Simulation

__all__ = ["Simulation", "Params", "GlsphError", "GlsphWarning", "ParameterError", "ContextError",
           "ShaderError", "HealthError"]
__version__ = "0.1.0"
