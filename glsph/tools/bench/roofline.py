"""The step's roofline on this machine: each pass's work counted, this machine's throughput for
the same formats and blend state measured, and each pass's fraction of its limit.

Work per pass and step (counted on the GPU, not modelled): fragments kept (samples-passed
queries: the density pass's own per-draw queries, one query around every other pass), texels
blended (kept fragments x the pass's RGBA32F attachments), texels cleared (the atlas at every
attachment), draws (one per slice group), and for the full-screen passes the texture taps
(particles x taps per particle, from the sampling stencil and the fields the shader samples).

Throughput (`micro`), on framebuffers of the pass's own size and format, additive blending
(ONE, ONE) as the splats use: point sprites of a trivial shader into 1, 4 and 8 attachments
(texels blended per second, fragments counted by a query), clears, texelFetch taps of an
RGBA32F texture from one fragment per particle, and the cost of an empty draw.

The limit of a pass is the sum of its work over the throughputs (on llvmpipe every resource is
the same CPU cores, so the times add), and its fraction is limit / measured (fenced wall clock,
glsph.tools.bench.timing): 1 is the pass doing nothing but the blends, clears, taps and draws
that its counts say; what is left is shading (the kernels' arithmetic, discarded fragments).
"""
from __future__ import annotations

import statistics
import time

import moderngl
import numpy as np

from ...gpu.context import park_framebuffer
from .timing import _per_pass

_VERT = """#version 430 core
uniform vec2 u_size;
uniform float u_point;
void main() {
    // points spread over the target by a hash of their id, like particles over a tile
    uint k = uint(gl_VertexID) * 2654435761u;
    vec2 p = vec2(float(k & 0xffffu), float((k >> 16) & 0xffffu)) / 65535.0;
    gl_Position = vec4(p * 2.0 - 1.0, 0.5, 1.0);
    gl_PointSize = u_point;
}
"""
_FRAG = """#version 430 core
layout(location = 0) out vec4 o0; layout(location = 1) out vec4 o1; layout(location = 2) out vec4 o2;
layout(location = 3) out vec4 o3; layout(location = 4) out vec4 o4; layout(location = 5) out vec4 o5;
layout(location = 6) out vec4 o6; layout(location = 7) out vec4 o7;
void main() {
    vec4 c = vec4(gl_FragCoord.xy, 1.0, 0.0);
    o0 = c; o1 = c; o2 = c; o3 = c; o4 = c; o5 = c; o6 = c; o7 = c;
}
"""
_FULL_VERT = """#version 430 core
void main() { gl_Position = vec4(vec2(gl_VertexID == 1, gl_VertexID == 2) * 4.0 - 1.0, 0.0, 1.0); }
"""
_TAP_FRAG = """#version 430 core
uniform sampler2D u_field;
uniform int u_taps;
uniform ivec2 u_size;
out vec4 o;
void main() {
    // a 4 x 4 x 4 stencil's worth of taps around a particle's cell: neighbouring texels
    uint k = uint(gl_FragCoord.x) * 2654435761u + uint(gl_FragCoord.y) * 40503u;
    ivec2 base = ivec2(int(k % uint(u_size.x - 8)), int((k >> 8) % uint(u_size.y - 8)));
    vec4 s = vec4(0.0);
    for (int t = 0; t < u_taps; ++t)
        s += texelFetch(u_field, base + ivec2(t & 3, (t >> 2) & 7), 0);
    o = s;
}
"""


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


def micro(ctx, size, particles=(64, 64), repeats=5, point=24.0, points=4000) -> dict:
    """This machine's throughput for the step's formats at atlas `size` (w, h):
    'blend_k' texels blended per second into k RGBA32F attachments (k = 1, 4, 8), 'clear_8'
    texels cleared per second (8 attachments), 'tap' texelFetch per second, 'draw_s' seconds per
    draw of one point."""
    out = {}
    textures = [ctx.texture(size, 4, dtype="f4") for _ in range(8)]
    prog = ctx.program(vertex_shader=_VERT, fragment_shader=_FRAG)
    prog["u_point"].value = point
    vao = ctx.vertex_array(prog, [])
    try:
        for k in (1, 4, 7, 8):
            fbo = ctx.framebuffer(color_attachments=textures[:k])
            fbo.use()
            ctx.viewport = (0, 0) + tuple(size)
            ctx.enable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
            ctx.blend_func = moderngl.ONE, moderngl.ONE
            query = ctx.query(samples=True)
            with query:
                vao.render(moderngl.POINTS, vertices=points)
            ctx.finish()
            frags = query.samples

            def draw():
                vao.render(moderngl.POINTS, vertices=points)
                ctx.finish()
            out[f"blend_{k}"] = frags * k / (_median_ms(draw, repeats) / 1e3)
            if k == 8:
                def clear():
                    fbo.clear(0.0, 0.0, 0.0, 0.0)
                    ctx.finish()
                out["clear_8"] = size[0] * size[1] * 8 / (_median_ms(clear, repeats) / 1e3)

                def draws():
                    for _ in range(200):
                        vao.render(moderngl.POINTS, vertices=1)
                    ctx.finish()
                out["draw_s"] = _median_ms(draws, repeats) / 1e3 / 200
            ctx.disable(moderngl.BLEND)
            park_framebuffer(ctx)        # a bound framebuffer must not be released
            fbo.release()
        out["tap"] = _taps(ctx, textures[0], size, particles, repeats)
    finally:
        vao.release()
        prog.release()
        for t in textures:
            t.release()
    return out


def _taps(ctx, texture, size, particles, repeats, taps=128) -> float:
    target = ctx.texture(particles, 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    prog = ctx.program(vertex_shader=_FULL_VERT, fragment_shader=_TAP_FRAG)
    vao = ctx.vertex_array(prog, [])
    try:
        prog["u_taps"].value, prog["u_size"].value = taps, tuple(size)
        texture.use(location=0)
        prog["u_field"].value = 0
        fbo.use()
        ctx.viewport = (0, 0) + tuple(particles)

        def run():
            vao.render(moderngl.TRIANGLES, vertices=3)
            ctx.finish()
        run()
        return particles[0] * particles[1] * taps / (_median_ms(run, repeats) / 1e3)
    finally:
        park_framebuffer(ctx)
        vao.release()
        prog.release()
        fbo.release()
        target.release()


class FragmentCounter:
    """A pipeline observer: fragments kept per pass by a samples-passed query around it. The
    density pass records its own per-draw queries (slab culling), which cannot nest in another
    occlusion query: its count is the sum of those."""

    def __init__(self, pipe):
        self.pipe, self.ctx = pipe, pipe.ctx
        self.query, self.counts = None, {}

    def begin(self, name):
        if name != "density":
            self.query = self.ctx.query(samples=True)
            self.query.__enter__()

    def end(self, name):
        if name == "density":
            qs = self.pipe._slab_queries or []
            self.counts[name] = sum(q.samples for q in qs)
            return
        self.query.__exit__(None, None, None)
        self.counts[name] = self.query.samples
        self.query = None


def stencil_cells(params) -> int:
    return 64 if params.sampling == "cubic" else 8


def pass_work(sim) -> dict:
    """Per pass of one step: kept fragments, attachments, cleared texels, draws, taps."""
    pipe = sim.pipeline
    counter = FragmentCounter(pipe)
    pipe.observers.append(counter)
    try:
        sim.step(1)
        sim.ctx.finish()
    finally:
        pipe.observers.remove(counter)
    layout, dens = pipe.layout, pipe.density_atlas.layout
    texels = layout.size[0] * layout.size[1]
    dens_texels = dens.size[0] * dens.size[1]
    force_k = 8 if pipe.weight_atlas is not None else 4
    particles = pipe.state.width * pipe.state.height
    cells = stencil_cells(pipe.params)
    # the fields integrate samples (forces.glsl): F, and A, the walls, the solid, the colour when present
    fields = 1 + sum(a is not None for a in (pipe.weight_atlas, pipe.wall_atlas, pipe.solid_atlas, pipe.color_atlas))
    work = {
        "mask": dict(kept=counter.counts.get("mask", 0), attachments=0, cleared=texels, draws=layout.tiles, taps=0),
        "density": dict(kept=counter.counts.get("density", 0), attachments=4, cleared=4 * dens_texels,
                        draws=dens.tiles, taps=0),
        "particle_density": dict(kept=particles, attachments=0, cleared=0, draws=1, taps=particles * cells),
        "force": dict(kept=counter.counts.get("force", 0), attachments=force_k, cleared=force_k * texels,
                      draws=layout.tiles, taps=0),
        "integrate": dict(kept=particles, attachments=0, cleared=0, draws=1, taps=particles * (cells * fields + 3)),
    }
    return {name: w for name, w in work.items() if name in counter.counts or name in ("density",)}


def limit_ms(work: dict, rates: dict) -> float:
    k = work["attachments"]
    blend = work["kept"] * k / rates[f"blend_{min((1, 4, 7, 8), key=lambda a: abs(a - k))}"] if k else 0.0
    clear = work["cleared"] / rates["clear_8"]
    return 1e3 * (blend + clear + work["draws"] * rates["draw_s"] + work["taps"] / rates["tap"])


def roofline(sim, steps: int = 5, rates: dict | None = None) -> tuple:
    """(rows, rates): per pass the counts, the measured fenced ms, the limit and the fraction."""
    sim.step(2)
    x = sim.read_particles()["position"]
    pairs = cells_in_reach(x, sim.pipeline.params, 1)
    work = pass_work(sim)
    measured = _per_pass(sim, True, steps)
    if rates is None:
        pipe = sim.pipeline
        rates = micro(sim.ctx, pipe.layout.size, (pipe.state.width, pipe.state.height))
    rows = []
    for name, w in work.items():
        ms = measured.get(name)
        lim = limit_ms(w, rates)
        slices = {"density": sim.pipeline.density_atlas.layout.slices_per_tile, "force": 4}.get(name)
        rows.append(dict(name=name, **w, ms=ms, limit_ms=lim, fraction=lim / ms if ms else float("nan"),
                         evaluations=w["kept"] * slices / pairs if slices else float("nan")))
    return rows, rates


def table(label: str, rows: list) -> list:
    """Markdown lines: one row per pass."""
    md = []
    for r in rows:
        md.append(f"| {label} | {r['name']} | {r['kept']:.3g} | {r['attachments']} | {r['cleared']:.3g} | "
                  f"{r['draws']} | {r['taps']:.3g} | {_x(r['evaluations'])} | {r['ms']:.2f} | {r['limit_ms']:.2f} | "
                  f"{r['fraction']:.0%} |")
    return md


HEADER = ["| case | pass | fragments kept | RGBA32F attachments | texels cleared | draws | taps "
          "| slice evaluations / pairs within h | ms (fenced) | limit ms | of limit |", "|" + "---|" * 11]


def _x(v) -> str:
    return "" if v != v else f"{v:.2f}x"


def rates_line(rates: dict) -> str:
    ks = (1, 4, 7, 8)
    return (f"blend into {' / '.join(map(str, ks))} attachments: "
            + " / ".join(f"{rates[f'blend_{k}'] / 1e6:.0f}" for k in ks) + " M texels/s ("
            + " / ".join(f"{rates[f'blend_{k}'] / k / 1e6:.0f}" for k in ks) + " M fragments/s); "
            f"clear {rates['clear_8'] / 1e6:.0f} M texels/s; texelFetch {rates['tap'] / 1e6:.0f} M taps/s; "
            f"{rates['draw_s'] * 1e6:.2f} us per draw")


def seventh_attachment_ms(rows, rates) -> float:
    """What the force pass would save at the same fragments with 7 attachments instead of 8
    (A.w is always zero; F.xyzw + A.xyz of four slices fit in 7): the blend micro-benchmark's
    difference per fragment times the pass's kept fragments."""
    force = next(r for r in rows if r["name"] == "force")
    per_fragment = 8 / rates["blend_8"] - 7 / rates["blend_7"]
    return 1e3 * force["kept"] * per_fragment


def cells_in_reach(x, params, slices: int, chunk: int = 4096) -> int:
    """The splat fragments a pass keeps, counted on the CPU: per particle and draw of `slices`
    slices, the cells (i, j) of the tile strictly within sqrt(h^2 - dz^2) in the plane, dz the
    distance to the draw's nearest slice (CONVENTIONS.md's sized sprites); with slices = 1, the
    particle-cell pairs within h: the kernel evaluations the method cannot do without."""
    x = np.asarray(x, np.float64)[:, :3]
    fnx, fny, fnz = params.field_grid
    m, dx, h = params.field_margin, params.dx, params.h
    centre = lambda k: (k - m + 0.5) * dx                              # noqa: E731
    lo = np.arange(0, fnz, slices)
    hi = np.minimum(lo + slices - 1, fnz - 1)
    rows = np.arange(fny)
    total = 0
    for s in range(0, len(x), chunk):
        p = x[s:s + chunk]
        dz = p[:, 2:3] - np.clip(p[:, 2:3], centre(lo), centre(hi))  # (n, draws)
        reach2 = h * h - dz * dz
        dy = centre(rows)[None, :] - p[:, 1:2]                          # (n, rows)
        rem = reach2[:, :, None] - (dy * dy)[:, None, :]                # (n, draws, rows)
        half = np.sqrt(np.maximum(rem, 0.0))
        a = (p[:, 0, None, None] - half) / dx + m - 0.5                 # i strictly inside (a, b)
        b = (p[:, 0, None, None] + half) / dx + m - 0.5
        first = np.maximum(np.floor(a) + 1, 0)
        last = np.minimum(np.ceil(b) - 1, fnx - 1)
        total += int(np.where(rem > 0, np.maximum(last - first + 1, 0), 0).sum())
    return total
