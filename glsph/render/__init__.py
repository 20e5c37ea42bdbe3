"""glsph.render: frames of the simulation drawn on the GPU from its state textures.

Renderer (renderer.py) puts the parts together: Camera (camera.py), sphere
impostors (particles.py), the screen-space free surface (surface.py), the
surface mesh of glsph.mesh (mesh.py), floor and obstacle meshes (scenery.py),
the colour map (colormap.py) and the legend (overlay.py). RenderJob (job.py) runs a simulation and writes a frame sequence,
and on request its video (video.py) and one animated USD file (usd.py).
"""
from .camera import Camera
from .renderer import STYLES, Renderer

__all__ = ["Camera", "Renderer", "STYLES"]
