"""Scenes: parameters, initial particles, emitter, obstacles and camera.

Built-in scenes are builders of declarative descriptions (the same structure a
TOML file holds), so a TOML scene and a built-in one go through one path:

    name = "mytank"
    description = "a box of water"
    [params]                      # any glsph.Params field, or n
    n = 32
    h = 0.2
    [[block]]                     # a lattice of particles filling a box
    lo = [0.0, 0.0, 0.0]
    hi = [1.0, 0.3, 1.0]
    spacing = 0.05
    velocity = [0.0, 0.0, 0.0]    # optional
    jitter = 0.0                  # optional, fraction of spacing, seeded
    [emitter]                     # optional: a nozzle pouring layers of particles
    center = [0.5, 0.85, 0.5]
    radius = 0.07
    velocity = [0.0, -2.0, 0.0]
    spacing = 0.032
    count = 2400
    [[obstacle]]                  # "cup" (center, r_in, r_out, height, base) or "annulus"
    type = "cup"
    [camera]
    eye = [0.5, 1.2, 2.3]
    target = [0.5, 0.3, 0.5]
    fov = 40.0

When `mass` is not given it is rest_density * spacing^3 of the first block
(or the emitter): a lattice at that spacing then sits at the rest density.
Every unknown key or out-of-range value raises ParameterError naming it.
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model import inputs, resolution
from ..model.errors import ParameterError
from ..model.inputs import Key
from ..model.obstacles import Annulus, cup
from ..model.params import DENSITY_KERNELS, Params, names as param_names
from . import timestep
from .builtin import SCENES
from .tomlwrite import dump_toml

SEED = 20050101  # lattice jitter is seeded: a scene is the same every time


@dataclass
class Scene:
    name: str
    description: str
    params: Params
    position: np.ndarray
    velocity: np.ndarray
    alive: np.ndarray
    emit_time: np.ndarray | None
    obstacles: tuple
    camera: dict
    spec: dict = field(repr=False, default_factory=dict)

    def to_toml(self) -> str:
        """The scene as a TOML file that loads back to the same scene."""
        spec = copy.deepcopy(self.spec)
        spec["params"] = self.params.to_dict()
        return dump_toml(spec)



def describe() -> dict:
    return {name: builder()["description"] for name, builder in SCENES.items()}


# ---- loading ----

def load_scene(name_or_path, **overrides) -> Scene:
    """A built-in name or a TOML file; overrides replace [params] entries.
    An error in a file names the file and the line of the key."""
    key = str(name_or_path)
    if key in SCENES:
        return build_scene(SCENES[key](), **overrides)
    path = Path(key)
    if not path.is_file():
        raise ParameterError(f"scene {key!r} is neither a built-in scene ({', '.join(SCENES)}) nor a file")
    try:
        spec = tomllib.loads(text := path.read_text())
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{path}: not a text file ({exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML: {exc}") from None
    spec.setdefault("name", path.stem)
    try:
        return build_scene(spec, **overrides)
    except ParameterError as exc:
        raise inputs.Source(path, text).locate(exc) from None


def scene_from_toml(text: str) -> Scene:
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"scene text is not valid TOML: {exc}") from None
    return build_scene(spec)


_TOP_KEYS = {"name", "description", "params", "block", "emitter", "obstacle", "camera"}
_BLOCK_KEYS = {"lo", "hi", "spacing", "velocity", "jitter", "settled"}
DATA = Path(__file__).resolve().parents[1] / "data"
_EMITTER_KEYS = {"center", "radius", "velocity", "spacing", "count", "jitter", "start"}
_CAMERA_KEYS = {"eye", "target", "fov"}
MIN_SPACING = 1e-6


def _params(spec, overrides) -> Params:
    raw = dict(inputs.known_keys(Key("params"), spec.get("params", {}), param_names()))
    bad = set(overrides) - param_names()
    if bad:
        raise ParameterError(f"unknown parameter override(s) {sorted(bad)}; allowed: {sorted(param_names())}")
    for given, dropped in (("n", "grid"), ("grid", "n")):    # an override's n replaces the file's grid
        if given in overrides:
            raw.pop(dropped, None)
    raw.update(overrides)
    rest = inputs.number(Key("params", "rest_density"), raw.get("rest_density", Params.rest_density))
    # what the scene leaves out follows from its spacing (glsph/model/resolution.py)
    if "mass" in raw:
        spacing = resolution.spacing_of(inputs.number(Key("params", "mass"), raw["mass"], lo=0, lo_open=True), rest)
    else:
        first = spec["block"][0] if spec.get("block") else spec["emitter"]
        where = Key("block", "spacing", 0) if spec.get("block") else Key("emitter", "spacing")
        spacing = inputs.number(where, first.get("spacing"), lo=MIN_SPACING, hi=1e100)   # cubed below
    derived = {k for k in ("h", "mass", "grid", "dt") if k not in raw and not (k == "grid" and "n" in raw)}
    h = inputs.number(Key("params", "h"), raw.setdefault("h", resolution.h_from_spacing(spacing)), lo=0, lo_open=True)
    if "mass" not in raw:
        # a lattice at the first block's (or the emitter's) spacing reads the rest density inside
        kernel = inputs.choice(Key("params", "density_kernel"), raw.get("density_kernel", Params.density_kernel),
                               DENSITY_KERNELS)
        raw["mass"] = resolution.lattice_mass(rest, spacing, h, kernel)
    if "grid" not in raw and "n" not in raw:
        raw["grid"] = resolution.grid_from_h(inputs.vector(Key("params", "domain"), raw.get("domain", Params.domain)), h)
    try:
        params = Params.create(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
        return params if "dt" in raw else params.replace(dt=_stable_dt(params, spec))
    except ParameterError as exc:
        key = exc.key if exc.key is not None else next((k for k in raw if str(exc).startswith(f"{k} ")), None)
        # an override has no line in the file, nor has what followed from the spacing
        from_file = key is not None and str(key) not in overrides and str(key) not in derived
        message = str(exc)
        if str(key) in derived:
            message += (f" (the scene gives no {key}: it followed from the spacing {spacing:.4g}, "
                        f"glsph/model/resolution.py; give {key} instead)")
        raise ParameterError(message, key=Key("params", str(key)) if from_file else None) from None


def _stable_dt(params, spec) -> float:
    """The stability bound for the scene's fastest start (a block's or the emitter's speed and
    a fall through the domain), to two significant figures, rounded down."""
    starts = [b.get("velocity", [0, 0, 0]) for b in spec.get("block", [])]
    if spec.get("emitter") is not None:
        starts.append(spec["emitter"].get("velocity", [0, 0, 0]))
    bound, _ = timestep.scene_bound(params, np.array([inputs.vector("velocity", v) for v in starts], float))
    scale = 10.0 ** (math.floor(math.log10(bound)) - 1)
    return math.floor(bound / scale) * scale


def build_scene(spec: dict, **overrides) -> Scene:
    spec = copy.deepcopy(inputs.known_keys("the scene", spec, _TOP_KEYS))
    blocks = inputs.tables(Key("block"), spec.get("block", []))
    emitter = spec.pop("emitter", None)     # None (a Python spec only) is no emitter: to_toml has no null
    if emitter is not None:
        spec["emitter"] = inputs.known_keys(Key("emitter"), emitter, _EMITTER_KEYS)
    for b, block in enumerate(blocks):
        inputs.known_keys(Key("block", None, b), block, _BLOCK_KEYS)
    if not blocks and emitter is None:
        raise ParameterError("a scene needs at least one [[block]] or an [emitter]")
    params = _params(spec, overrides)
    rng = np.random.default_rng(SEED)

    parts, budget = [], inputs.MAX_PARTICLES      # (position, velocity, emit time) per source
    for b, block in enumerate(blocks):
        p, v = _lattice_block(Key("block", None, b), block, params, rng, budget)
        budget -= len(p)
        parts.append((p, v, np.full(len(p), -np.inf)))
    if emitter is not None:
        parts.append(_emitter_particles(emitter, params, rng, budget))
    position, velocity, emit_time = (np.concatenate(c) for c in zip(*parts))
    alive = np.isneginf(emit_time)
    obstacles = _obstacles(inputs.tables(Key("obstacle"), spec.get("obstacle", [])))
    camera = _camera(spec.get("camera", {}), params.domain)
    spec["camera"] = camera
    return Scene(name=inputs.string("name", spec.get("name", "scene")),
                 description=inputs.string("description", spec.get("description", "")),
                 params=params, position=position, velocity=velocity, alive=alive,
                 emit_time=None if emitter is None else emit_time, obstacles=obstacles, camera=camera, spec=spec)


def _camera(camera, L):
    key = Key("camera")
    inputs.known_keys(key, camera, _CAMERA_KEYS)
    out = {"eye": list(inputs.vector(key.sub("eye"), camera.get("eye", [0.5 * L[0], 1.1 * L[1],
                                                                         0.5 * L[2] + 2.2 * max(L)]))),
           "target": list(inputs.vector(key.sub("target"), camera.get("target", [0.5 * c for c in L]))),
           "fov": inputs.number(key.sub("fov"), camera.get("fov", 40.0), 5.0, 150.0)}
    if max(abs(a - b) for a, b in zip(out["eye"], out["target"])) < 1e-9 * max(1.0, *map(abs, out["eye"])):
        inputs.fail(key.sub("target"), out["target"], "a point away from camera.eye")
    return out


def _lattice_block(key, block, params, rng, budget):
    lo = np.array(inputs.vector(key.sub("lo"), block.get("lo")))
    hi = np.array(inputs.vector(key.sub("hi"), block.get("hi")))
    s = inputs.number(key.sub("spacing"), block.get("spacing"), lo=MIN_SPACING)
    jitter = inputs.number(key.sub("jitter"), block.get("jitter", 0.0), 0.0, 0.5)
    v = np.array(inputs.vector(key.sub("velocity"), block.get("velocity", [0, 0, 0])))
    L = np.array(params.domain)
    if (lo < 0).any() or (hi > L).any() or (hi <= lo).any():
        raise ParameterError(f"{key}: need 0 <= lo < hi <= domain {params.domain}, got lo={lo.tolist()}, "
                             f"hi={hi.tolist()}", key=key.sub("hi"))
    counts = np.floor((hi - lo) / s + 1e-9)
    if (counts < 1).any():
        raise ParameterError(f"{key}: spacing {s} is larger than the block {(hi - lo).tolist()}",
                             key=key.sub("spacing"))
    total = float(np.prod(counts))      # before any allocation: a tiny spacing means ~1e18 points
    if total > budget:
        raise ParameterError(f"{key} spacing = {s:g} gives {total:.3g} particles "
                             f"({' x '.join(f'{c:.0f}' for c in counts)}); a scene holds at most "
                             f"{inputs.MAX_PARTICLES:.0e} particles in all; use a larger spacing",
                             key=key.sub("spacing"))
    counts = counts.astype(int)
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * s for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid += rng.uniform(-jitter, jitter, grid.shape) * s
    grid = np.clip(grid, 0.0, L)
    if "settled" in block:     # the same particles after settling (glsph/data, scripts/settle_dambreak.py)
        path = DATA / inputs.string(key.sub("settled"), block["settled"])
        try:
            settled = np.load(path)["position"].astype(np.float64)
        except (OSError, ValueError, KeyError, EOFError):
            settled = None
        if settled is None or settled.shape != grid.shape:
            raise ParameterError(f"{key}: settled state {path.name} is missing or not {len(grid)} particles",
                                 key=key.sub("settled"))
        grid = np.clip(settled, 0.0, L)
    return grid, np.tile(v, (len(grid), 1))


def _emitter_particles(emitter, params, rng, budget):
    key = Key("emitter")
    c = np.array(inputs.vector(key.sub("center"), emitter.get("center")))
    r = inputs.number(key.sub("radius"), emitter.get("radius"), lo=MIN_SPACING)
    v = np.array(inputs.vector(key.sub("velocity"), emitter.get("velocity")))
    s = inputs.number(key.sub("spacing"), emitter.get("spacing"), lo=MIN_SPACING)
    count = inputs.number(key.sub("count"), emitter.get("count"), 1, budget, integer=True)
    jitter = inputs.number(key.sub("jitter"), emitter.get("jitter", 0.0), 0.0, 0.5)
    start = inputs.number(key.sub("start"), emitter.get("start", 0.0), 0.0)
    speed = float(np.linalg.norm(v))
    if not speed > 0:
        raise ParameterError("[emitter] velocity must be non-zero: layers leave the nozzle one spacing apart",
                             key=key.sub("velocity"))
    L = np.array(params.domain)
    if r > max(L):
        raise ParameterError(f"[emitter] radius = {r:g} is wider than the domain {params.domain}",
                             key=key.sub("radius"))
    k = int(math.floor(r / s))
    if (2 * k + 1) ** 2 > 4 * inputs.MAX_PARTICLES:
        raise ParameterError(f"[emitter] radius / spacing = {r / s:.3g} makes a nozzle of ~{math.pi * k * k:.3g} "
                             f"points; at most {inputs.MAX_PARTICLES:.0e}", key=key.sub("spacing"))
    # a disc of lattice points across the jet, layers one spacing apart in time
    axis = v / speed
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    inside = (i * i + j * j) * s * s <= r * r
    disc = np.column_stack([i[inside], j[inside]]) * s
    layers = math.ceil(count / len(disc))
    offsets = np.tile(disc, (layers, 1))[:count]
    layer = np.repeat(np.arange(layers), len(disc))[:count]
    pos = c + offsets[:, :1] * e1 + offsets[:, 1:] * e2
    pos += rng.uniform(-jitter, jitter, pos.shape) * s
    if (pos < 0).any() or (pos > L).any():
        raise ParameterError(f"emitter nozzle (center {c.tolist()}, radius {r}) reaches outside the domain "
                             f"{params.domain}", key=key.sub("center"))
    # emit each layer in the middle of the step that reaches its time, so float32
    # rounding of the time cannot move a layer to a neighbouring step
    t = start + layer * (s / speed)
    step_index = np.maximum(np.ceil(t / params.dt - 1e-9), 1.0)
    emit_time = (step_index - 0.5) * params.dt
    if not np.isfinite(emit_time).all():
        inputs.fail(key.sub("start"), start, "a start time whose emission times stay finite")
    return pos, np.tile(v, (count, 1)), emit_time


def _obstacles(entries):
    out = []
    for o, entry in enumerate(entries):
        key = Key("obstacle", None, o)
        kind = entry.get("type")
        if kind == "cup":
            inputs.known_keys(key, entry, {"type", "center", "r_in", "r_out", "height", "base", "floor"})
            kw = {k: inputs.number(key.sub(k), entry[k]) for k in ("r_in", "r_out", "height", "base", "floor")
                  if k in entry}
            center = inputs.vector(key.sub("center"), entry.get("center", [0.5, 0.5]), 2)
            out.extend(_located(key, cup, center=center, **kw))
        elif kind == "annulus":
            inputs.known_keys(key, entry, {"type", "center", "r_in", "r_out", "y0", "y1"})
            center = inputs.vector(key.sub("center"), entry.get("center"), 2)
            out.append(_located(key, Annulus, center, *(inputs.number(key.sub(k), entry.get(k))
                                                         for k in ("r_in", "r_out", "y0", "y1"))))
        else:
            inputs.fail(key.sub("type"), kind, '"cup" or "annulus"')
    return tuple(out)


def _located(key, make, *args, **kw):      # obstacles check themselves: their errors get the key
    try:
        return make(*args, **kw)
    except ParameterError as exc:
        raise ParameterError(f"{key}: {exc}", key=key) from None
