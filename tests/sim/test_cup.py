"""The paper's cup scene (`paper-cup`), end to end on its built-in defaults: 2000 steps.

A long run (80 s on llvmpipe): marked slow, so the suite leaves it out and
`.ci/run` runs it after the suite (`python3 -m pytest -m slow`)."""
import numpy as np
import pytest

import glsph
from glsph.mesh import closed_and_oriented, enclosed_volume, surface_mesh_of


@pytest.mark.slow
def test_cup_2000_steps_ends_in_the_cup(ctx):
    sim = glsph.Simulation.from_scene("paper-cup")
    wall, base = sim.scene.obstacles
    sim.step(2000)
    r = sim.read_particles()
    x = r["position"]
    assert r["alive"].all(), f"{(~r['alive']).sum()} particles never emitted"
    assert np.isfinite(x).all() and np.isfinite(r["velocity"]).all()
    assert ((x >= 0) & (x <= np.array(sim.params.domain))).all()
    rho = np.hypot(x[:, 0] - wall.center[0], x[:, 2] - wall.center[1])
    in_cup = (rho <= wall.r_in + 1e-6) & (x[:, 1] >= base.y1 - 1e-6) & (x[:, 1] < wall.y1)
    print(f"cup after 2000 steps: {in_cup.sum()} of {len(x)} particles inside the cup's walls, "
          f"max speed {np.linalg.norm(r['velocity'], axis=1).max():.3f} m/s")
    assert in_cup.mean() > 0.97, f"only {in_cup.sum()} of {len(x)} particles inside the cup"
    # its surface mesh (glsph.mesh): closed, and holding the particles' volume N m / rho_0
    v, f, _ = surface_mesh_of(sim)
    volume = len(x) * sim.params.mass / sim.params.rest_density
    print(f"settled cup mesh: {len(f)} triangles, volume {enclosed_volume(v, f) / volume - 1:+.1%} of N m / rho_0")
    assert closed_and_oriented(f)
    assert abs(enclosed_volume(v, f) / volume - 1) < 0.10
