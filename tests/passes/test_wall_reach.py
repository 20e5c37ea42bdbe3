"""The wall reach pass (glsph/passes/wall_reach.py): the solid pass draws a block of solid
cells only where the liquid came within h of it.

- Its occlusion queries match the twin (glsph.reference.solid.reached) block for block, on
  clouds by one face, in a corner and in a cup standing on the floor; each case reaches some
  blocks and leaves others, so neither "all" nor "none" passes.
- It is conservative: every block with a solid cell within h of an alive particle is reached
  (float64 distances, every cell against every particle).
- The solid field it lets through is the whole field's, to the bit: the culled draws are
  sprites of no weight.
- The cells inside an obstacle push too: the cup's solid field matches its twin, and its twin
  without those cells differs.
Mutation caught: the reach at h/2 (the cloud at 0.6 h from its face reaches nothing), a
reach map read on the wrong axes (the cup's liquid reaches the floor's blocks), a block's
corner left unmarked (the corner's cloud spans two blocks per axis).
"""
import numpy as np
import pytest

from glsph.model.obstacles import cup
from glsph.model.walls import cell_centres, solid_cells
from glsph.passes import step
from glsph.reference import oracle
from tests.helpers import cloud_params, make_sim

SOLID = dict(walls=True, wall_force="solid", clamp_pressure=True)


def cases(rng):
    """(name, positions, obstacles): clouds that reach a few blocks of a few faces."""
    h = 0.2
    by_face = np.column_stack([1.0 - 0.6 * h + rng.uniform(-0.01, 0.01, 60), rng.uniform(0.3, 0.45, 60),
                               rng.uniform(0.2, 0.35, 60)])
    corner = rng.uniform(0.0, 0.3, (200, 3))
    inside = rng.uniform(-1, 1, (400, 3))
    inside = inside[np.hypot(inside[:, 0], inside[:, 2]) < 1][:150]
    in_cup = np.column_stack([0.5 + 0.2 * inside[:, 0], 0.06 + 0.05 * (inside[:, 1] + 1), 0.5 + 0.2 * inside[:, 2]])
    spilled = np.column_stack([rng.uniform(0.0, 0.1, 20), rng.uniform(0.0, 0.05, 20), rng.uniform(0.4, 0.6, 20)])
    return [("by a face", by_face, ()), ("in a corner", corner, ()),
            ("in a cup", np.vstack([in_cup, spilled]), tuple(cup()))]


def run_reach(x, obstacles):
    sim = make_sim(cloud_params(n=32, **SOLID), x, np.zeros_like(x), obstacles=obstacles)
    pipe = sim.pipeline
    step.run_fields(pipe)
    gpu = np.array([q.samples > 0 for q in pipe.reach_queries])
    return sim, gpu


def drawn_cells(pipe):
    """The centres of the solid pass's cells and each one's block, as its draws name them."""
    cells = np.frombuffer(pipe.solid_cells.read(), np.float32).reshape(-1, 4)
    block = np.full(len(cells), -1)
    for runs in pipe.solid_ranges:
        for first, n, b in runs:
            block[first:first + n] = -2 if b is None else b      # None: an obstacle's, always drawn
    ijk = cells[block >= 0, :3].astype(int)
    nx, ny, _ = pipe.params.field_grid
    return cell_centres(pipe.params)[(ijk[:, 2] * ny + ijk[:, 1]) * nx + ijk[:, 0]], block[block >= 0]


@pytest.mark.parametrize("case", range(3))
def test_the_reach_queries_match_their_twin_and_miss_no_cell_in_reach(ctx, rng, case):
    name, x, obstacles = cases(rng)[case]
    sim, gpu = run_reach(x, obstacles)
    pipe, p = sim.pipeline, sim.params
    want = oracle.reached(x, np.ones(len(x), bool), pipe.solid_blocks, pipe.reach_map, p)
    centres, block = drawn_cells(pipe)
    d2 = ((centres[:, None, :] - x[None, :, :]) ** 2).sum(axis=2)
    in_reach = np.unique(block[(d2 < p.h * p.h).any(axis=1)])
    sim.release()
    assert 0 < gpu.sum() < len(gpu), f"{name}: {gpu.sum()} of {len(gpu)} blocks reached: the case tests nothing"
    assert np.array_equal(gpu, want), f"{name}: blocks {np.nonzero(gpu != want)[0]} differ from the twin"
    missed = [b for b in in_reach if not gpu[b]]
    assert not missed, f"{name}: blocks {missed} hold a solid cell within h of a particle but were not reached"


def test_the_culled_solid_field_is_the_whole_field_to_the_bit(ctx, rng):
    fields = []
    _, x, obstacles = cases(rng)[1]
    for cull in (True, False):
        sim = make_sim(cloud_params(n=32, **SOLID), x, np.zeros_like(x), obstacles=obstacles)
        pipe = sim.pipeline
        if not cull:
            pipe.reach_queries = None           # every block drawn, as the paper scheme does
        step.run_fields(pipe)
        ran = [p.name for p in step.field_passes(pipe)]
        fields.append(pipe.solid_atlas.read().copy())
        sim.release()
        assert ("wall_reach" in ran) == cull, ran
    assert np.abs(fields[1]).max() > 0, "no solid cell carried a weight: the case tests nothing"
    assert np.array_equal(fields[0], fields[1])


def test_the_cells_inside_an_obstacle_push_as_the_boxs_do(ctx, rng):
    """The cup's own cells are solid cells (glsph/model/walls.py): the solid field of liquid in
    the cup matches its twin to 2e-5 of its largest value, and the twin without those cells
    differs by far more, so a pass that dropped them (or their always-drawn runs) fails."""
    _, x, obstacles = cases(rng)[2]
    sim = make_sim(cloud_params(n=32, **SOLID), x, np.zeros_like(x), obstacles=obstacles)
    pipe, p = sim.pipeline, sim.params
    pipe.masking = False                      # the whole field, as the twin gives it
    step.run_fields(pipe)
    got = pipe.solid_atlas.read().copy()
    walls = pipe.walls
    sim.release()
    D = oracle.density(x, np.ones(len(x), bool), p) + walls[..., 3]
    want = oracle.solid(D, walls, p)
    box_only = walls.copy()
    box_only[..., 5] = solid_cells(p)
    without = oracle.solid(D, box_only, p)
    scale = np.abs(want).max()
    assert np.abs(got - want).max() < 2e-5 * scale
    assert np.abs(want - without).max() > 0.1 * scale, "the cup's cells carry no weight: the case tests nothing"
