"""Pipeline: what the passes of a step share on the GPU.

It owns the compiled shader variants (one cache, the constants set once per
program), the slice atlases the scheme's passes write, the wall field and the
drawing every pass is made of: a splat of all particles per slice group into an
atlas, or one fragment per particle texel. Nothing is read back between passes.
"""
from __future__ import annotations

import math
from contextlib import contextmanager

import moderngl
import numpy as np

from ..gpu import units
from ..gpu.atlas import FusedAtlases, SliceAtlas, TileLayout
from ..gpu.context import park_framebuffer
from ..gpu.shaders import build_program, set_uniforms
from ..model.errors import GlsphError
from ..model.kernels import kernel_constants, repulsion_constants
from ..model.obstacles import MAX_OBSTACLES
from ..model.params import scheme_name
from ..model.splat_filter import SPLAT_DEGREE, splat_polynomial
from ..model.reach import block_cells, block_order, box_face, group_runs, reach_blocks, reach_map, tiles
from ..model.walls import cell_centres
from .declare import SCHEMES, Scheme

GL_CLIP_DISTANCE0 = 0x3000


def scheme_of(scheme) -> Scheme:
    return scheme if isinstance(scheme, Scheme) else SCHEMES[scheme_name(scheme)]


class Pipeline:
    def __init__(self, ctx, params, state, obstacles=(), has_emitter=False, debug=False, scheme="glsph"):
        self.ctx = ctx
        self.debug = debug          # check the GL error after every pass, naming it
        self.params = params
        self.scheme = scheme_of(scheme)
        self.state = state
        self.obstacles = tuple(obstacles)
        self.has_emitter = has_emitter
        self.cache = {}
        self.dtype = "f2" if params.precision == "float16" else "f4"
        self.linear = params.sampling == "hardware"
        self.density_atlas = self.atlas(1, "density", pack=4 if self.scheme.packed_density else 1)
        # the mask: a depth texture in the force/colour layout marks the cells the
        # integrate pass will read; the mask pass writes it, the splats test it
        self.mask = None
        if self.scheme.mask_cells:
            depth = ctx.depth_texture(TileLayout(params.field_grid).size)
            self.mask = (depth, ctx.framebuffer(depth_attachment=depth))
        self.force_atlas = self.atlas(4, "force", masked=True)
        # the force pass also writes the pressure weights A: eight attachments in one
        # draw (GL 4.5 guarantees eight draw buffers)
        self.weight_atlas = self.force_target = None
        if self.scheme.split_pressure:
            self.weight_atlas = self.atlas(4, "pressure weights", masked=True)
            self.force_target = self.fused([self.force_atlas, self.weight_atlas], "force+weights")
        self.color_atlas = self.atlas(4, "color", masked=True) if self.has_surface_tension else None
        self.masking = self.mask is not None   # read_fields() turns it off for whole fields
        self.walls = self.wall_atlas = self.density_base = None
        self.solid_atlas = self.solid_cells = None
        self.solid_ranges = None     # per slice group: (first, count, block) of the solid cells it draws
        self.solid_blocks = ()       # (face, tile u, tile v) of each block of solid cells (glsph.model.reach)
        self.reach_queries = self.reach_texture = self.block_map = self.block_fbo = None
        self.reach_map = None        # (6, n, n): where a particle can reach each face's solid cells
        if params.walls:
            self._upload_walls()
        # rho_j per particle, written once per step by the particle density pass
        self.rho_texture = ctx.texture((state.width, state.height), 1, dtype="f4")
        self.rho_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.rho_fbo = ctx.framebuffer(color_attachments=[self.rho_texture])
        self.visc_atlas = None      # only evaluate() needs the viscosity part on its own
        self.eval_targets = None
        self.layout = self.force_atlas.layout
        self.vao_cache = {}
        self._slab_queries = None
        self.constants = self._constants()
        self.flags = self._flags()
        # tools observe the passes through these (begin(name) / end(name) around every
        # pass of a step): the benchmark's per-pass timers
        self.observers = []

    # ---- resources ----

    @property
    def has_surface_tension(self) -> bool:
        return self.params.surface_tension > 0.0

    @property
    def has_solid(self) -> bool:
        """The solid cells' own pressure (wall_force = "solid"): the solid pass runs."""
        return self.params.solid_walls

    def atlas(self, components, name, pack=1, masked=False, dtype=None, linear=None):
        depth = self.mask[0] if masked and self.mask else None
        return SliceAtlas(self.ctx, self.params.field_grid, components, dtype or self.dtype,
                          self.linear if linear is None else linear, name, pack=pack, depth=depth)

    def fused(self, atlases, name):
        """One framebuffer over the attachments of several atlases of one layout."""
        return FusedAtlases(self.ctx, atlases, name, self.mask[0] if self.mask else None)

    def _upload_walls(self):
        """The static boundary field (G, D_w, L_w), computed once on the CPU."""
        from ..model.walls import wall_field
        self.walls = wall_field(self.params, self.obstacles)
        self.wall_atlas = self.atlas(4, "wall gradient", dtype="f4")
        self.wall_atlas.write(self.walls[..., (0, 1, 2, 4)].astype("f4"))   # G, L_w
        # the density pass starts from the walls' density, in the density layout
        self.density_base = self.atlas(1, "wall density", pack=self.density_atlas.layout.pack,
                                       dtype="f4", linear=False)
        self.density_base.write(self.walls[..., 3].astype("f4"))
        if self.has_solid:
            self._upload_solid_cells()

    def _upload_solid_cells(self):
        """The solid pass's sources: one texel per solid cell, (i, j, k, D_w) with D_w
        rounded as the density field stores it (solid.vert compares the two), and the
        field it writes."""
        p = self.params
        solid = self.walls[..., 5] > 0
        # a cell more than h beyond the box is out of every particle's reach: never drawn
        centres = cell_centres(p).reshape(solid.shape + (3,))
        beyond = np.linalg.norm(np.maximum(np.maximum(-centres, centres - np.asarray(p.domain)), 0.0), axis=-1)
        k, j, i = np.nonzero(solid & (beyond < p.h) & (beyond > 0))
        # the box's cells block by block, each in k order
        face = box_face(p, centres[k, j, i])
        order = block_order(p, face, np.column_stack([i, j, k]))
        k, j, i, face = k[order], j[order], i[order], face[order]
        box_cells = np.column_stack([i, j, k])
        self.solid_blocks, block = reach_blocks(p, face, box_cells)
        # then the obstacles' cells, in k order, always drawn: liquid anywhere in the box may be
        # beside an obstacle, far from every face (block len(solid_blocks): in no reach query)
        inner = np.nonzero(solid & (beyond == 0))
        inner = [a[np.argsort(inner[0], kind="stable")] for a in inner]
        k, j, i = (np.concatenate([a, b]) for a, b in zip((k, j, i), inner))
        block = np.concatenate([block, np.full(len(inner[0]), len(self.solid_blocks))])
        dw = self.walls[k, j, i, 3].astype(self.dtype).astype("f4")
        cells = np.column_stack([i, j, k, dw]).astype("f4")
        width = max(1, min(len(cells), 4096))     # a texture of at least one texel
        rows = -(-len(cells) // width)
        padded = np.zeros((width * rows, 4), "f4")
        padded[:len(cells)] = cells
        self.solid_cells = self.ctx.texture((width, rows), 4, padded.tobytes(), dtype="f4")
        self.solid_cells.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.solid_atlas = self.atlas(4, "solid", masked=True)
        layout = self.solid_atlas.layout
        self.solid_ranges = group_runs(k, block, len(self.solid_blocks), layout.slices_per_tile, layout.tiles,
                                       math.ceil(p.h / p.dx))
        # the wall reach pass's map of where each face is in reach, its block map and queries
        if self.scheme.cull_empty_slabs:
            self.reach_map = reach_map(p, face, box_cells)
            n = self.reach_map.shape[1]
            # face f's map is rows f n .. f n + n - 1, texel (u, f n + v)
            texels = np.ascontiguousarray(np.swapaxes(self.reach_map, 1, 2)).reshape(6 * n, n)
            self.reach_texture = self.ctx.texture((n, 6 * n), 1, (255 * texels).astype("u1").tobytes())
            self.reach_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            # the block map: one depth texel per block, face f's in rows f t .. f t + t - 1
            t = tiles(p)
            self.block_map = self.ctx.depth_texture((t, 6 * t))
            self.block_fbo = self.ctx.framebuffer(depth_attachment=self.block_map)
            self.reach_queries = [self.ctx.query(samples=True) for _ in self.solid_blocks]

    def viscosity_atlas(self):
        if self.visc_atlas is None:
            self.visc_atlas = self.atlas(4, "viscosity")
        return self.visc_atlas

    # ---- variants and constants ----

    def _flags(self) -> dict:
        p = self.params
        flags = {"SAMPLING_HARDWARE": p.sampling == "hardware", "SAMPLING_CUBIC": p.sampling == "cubic",
                 "SAMPLING_CUBIC6": p.sampling == "cubic6",
                 "PRESSURE_WENDLAND": p.pressure_kernel == "wendland", "PRESSURE_POLY6": p.pressure_kernel == "poly6",
                 "DENSITY_WENDLAND": p.density_kernel == "wendland", "SPLAT_FILTER": p.splat_filter,
                 "SELF_CORRECTION": p.self_correction, "CLAMP_PRESSURE": p.clamp_pressure, "HAS_REPULSION": p.repulsion > 0,
                 "HAS_VISCOSITY": p.viscosity > 0.0, "HAS_WALLS": p.walls,
                 "WALL_NO_SLIP": p.walls and p.no_slip != "none", "WALL_SKIN_FRICTION": p.walls and p.skin_friction > 0,
                 "WALL_SOLID": self.has_solid}
        return {"MAX_OBSTACLES": MAX_OBSTACLES, "SPLAT_DEGREE": SPLAT_DEGREE, **self.scheme.defines(),
                **{k: True for k, on in flags.items() if on}}

    def _constants(self) -> dict:
        p, k = self.params, kernel_constants(self.params.h)
        values = {
            "u_h": p.h, "u_h2": p.h * p.h, "u_inv_h": 1.0 / p.h, "u_poly6": k.poly6, "u_poly6_grad": k.poly6_grad,
            "u_poly6_lapl": k.poly6_lapl, "u_spiky_grad": k.spiky_grad, "u_visc_lapl": k.visc_lapl,
            "u_wendland": k.wendland, "u_wendland_grad": k.wendland_grad, "u_margin": p.field_margin,
            "u_mass": p.mass, "u_rest_density": p.rest_density, "u_gas_constant": p.gas_constant,
            "u_viscosity": p.viscosity, "u_skin_friction": p.skin_friction, "u_surface_tension": p.surface_tension,
            "u_surface_threshold": p.surface_threshold, "u_gravity": p.gravity,
            "u_dx": p.dx, "u_grid": p.field_grid, "u_tile_cols": self.layout.cols,
            "u_atlas_size": tuple(float(s) for s in self.layout.size),
            "u_density_tile_cols": self.density_atlas.layout.cols,
            "u_density_atlas_size": tuple(float(s) for s in self.density_atlas.layout.size),
            "u_domain": p.domain, "u_point_size": p.point_size, "u_state_width": self.state.width,
            "u_dt": p.dt, "u_restitution": p.restitution, **units.SAMPLERS,
        }
        if p.splat_filter:
            values.update(u_splat_cheb=splat_polynomial(p))
        if p.repulsion > 0:
            p_r, inv_ws = repulsion_constants(p)
            values.update(u_repulsion=p_r, u_inv_w_spacing=inv_ws)
        if self.has_solid:
            values.update(u_solid_width=self.solid_cells.width, u_solid_mass=p.solid_cell_mass)
        if self.reach_map is not None:
            values.update(u_reach_size=self.reach_map.shape[1], u_block_cells=block_cells(p), u_tiles=tiles(p))
        if self.obstacles:
            pad = [(0.0,) * 4] * (MAX_OBSTACLES - len(self.obstacles))
            values.update(u_obstacle_count=len(self.obstacles),
                          u_obstacle_a=[o.as_vec4s()[0] for o in self.obstacles] + pad,
                          u_obstacle_b=[o.as_vec4s()[1] for o in self.obstacles] + pad)
        return values

    def program(self, vertex: str, fragment: str, **defines):
        """The compiled variant (glsph.gpu.shaders' cache): the scene's and the scheme's
        flags go to the programs whose files read them, the constants are set once."""
        built = len(self.cache)
        prog = build_program(self.ctx, vertex, fragment, defines, self.cache, optional=self.flags)
        if len(self.cache) > built:
            set_uniforms(prog, self.constants)   # constants once, not per draw
        return prog

    def set_dt(self, dt: float):
        """A new time step for the integrate pass (adaptive_dt)."""
        self.constants["u_dt"] = dt
        for prog in self.cache.values():
            set_uniforms(prog, u_dt=dt)

    def vao(self, program):
        if id(program) not in self.vao_cache:
            self.vao_cache[id(program)] = self.ctx.vertex_array(program, [])
        return self.vao_cache[id(program)]

    def release(self):
        park_framebuffer(self.ctx)
        for atlas in (self.force_target, self.density_atlas, self.force_atlas, self.weight_atlas,
                      self.color_atlas, self.visc_atlas, self.wall_atlas, self.density_base,
                      self.solid_atlas, self.solid_cells, self.reach_texture):
            if atlas is not None:
                atlas.release()
        if self.eval_targets is not None:
            self.eval_targets[1].release()
            for tex in self.eval_targets[0]:
                tex.release()
        if self.mask is not None:
            self.mask[1].release()
            self.mask[0].release()
        self.rho_fbo.release()
        self.rho_texture.release()
        if self.block_fbo is not None:
            self.block_fbo.release()
            self.block_map.release()
        self._slab_queries = self.reach_queries = None   # queries have no release: they go with the context
        for resource in (*self.vao_cache.values(), *self.cache.values()):
            resource.release()
        self.cache.clear()
        self.vao_cache.clear()

    # ---- observing and binding ----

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

    def bind_state(self, state_set, previous=None):
        state_set.position.use(location=units.POSITION)
        state_set.velocity.use(location=units.VELOCITY)
        if previous is not None:
            previous.position.use(location=units.PREV_POSITION)
        if self.state.emit_time is not None:
            self.state.emit_time.use(location=units.EMIT_TIME)

    def bind_density(self):
        """The density field as the later passes read it (with the walls, if any),
        and rho_j of the particle density pass."""
        self.density_atlas.bind(units.DENSITY)
        self.rho_texture.use(location=units.PARTICLE_DENSITY)
        if self.wall_atlas is not None:
            self.wall_atlas.bind(units.WALL)

    def bind_fields(self):
        self.bind_density()
        for atlas, unit in ((self.force_atlas, units.FORCE), (self.weight_atlas, units.WEIGHT),
                            (self.color_atlas, units.COLOR), (self.visc_atlas, units.VISC),
                            (self.solid_atlas, units.SOLID)):
            if atlas is not None:
                atlas.bind(unit)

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

    def slabs(self, record=False):
        """How a splat uses the density draws' occlusion queries, if the scheme culls."""
        if not self.scheme.cull_empty_slabs:
            return None
        return "record" if record else "skip"

    def splat(self, program, atlas, slabs: str | None = None, ranges: list | None = None, reached=None):
        """One draw of all particles per slice group, additively into its slices; or, per
        group, one draw of each (first, count, block) of `ranges` (the solid cells), under
        reached[block] if given and block is not None.

        slabs="record": each draw counts its fragments in an occlusion query;
        slabs="skip": a group is drawn only if the recorded draw that covered its
        slices produced a fragment; reached: a block is drawn only if its query passed a
        fragment (conditional rendering: the GPU decides, no round trip to the CPU)."""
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
        if self.masking and atlas is not self.density_atlas:
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = ">="    # fragments at depth 0.5 pass where the mask wrote 0
        vao = self.vao(program)
        program["u_slices_per_group"].value = layout.slices_per_tile
        for group in range(layout.tiles):
            x0, y0 = layout.tile_origin(group)
            ctx.viewport = ctx.scissor = (x0, y0, layout.nx, layout.ny)   # wide points stay in the tile
            program["u_group"].value = group
            program["u_tile_origin"].value = (x0, y0)
            if ranges is not None:
                for first, count, block in ranges[group]:
                    if reached is None or block is None:
                        vao.render(moderngl.POINTS, vertices=count, first=first)
                        continue
                    with reached[block].crender:
                        vao.render(moderngl.POINTS, vertices=count, first=first)
                continue
            count = self.state.count
            if slabs == "record":
                with self.slab_queries()[group]:
                    vao.render(moderngl.POINTS, vertices=count)
            elif slabs == "skip":
                covering = group * layout.slices_per_tile // self.density_atlas.layout.slices_per_tile
                with self.slab_queries()[covering].crender:
                    vao.render(moderngl.POINTS, vertices=count)
            elif count:
                vao.render(moderngl.POINTS, vertices=count)
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        ctx.disable_direct(GL_CLIP_DISTANCE0 + 1)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        ctx.depth_func = "<"         # GL's default: the renderer shares this context
        ctx.scissor = None
        self.check(f"{atlas.name} splat")

    def fill_from_base(self):
        """Density atlas := the walls' density (a copy pass instead of a clear)."""
        self.density_base.bind(units.BASE)
        program = self.program("fullscreen.vert", "copy_atlas.frag")
        self.density_atlas.fbo.use()
        self.ctx.disable(moderngl.BLEND)
        self.ctx.scissor = None
        self.ctx.viewport = (0, 0) + self.density_atlas.layout.size
        self.vao(program).render(moderngl.TRIANGLES, vertices=3)

    def full_screen(self, program, fbo, name: str):
        """One fragment per particle texel."""
        fbo.use()
        self.ctx.disable(moderngl.BLEND)
        self.ctx.scissor = None
        self.ctx.viewport = (0, 0, self.state.width, self.state.height)
        self.vao(program).render(moderngl.TRIANGLES, vertices=3)
        self.check(name)
