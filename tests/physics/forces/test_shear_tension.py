"""The shear rigidity that follows the thread tension (physics.forces.shear, ShearTension).

A cloth stretched along the warp to a tension T per width and then sheared by a small angle
carries the shear forces of the constant-G model scaled by min(max(T/T_full, r), 1): T_full
the tension from which the full G holds, r the slack crossings' share. Its weft arms carry
nothing (unstretched), so T is the warp tension. The forces stay momentum-conserving, and a
model built without the option is the constant-G model, force for force.
"""

import dataclasses

import numpy as np
import pytest

from physics.lab.stretch import strain_at_tension, tensile_law
from physics.material import FULL_SHEAR_TENSION_SHARE, KES_SHEAR_TENSION
from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth, stretched_and_sheared
from tests.physics.finite_differences import forces

SIZE, N = 0.04, 5
FULL = FULL_SHEAR_TENSION_SHARE * KES_SHEAR_TENSION  # [N/m], from_fabric's T_G
SHEAR = 0.01  # [rad]


def _sheared_forces(material, tension: float) -> np.ndarray:
    """Shear forces of the cloth stretched along the warp (x) to ``tension`` [N/m], then
    sheared by turning the weft (z) lines through SHEAR: no arm changes its length."""
    b, _ = flat_cloth(material, SIZE, N)
    model = b.finalize()
    strain = float(strain_at_tension(tensile_law(material, "warp"), np.array([tension]))[0])
    x = stretched_and_sheared(model.initial_positions, strain, SHEAR)
    return forces(model.shear, x, np.zeros_like(x))


@pytest.mark.parametrize("tension, scale", [
    (0.25 * FULL, 0.25), (0.5 * FULL, 0.5), (2.0 * FULL, 1.0), (1e-4 * FULL, 0.01)])
def test_shear_forces_scale_with_the_warp_tension(tension, scale):
    slack = dataclasses.replace(TEST_MATERIAL, shear_reference_tension=FULL,
                                slack_shear_ratio=0.01)
    constant = _sheared_forces(TEST_MATERIAL, tension)
    follows = _sheared_forces(slack, tension)
    assert np.abs(constant).max() > 0
    np.testing.assert_allclose(follows, scale * constant, rtol=1e-6,
                               atol=1e-9 * np.abs(constant).max())
    f = follows.reshape(-1, 3)
    assert np.abs(f.sum(axis=0)).max() < 1e-9 * np.abs(f).max()


def _loop_work(material) -> tuple[float, float]:
    """Work [J] of the shear forces around a closed loop of deformations — stretch the warp
    from a quarter to three quarters of T_G, shear by 0.05 rad, unstretch, unshear — by the
    midpoint rule, and the work of the shearing leg alone."""
    b, _ = flat_cloth(material, SIZE, N)
    model = b.finalize()
    x0 = model.initial_positions.copy()
    law = tensile_law(material, "warp")
    lo, hi = (float(e) for e in strain_at_tension(law, np.array([0.25 * FULL, 0.75 * FULL])))
    corners = [(lo, 0.0), (hi, 0.0), (hi, 0.05), (lo, 0.05), (lo, 0.0)]
    legs = []
    for (e0, a0), (e1, a1) in zip(corners[:-1], corners[1:], strict=True):
        path = [stretched_and_sheared(x0, e0 + t * (e1 - e0), a0 + t * (a1 - a0))
                for t in np.linspace(0.0, 1.0, 200)]
        legs.append(sum(float(forces(model.shear, 0.5 * (xa + xb), np.zeros_like(xa))
                              @ (xb - xa).ravel())
                        for xa, xb in zip(path[:-1], path[1:], strict=True)))
    return sum(legs), abs(legs[1])


def test_constant_shear_does_no_work_around_a_closed_loop():
    """An elastic force has an energy: its work around any closed path of configurations is
    zero (here to the midpoint rule's error)."""
    loop, leg = _loop_work(TEST_MATERIAL)
    assert leg > 0
    assert abs(loop) < 1e-4 * leg


@pytest.mark.xfail(strict=True, reason=(
    "known defect: the tension-following shear scales k by s(T) and leaves out the energy's "
    "-1/2 k gamma^2 grad s, so it is not conservative: sheared while stretched and released "
    "while slack, a crossing gives back less than it took, and the reverse loop pumps energy "
    "in (a draped cloth never comes to rest: tests/physics/collision/test_sphere_drop.py)"))
def test_tension_shear_does_no_work_around_a_closed_loop():
    slack = dataclasses.replace(TEST_MATERIAL, shear_reference_tension=FULL,
                                slack_shear_ratio=0.01)
    loop, leg = _loop_work(slack)
    assert leg > 0
    assert abs(loop) < 1e-4 * leg
