"""glsph.mesh: the liquid's free surface as a closed triangle mesh, per frame.

    particles --GPU splat--> smoothed indicator c on a fine grid --marching cubes/tetrahedra--> mesh

The field (field.py, glsl/surface_field.vert/.frag) is c(x) = sum_j V_j W(x - P_j)
with a normalised poly6 kernel of its own support r_s = 3 spacings on a grid of
half a spacing, V_j = m / rho_0: 1 in the liquid, 0 outside, the surface at
c = 0.4. The simulation's h (6 spacings in the cup) would round every corner
away; a smaller r_s leaves holes where the settled liquid's particles clump in
pairs, and c = 1/2 sits inside a convex surface by its curvature. The
measurements behind the defaults are in the README ("Surface mesh export",
scripts/mesh_study.py). Extraction is scikit-image's marching cubes where
that optional extra is installed (library.py: faster, a third of the
triangles), else marching tetrahedra in vectorised numpy (tetra.py), so a bare
install needs nothing more; the PLY writer is ply.py, the checks measure.py.
Only a frame that asks for its mesh pays for any of it.
"""
from __future__ import annotations

import weakref

import numpy as np

from ..model.errors import ParameterError
from . import library
from .field import SurfaceField, SurfaceGrid, spacing
from .measure import closed_and_oriented, enclosed_volume, mean_curvature_radius
from .ply import write_mesh_ply
from .settings import MeshSettings
from .tetra import extract

__all__ = ["MeshSettings", "SurfaceField", "SurfaceGrid", "surface_mesh", "surface_mesh_of", "surface_field",
           "write_mesh_ply", "closed_and_oriented", "enclosed_volume", "mean_curvature_radius", "extract",
           "extractor", "spacing"]


def _settings(settings, options) -> MeshSettings:
    if settings is not None and options:
        raise TypeError("give either a MeshSettings or keyword options, not both")
    return settings if settings is not None else MeshSettings(**options)


def surface_field(sim, field_pass: SurfaceField, settings: MeshSettings | None = None, **options):
    """(c as (nz, ny, nx) float32, its SurfaceGrid), or (None, None) with no particle alive."""
    settings = _settings(settings, options)
    particles = sim.read_particles()
    alive = particles["position"][particles["alive"]]
    if not len(alive):
        return None, None
    return field_pass.compute(sim, settings, alive.astype(np.float64))


def surface_mesh(sim, field_pass: SurfaceField, settings: MeshSettings | None = None, **options):
    """(vertices float32 (V, 3), faces int32 (F, 3), normals float32 (V, 3)) of the
    current state's surface; empty arrays when no particle is alive."""
    settings = _settings(settings, options)
    field, grid = surface_field(sim, field_pass, settings)
    if field is None:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros((0, 3), np.float32)
    return extractor(settings.method)(field, settings.level, grid.origin, grid.cell)


# each simulation's field pass, so that its splat program is compiled once per simulation
_FIELD_PASSES = weakref.WeakKeyDictionary()


def surface_mesh_of(sim, settings: MeshSettings | None = None, **options):
    """The free surface of sim's current state as a closed triangle mesh: float32 vertices
    (V, 3), int32 faces (F, 3) wound counter-clockwise seen from outside, float32 unit
    normals (V, 3). Options: MeshSettings' fields. The field pass is kept for the
    simulation; its GL objects go with sim.release(), or when the simulation is collected."""
    field_pass = _FIELD_PASSES.get(sim)
    if field_pass is None:
        field_pass = _FIELD_PASSES[sim] = SurfaceField(sim.ctx)
        release = weakref.finalize(sim, field_pass.release)    # runs once, whichever comes first
        release.atexit = False                  # not at interpreter exit: the context may be gone
        sim.on_release(release)
    return surface_mesh(sim, field_pass, settings, **options)


def extractor(method: str):
    """The extraction function a MeshSettings.method names ("auto": the library where installed)."""
    if method == "tetra" or (method == "auto" and not library.available()):
        return extract
    if not library.available():
        raise ParameterError("mesh method 'skimage' needs scikit-image: pip install 'glsph[mesh]'")
    return library.extract_skimage
