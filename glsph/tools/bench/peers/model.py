"""The model every peer implements, as plain numbers taken from Params once on the CPU.

The peers compute the direct sums of glsph.reference.direct (CONVENTIONS.md): the
density W (poly6 or Wendland C2) over every particle within h, self included; p = k (rho -
rho_0) (cut at 0 with clamp_pressure); the pressure force -sum m (p_i + p_j)/(2 rho_j) grad W_p
(spiky with grad W(0) = 0, Wendland C2 or poly6); the viscosity mu sum m (v_j - v_i)/rho_j lapl
W_visc; a = (f_p + f_v)/rho_i + g; symplectic Euler and the box's collision rule. What the
peers leave out (walls, obstacles, surface tension, Verlet, emission) is refused here rather
than silently dropped, so a peer's time is always the time of the same step.
"""
from __future__ import annotations

from dataclasses import dataclass

from ....model.errors import ParameterError
from ....model.kernels import kernel_constants

DENSITY_KERNELS = {"poly6": 0, "wendland": 1}
PRESSURE_KERNELS = {"spiky": 0, "wendland": 1, "poly6": 2}


@dataclass(frozen=True)
class PeerModel:
    h: float
    mass: float
    rest_density: float
    gas_constant: float
    viscosity: float
    dt: float
    gravity: tuple
    restitution: float
    domain: tuple
    clamp: int                  # 1: p = k max(rho - rho_0, 0)
    density_kernel: int         # DENSITY_KERNELS
    pressure_kernel: int        # PRESSURE_KERNELS
    poly6: float
    poly6_grad: float
    spiky_grad: float
    visc_lapl: float
    wendland: float
    wendland_grad: float

    @property
    def cells(self) -> tuple:
        """The neighbour grid: cells of edge >= h over the box (a particle's neighbours lie in
        the 27 cells around its own)."""
        return tuple(max(1, int(L // self.h)) for L in self.domain)


def peer_model(params) -> PeerModel:
    """The numbers a peer needs; ParameterError for anything the peers do not implement."""
    unsupported = [name for name, off in (("surface_tension", params.surface_tension == 0),
                                          ("walls", not params.walls), ("repulsion", params.repulsion == 0),
                                          ("integrator", params.integrator == "symplectic_euler"),
                                          ("adaptive_dt", not params.adaptive_dt))
                   if not off]
    if unsupported:
        raise ParameterError(f"the peers implement the plain box model; not {', '.join(unsupported)}")
    kc = kernel_constants(params.h)
    return PeerModel(h=params.h, mass=params.mass, rest_density=params.rest_density,
                     gas_constant=params.gas_constant, viscosity=params.viscosity, dt=params.dt,
                     gravity=tuple(map(float, params.gravity)), restitution=params.restitution,
                     domain=tuple(map(float, params.domain)), clamp=int(params.clamp_pressure),
                     density_kernel=DENSITY_KERNELS[params.density_kernel],
                     pressure_kernel=PRESSURE_KERNELS[params.pressure_kernel],
                     poly6=kc.poly6, poly6_grad=kc.poly6_grad, spiky_grad=kc.spiky_grad,
                     visc_lapl=kc.visc_lapl, wendland=kc.wendland, wendland_grad=kc.wendland_grad)
