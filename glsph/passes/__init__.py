"""The GPU passes of one step, one function each.

    mask -> density -> particle density -> [color, if surface tension] -> force -> integrate (A -> B) -> swap

A Pipeline owns the compiled shader variants, the slice atlases and the
texture-unit plan; the pass functions only bind, set the per-draw uniforms
and draw. Nothing is read back between passes.
"""
from __future__ import annotations

from contextlib import contextmanager

import moderngl
import numpy as np

from ..gpu.atlas import ATTACHMENTS, FusedAtlases, SliceAtlas, TileLayout as SliceAtlasLayout
from ..gpu.context import park_framebuffer
from ..model.errors import GlsphError
from ..model.kernels import kernel_constants
from ..model.obstacles import MAX_OBSTACLES
from ..model.params import FIELD_MARGIN
from ..gpu.shaders import build_program

GL_CLIP_DISTANCE0 = 0x3000

# Texture units, fixed once so sampler uniforms are set once per program.
UNIT_DENSITY, UNIT_FORCE, UNIT_COLOR, UNIT_VISC = 0, 4, 8, 12
UNIT_POSITION, UNIT_VELOCITY, UNIT_PREV_POSITION, UNIT_EMIT_TIME = 16, 17, 18, 19
UNIT_WEIGHT, UNIT_WALL, UNIT_BASE = 20, 24, 28
# rho_j shares the wall-density base's first unit: the base is bound only by the
# copy pass that starts the density field, which reads nothing else
UNIT_PARTICLE_DENSITY = UNIT_BASE
SAMPLER_UNITS = {
    **{f"u_density{a}": UNIT_DENSITY + a for a in range(ATTACHMENTS)},
    **{f"u_force{a}": UNIT_FORCE + a for a in range(ATTACHMENTS)},
    **{f"u_color{a}": UNIT_COLOR + a for a in range(ATTACHMENTS)},
    **{f"u_visc{a}": UNIT_VISC + a for a in range(ATTACHMENTS)},
    **{f"u_weight{a}": UNIT_WEIGHT + a for a in range(ATTACHMENTS)},
    **{f"u_wall{a}": UNIT_WALL + a for a in range(ATTACHMENTS)},
    **{f"u_base{a}": UNIT_BASE + a for a in range(ATTACHMENTS)},
    "u_position": UNIT_POSITION, "u_velocity": UNIT_VELOCITY,
    "u_prev_position": UNIT_PREV_POSITION, "u_emit_time": UNIT_EMIT_TIME,
    "u_particle_density": UNIT_PARTICLE_DENSITY,
}


def set_uniforms(program, values: dict):
    """Set the uniforms the program kept; the compiler drops unused ones."""
    for name, value in values.items():
        if name in program:
            program[name].value = value


class Pipeline:
    def __init__(self, ctx, params, state, obstacles=(), has_emitter=False, debug=False):
        self.ctx = ctx
        self.debug = debug          # check the GL error after every pass, naming it
        self.params = params
        self.state = state
        self.obstacles = tuple(obstacles)
        self.has_emitter = has_emitter
        self.cache = {}
        dtype = "f2" if params.precision == "float16" else "f4"
        linear = params.sampling == "hardware"
        grid = params.field_grid
        self.density_atlas = SliceAtlas(ctx, grid, 1, dtype, linear, "density",
                                        pack=4 if params.packed_density else 1)
        # mask_cells: a depth texture in the force/colour layout marks the cells
        # the integrate pass will read; mask() writes it, the splats test it
        self.mask = None
        if params.mask_cells:
            depth = ctx.depth_texture(SliceAtlasLayout(grid).size)
            self.mask = (depth, ctx.framebuffer(depth_attachment=depth))
        depth = self.mask[0] if self.mask else None
        self.force_atlas = SliceAtlas(ctx, grid, 4, dtype, linear, "force", depth=depth)
        # split_pressure: the force pass also writes the pressure weights A, eight
        # attachments in one draw (GL 4.5 guarantees eight draw buffers)
        self.weight_atlas = self.force_target = None
        if params.split_pressure:
            self.weight_atlas = SliceAtlas(ctx, grid, 4, dtype, linear, "pressure weights", depth=depth)
            self.force_target = FusedAtlases(ctx, [self.force_atlas, self.weight_atlas], "force+weights", depth)
        self.color_atlas = (SliceAtlas(ctx, grid, 4, dtype, linear, "color", depth=depth)
                            if self.has_surface_tension else None)
        self.masking = self.mask is not None   # read_fields() turns it off for whole fields
        # walls: the static boundary field (G, D_w, L_w), computed once on the CPU
        self.walls = self.wall_atlas = self.density_base = None
        if params.walls:
            from ..model.walls import wall_field
            self.walls = wall_field(params, self.obstacles)
            self.wall_atlas = SliceAtlas(ctx, grid, 4, "f4", linear, "wall gradient")
            self.wall_atlas.write(self.walls[..., (0, 1, 2, 4)].astype("f4"))   # G, L_w
            # the density pass starts from the walls' density, in the density layout
            self.density_base = SliceAtlas(ctx, grid, 1, "f4", False, "wall density", pack=self.density_atlas.layout.pack)
            self.density_base.write(self.walls[..., 3].astype("f4"))
        # rho_j per particle, written once per step by the particle density pass
        self.rho_texture = ctx.texture((state.width, state.height), 1, dtype="f4")
        self.rho_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.rho_fbo = ctx.framebuffer(color_attachments=[self.rho_texture])
        self.visc_atlas = None      # only evaluate() needs the viscosity part on its own
        self.fused = (FusedAtlases(ctx, [self.color_atlas, self.force_atlas], "color+force", depth)
                      if self.color_atlas is not None and params.fuse_color_force and not params.split_pressure
                      else None)   # eight draw buffers: required by context.py
        self.eval_targets = None
        self.layout = self.force_atlas.layout
        self.vao_cache = {}
        self._slab_queries = None
        self.constants = self._constants()
        # tools observe the passes through these (begin(name) / end(name) around every
        # pass of a step): the benchmark's per-pass timers
        self.observers = []

    # ---- variants and constants ----

    @property
    def has_surface_tension(self) -> bool:
        return self.params.surface_tension > 0.0

    def _common_defines(self) -> dict:
        d = {"MAX_OBSTACLES": MAX_OBSTACLES}
        if self.params.sampling == "hardware":
            d["SAMPLING_HARDWARE"] = True
        if self.params.sampling == "cubic":
            d["SAMPLING_CUBIC"] = True
        if self.params.pressure_kernel == "wendland":
            d["PRESSURE_WENDLAND"] = True
        if self.params.self_correction:
            d["SELF_CORRECTION"] = True
        if self.params.split_pressure:
            d["SPLIT_PRESSURE"] = True
        if self.params.clamp_pressure:
            d["CLAMP_PRESSURE"] = True
        if self.params.packed_density:
            d["PACKED_DENSITY"] = True
        if self.params.sized_sprites:
            d["SIZED_SPRITES"] = True
        if self.params.viscosity > 0.0:
            d["HAS_VISCOSITY"] = True
        if self.params.mask_cells:
            d["MASK_CELLS"] = True
        if self.params.walls:
            d["HAS_WALLS"] = True
            if self.params.no_slip != "none":
                d["WALL_NO_SLIP"] = True
        return d

    def _constants(self) -> dict:
        p, k = self.params, kernel_constants(self.params.h)
        values = {
            "u_h": p.h, "u_h2": p.h * p.h, "u_inv_h": 1.0 / p.h, "u_poly6": k.poly6, "u_poly6_grad": k.poly6_grad,
            "u_poly6_lapl": k.poly6_lapl, "u_spiky_grad": k.spiky_grad, "u_visc_lapl": k.visc_lapl,
            "u_wendland_grad": k.wendland_grad, "u_margin": FIELD_MARGIN,
            "u_mass": p.mass, "u_rest_density": p.rest_density, "u_gas_constant": p.gas_constant,
            "u_viscosity": p.viscosity, "u_surface_tension": p.surface_tension,
            "u_surface_threshold": p.surface_threshold, "u_gravity": p.gravity,
            "u_dx": p.dx, "u_grid": p.field_grid, "u_tile_cols": self.layout.cols,
            "u_atlas_size": tuple(float(s) for s in self.layout.size),
            "u_density_tile_cols": self.density_atlas.layout.cols,
            "u_density_atlas_size": tuple(float(s) for s in self.density_atlas.layout.size),
            "u_domain": p.domain, "u_point_size": p.point_size, "u_state_width": self.state.width,
            "u_dt": p.dt, "u_restitution": p.restitution, **SAMPLER_UNITS,
        }
        if self.obstacles:
            a = [o.as_vec4s()[0] for o in self.obstacles] + [(0.0,) * 4] * (MAX_OBSTACLES - len(self.obstacles))
            b = [o.as_vec4s()[1] for o in self.obstacles] + [(0.0,) * 4] * (MAX_OBSTACLES - len(self.obstacles))
            values.update(u_obstacle_count=len(self.obstacles), u_obstacle_a=a, u_obstacle_b=b)
        return values

    def program(self, vertex: str, fragment: str, **defines):
        key = (vertex, fragment, tuple(sorted(defines.items())))
        if key not in self.cache:
            # the scene's flags go to the programs whose files read them
            prog = build_program(self.ctx, vertex, fragment, defines, optional=self._common_defines())
            set_uniforms(prog, self.constants)   # constants once, not per draw
            self.cache[key] = prog
        return self.cache[key]

    def set_dt(self, dt: float):
        """A new time step for the integrate pass (adaptive_dt)."""
        self.constants["u_dt"] = dt
        for prog in self.cache.values():
            set_uniforms(prog, {"u_dt": dt})

    def vao(self, program):
        if id(program) not in self.vao_cache:
            self.vao_cache[id(program)] = self.ctx.vertex_array(program, [])
        return self.vao_cache[id(program)]

    def integrate_defines(self, evaluate=False) -> dict:
        d = {}
        if self.has_surface_tension:
            d["HAS_SURFACE_TENSION"] = True
        if evaluate:
            d.update(EVALUATE=True, FORCE_SPLIT=True)
            return d
        if self.obstacles:
            d["HAS_OBSTACLES"] = True
        if self.has_emitter:
            d["HAS_EMITTER"] = True
        if self.params.integrator == "verlet":
            d["INTEGRATOR_VERLET"] = True
        return d

    def release(self):
        park_framebuffer(self.ctx)
        for atlas in (self.fused, self.force_target, self.density_atlas, self.force_atlas, self.weight_atlas,
                      self.color_atlas, self.visc_atlas, self.wall_atlas, self.density_base):
            if atlas is not None:
                atlas.release()
        if self.eval_targets is not None:
            self.eval_targets[1].release()
            for tex in self.eval_targets[0]:
                tex.release()
        self.rho_fbo.release()
        self.rho_texture.release()
        self._slab_queries = None   # moderngl queries have no release; they go with the context
        for vao in self.vao_cache.values():
            vao.release()
        for prog in self.cache.values():
            prog.release()
        self.cache.clear()
        self.vao_cache.clear()

    @contextmanager
    def observed(self, name: str):
        """Run one pass between its observers' begin(name) and end(name)."""
        for observer in self.observers:
            observer.begin(name)
        try:
            yield
        finally:
            for observer in reversed(self.observers):
                observer.end(name)

    # ---- binding ----

    def bind_state(self, state_set, previous=None):
        state_set.position.use(location=UNIT_POSITION)
        state_set.velocity.use(location=UNIT_VELOCITY)
        if previous is not None:
            previous.position.use(location=UNIT_PREV_POSITION)
        if self.state.emit_time is not None:
            self.state.emit_time.use(location=UNIT_EMIT_TIME)

    def bind_density(self):
        """The density field as the later passes read it (with the walls, if any),
        and rho_j of the particle density pass."""
        self.density_atlas.bind(UNIT_DENSITY)
        self.rho_texture.use(location=UNIT_PARTICLE_DENSITY)
        if self.wall_atlas is not None:
            self.wall_atlas.bind(UNIT_WALL)

    def bind_fields(self):
        self.bind_density()
        self.force_atlas.bind(UNIT_FORCE)
        if self.weight_atlas is not None:
            self.weight_atlas.bind(UNIT_WEIGHT)
        if self.color_atlas is not None:
            self.color_atlas.bind(UNIT_COLOR)
        if self.visc_atlas is not None:
            self.visc_atlas.bind(UNIT_VISC)

    # ---- drawing ----

    def check(self, name: str):
        """In debug mode: a pending GL error fails here, naming the pass."""
        if self.debug:
            error = self.ctx.error
            if error != "GL_NO_ERROR":
                raise GlsphError(f"{error} after the {name} pass (GLSPH_DEBUG)")

    def slab_queries(self):
        """One samples-passed query per density draw, made once (cull_empty_slabs)."""
        if self._slab_queries is None:
            self._slab_queries = [self.ctx.query(samples=True) for _ in range(self.density_atlas.layout.tiles)]
        return self._slab_queries

    def splat(self, program, atlas, slabs: str | None = None):
        """One draw of all particles per slice group, additively into its slices.

        slabs="record": each draw counts its fragments in an occlusion query;
        slabs="skip": a group is drawn only if the recorded draw that covered its
        slices produced a fragment (conditional rendering: the GPU decides, no
        round trip to the CPU)."""
        ctx, layout = self.ctx, atlas.layout
        if atlas is self.density_atlas and self.density_base is not None:
            self.fill_from_base()
        else:
            atlas.clear()
        atlas.fbo.use()
        ctx.enable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.enable_direct(GL_CLIP_DISTANCE0)
        ctx.enable_direct(GL_CLIP_DISTANCE0 + 1)
        masked = self.masking and atlas is not self.density_atlas
        if masked:
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = ">="    # fragments at depth 0.5 pass where the mask wrote 0
        vao = self.vao(program)
        program["u_slices_per_group"].value = layout.slices_per_tile
        for group in range(layout.tiles):
            x0, y0 = layout.tile_origin(group)
            box = (x0, y0, layout.nx, layout.ny)
            ctx.viewport = box
            ctx.scissor = box   # guard: wide points may make fragments outside the viewport
            program["u_group"].value = group
            program["u_tile_origin"].value = (x0, y0)
            if slabs == "record":
                with self.slab_queries()[group]:
                    vao.render(moderngl.POINTS, vertices=self.state.count)
            elif slabs == "skip":
                covering = group * layout.slices_per_tile // self.density_atlas.layout.slices_per_tile
                with self.slab_queries()[covering].crender:
                    vao.render(moderngl.POINTS, vertices=self.state.count)
            else:
                vao.render(moderngl.POINTS, vertices=self.state.count)
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        ctx.disable_direct(GL_CLIP_DISTANCE0 + 1)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        ctx.depth_func = "<"         # GL's default: the renderer shares this context
        ctx.scissor = None
        self.check(f"{atlas.name} splat")

    def fill_from_base(self):
        """Density atlas := the walls' density (a copy pass instead of a clear)."""
        self.density_base.bind(UNIT_BASE)
        program = self.program("fullscreen.vert", "copy_atlas.frag")
        fbo = self.density_atlas.fbo
        fbo.use()
        self.ctx.disable(moderngl.BLEND)
        self.ctx.scissor = None
        self.ctx.viewport = (0, 0) + self.density_atlas.layout.size
        self.vao(program).render(moderngl.TRIANGLES, vertices=3)

    def mark_cells(self):
        """Write the mask: depth 0 at the 8 trilinear corners of every alive particle."""
        ctx, layout = self.ctx, self.force_atlas.layout
        depth, fbo = self.mask
        fbo.use()
        ctx.scissor = None
        fbo.clear(depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
        ctx.depth_func = "1"         # always: every marked cell gets depth 0
        ctx.enable_direct(GL_CLIP_DISTANCE0)
        program = self.program("mask.vert", "mask.frag")
        vao = self.vao(program)
        for group in range(layout.tiles):
            x0, y0 = layout.tile_origin(group)
            ctx.viewport = ctx.scissor = (x0, y0, layout.nx, layout.ny)
            program["u_group"].value = group
            vao.render(moderngl.POINTS, vertices=self.state.count)
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        ctx.disable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.scissor = None
        self.check("mask")

    def full_screen(self, program, fbo, name: str):
        """One fragment per particle texel."""
        fbo.use()
        self.ctx.disable(moderngl.BLEND)
        self.ctx.scissor = None
        self.ctx.viewport = (0, 0, self.state.width, self.state.height)
        self.vao(program).render(moderngl.TRIANGLES, vertices=3)
        self.check(name)


# ---- the passes: numpy twins of the same names live in glsph/reference/oracle.py ----

def _slabs(pipe: Pipeline, record=False):
    if not pipe.params.cull_empty_slabs:
        return None
    return "record" if record else "skip"


def density(pipe: Pipeline):
    pipe.bind_state(pipe.state.current)
    pipe.splat(pipe.program("splat.vert", "density.frag", PASS_DENSITY=True), pipe.density_atlas,
               _slabs(pipe, record=True))


def particle_density(pipe: Pipeline):
    """rho_j of every particle, once per step, into pipe.rho_texture."""
    pipe.bind_state(pipe.state.current)
    pipe.density_atlas.bind(UNIT_DENSITY)
    if pipe.wall_atlas is not None:
        pipe.wall_atlas.bind(UNIT_WALL)
    pipe.full_screen(pipe.program("fullscreen.vert", "particle_density.frag"), pipe.rho_fbo, "particle density")


def color(pipe: Pipeline):
    pipe.bind_state(pipe.state.current)
    pipe.bind_density()
    pipe.splat(pipe.program("splat.vert", "color.frag"), pipe.color_atlas, _slabs(pipe))


def force(pipe: Pipeline, part: str = "all"):
    """part: "all" (the step), or "pressure" / "viscosity" for evaluate()."""
    defines = {}
    target = pipe.force_target or pipe.force_atlas
    if part == "pressure":
        defines["FORCE_PRESSURE_ONLY"] = True
    elif part == "viscosity":
        defines["FORCE_VISCOSITY_ONLY"] = True
        if pipe.visc_atlas is None:
            pipe.visc_atlas = SliceAtlas(pipe.ctx, pipe.params.field_grid, 4, pipe.density_atlas.dtype,
                                         pipe.params.sampling == "hardware", "viscosity")
        target = pipe.visc_atlas
    pipe.bind_state(pipe.state.current)
    pipe.bind_density()
    pipe.splat(pipe.program("splat.vert", "force.frag", **defines), target, _slabs(pipe))


def color_force(pipe: Pipeline):
    """The colour and force passes in one draw per group, eight attachments."""
    pipe.bind_state(pipe.state.current)
    pipe.bind_density()
    program = pipe.program("splat.vert", "color_force.frag")
    pipe.splat(program, pipe.fused, _slabs(pipe))


def mask(pipe: Pipeline):
    """Mark the cells the integrate pass reads (mask_cells)."""
    pipe.bind_state(pipe.state.current)
    pipe.mark_cells()


def fields(pipe: Pipeline):
    """The field passes of one step, as the scene needs them."""
    todo = [mask] if pipe.masking else []
    todo += [density, particle_density]
    if pipe.fused is not None:
        todo.append(color_force)
    else:
        todo += [color, force] if pipe.has_surface_tension else [force]
    for fn in todo:
        with pipe.observed(fn.__name__):
            fn(pipe)


def integrate(pipe: Pipeline, time_after: float):
    state = pipe.state
    verlet = pipe.params.integrator == "verlet"
    target = state.following(1)
    pipe.bind_state(state.current, previous=state.previous if verlet else None)
    pipe.bind_fields()
    program = pipe.program("fullscreen.vert", "integrate.frag", **pipe.integrate_defines())
    if "u_time_after" in program:
        program["u_time_after"].value = time_after
    with pipe.observed("integrate"):
        pipe.full_screen(program, target.fbo, "integrate")
    state.advance()


def evaluate(pipe: Pipeline) -> dict:
    """Per-particle terms for the current state, as the integrate pass sees them."""
    if pipe.masking:
        mask(pipe)
    density(pipe)
    particle_density(pipe)
    if pipe.has_surface_tension:
        color(pipe)
    force(pipe, "pressure")
    force(pipe, "viscosity")
    state = pipe.state
    if pipe.eval_targets is None:
        size = (state.width, state.height)
        textures = [pipe.ctx.texture(size, 4, dtype="f4") for _ in range(4)]
        pipe.eval_targets = (textures, pipe.ctx.framebuffer(color_attachments=textures))
    textures, fbo = pipe.eval_targets
    pipe.bind_state(state.current)
    pipe.bind_fields()
    pipe.full_screen(pipe.program("fullscreen.vert", "integrate.frag", **pipe.integrate_defines(True)), fbo, "evaluate")
    rows = [np.frombuffer(t.read(), dtype=np.float32).reshape(-1, 4)[:state.count] for t in textures]
    return {
        "density": rows[0][:, 3].copy(),
        "pressure_force": rows[0][:, :3].copy(),
        "viscosity_force": rows[1][:, :3].copy(),
        "surface_force": rows[2][:, :3].copy(),
        "acceleration": rows[3][:, :3].copy(),
    }
