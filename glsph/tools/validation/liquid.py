"""5. Is it a liquid? What a user sees of the model, per built-in scene.

A scene runs to its end on the GPU, or by the float64 direct sums
(glsph.reference.baseline, emission and obstacles as on the GPU), and is read
at the end and over its last second:

- paired: the fraction of particles with another within half a spacing
  (rest.paired): a liquid's pressure keeps it near 0, Müller's model at the
  paper's 6.25 spacings per h stacks most of them in pairs;
- the kinetic energy per mass at the end, in g H (H the liquid's height: the
  99th percentile of y at the end, above the lowest particle);
- the fastest particle over the last second, in sqrt(2 g H) (a liquid at rest
  stays far under it; one that throws drops reaches it);
- the top's drift: the 99th percentile of y at the end against the start
  (scenes with a block), a pool that sinks or swells;
- the stand-off from the walls in spacings: the box's faces (rest.stand_off)
  and, for a cup, its inner wall and base (rest.cup_stand_off);
- ms per step and wall-clock seconds per simulated second;
- and what the paired particles have that the others lack (rest.pairing_cause):
  how many are under rest density, where the clamped pressure is 0, and how
  many neighbours they have within h (`cause_table`).
"""
from __future__ import annotations

import time

import numpy as np

from ...model.resolution import spacing_of
from ...sim.scenes import build_scene, load_scene
from ..accuracy import direct_step
from .rest import cup_stand_off, kinetic_energy, paired, pairing_cause, stand_off

METHODS = ("gpu", "direct")


class _Direct:
    """A scene stepped by the direct sums, emission included, behind the Simulation calls used here."""

    def __init__(self, scene):
        from ...model.walls import wall_field
        self.scene, self.params = scene, scene.params
        self.x = np.array(scene.position, np.float64)
        self.v = np.array(scene.velocity, np.float64)
        self.alive = np.array(scene.alive, bool)
        self.rho = np.zeros(len(self.x))
        self.walls = wall_field(self.params, scene.obstacles) if self.params.walls else None
        self.time, self.steps_done = 0.0, 0

    def step(self, steps):
        for _ in range(steps):
            self.x, self.v, self.alive, self.rho = direct_step(self.scene, self.x, self.v, self.alive, self.time,
                                                               self.walls)
            self.time += self.params.dt
            self.steps_done += 1

    def read_particles(self):
        return {"position": self.x, "velocity": self.v, "density": self.rho, "alive": self.alive}

    def release(self):
        pass


def _runner(scene, method):
    if method == "gpu":
        import warnings
        from ...sim.simulation import Simulation
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # the regime's warning is what the table shows
            return Simulation.from_scene(scene)
    if method == "direct":
        return _Direct(scene)
    raise ValueError(f"method = {method!r} must be one of {METHODS}")


def measure(name, t_end, method="gpu", every=0.05, log=None, **overrides) -> dict:
    """Run scene `name` (built-in, TOML, or a scene description as glsph.sim.builtin's) to
    t_end and read it as the module says."""
    scene = build_scene(name, **overrides) if isinstance(name, dict) else load_scene(name, **overrides)
    p = scene.params
    s = spacing_of(p.mass, p.rest_density)
    g = float(np.linalg.norm(p.gravity)) or 9.80665
    y_start = (float(np.percentile(scene.position[scene.alive, 1], 99))
               if scene.emit_time is None else float("nan"))
    sim = _runner(scene, method)
    chunk = max(1, int(round(every / p.dt)))
    speeds, seconds = [], 0.0
    try:
        while sim.time < t_end - 1e-9:
            start = time.perf_counter()
            sim.step(min(chunk, max(1, int(round((t_end - sim.time) / p.dt)))))
            seconds += time.perf_counter() - start
            st = sim.read_particles()
            v = np.asarray(st["velocity"])[st["alive"]]
            speeds.append((sim.time, float(np.linalg.norm(v, axis=1).max()) if len(v) else 0.0))
            if log:
                log(f"  {scene.name} ({method}): t = {sim.time:.2f} / {t_end:g} s, {seconds:.0f} s")
        st = {k: np.asarray(v) for k, v in sim.read_particles().items()}
        steps = sim.steps_done
    finally:
        sim.release()
    alive = st["alive"].astype(bool)
    y = st["position"][alive, 1]
    height = float(np.percentile(y, 99) - y.min()) if alive.any() else float("nan")
    t, vmax = np.array(speeds).T
    last = t >= t_end - 1.0 - 1e-9
    out = {"scene": scene.name, "method": method, "t_end": t_end, "count": int(alive.sum()),
           "spacings_per_h": p.h / s, "cells_per_h": p.h / p.dx, "grid": tuple(p.grid), "dt": p.dt,
           "nu": p.viscosity / p.rest_density,
           "paired": paired(st["position"], alive, s),
           "kinetic_gH": kinetic_energy(st["velocity"], alive) / (g * height),
           "fastest": float(vmax[last].max() / np.sqrt(2 * g * height)),
           "top_drift": float(np.percentile(y, 99) / y_start - 1.0) if np.isfinite(y_start) else float("nan"),
           "stand_off": stand_off(st["position"], alive, p, s),
           "pairing": pairing_cause(st["position"], alive, st["density"], p, s),
           "ms_per_step": 1e3 * seconds / max(steps, 1), "seconds_per_second": seconds / t_end}
    if len(scene.obstacles) == 2:           # a cup: its wall and base (obstacles.cup)
        out["cup"] = cup_stand_off(st["position"], alive, st["density"], p.rest_density, *scene.obstacles, s)
        out["left_cup"] = left_cup(st["position"], alive, scene.obstacles[0])
    return out


def left_cup(position, alive, wall) -> float:
    """The fraction of the liquid outside a cup's wall (r > r_out): over the rim, on the floor."""
    x = np.asarray(position)[np.asarray(alive, bool)]
    return float(np.mean(np.hypot(x[:, 0] - wall.center[0], x[:, 2] - wall.center[1]) > wall.r_out)) if len(x) else 0.0


# A ring standing through the tank's pool, 0.06 thick (3.2 cells at 32^3) like the cup's wall
RING = {"center": (0.3, 0.3), "r_in": 0.14, "r_out": 0.2}


def ring_in_tank(t_end=1.5, method="gpu", every=0.25, log=None) -> list:
    """The tank with a ring standing through its pool (RING, floor to ceiling), the particles
    within 0.02 of the ring's solid left out: does an obstacle's wall field keep the liquid's
    energy? Returns one row per `every` seconds: t, kinetic energy per mass (J/kg), the
    fastest particle (m/s), the top (99th percentile of y) and the fraction paired."""
    import dataclasses
    from ...model.obstacles import Annulus
    scene = load_scene("tank")
    p = scene.params
    ring = Annulus(RING["center"], RING["r_in"], RING["r_out"], 0.0, p.domain[1])
    r = np.hypot(scene.position[:, 0] - ring.center[0], scene.position[:, 2] - ring.center[1])
    keep = (r < ring.r_in - 0.02) | (r > ring.r_out + 0.02)
    scene = dataclasses.replace(scene, name="tank with a ring", position=scene.position[keep],
                                velocity=scene.velocity[keep], alive=scene.alive[keep], obstacles=(ring,))
    s = spacing_of(p.mass, p.rest_density)
    sim, rows = _runner(scene, method), []
    try:
        while sim.time < t_end - 1e-9:
            sim.step(max(1, int(round(every / p.dt))))
            st = {k: np.asarray(v) for k, v in sim.read_particles().items()}
            alive = st["alive"].astype(bool)
            v = st["velocity"][alive]
            rows.append({"t": sim.time, "kinetic": kinetic_energy(st["velocity"], alive),
                         "fastest": float(np.linalg.norm(v, axis=1).max()),
                         "top": float(np.percentile(st["position"][alive, 1], 99)),
                         "paired": paired(st["position"], alive, s)})
            if log:
                log(f"  {scene.name} ({method}): t = {sim.time:.2f} / {t_end:g} s")
    finally:
        sim.release()
    return rows


COLUMNS = (("paired", "{:.1%}"), ("kinetic_gH", "{:.2g}"), ("fastest", "{:.3f}"), ("top_drift", "{:+.2%}"),
           ("ms_per_step", "{:.1f}"), ("seconds_per_second", "{:.0f}"))


def _cell(fmt, value) -> str:
    """A number, or "-" where there is none (no start to drift from, no particle by a wall)."""
    return "-" if isinstance(value, float) and np.isnan(value) else fmt.format(value)


def table(rows) -> list:
    """Markdown lines: one row per measured run."""
    head = ["scene", "method", "t (s)", "N", "h / s", "cells / h", "nu (m^2/s)", "paired", "KE (g H)",
            "fastest, last s (sqrt(2 g H))", "top drift", "stand-off x / z / floor (s)", "cup wall / base (s)",
            "left the cup", "ms / step", "s / simulated s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        so = r["stand_off"]
        cup = r.get("cup")
        cells = [r["scene"], r["method"], f"{r['t_end']:g}", str(r["count"]), f"{r['spacings_per_h']:.2f}",
                 f"{r['cells_per_h']:.1f}", f"{r['nu']:.2g}"]
        cells += [_cell(fmt, r[k]) for k, fmt in COLUMNS[:4]]
        cells += [" / ".join(_cell("{:.2f}", so[k]) for k in ("x", "z", "floor")),
                  f"{cup['wall']:.2f} / {cup['base']:.2f}" if cup else "-"]
        cells += [f"{r['left_cup']:.1%}" if "left_cup" in r else "-"]
        cells += [_cell(fmt, r[k]) for k, fmt in COLUMNS[4:]]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def cause_table(rows) -> list:
    """Markdown lines: per run, the paired particles against the others (rest.pairing_cause)."""
    head = ["scene", "method", "t (s)", "paired", "of them within s / 4", "under rho_0: paired / others",
            "median rho / rho_0: paired / others", "median neighbours within h: paired / others"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        c = r["pairing"]
        a, b = c["of_paired"], c["of_others"]
        cells = [r["scene"], r["method"], f"{r['t_end']:g}", f"{c['paired']:.1%}", _cell("{:.0%}", c["stacked"]),
                 f"{_cell('{:.0%}', a['under_rest'])} / {_cell('{:.0%}', b['under_rest'])}",
                 f"{_cell('{:.3f}', a['rho'])} / {_cell('{:.3f}', b['rho'])}",
                 f"{_cell('{:.0f}', a['neighbours'])} / {_cell('{:.0f}', b['neighbours'])}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines
