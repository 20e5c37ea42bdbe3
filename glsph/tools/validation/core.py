"""Running a scene on the GPU or by direct sums behind one interface; the shipped data."""
from __future__ import annotations

import time as _time
from pathlib import Path

import numpy as np

from ...reference import baseline, oracle

# Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, Figure 3, n^2 = 2
# (column of base a = 2.25 in and height 2a), as tabulated in PySPH
# (pysph/examples/db_exp_data.py):
# T = t sqrt(2 g / a), Z = z / a (surge front from the back wall).
MARTIN_MOYCE = np.array([
    (0.832, 1.217), (1.219, 1.474), (1.997, 2.292), (2.547, 2.995), (3.345, 4.134),
    (4.034, 4.944), (4.418, 5.881), (5.091, 6.980), (5.685, 7.945), (6.306, 8.966),
    (6.822, 9.986), (7.439, 10.963), (8.031, 11.977), (8.633, 13.005), (9.237, 13.970)])

# Another particle method on the same collapse: Koshizuka & Oka (1996), Nucl. Sci. Eng.
# 123, 421-434, their MPS (moving particle semi-implicit, incompressible) surge front, as
# tabulated in PySPH (pysph/examples/db_exp_data.py), in the same T and Z. A model's
# front, not a measurement: where glsph follows it and both lead the data, the lead is
# the particle models', not glsph's.
KOSHIZUKA_OKA_MPS = np.array([
    (0.000, 1.002), (0.227, 1.019), (0.416, 1.091), (0.591, 1.205), (0.778, 1.351), (0.958, 1.512),
    (1.095, 1.637), (1.226, 1.771), (1.381, 1.931), (1.536, 2.100), (1.684, 2.268), (1.858, 2.480),
    (2.043, 2.707), (2.278, 3.004), (2.451, 3.251), (2.604, 3.481), (2.752, 3.700), (2.943, 3.997)])

METHODS = ("gpu", "direct", "oracle")


def martin_moyce(path=None):
    """(T, Z) of the n^2 = 2 surge front: the CSV at `path` (comment lines start
    with #, then a header row T,Z) when given, else the table above."""
    if path is None:
        data = MARTIN_MOYCE
    else:
        rows = [line.split(",") for line in Path(path).read_text().splitlines()
                if line.strip() and not line.startswith("#")]
        data = np.array([[float(c) for c in row[:2]] for row in rows[1:]])
    return data[:, 0].copy(), data[:, 1].copy()


def koshizuka_oka_mps():
    """(T, Z) of Koshizuka & Oka's MPS surge front (the table above)."""
    return KOSHIZUKA_OKA_MPS[:, 0].copy(), KOSHIZUKA_OKA_MPS[:, 1].copy()


# ---------------------------------------------------------------- running

class Run:
    """One scene stepped by the GPU or by float64 direct sums, behind one interface."""

    def __init__(self, scene, method="gpu"):
        if method not in METHODS:
            raise ValueError(f"method = {method!r} must be one of {METHODS}")
        if scene.emit_time is not None:
            raise ValueError("validation runs take scenes without an emitter")
        self.scene, self.method, self.params = scene, method, scene.params
        self.sim = None
        if method == "gpu":
            from ...sim.simulation import Simulation
            self.sim = Simulation(scene.params, scene.position, scene.velocity, scene.alive,
                                  scene.obstacles, scene=scene)
        else:
            self.x = np.array(scene.position, np.float64)
            self.v = np.array(scene.velocity, np.float64)
            self.alive = np.array(scene.alive, bool)
            self.rho = np.zeros(len(self.x))
            self._time, self._steps = 0.0, 0
            # the static wall field (glsph.model.walls) is a field on the grid for the
            # direct sums too: sampled at the particles, as on the GPU
            self.walls = None
            if getattr(scene.params, "walls", False):
                from ...model.walls import wall_field
                self.walls = wall_field(scene.params, scene.obstacles)
        self.seconds = 0.0          # wall-clock time spent stepping

    @property
    def time(self):
        return self.sim.time if self.sim is not None else self._time

    @property
    def steps(self):
        return self.sim.steps_done if self.sim is not None else self._steps

    def advance(self, steps):
        start = _time.perf_counter()
        if self.sim is not None:
            self.sim.step(steps)
        else:
            for _ in range(steps):
                if self.method == "direct":
                    out = baseline.step(self.x, self.v, self.alive, self.params, self.scene.obstacles,
                                        walls=self.walls)
                else:
                    out = oracle.step(self.x, self.v, self.alive, self.params, self.scene.obstacles,
                                      direct=True, walls=self.walls)
                self.x, self.v, self.rho = out["position"], out["velocity"], out["density"]
                self._time += self.params.dt
                self._steps += 1
        self.seconds += _time.perf_counter() - start

    def damp(self, factor):
        """Multiply every velocity by `factor` (settling a start state; not a physical step)."""
        if self.sim is not None:
            pos, vel = self.sim.state.download()
            vel[:, :3] *= factor
            self.sim.state.upload_rows(pos, vel)
        else:
            self.v *= factor

    def state(self):
        """position (N, 3), velocity (N, 3), density (N,): rho_i of the last step (the
        density at the positions before it, as the GPU's velocity.w), alive (N,)."""
        if self.sim is not None:
            out = self.sim.read_particles()
            return {k: np.asarray(v, np.float64) if k != "alive" else v for k, v in out.items()}
        return {"position": self.x.copy(), "velocity": self.v.copy(), "density": self.rho.copy(),
                "alive": self.alive.copy()}

    def release(self):
        if self.sim is not None:
            self._time, self._steps = self.sim.time, self.sim.steps_done
            self.sim.release()
            self.sim = None


def _info(run, scene):
    p = scene.params
    return {"method": run.method, "count": int(scene.alive.sum()), "grid": tuple(p.grid), "dx": p.dx,
            "h": p.h, "h_over_dx": p.h / p.dx, "dt": p.dt, "gas_constant": p.gas_constant,
            "viscosity": p.viscosity, "walls": bool(getattr(p, "walls", False)),
            "self_correction": p.self_correction, "splat_filter": p.splat_filter, "sampling": p.sampling,
            "precision": p.precision,
            "steps": run.steps, "seconds": run.seconds,
            "ms_per_step": 1e3 * run.seconds / max(run.steps, 1)}


def first_density(scene, method="direct"):
    """rho_i / rho_0 of the scene's alive particles where they stand: the density of the
    first step of `method` (walls included when on)."""
    run = Run(scene, method)
    try:
        run.advance(1)
        st = run.state()
    finally:
        run.release()
    return st["density"][st["alive"]] / scene.params.rest_density


def settle(run, t_settle, tau=0.01, every=10, log=None):
    """Step `run` for t_settle with its velocities damped as exp(-t / tau) (every `every`
    steps): the lattice start's compression waves are taken out, the liquid finds the
    positions its own forces, walls included, hold at rest. Returns (position, zero velocity)."""
    return settle_stages(run, [(t_settle, tau)], every, log)


def settle_stages(run, stages, every=10, log=None):
    """`settle` through stages of (seconds, tau), one after the other: a strong damping takes
    out the start's acoustic ringing but overdamps the pool's slow modes into a creep that
    outlasts it; a lighter one after it lets them run out. `log` takes a line about every
    twentieth of the whole."""
    p = run.params
    end = run.steps
    report = max(every, sum(int(round(t / p.dt)) for t, _ in stages) // 20)
    for stage, (t_stage, tau) in enumerate(stages):
        end += int(round(t_stage / p.dt))
        factor = float(np.exp(-every * p.dt / tau))
        while run.steps < end:
            run.advance(min(every, end - run.steps))
            run.damp(factor)
            if log is not None and run.steps % report < every:
                log(f"  stage {stage + 1}/{len(stages)} (tau {tau:g} s): t = {run.steps * p.dt:.2f} s, "
                    f"{run.seconds:.0f} s of wall time")
    st = run.state()
    # float32 positions on a face may round a hair beyond it
    return np.clip(st["position"], 0.0, np.asarray(p.domain)), st["velocity"] * 0.0
