"""One animated USD file per render (`glsph render --export usd`): DIR/SCENE.usdc.

Blender, Houdini, Omniverse and usdview open it as one animation. Its stage, Y up, one
unit a metre, time code = frame index at `frame_rate` codes a second:

    /World              Xform, the default prim
      Particles         Points: points, velocities, widths (the particle spacing), ids
                        (particle slots), primvars:density; one time sample a frame
      Surface           Mesh of the free surface (with --export mesh too), one sample a frame
      Camera            the render's camera: its eye, target and vertical field of view
      Obstacles/NAME_k  Mesh of each obstacle (the cup's wall and base), not animated

The stage lives in memory and the file is rewritten whole (a temporary renamed over it)
with every checkpoint, so it always holds the frames up to the checkpoint a resume starts
from; a resume reads it back and drops any later sample. usd-core is the optional extra
`pip install 'glsph[usd]'`; the module imports pxr only when used.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.errors import OutputError, ParameterError
from ..model.files import atomic_target
from .particles import particle_spacing
from .scenery import annulus_triangles

INSTALL = "pip install 'glsph[usd]'"
HORIZONTAL_APERTURE = 20.955        # USD's default 35 mm film back; only the ratio to the focal length counts
NO_SUBDIVISION = "none"             # a mesh's default scheme is Catmull-Clark: renderers would round the triangles


def available() -> bool:
    try:
        import pxr.Usd  # noqa: F401
    except ImportError:
        return False
    return True


def require():
    if not available():
        raise ParameterError(f"export usd needs usd-core (the pxr module), which is not installed: {INSTALL}")


def _mesh(stage, path, vertices, faces, normals, time=None):
    """Define (or reuse) the Mesh at `path` and set its arrays, at `time` or as defaults."""
    from pxr import Usd, UsdGeom, Vt
    mesh = UsdGeom.Mesh.Define(stage, path)
    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    vertices = np.asarray(vertices, np.float32).reshape(-1, 3)
    faces = np.asarray(faces, np.int32).reshape(-1, 3)
    mesh.CreateSubdivisionSchemeAttr(NO_SUBDIVISION)
    mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(vertices), code)
    mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)), code)
    mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(faces.ravel()), code)
    mesh.GetNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(np.asarray(normals, np.float32).reshape(-1, 3)), code)
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    mesh.GetExtentAttr().Set(_extent(vertices), code)
    return mesh


def _extent(points):
    from pxr import Vt
    box = np.zeros((2, 3), np.float32) if not len(points) else np.stack([points.min(axis=0), points.max(axis=0)])
    return Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(box, np.float32))


def _camera(stage, camera, size):
    """The render's camera: USD's looks down -z with y up in its own frame, as the view matrix's."""
    from pxr import Gf, UsdGeom
    width, height = size
    aspect = width / height
    vertical = HORIZONTAL_APERTURE / aspect
    usd_camera = UsdGeom.Camera.Define(stage, "/World/Camera")
    usd_camera.CreateHorizontalApertureAttr(HORIZONTAL_APERTURE)
    usd_camera.CreateVerticalApertureAttr(vertical)
    usd_camera.CreateFocalLengthAttr(vertical / (2.0 * math.tan(math.radians(camera.vertical_fov(aspect)) / 2)))
    distance = float(np.linalg.norm(np.subtract(camera.target, camera.eye)))
    usd_camera.CreateClippingRangeAttr(Gf.Vec2f(0.02 * distance, 50.0 * distance))
    # USD's matrices act on row vectors: the transpose of the camera-to-world matrix
    to_world = np.linalg.inv(camera.view()).T
    usd_camera.AddTransformOp().Set(Gf.Matrix4d(to_world.tolist()))


def _obstacles(stage, obstacles):
    from pxr import UsdGeom
    UsdGeom.Xform.Define(stage, "/World/Obstacles")
    for k, obstacle in enumerate(obstacles):
        rows = annulus_triangles(obstacle).astype(np.float64)
        # the triangles' rows share corners: one vertex per distinct (position, normal)
        unique, index = np.unique(rows, axis=0, return_inverse=True)
        _mesh(stage, f"/World/Obstacles/{type(obstacle).__name__}_{k}", unique[:, :3], index.reshape(-1, 3),
              unique[:, 3:])


class UsdExport:
    """The in-memory stage of one render; add() a frame, save() the file."""

    def __init__(self, stage, path, width: float, last: int = -1):
        self.stage = stage
        self.path = path
        self.width = width          # every particle's, the spacing: spheres that touch at rest
        self.last = last            # the last frame added

    @classmethod
    def create(cls, path, params, obstacles, camera, size, frame_rate: float, title: str):
        require()
        from pxr import Usd, UsdGeom
        stage = Usd.Stage.CreateInMemory()
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(stage, 1.0)
        world = UsdGeom.Xform.Define(stage, "/World")
        stage.SetDefaultPrim(world.GetPrim())
        stage.GetRootLayer().documentation = title
        stage.SetTimeCodesPerSecond(frame_rate)
        stage.SetFramesPerSecond(frame_rate)
        _camera(stage, camera, size)
        _obstacles(stage, obstacles)
        points = UsdGeom.Points.Define(stage, "/World/Particles")
        UsdGeom.PrimvarsAPI(points).CreatePrimvar("density", _value_types().FloatArray, UsdGeom.Tokens.vertex)
        return cls(stage, path, particle_spacing(params))

    @classmethod
    def resume(cls, path, params, last_frame: int):
        """The file a run saved, its samples after `last_frame` dropped."""
        require()
        from pxr import Sdf, Usd
        try:
            saved = Sdf.Layer.FindOrOpen(str(path))
        except Exception:       # noqa: BLE001 (pxr raises its own Tf.ErrorException)
            saved = None
        if saved is None:
            raise ParameterError(f"{path} is missing or not a USD file: the USD export cannot be resumed; "
                                 "render again without --resume")
        # a copy in memory: the file is replaced under its name at the next save
        layer = Sdf.Layer.CreateAnonymous(".usdc")
        layer.TransferContent(saved)
        stage = Usd.Stage.Open(layer)
        for prim in stage.Traverse():
            for attr in prim.GetAttributes():
                for t in attr.GetTimeSamples():
                    if t > last_frame:
                        attr.ClearAtTime(t)
        stage.SetEndTimeCode(min(stage.GetEndTimeCode(), last_frame))
        return cls(stage, path, particle_spacing(params), last_frame)

    def add(self, index: int, particles: dict, mesh=None):
        """Frame `index`: the alive particles, and the surface mesh when given."""
        from pxr import Usd, UsdGeom, Vt
        alive = np.asarray(particles["alive"], bool)
        position = np.ascontiguousarray(particles["position"][alive], np.float32)
        code = Usd.TimeCode(index)
        points = UsdGeom.Points(self.stage.GetPrimAtPath("/World/Particles"))
        points.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(position), code)
        points.GetVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(
            np.ascontiguousarray(particles["velocity"][alive], np.float32)), code)
        points.GetWidthsAttr().Set(Vt.FloatArray.FromNumpy(np.full(len(position), self.width, np.float32)), code)
        points.GetIdsAttr().Set(Vt.Int64Array.FromNumpy(np.flatnonzero(alive).astype(np.int64)), code)
        points.GetExtentAttr().Set(_extent(position), code)
        UsdGeom.PrimvarsAPI(points).GetPrimvar("density").Set(Vt.FloatArray.FromNumpy(
            np.ascontiguousarray(particles["density"][alive], np.float32)), code)
        if mesh is not None:
            _mesh(self.stage, "/World/Surface", *mesh, time=index)
        self.last = max(self.last, index)

    def save(self, frame_rate: float):
        """Write the file whole: the frames added so far, at `frame_rate` frames a second."""
        self.stage.SetStartTimeCode(0)
        self.stage.SetEndTimeCode(max(self.last, 0))
        self.stage.SetTimeCodesPerSecond(frame_rate)
        self.stage.SetFramesPerSecond(frame_rate)
        try:
            with atomic_target(self.path, suffix=".tmp.usdc") as tmp:
                if not self.stage.GetRootLayer().Export(str(tmp)):
                    raise OSError("the USD library could not export the stage")
        except OSError:
            raise
        except Exception as exc:    # noqa: BLE001 (pxr's Tf.ErrorException: one line of it)
            raise OutputError(f"cannot write {self.path}: {str(exc).strip().splitlines()[-1]}") from None


def _value_types():
    from pxr import Sdf
    return Sdf.ValueTypeNames
