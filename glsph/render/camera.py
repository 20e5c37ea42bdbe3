"""Look-at camera with a perspective projection, from a scene's camera dict.

The scene gives eye, target and a vertical field of view chosen for a 4:3
picture. A narrower picture (a panel of `--style both`, a portrait size) keeps
the horizontal extent of that 4:3 view by widening the vertical angle, so the
framing a scene author chose never loses the sides of the cup.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.errors import ParameterError

REFERENCE_ASPECT = 4.0 / 3.0


@dataclass(frozen=True)
class Camera:
    eye: tuple
    target: tuple
    fov: float = 40.0            # vertical, degrees, for a REFERENCE_ASPECT picture
    up: tuple = (0.0, 1.0, 0.0)

    def __post_init__(self):
        for name in ("eye", "target", "up"):
            try:
                vec = tuple(float(c) for c in getattr(self, name))
            except (TypeError, ValueError):
                vec = ()
            if len(vec) != 3 or not all(math.isfinite(c) for c in vec):
                raise ParameterError(f"camera {name} must be 3 finite numbers x,y,z, got {getattr(self, name)!r}")
            object.__setattr__(self, name, vec)
        if not 1.0 <= float(self.fov) <= 170.0:
            raise ParameterError(f"camera fov = {self.fov} must lie in [1, 170] degrees")
        object.__setattr__(self, "fov", float(self.fov))
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) < 1e-9:
            raise ParameterError("camera eye and target must differ")
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-9 * np.linalg.norm(forward):
            raise ParameterError("camera must not look straight along the up axis (y)")

    @classmethod
    def from_scene(cls, camera: dict | None, domain, eye=None, target=None, fov=None):
        """The scene's camera (or a default framing of the domain), with overrides."""
        base = dict(camera) if camera else cls.framing(domain)
        for key, value in (("eye", eye), ("target", target), ("fov", fov)):
            if value is not None:
                base[key] = value
        unknown = set(base) - {"eye", "target", "fov", "up"}
        if unknown:
            raise ParameterError(f"unknown camera key(s) {sorted(unknown)}; allowed: eye, target, fov, up")
        return cls(**base)

    @staticmethod
    def framing(domain) -> dict:
        """Above and in front of the domain, looking at its lower middle."""
        lx, ly, lz = (float(c) for c in domain)
        size = max(lx, ly, lz)
        return {"eye": (0.5 * lx, 0.95 * ly, 0.5 * lz + 1.9 * size),
                "target": (0.5 * lx, 0.3 * ly, 0.5 * lz), "fov": 40.0}

    def view(self) -> np.ndarray:
        """World -> eye (row-major 4x4; the camera looks down -z)."""
        eye = np.asarray(self.eye, np.float64)
        forward = np.asarray(self.target, np.float64) - eye
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        m = np.identity(4)
        m[0, :3], m[1, :3], m[2, :3] = right, up, -forward
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def vertical_fov(self, aspect: float) -> float:
        """Degrees: the scene's fov, widened below REFERENCE_ASPECT to keep the width."""
        half = math.radians(self.fov) / 2
        if aspect < REFERENCE_ASPECT:
            half = math.atan(math.tan(half) * REFERENCE_ASPECT / aspect)
        return math.degrees(2 * half)

    def projection(self, aspect: float) -> np.ndarray:
        """Eye -> clip (row-major, OpenGL conventions); near and far follow the eye distance."""
        distance = float(np.linalg.norm(np.subtract(self.target, self.eye)))
        near, far = 0.02 * distance, 50.0 * distance
        f = 1.0 / math.tan(math.radians(self.vertical_fov(aspect)) / 2)
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = f / aspect, f
        m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        m[3, 2] = -1.0
        return m


def gl_matrix(m: np.ndarray) -> bytes:
    """A row-major numpy matrix as the column-major float32 bytes GLSL's mat4 expects."""
    return np.ascontiguousarray(m.T, dtype=np.float32).tobytes()
