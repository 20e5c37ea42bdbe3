"""What a run will need, estimated before anything is allocated.

`estimate(params, count)` adds up the GPU textures the pipeline creates (the
slice atlases, the cell mask, the particle state sets), the host memory of
the static wall field (the largest host allocation, glsph/model/walls.py)
and the particle arrays, and predicts the time per step from the splatting
work: the particles' sprites and, given the start's positions, the solid
cells within h of them, which the solid pass draws. `check(est, ctx)`
refuses, with the numbers, a run that exceeds the context's texture or
point-size limits or the memory allowed: on llvmpipe the textures live in
host memory, so GPU and host bytes count against the memory available
(MemAvailable) unless `max_memory` says otherwise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..gpu.atlas import ATTACHMENTS, TileLayout
from ..model.errors import ParameterError, ResourceError
from ..model.reach import tiles
from ..model.walls import inside_owner
from ..passes.pipeline import scheme_of

FIELD_BYTES = {"float32": 4, "float16": 2}
TEXEL = 16                           # RGBA32F state and wall textures

# Time per step on llvmpipe, 2 cores, as ms = TIME_FIT . time_terms(): the fragments of the
# particles' sprites (their area times the slice groups they reach), those of the solid pass's
# sprites (one per solid cell within h of the liquid, cheaper: most of each is masked off),
# the particles, the field's cells (the full-screen passes) and a constant. Fitted by
# `python3 scripts/time_estimate.py` (2026-12-24) to ten runs of the built-in scenes, paper-cup
# at 16^3 to 64^3 among them, within 0.69-1.37x of each; the same runs on the same machine an
# hour apart differed by up to 1.7x (paper-cup at 64^3: 232 and 139 ms), so ~2x it is.
TIME_TERMS = ("particle fragments", "solid fragments", "particles", "field cells", "1")
TIME_FIT = (1.0e-5, 2.18e-6, 9.18e-3, 2.17e-5, 5.8)
# Particles the reach count looks at, at most: a denser wall is reached by a sample as by all
REACH_SAMPLE = 20000


def sprite_work(params) -> float:
    """Fragments one sprite shades: its area times the slice groups it reaches."""
    q = params.h / params.dx
    return (2 * q + 1) ** 2 * (q / 2 + 1)


def time_terms(params, count, solid_cells: int = 0) -> tuple:
    """TIME_TERMS of a step with `count` particles and `solid_cells` solid sprites."""
    work = sprite_work(params)
    return (count * work, solid_cells * work, count, math.prod(params.field_grid), 1.0)


def ms_per_step(params, count, solid_cells: int = 0) -> float:
    return sum(c * t for c, t in zip(TIME_FIT, time_terms(params, count, solid_cells)))


def reached_solid_cells(params, positions, obstacles=()) -> int:
    """The solid cells (the field's margin beyond the box's faces and the cells inside the
    obstacles) whose centres lie within h of a particle: the sprites the solid pass draws
    for this state. With the walls' continuum (wall_layers off) fewer of them have a
    pressure, so this is an upper bound there."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    if not params.solid_walls or not len(p):
        return 0
    h, dx, m = params.h, params.dx, params.field_margin
    grid, field_grid = np.asarray(params.grid), np.asarray(params.field_grid)
    near = np.any((p < h) | (p > np.asarray(params.domain) - h), axis=1)
    for ob in obstacles:
        near |= ob.contains(p, depth=-h)
    p = p[near]
    if len(p) > REACH_SAMPLE:
        p = p[np.random.default_rng(0).choice(len(p), REACH_SAMPLE, replace=False)]
    r = math.ceil(h / dx) + 1
    o = np.arange(-r, r + 1)
    offsets = np.stack(np.meshgrid(o, o, o, indexing="ij"), axis=-1).reshape(-1, 3)
    reached = []
    for chunk in np.array_split(p, max(1, len(p) // 256)):
        cells = (np.floor(chunk / dx).astype(np.int64) + m)[:, None, :] + offsets[None]
        centres = (cells - m + 0.5) * dx
        within = np.sum((centres - chunk[:, None, :]) ** 2, axis=-1) < h * h
        cells, centres = cells[within], centres[within]
        # solid as the wall field has it: beyond a face (walls.solid_cells), or held by an obstacle
        inside = np.all((cells >= m) & (cells < m + grid), axis=1)
        solid = ~inside & np.all((cells >= 0) & (cells < field_grid), axis=1)
        if obstacles:
            solid |= inside & (inside_owner(params, obstacles, centres) >= 0)
        reached.append(np.ravel_multi_index(cells[solid].T, field_grid))
    return int(len(np.unique(np.concatenate(reached)))) if reached else 0


def _atlas(grid, components, texel_bytes, pack=1):
    layout = TileLayout(grid, pack)
    return layout.size, ATTACHMENTS * layout.size[0] * layout.size[1] * components * pack * texel_bytes


def _wall_field_bytes(params) -> int:
    """Peak host memory of glsph.model.walls.wall_field: float64 arrays over the field grid
    (the box's inclusion-exclusion, the obstacles' terms) and the slab temporaries of
    its cumulative kernel tables (sub^3 points per cell of a (2m+1)^3 cube, one slab of
    x at a time). The two coefficients are fitted to the cup's measured peaks
    (tracemalloc: 34 MiB at 32^3, 103 MiB at 64^3), with 15% on top."""
    m = math.ceil(params.h / params.dx - 0.5)
    K = 2 * m + 1
    sub = max(2, math.ceil(50 * params.dx / params.h))
    slab = sub * (K * sub) ** 2
    return int(1.15 * (340 * math.prod(params.field_grid) + 240 * slab))


@dataclass
class Estimate:
    particles: int
    gpu: dict = field(default_factory=dict)       # name -> bytes
    host: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)  # name -> (width, height)
    point_size: float = 0.0
    dx: float = 0.0
    ms_per_step: float = 0.0
    solid_sprites: int = 0                        # solid cells within h of the start's particles

    @property
    def gpu_bytes(self) -> int:
        return sum(self.gpu.values())

    @property
    def host_bytes(self) -> int:
        return sum(self.host.values())

    @property
    def largest_texture(self) -> tuple:
        return max(self.textures.values(), key=max)

    def summary(self) -> str:
        w, h = self.largest_texture
        return (f"{self.particles} particles, GPU textures {size_text(self.gpu_bytes)} "
                f"(largest {w}x{h}), host {size_text(self.host_bytes)}, "
                f"sprites {self.point_size:.1f} px, about {self.ms_per_step:.3g} ms/step on llvmpipe")

    def lines(self) -> list:
        out = [f"particles: {self.particles}", f"point sprite: {self.point_size:.1f} px"]
        if self.solid_sprites:
            out.append(f"solid cells within h of the start's particles: {self.solid_sprites}")
        out += [f"texture {k}: {w}x{h}" for k, (w, h) in self.textures.items()]
        out += [f"GPU {k}: {size_text(v)}" for k, v in self.gpu.items()]
        out += [f"host {k}: {size_text(v)}" for k, v in self.host.items()]
        out += [f"GPU total: {size_text(self.gpu_bytes)}", f"host total: {size_text(self.host_bytes)}",
                f"time per step at the start (llvmpipe, 2 cores at a load of 1-2, within ~2x): "
                f"{self.ms_per_step:.3g} ms"]
        return out


def estimate(params, count: int, has_emitter: bool = False, scheme="glsph", positions=None,
             obstacles=()) -> Estimate:
    """The run's memory and time per step; `positions` (the particles alive at the start)
    and `obstacles` add the solid pass's sprites to the time."""
    p, fb, scheme = params, FIELD_BYTES.get(params.precision, 4), scheme_of(scheme)
    solid = 0 if positions is None else reached_solid_cells(p, positions, obstacles)
    est = Estimate(particles=int(count), point_size=p.point_size, dx=p.dx,
                   ms_per_step=ms_per_step(p, count, solid), solid_sprites=solid)
    pack = 4 if scheme.packed_density else 1
    grid = p.field_grid                      # the fields carry a margin beyond every face
    est.textures["density atlas"], est.gpu["density atlas"] = _atlas(grid, 1, fb, pack)
    fields = ["force"] + (["pressure weights"] if scheme.split_pressure else []) \
        + (["color"] if p.surface_tension > 0 else [])
    for name in fields:
        est.textures[f"{name} atlas"], est.gpu[f"{name} atlas"] = _atlas(grid, 4, fb)
    if scheme.mask_cells:
        est.gpu["cell mask"] = _atlas(grid, 1, 4)[1] // ATTACHMENTS
    width = max(1, math.ceil(math.sqrt(count)))
    est.textures["particle state"] = (width, math.ceil(count / width))
    sets = 3 if p.integrator == "verlet" else 2
    # position and velocity per set, rho_j (R32F) and the emission times
    est.gpu["particle state"] = sets * 2 * width * width * TEXEL + width * width * 4 * (2 if has_emitter else 1)
    if p.walls:
        est.gpu["wall field"] = _atlas(grid, 4, 4)[1] + _atlas(grid, 1, 4, pack)[1]
        est.host["wall field"] = _wall_field_bytes(p)
    if p.solid_walls:
        # the solid pass's field, and one RGBA32F source texel per solid cell of the margin
        # (an obstacle's cells add a few more)
        est.textures["solid atlas"], est.gpu["solid atlas"] = _atlas(grid, 4, fb)
        est.gpu["solid cells"] = (math.prod(grid) - math.prod(p.grid)) * TEXEL
        if scheme.cull_empty_slabs:
            # the wall reach pass: a byte per in-plane cell of each face, a depth texel per block
            n, t = max(grid), tiles(p)
            est.gpu["wall reach maps"] = 6 * n * n + 6 * t * t * 4
    est.host["particle arrays"] = count * 8 * 8 * 2     # scene and upload copies, float64
    return est


def size_text(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024


def parse_size(text) -> int:
    """'8G', '512M', '2.5GiB', '1000000' -> bytes."""
    units = {"": 1, "k": 2 ** 10, "m": 2 ** 20, "g": 2 ** 30, "t": 2 ** 40}
    t = str(text).strip().lower().removesuffix("ib").removesuffix("b")
    number, unit = (t[:-1], t[-1]) if t and t[-1] in units else (t, "")
    try:
        value = float(number) * units[unit]
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise ParameterError(f"--max-memory = {text!r}: expected a size such as 8G, 512M or 1000000 (bytes)")
    return int(value)


def host_available() -> int | None:
    """MemAvailable from /proc/meminfo (bytes), None where there is none."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def software_renderer(info: dict) -> bool:
    renderer = str(info.get("GL_RENDERER", "")).lower()
    return any(name in renderer for name in ("llvmpipe", "softpipe", "swrast"))


def check(est: Estimate, info: dict, max_memory: int | None = None):
    """Raise ResourceError, with the estimate, if the run cannot fit."""
    lo, hi = info.get("GL_POINT_SIZE_RANGE") or (1.0, 64.0)
    if est.point_size > hi:
        raise ResourceError(f"point sprites of {est.point_size:.1f} px (2h/dx + 1) exceed the context's "
                            f"largest point size {hi:g} px: h must be at most {(hi - 1) * est.dx / 2:g} at dx = {est.dx:g} "
                            f"({est.summary()})")
    limit = info.get("GL_MAX_TEXTURE_SIZE", 16384)
    for name, (w, h) in est.textures.items():
        if max(w, h) > limit:
            raise ResourceError(f"the {name} texture would be {w}x{h} texels, over the context's "
                                f"GL_MAX_TEXTURE_SIZE {limit} ({est.summary()})")
    check_memory(est, info, max_memory)


def check_memory(est: Estimate, info: dict | None, max_memory: int | None = None):
    """The memory part of check(). Without a context's info (before creating one)
    only the host bytes are known to count, so a run refused here is refused
    before the context costs its start-up."""
    shared = info is not None and software_renderer(info)
    need = est.host_bytes + (est.gpu_bytes if shared else 0)
    if max_memory is not None:
        need, allowed, what = est.host_bytes + est.gpu_bytes, max_memory, "--max-memory"
    else:
        allowed, what = host_available(), "the memory available (MemAvailable" + \
            (", which llvmpipe's textures share)" if shared else ")")
    if allowed is not None and need > allowed:
        raise ResourceError(f"this run needs about {size_text(need)}, more than {what} "
                            f"{size_text(allowed)}: {est.summary()}")
