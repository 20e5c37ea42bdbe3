"""The results at the defaults are those recorded before the code was restructured.

    python3 tests/passes/test_unchanged.py --record [CASE ...]   # re-record tests/data/step_reference.npz

The file names the revision that last wrote it (a case re-recorded alone keeps the
others' arrays). A restructuring must reproduce it to float32 rounding: every array within 1e-5 of its own largest magnitude (a few ulp
of float32 summed over the splats), positions within 1e-6 of the domain. Re-record
only with a change meant to alter results, and say so in its commit.
Mutation caught: a 1% change of gas_constant moves the cup's pressure force by
~1e-3 of its maximum, a hundred times the tolerance.

Cases: the paper's cup and the tank scenes (walls, obstacles, default Params) and a random
cloud with surface tension (the colour pass). For each: the particle state after
STEPS steps, the per-particle terms of evaluate() and the fields of read_fields().
"""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "step_reference.npz"
STEPS = 3
REL = 1e-5
CASES = ("paper-cup", "tank", "cloud")


def make(case):
    import glsph
    from glsph import Params
    from glsph.model.params import PLAIN_MODEL
    if case in ("paper-cup", "tank"):
        return glsph.Simulation.from_scene(case)
    rng = np.random.default_rng(7)
    params = Params.create(n=32, h=0.2, mass=1.0 / 600 * 0.125, gas_constant=20.0, viscosity=0.05,
                           surface_tension=0.02, surface_threshold=0.5, dt=0.001, **PLAIN_MODEL)
    return glsph.Simulation(params, rng.uniform(0.25, 0.75, (600, 3)), rng.normal(0.0, 0.3, (600, 3)))


def record(case) -> dict:
    sim = make(case)
    try:
        sim.step(STEPS)
        out = {f"particles.{k}": v for k, v in sim.read_particles().items()}
        out.update({f"evaluate.{k}": v for k, v in sim.evaluate().items()})
        out.update({f"fields.{k}": v.astype(np.float32) for k, v in sim.read_fields().items() if v is not None})
    finally:
        sim.release()
    return out


@pytest.fixture(scope="module")
def reference():
    with np.load(DATA) as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize("case", CASES)
def test_results_unchanged(case, reference, ctx):
    got = record(case)
    want = {k.split("/", 1)[1]: v for k, v in reference.items() if k.startswith(case + "/")}
    assert set(got) == set(want), f"{case}: arrays {sorted(set(got) ^ set(want))} differ in presence"
    for key, w in want.items():
        g = got[key]
        assert g.shape == w.shape, f"{case} {key}: shape {g.shape} != {w.shape}"
        if w.dtype == bool:
            assert (g == w).all(), f"{case} {key}: flags differ"
            continue
        position = key == "particles.position"
        tol = 1e-6 if position else REL * max(float(np.abs(w).max()), 1e-30)
        err = float(np.abs(g.astype(np.float64) - w).max())
        assert err <= tol, f"{case} {key}: max |diff| {err:.3g} > {tol:.3g} (recorded at {reference['revision']})"


if __name__ == "__main__":
    if sys.argv[1:2] != ["--record"] or not set(sys.argv[2:]) <= set(CASES):
        sys.exit(f"usage: python3 {Path(__file__).name} --record [CASE ...]  (overwrites {DATA.name}; "
                 f"cases {', '.join(CASES)}, all by default)")
    root = Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root))
    cases = sys.argv[2:] or CASES          # re-record these cases, keep the others' arrays
    with np.load(DATA) as old:
        data = {k: old[k] for k in old.files if k != "revision" and k.split("/", 1)[0] not in cases}
    data.update({f"{case}/{k}": v for case in cases for k, v in record(case).items()})
    rev = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip()
    np.savez_compressed(DATA, revision=np.array(rev), **data)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e6:.2f} MB), recorded at {rev}")
