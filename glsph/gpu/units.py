"""The texture-unit plan: one fixed unit per sampler of every simulation program.

Sampler uniforms are set once per program from SAMPLERS, so a pass only binds its
textures to these units. A field atlas takes four consecutive units, one per
attachment. No two samplers share a unit, except where a comment says why.
"""
from .atlas import ATTACHMENTS

DENSITY, FORCE, COLOR, VISC = 0, 4, 8, 12           # field atlases (four units each)
POSITION, VELOCITY, PREV_POSITION, EMIT_TIME = 16, 17, 18, 19
WEIGHT, WALL, BASE = 20, 24, 28                      # pressure weights, wall field, wall density
# rho_j shares the wall-density base's first unit: the base is bound only by the
# copy pass that starts the density field, which reads nothing else
PARTICLE_DENSITY = BASE
PREV_VELOCITY, EXTREMES, COUNTS = 32, 33, 34          # the health check's reduction
SOLID_CELLS, SOLID, REACH_MAP = 35, 36, 40            # the solid pass's sources, its field; the reach map
# GL 4.5 guarantees 80 combined units; the busiest fragment stage reads 30 of them

_ATLASES = {"density": DENSITY, "force": FORCE, "color": COLOR, "visc": VISC, "weight": WEIGHT,
            "wall": WALL, "base": BASE, "solid": SOLID}
SAMPLERS = {
    **{f"u_{name}{a}": unit + a for name, unit in _ATLASES.items() for a in range(ATTACHMENTS)},
    "u_position": POSITION, "u_velocity": VELOCITY, "u_prev_position": PREV_POSITION,
    "u_emit_time": EMIT_TIME, "u_particle_density": PARTICLE_DENSITY,
    "u_prev_velocity": PREV_VELOCITY, "u_extremes": EXTREMES, "u_counts": COUNTS,
    "u_solid_cells": SOLID_CELLS, "u_reach_map": REACH_MAP,
}
