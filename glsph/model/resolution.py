"""Resolution from physics: h from the particle spacing, the grid from h.

A scene states its liquid's spacing s (the lattice it starts on, or its mass:
s = (m / rho_0)^(1/3)); the kernel radius, the grid and the step follow unless
the scene gives them:

    h    = H_PER_SPACING s                Müller's model is a liquid here: it holds a column at
                                          rest with a few per cent of its particles paired, where
                                          the paper's 6.25 spacings pair most of them
    dx  ~= h / CELLS_PER_H                the grid resolves the kernel's pressure gradient; each
                                          axis a multiple of 4 cells, cubic cells
    dt   = the stability bound            (glsph/sim/timestep.py, with the start's speeds)

From pairing_onset(repulsion) spacings per h the model pairs its particles: a run
there warns (docs/scenes.md, "Where particles pair").
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError
from .kernels import kernel_constants, w_of

H_PER_SPACING = 2.4
# On the liquid pool that the direct sums settled, the GPU's force is 0.089 g RMS from theirs at
# 6.4 cells per h, 0.033 g at 8 and 0.004 g at 12.8 by the six-point stencil (Catmull-Rom: 0.27,
# 0.12, 0.02; docs/accuracy.md); 8 cells per h doubles the step (the cup at 80^3 against 64^3:
# 2.0x), and the main job's 3 minutes with it.
CELLS_PER_H = 6.4
# h / s from which a column at rest pairs (scripts/regime.py). With Müller's pair force: none of
# its particles at 2.0 and 2.4 spacings, 7.8% at 3 within 0.2 s, GPU and direct sums alike, 25%
# at 4. With the default short-range part (repulsion 1e-4, --repulsion 1e-4): 0.8% on the GPU
# and none by the direct sums at 3 and 3.5, 22% and 6.2% at 4; less of it is taken as none.
PAIRING_ONSET = 3.0
PAIRING_ONSET_REPULSION = (1e-4, 4.0)       # (repulsion at least, onset)
# Grids tried above the nearest one before a domain counts as having no cubic grid near h
_MAX_TRIES = 64


def spacing_of(mass: float, rest_density: float) -> float:
    """The lattice spacing at which particles of this mass sit at the rest density."""
    return (mass / rest_density) ** (1.0 / 3.0)


def lattice_reading(spacing: float, h: float, kernel: str) -> float:
    """What a cubic lattice of this spacing reads inside, over rest_density, at mass
    rest_density spacing^3: sum_j spacing^3 W(|x_j|) (Wendland C2 at 2.4 spacings: 1.017)."""
    if h > 8 * spacing:
        return 1.0                      # many neighbours: the sum is the integral, 1, to 1e-4
    reach = math.ceil(h / spacing)
    axis = np.arange(-reach, reach + 1) * spacing
    r = np.sqrt(sum(c * c for c in np.meshgrid(axis, axis, axis, indexing="ij")))
    return float(spacing ** 3 * w_of(kernel, kernel_constants(h), r).sum())


def lattice_mass(rest_density: float, spacing: float, h: float, kernel: str) -> float:
    """The particle mass at which a lattice of this spacing reads rest_density inside, so
    that a liquid started on it is at rest but for its surface and its weight."""
    return rest_density * spacing ** 3 / lattice_reading(spacing, h, kernel)


def h_from_spacing(spacing: float) -> float:
    return H_PER_SPACING * spacing


def grid_from_h(domain, h: float, cells_per_h: float = CELLS_PER_H) -> tuple:
    """The coarsest grid of cubic cells no larger than h / cells_per_h with every axis a
    multiple of 4 cells that tiles `domain` exactly; a ParameterError naming the domain
    when no such grid lies within a few dozen refinements (then give grid instead)."""
    domain = [float(L) for L in domain]
    small = min(domain)
    first = 4 * math.ceil(small / (4.0 * h / cells_per_h) - 1e-9)
    for n in range(first, first + 4 * _MAX_TRIES, 4):
        dx = small / n
        cells = [L / dx for L in domain]
        grid = [round(c) for c in cells]
        if all(g % 4 == 0 and abs(g - c) < 1e-6 * c for g, c in zip(grid, cells)):
            if max(grid) > 1024:
                break
            return tuple(grid)
    raise ParameterError(
        f"domain {tuple(domain)}: no grid of cubic cells about h / {cells_per_h:g} = {h / cells_per_h:.4g} "
        f"with every axis a multiple of 4 cells up to 1024; give grid (or n) explicitly", key="grid")


def pairing_onset(repulsion: float = 0.0) -> float:
    """h / s from which the model pairs, for its short-range part (Params.repulsion)."""
    least, onset = PAIRING_ONSET_REPULSION
    return onset if repulsion >= least * (1 - 1e-9) else PAIRING_ONSET


def pairing_warning(h: float, spacing: float, repulsion: float = 0.0) -> str | None:
    """The regime warning for a kernel this many spacings wide, or None below the onset."""
    ratio, onset = h / spacing, pairing_onset(repulsion)
    if ratio < onset * (1 - 1e-9):
        return None
    return (f"h = {h:g} is {ratio:.2f} particle spacings (s = {spacing:.4g}): from {onset:g} spacings "
            f"Müller's model pairs its particles (the liquid beads and churns; docs/scenes.md, "
            f"\"Where particles pair\"); h = {H_PER_SPACING:g} s = {h_from_spacing(spacing):.4g} is a liquid")


# Water's kinematic viscosity at 20 C, m^2/s: the yardstick a scene's viscosity is read against
WATER_NU = 1.0e-6


def describe(params) -> list:
    """A scene's resolution and viscosity in the terms a user chooses them by."""
    s = spacing_of(params.mass, params.rest_density)
    nu = params.viscosity / params.rest_density
    lines = [f"spacing (m / rho_0)^(1/3): {s:.4g}",
             f"h: {params.h:.4g} = {params.h / s:.3g} spacings = {params.h / params.dx:.3g} cells "
             f"(default {H_PER_SPACING:g} spacings, {CELLS_PER_H:g} cells)",
             f"dt: {params.dt:.3g}"]
    water = f" = {nu / WATER_NU:.3g} x water's {WATER_NU:g} m^2/s" if nu > 0 else ""
    lines.append(f"viscosity: mu = {params.viscosity:.3g}, nu = mu / rho_0 = {nu:.3g}{water}")
    warning = pairing_warning(params.h, s)
    if warning:
        lines.append(f"warning: {warning}")
    return lines
