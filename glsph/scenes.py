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

from .errors import ParameterError
from .obstacles import Annulus, cup
from .params import Params, names as param_names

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
        return _dump_toml(spec)


# ---- built-in scenes ----

def _cup_spec() -> dict:
    """The paper's Figure 3: about 2400 particles poured from above into a cup,
    a 32^3 force field, kernel radius 0.2 of the field's size."""
    return {
        "name": "cup",
        "description": "the paper's Figure 3: 2400 particles poured into a cup, 32^3 grid, h = 0.2",
        # The cup is only 2.6 kernel radii wide: without the wall field a kernel
        # near its walls is half empty and the liquid piles up on the floor
        # (walls, glsph/walls.py). Negative pressure is cut so the falling jet
        # does not clump by suction. The viscosity is numerical (about 0.025 h c)
        # and keeps the large-kernel liquid from churning.
        "params": {"n": 32, "h": 0.2, "mass": 0.032 ** 3, "rest_density": 1.0, "clamp_pressure": True,
                   "walls": True, "gas_constant": 400.0, "viscosity": 0.1, "dt": 0.0015,
                   "restitution": 0.2},
        "emitter": {"center": [0.5, 0.85, 0.5], "radius": 0.1, "velocity": [0.0, -2.0, 0.0],
                    "spacing": 0.032, "count": 2400, "jitter": 0.05},
        "obstacle": [{"type": "cup", "center": [0.5, 0.5], "r_in": 0.26, "r_out": 0.32,
                      "height": 0.5, "base": 0.05}],
        "camera": {"eye": [0.5, 1.25, 2.2], "target": [0.5, 0.3, 0.5], "fov": 40.0},
    }


def _tank_spec() -> dict:
    return {
        "name": "tank",
        "description": "a box of water at rest under gravity, 2400 particles, 32^3 grid",
        # at rest: the wall field holds the floor layer up; a numerical viscosity of
        # 0.05 h c damps the spurious currents of the large kernel
        "params": {"n": 32, "h": 0.2, "mass": 0.05 ** 3, "rest_density": 1.0, "clamp_pressure": True,
                   "walls": True, "gas_constant": 400.0, "viscosity": 0.2, "dt": 0.0015},
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [1.0, 0.3, 1.0], "spacing": 0.05, "jitter": 0.0}],
        "camera": {"eye": [0.5, 1.0, 2.3], "target": [0.5, 0.2, 0.5], "fov": 40.0},
    }


def _spray_spec() -> dict:
    return {
        "name": "spray",
        "description": "a thin jet shot sideways across an empty box: sparse, few slice groups occupied",
        "params": {"n": 32, "h": 0.1, "mass": 0.02 ** 3, "rest_density": 1.0, "clamp_pressure": True,
                   "gas_constant": 400.0, "viscosity": 0.01, "dt": 0.0007},
        "emitter": {"center": [0.08, 0.35, 0.5], "radius": 0.03, "velocity": [3.0, 2.0, 0.0],
                    "spacing": 0.02, "count": 2400, "jitter": 0.05},
        "camera": {"eye": [0.5, 0.6, 2.3], "target": [0.5, 0.4, 0.5], "fov": 40.0},
    }


def _dambreak_spec() -> dict:
    """Martin & Moyce's (1952) collapsing column, n^2 = 2: water a = 0.1 m wide and
    2a high against the back wall (x = 0) of a tank 15a long, settled behind a gate
    at x = a and released at t = 0. glsph.validation compares its surge front with
    their data."""
    a = 0.1
    return {
        "name": "dambreak",
        "description": "a water column 0.1 m wide and 0.2 m high, settled behind a gate, collapsing along "
                       "a tank 1.5 m long (Martin & Moyce 1952), 2592 particles, 240x40x12 grid",
        # The column is 12 particles wide, 24 high and 9 deep (the tank is 0.75 a
        # deep in z; the flow runs along x), h = 2.4 spacings = 3.2 cells. gas_constant
        # 400 is a sound speed of 20 m/s, ten times sqrt(2 g 2a); viscosity 1e-3
        # (nu = 1e-3 m^2/s, Monaghan's alpha h c / 8 with alpha = 0.02) damps the
        # grid's noise. Walls on, slip (no_slip = "floor" gives the floor friction).
        # The particles start where the column settled behind the gate, walls on,
        # not on the lattice (3.7% over rest density at the walls); the tank is
        # long enough for the data's last point (Z = 14 at T = 9.2).
        "params": {"grid": [240, 40, 12], "domain": [15 * a, 2.5 * a, 0.75 * a], "h": 0.2 * a,
                   "rest_density": 1.0, "gas_constant": 400.0, "viscosity": 1e-3, "dt": 1.6e-4,
                   "restitution": 0.0, "clamp_pressure": True, "walls": True},
        "block": [{"lo": [0.0, 0.0, 0.0], "hi": [a, 2 * a, 0.75 * a], "spacing": a / 12,
                   "settled": "dambreak_settled.npz"}],
        "camera": {"eye": [0.75, 0.3, 1.9], "target": [0.75, 0.06, 0.0375], "fov": 40.0},
    }


def _drop_spec() -> dict:
    """A 1 cm cube of water in zero gravity: surface tension pulls it towards a
    sphere and it rings in Rayleigh's l = 4 mode (glsph.validation)."""
    edge = 0.01
    h = 0.2 * edge
    return {
        "name": "drop",
        "description": "a 1 cm cube of water in zero gravity pulled into a sphere by surface tension, "
                       "1728 particles, 48^3 grid",
        # Water's surface tension 0.0728 N/m is 7.28e-5 in these units (density
        # in 1000 kg/m^3). 12^3 particles, h = 2.4 spacings = 4 cells; the
        # threshold eps = 0.3 / h keeps the surface force on the outer layer.
        # gas_constant 10 (c = 3.2 m/s) holds the Laplace pressure 2 sigma / R to
        # 0.2% compression; viscosity 3e-5, 30 times water's (Ohnesorge number
        # 0.05), damps the lattice's noise. No wall is within h of the drop.
        "params": {"n": 48, "domain": [2.4 * edge] * 3, "h": h, "rest_density": 1.0,
                   "gas_constant": 10.0, "viscosity": 3e-5, "surface_tension": 7.28e-5,
                   "surface_threshold": 0.3 / h, "gravity": [0.0, 0.0, 0.0], "dt": 1e-4,
                   "clamp_pressure": True},
        "block": [{"lo": [0.7 * edge] * 3, "hi": [1.7 * edge] * 3, "spacing": edge / 12}],
        "camera": {"eye": [0.012, 0.02, 0.05], "target": [0.012, 0.012, 0.012], "fov": 40.0},
    }


SCENES = {"cup": _cup_spec, "tank": _tank_spec, "spray": _spray_spec,
          "dambreak": _dambreak_spec, "drop": _drop_spec}


def describe() -> dict:
    return {name: builder()["description"] for name, builder in SCENES.items()}


# ---- loading ----

def load_scene(name_or_path, **overrides) -> Scene:
    """A built-in name or a TOML file; overrides replace [params] entries."""
    key = str(name_or_path)
    if key in SCENES:
        spec = SCENES[key]()
    else:
        path = Path(key)
        if not path.is_file():
            raise ParameterError(f"scene {key!r} is neither a built-in scene ({', '.join(SCENES)}) nor a file")
        try:
            spec = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"{path}: not valid TOML: {exc}") from None
        spec.setdefault("name", path.stem)
    return build_scene(spec, **overrides)


def scene_from_toml(text: str) -> Scene:
    return build_scene(tomllib.loads(text))


_TOP_KEYS = {"name", "description", "params", "block", "emitter", "obstacle", "camera"}
_BLOCK_KEYS = {"lo", "hi", "spacing", "velocity", "jitter", "settled"}
DATA = Path(__file__).resolve().parent / "data"
_EMITTER_KEYS = {"center", "radius", "velocity", "spacing", "count", "jitter", "start"}
_CAMERA_KEYS = {"eye", "target", "fov"}


def _check_keys(where, table, allowed):
    if not isinstance(table, dict):
        raise ParameterError(f"{where} must be a table, got {type(table).__name__}")
    unknown = set(table) - set(allowed)
    if unknown:
        raise ParameterError(f"unknown key(s) {sorted(unknown)} in {where}; allowed: {sorted(allowed)}")


def _vector(where, value, length=3):
    try:
        vec = [float(c) for c in value]
    except (TypeError, ValueError):
        vec = []
    if len(vec) != length or not all(math.isfinite(c) for c in vec):
        raise ParameterError(f"{where} must be {length} finite numbers, got {value!r}")
    return vec


def _number(where, value, lo=None, hi=None, integer=False):
    ok = isinstance(value, int if integer else (int, float)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or (lo is not None and value < lo) or (hi is not None and value > hi):
        kind = "an integer" if integer else "a number"
        bounds = f" in [{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        raise ParameterError(f"{where} must be {kind}{bounds}, got {value!r}")
    return value


def build_scene(spec: dict, **overrides) -> Scene:
    spec = copy.deepcopy(spec)
    _check_keys("the scene", spec, _TOP_KEYS)
    raw = dict(spec.get("params", {}))
    _check_keys("[params]", raw, param_names())
    bad = set(overrides) - param_names()
    if bad:
        raise ParameterError(f"unknown parameter override(s) {sorted(bad)}; allowed: {sorted(param_names())}")
    if "n" in overrides:
        raw.pop("grid", None)
    if "grid" in overrides:
        raw.pop("n", None)
    raw.update(overrides)
    blocks = spec.get("block", [])
    emitter = spec.get("emitter")
    if not blocks and emitter is None:
        raise ParameterError("a scene needs at least one [[block]] or an [emitter]")
    first_spacing = blocks[0].get("spacing") if blocks else emitter.get("spacing")
    rest = raw.get("rest_density", Params.rest_density)
    if "mass" not in raw:
        _number("spacing", first_spacing, lo=1e-6)
        raw["mass"] = float(rest) * float(first_spacing) ** 3
    params = Params.create(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
    rng = np.random.default_rng(SEED)

    pos, vel, emit = [], [], []
    for b, block in enumerate(blocks):
        where = f"[[block]] {b + 1}"
        _check_keys(where, block, _BLOCK_KEYS)
        p, v = _lattice_block(where, block, params, rng)
        pos.append(p)
        vel.append(v)
        emit.append(np.full(len(p), -np.inf))
    if emitter is not None:
        p, v, t = _emitter_particles(emitter, params, rng)
        pos.append(p)
        vel.append(v)
        emit.append(t)
    position = np.concatenate(pos)
    velocity = np.concatenate(vel)
    emit_time = np.concatenate(emit)
    alive = np.isneginf(emit_time)
    obstacles = _obstacles(spec.get("obstacle", []))
    camera = spec.get("camera", {})
    _check_keys("[camera]", camera, _CAMERA_KEYS)
    L = params.domain
    camera = {"eye": _vector("camera.eye", camera.get("eye", [0.5 * L[0], 1.1 * L[1], 0.5 * L[2] + 2.2 * max(L)])),
              "target": _vector("camera.target", camera.get("target", [0.5 * c for c in L])),
              "fov": float(_number("camera.fov", camera.get("fov", 40.0), 5.0, 150.0))}
    spec["camera"] = camera
    return Scene(name=str(spec.get("name", "scene")), description=str(spec.get("description", "")),
                 params=params, position=position, velocity=velocity, alive=alive,
                 emit_time=None if emitter is None else emit_time, obstacles=obstacles, camera=camera, spec=spec)


def _lattice_block(where, block, params, rng):
    lo = np.array(_vector(f"{where} lo", block.get("lo")))
    hi = np.array(_vector(f"{where} hi", block.get("hi")))
    s = float(_number(f"{where} spacing", block.get("spacing"), lo=1e-6))
    jitter = float(_number(f"{where} jitter", block.get("jitter", 0.0), 0.0, 0.5))
    v = np.array(_vector(f"{where} velocity", block.get("velocity", [0, 0, 0])))
    L = np.array(params.domain)
    if (lo < 0).any() or (hi > L).any() or (hi <= lo).any():
        raise ParameterError(f"{where}: need 0 <= lo < hi <= domain {params.domain}, got lo={lo.tolist()}, hi={hi.tolist()}")
    counts = np.floor((hi - lo) / s + 1e-9).astype(int)
    if (counts < 1).any():
        raise ParameterError(f"{where}: spacing {s} is larger than the block {(hi - lo).tolist()}")
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * s for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid += rng.uniform(-jitter, jitter, grid.shape) * s
    grid = np.clip(grid, 0.0, L)
    if "settled" in block:     # the same particles after settling (glsph/data, scripts/settle_dambreak.py)
        path = DATA / str(block["settled"])
        settled = np.load(path)["position"].astype(np.float64) if path.is_file() else None
        if settled is None or settled.shape != grid.shape:
            raise ParameterError(f"{where}: settled state {path.name} is missing or not {len(grid)} particles")
        grid = np.clip(settled, 0.0, L)
    return grid, np.tile(v, (len(grid), 1))


def _emitter_particles(emitter, params, rng):
    _check_keys("[emitter]", emitter, _EMITTER_KEYS)
    c = np.array(_vector("emitter.center", emitter.get("center")))
    r = float(_number("emitter.radius", emitter.get("radius"), lo=1e-6))
    v = np.array(_vector("emitter.velocity", emitter.get("velocity")))
    s = float(_number("emitter.spacing", emitter.get("spacing"), lo=1e-6))
    count = int(_number("emitter.count", emitter.get("count"), 1, 10_000_000, integer=True))
    jitter = float(_number("emitter.jitter", emitter.get("jitter", 0.0), 0.0, 0.5))
    start = float(_number("emitter.start", emitter.get("start", 0.0), 0.0))
    speed = float(np.linalg.norm(v))
    if speed <= 0:
        raise ParameterError("emitter.velocity must be non-zero: layers leave the nozzle one spacing apart")
    # a disc of lattice points across the jet, layers one spacing apart in time
    axis = v / speed
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    k = int(math.floor(r / s))
    disc = [(i * s, j * s) for i in range(-k, k + 1) for j in range(-k, k + 1) if (i * i + j * j) * s * s <= r * r]
    disc = np.array(disc)
    layers = math.ceil(count / len(disc))
    offsets = np.tile(disc, (layers, 1))[:count]
    layer = np.repeat(np.arange(layers), len(disc))[:count]
    pos = c + offsets[:, :1] * e1 + offsets[:, 1:] * e2
    pos += rng.uniform(-jitter, jitter, pos.shape) * s
    L = np.array(params.domain)
    if (pos < 0).any() or (pos > L).any():
        raise ParameterError(f"emitter nozzle (center {c.tolist()}, radius {r}) reaches outside the domain {params.domain}")
    # emit each layer in the middle of the step that reaches its time, so float32
    # rounding of the time cannot move a layer to a neighbouring step
    t = start + layer * (s / speed)
    step_index = np.maximum(np.ceil(t / params.dt - 1e-9), 1.0)
    emit_time = (step_index - 0.5) * params.dt
    return pos, np.tile(v, (count, 1)), emit_time


def _obstacles(entries):
    out = []
    for o, entry in enumerate(entries):
        where = f"[[obstacle]] {o + 1}"
        kind = entry.get("type") if isinstance(entry, dict) else None
        if kind == "cup":
            _check_keys(where, entry, {"type", "center", "r_in", "r_out", "height", "base", "floor"})
            kw = {k: entry[k] for k in ("r_in", "r_out", "height", "base", "floor") if k in entry}
            for k, value in kw.items():
                _number(f"{where} {k}", value)
            out.extend(cup(center=tuple(_vector(f"{where} center", entry.get("center", [0.5, 0.5]), 2)), **kw))
        elif kind == "annulus":
            _check_keys(where, entry, {"type", "center", "r_in", "r_out", "y0", "y1"})
            out.append(Annulus(tuple(_vector(f"{where} center", entry.get("center"), 2)),
                               *(_number(f"{where} {k}", entry.get(k)) for k in ("r_in", "r_out", "y0", "y1"))))
        else:
            raise ParameterError(f"{where}: type must be \"cup\" or \"annulus\", got {kind!r}")
    return tuple(out)


# ---- TOML writing (the stdlib reads TOML but does not write it) ----

def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def _dump_toml(spec: dict) -> str:
    lines = [f"{k} = {_toml_value(v)}" for k, v in spec.items() if not isinstance(v, (dict, list))]
    for k, v in spec.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
        elif isinstance(v, list):
            for item in v:
                lines.append(f"\n[[{k}]]")
                lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in item.items())
    return "\n".join(lines) + "\n"
