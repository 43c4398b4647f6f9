"""Grids clipped to an outline (ClothBuilder.add_grid ``mask``) and the solvers that read them.

A specimen cut from the cloth keeps straight threads: the builder takes the square grid of
thread crossings with a mask of the crossings that carry particles. What must hold:

- the cloth is exactly the kept cells: its mass is the area density times their area, every
  particle has a share of it, every crossing is square (the threads stay straight);
- the cut leaves no force behind: the flat rest state is in equilibrium;
- the thread-line preconditioner sees every particle once along each thread direction, an
  interrupted row as separate lines; the coarse level puts every particle in one patch and
  numbers no empty patch;
- the two-level preconditioned solve gives the same step as block Jacobi.
"""

import numpy as np
import pytest
import taichi as ti

from physics.builder import ClothBuilder
from physics.control import Control
from physics.integrators import make_integrator
from physics.lab.drape import cut_grid
from physics.linalg.coarse import patches
from physics.linalg.lines import thread_lines
from physics.particle_grid import ParticleGrid
from tests.physics.cloth_fixtures import TEST_MATERIAL

RADIUS, CELLS = 0.1, 12  # [m], cells across


def _disc(material=TEST_MATERIAL, pin_radius: float = 0.0):
    grid, mask = cut_grid(RADIUS, CELLS)
    rest = grid.reshape(-1, 2)
    pos = np.stack([rest[:, 0], np.full(len(rest), 0.5), rest[:, 1]], axis=1)
    b = ClothBuilder(material)
    b.add_grid(rest, pos, grid.shape[:2], mask=mask)
    ids = b.grids[-1].ids.ravel()
    kept = rest[ids >= 0]
    if pin_radius > 0.0:
        b.pin(ids[ids >= 0][np.linalg.norm(kept, axis=1) < pin_radius])
    return b.finalize(), grid, mask


def test_the_cut_cloth_is_its_kept_cells():
    model, grid, mask = _disc()
    h = 2 * RADIUS / CELLS
    cells = mask[:-1, :-1] & mask[1:, :-1] & mask[:-1, 1:] & mask[1:, 1:]
    assert model.particle_count == int(mask.sum()) < mask.size
    assert model.area_np.sum() == pytest.approx(cells.sum() * h * h, rel=1e-12)
    assert model.mass_np.sum() == pytest.approx(
        TEST_MATERIAL.area_density * cells.sum() * h * h, rel=1e-12)
    assert (model.area_np > 0).all()
    # The kept cells approximate the disc (cells whose centre is inside).
    assert cells.sum() * h * h == pytest.approx(np.pi * RADIUS ** 2, rel=0.05)
    rest_angle = model.shear.rest_angle.to_numpy()[:model.shear.count]
    assert np.allclose(rest_angle, 0.5 * np.pi)
    assert model.shear.count == 4 * cells.sum()
    assert len(model.triangles_np) == 2 * cells.sum()


def test_the_rest_state_carries_no_force():
    model, _, _ = _disc()
    state = model.state()
    f = ti.Vector.field(3, float, model.particle_count)
    for force in model.forces:
        force.accumulate_forces(state.x, state.v, f)
    assert np.abs(f.to_numpy()).max() < 1e-12


def test_lines_and_patches_of_a_clipped_grid():
    ids = np.arange(20).reshape(4, 5)
    ids[1, 2] = -1  # a hole splits row 1 and column 2
    present = np.sort(ids[ids >= 0])
    ids[ids >= 0] = np.arange(len(present))
    grid = ParticleGrid(ids)
    assert [len(r) for r in grid.row_runs()] == [5, 2, 2, 5, 5]
    assert [len(c) for c in grid.column_runs()] == [4, 4, 1, 2, 4, 4]
    n = len(present)
    line_ptr, order = thread_lines(n, [grid])
    assert np.array_equal(np.bincount(order, minlength=n), np.full(n, 2))
    corner = ParticleGrid(np.where(np.add.outer(np.arange(8), np.arange(8)) < 8,
                                   np.arange(64).reshape(8, 8), -1))
    keep = corner.ids >= 0
    corner = ParticleGrid(np.where(keep, np.cumsum(keep).reshape(8, 8) - 1, -1))
    agg = patches(int(keep.sum()), [corner], 4)
    assert (agg >= 0).all()
    assert np.array_equal(np.unique(agg), np.arange(agg.max() + 1))  # no empty patch
    assert agg.max() + 1 == 3  # of the 2×2 patches, the far corner one is empty


def test_two_level_step_matches_block_jacobi():
    model, _, _ = _disc(pin_radius=0.04)
    out = {}
    for pc in ("block-jacobi", "two-level"):
        integ = make_integrator("implicit", model, tolerance=1e-10, max_iterations=2000,
                                preconditioner=pc)
        state = model.state()
        for _ in range(3):
            rep = integ.step(state, Control(), 0.02)
            assert rep.converged
        out[pc] = state.x.to_numpy()
    sag = out["block-jacobi"][:, 1].min()
    assert sag < 0.5 - 1e-3  # the free ring has fallen
    assert np.abs(out["two-level"] - out["block-jacobi"]).max() < 1e-7
