"""What a pass declares: the fields it reads and writes, its GLSL pair, its twin.

The step (glsph/passes/step.py) lists the passes; read_fields, the dump, the
tests' oracle map and the benchmark's per-pass timing all come from these
declarations instead of lists of their own.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..model import params


@dataclass(frozen=True)
class Field:
    """A quantity a pass writes: a grid field in a slice atlas, or one value per particle."""
    name: str
    components: tuple          # what each channel holds, e.g. ("F.x", "F.y", "F.z", "F.w")
    layout: str                # "slices" (CONVENTIONS.md's atlas; the atlas says if packed) or "particles"
    atlas: str                 # the Pipeline attribute that holds it
    twin: str                  # the float64 twin in glsph.reference.oracle


@dataclass(frozen=True)
class Pass:
    name: str
    vertex: str
    fragment: str
    reads: tuple               # field names (and "state": the particle textures)
    writes: tuple
    run: object                # run(pipe): bind, set per-draw uniforms, draw
    twin: str | None = None    # its float64 twin: a function of glsph.reference.oracle


FIELDS = {f.name: f for f in (
    Field("density", ("D",), "slices", "density_atlas", "density"),
    Field("rho", ("rho_j",), "particles", "rho_texture", "particle_density"),
    Field("color", ("n.x", "n.y", "n.z", "lapl c"), "slices", "color_atlas", "color"),
    Field("force", ("F.x", "F.y", "F.z", "F.w"), "slices", "force_atlas", "force"),
    Field("pressure_weights", ("A.x", "A.y", "A.z", "0"), "slices", "weight_atlas", "pressure_weights"),
    Field("solid", ("S.x", "S.y", "S.z", "0"), "slices", "solid_atlas", "solid"),
)}


@dataclass(frozen=True)
class Scheme:
    """How the step computes the same model. "glsph" is the pipeline; "paper" is Kolb &
    Cuntz's scheme as published, kept to be measured against: one density slice per
    channel, sprites of the kernel's full size, every slice group drawn, every cell
    shaded, and the pressure force with p(x_c) at the cell (CONVENTIONS.md)."""
    name: str
    packed_density: bool       # four density slices per texel: 16 slices per draw
    sized_sprites: bool        # sprite = the kernel's cut with the group's nearest slice
    cull_empty_slabs: bool     # later passes skip slice groups the density pass left empty
    mask_cells: bool           # colour and force only at cells the particles will sample
    split_pressure: bool       # p_i at the particle: the force pass reads no density

    def defines(self) -> dict:
        flags = {"PACKED_DENSITY": self.packed_density, "SIZED_SPRITES": self.sized_sprites,
                 "MASK_CELLS": self.mask_cells, "SPLIT_PRESSURE": self.split_pressure}
        return {k: True for k, on in flags.items() if on}


SCHEMES = {s.name: s for s in (Scheme("glsph", True, True, True, True, True),
                               Scheme("paper", False, False, False, False, False))}
assert tuple(SCHEMES) == params.SCHEMES
