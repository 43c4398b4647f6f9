"""The friction sliders' slip state rolls back with the cloth (physics.model.ClothModel).

A rejected frame (the pipeline's rollback, app.pipeline.simulation) restores positions and
velocities; the sliders' slip q_p must go back with them, or the retried frame starts from a
history that never happened (a crease set by a step that was undone).
"""

import dataclasses

import numpy as np
import taichi as ti

from physics.forces.shear_friction import ShearFriction
from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth, stretched_and_sheared


def test_shear_slip_rolls_back_with_a_snapshot():
    material = dataclasses.replace(TEST_MATERIAL, shear_friction=0.01, shear_yield_angle=1e-3)
    b, _ = flat_cloth(material, 0.04, 4)
    model = b.finalize()
    model.state()
    sliders = [f for f in model.stateful_forces if isinstance(f, ShearFriction)]
    assert len(sliders) == 1
    slip = sliders[0].plastic
    snap = model.forces_snapshot()
    before = slip.to_numpy().copy()
    # every crossing sheared by 0.1 rad, past the yield
    x = stretched_and_sheared(model.initial_positions, 0.0, 0.1)
    field = ti.Vector.field(3, float, len(x))
    field.from_numpy(x)
    model.after_step(field)
    moved = slip.to_numpy()
    assert np.abs(moved - before)[:sliders[0].count].min() > 0.09  # slipped to within γ_y
    model.restore_forces(snap)
    np.testing.assert_array_equal(slip.to_numpy(), before)
