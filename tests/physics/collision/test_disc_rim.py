"""A cloth clamped on a disc and hanging over its rim comes to rest (the Cusick drape's rim).

The particles at the rim rest within the colliders' default contact margin (1 mm) without
touching. A constrained contact is put on the offset surface after every step, so they were
moved by up to the margin against their threads, sprang off, were released and came back
into the margin, a flip every other step that kept a draped specimen moving at centimetres
per second (issue 8). The drape's disc takes the cloth's thickness as its margin
(:func:`physics.lab.drape.disc_contact_margin`); with the default margin this test fails.
"""

import numpy as np
import pytest

from physics.builder import ClothBuilder, rectangle_grid
from physics.collision import attach_colliders
from physics.collision.base import CONTACT
from physics.collision.disc import DiscCollider
from physics.control import Control
from physics.fabric import get_fabric
from physics.integrators import make_integrator
from physics.lab.drape import disc_contact_margin
from physics.material import Material

RADIUS = 0.09  # [m] disc radius
SPACING = 0.01  # [m]
RIM_GAP = 3e-4  # [m] the third column of particles lies this far beyond the rim
STEPS, DT = 300, 0.02


@pytest.fixture(scope="module")
def hanging():
    material = Material.from_fabric(get_fabric("silk").with_kes({"weight": 66.5, "B": 0.089}))
    cols, rows = 9, 3
    rest = rectangle_grid((cols - 1) * SPACING, (rows - 1) * SPACING, rows, cols)
    x0 = RADIUS + RIM_GAP - 2 * SPACING
    pos = np.stack([x0 + rest[:, 0], np.full(len(rest), material.thickness),
                    rest[:, 1] - SPACING], axis=1)
    b = ClothBuilder(material)
    b.add_grid(rest, pos, (rows, cols))
    b.pin(np.flatnonzero(pos[:, 0] < RADIUS))
    model = b.finalize()
    disc = DiscCollider(model, np.zeros((1, 3)), RADIUS, thickness=material.thickness,
                        margin=disc_contact_margin(material),
                        friction=(material.friction_static, material.friction_kinetic))
    integ = make_integrator("implicit", model, tolerance=1e-5, max_iterations=300)
    attach_colliders(integ, [disc])
    state, control = model.state(), Control()
    flags = []
    for _ in range(STEPS):
        integ.step(state, control, DT)
        flags.append(disc.contacts_np().copy())
    return model, state, np.array(flags), pos


def test_the_cloth_over_the_rim_comes_to_rest(hanging):
    model, state, flags, _ = hanging
    assert np.linalg.norm(state.velocities(), axis=1).max() < 1e-3  # [m/s]
    # The contact set has settled too: no flag changes over the last second.
    assert (flags[-50:] == flags[-1]).all()


def test_it_hangs_over_the_rim_without_entering_the_disc(hanging):
    model, state, flags, pos = hanging
    x = state.positions()
    beyond = pos[:, 0] > RADIUS + SPACING  # the columns that hang free
    assert (x[beyond, 1] < -0.005).all()  # they hang down over the edge
    rho = np.hypot(x[:, 0], x[:, 2])
    inside = (rho < RADIUS) & (x[:, 1] < 0.0) & (x[:, 1] > -0.005)
    assert not inside.any()
    assert (flags[-1] == CONTACT).sum() >= 1  # the rim carries it
