"""Impacts: a particle that reaches a surface during a step moved freely until it touched.

Friction's change of velocity is applied to the step's tangential displacement only for a
particle that was in contact all step; applied to one that has just arrived, it moved the
particle back along the surface by its whole tangential travel (2.6 cm here, against a
cloth spacing under 1 cm at the drop scene's N = 128).
"""

from dataclasses import replace

import numpy as np

from physics.fabric import get_fabric
from physics.material import Material
from tests.physics.collision.scenes import panel, simulate

COTTON = replace(Material.from_fabric(get_fabric("cotton")), air_drag=0.0)  # free flight
SLOPE = np.radians(30.0)
NORMAL = np.array([-np.sin(SLOPE), np.cos(SLOPE), 0.0])  # the plane through the origin
DT = 1 / 60  # [s]
SPEED = 3.0  # falling vertically [m/s]
MARGIN = 1e-3  # physics.collision.base.DEFAULT_MARGIN [m]


def test_a_particle_landing_on_a_slope_stays_where_its_path_met_it():
    # A small patch parallel to the 30° slope, falling vertically; after one step of
    # free flight under gravity it ends inside the contact margin, without crossing.
    drop = (SPEED + 9.81 * DT) * DT  # vertical travel in the step [m]
    end_gap = COTTON.thickness + 0.5 * MARGIN
    start_gap = end_gap + drop * np.cos(SLOPE)
    tangent = np.array([np.cos(SLOPE), np.sin(SLOPE), 0.0])
    model = panel(2, 0.01, start_gap * NORMAL, tangent, (0, 0, 1), material=COTTON).finalize()
    x0 = model.initial_positions
    path = []
    specs = [{"kind": "plane", "point": (0, 0, 0), "normal": NORMAL, "friction": (1.0, 0.9)}]
    simulate(model, specs, steps=30, dt=DT, velocity=(0, -SPEED, 0),
             each=lambda k, st, cols: path.append(st.x.to_numpy()))
    first, last = path[0], path[-1]
    sideways = np.hypot(first[:, 0] - x0[:, 0], first[:, 2] - x0[:, 2])
    assert sideways.max() < 1e-3  # [m]: where the vertical path met the surface
    assert np.allclose(x0[:, 1] - first[:, 1], drop, atol=1e-4)  # fell freely all step
    assert np.all(first @ NORMAL >= COTTON.thickness - 1e-9)  # it touched, outside
    gap = last @ NORMAL
    assert np.all(np.abs(gap - COTTON.thickness) < 0.5 * MARGIN)  # resting at the offset
    # static friction (μ_s = 1 > tan 30°) holds it there
    assert np.abs(last[:, [0, 2]] - first[:, [0, 2]]).max() < 1e-3
