"""Step-size control of the implicit integrator (as in Baraff & Witkin 1998, "Large steps").

A cotton cloth falls at 2.4 m/s onto a small sphere with threads of 0.8 cm, 4 cm per step
of 1/60 s: the rim of the contact is where one linearised step fails. Its threads turn
through a large angle within the step, which the linearisation at their start sees as no
stretch. Physically, the impact stretches cotton by about v/c ≈ 0.4 % (c = √(k/ρ) ≈ 550
m/s for its tangent stiffness at EMT). Halving the steps whose strain jumps keeps the
threads within twice EMT; without it the first impact step stretches them far past EMT.
"""

import numpy as np
import pytest

from physics.collision import attach_colliders, make_colliders
from physics.control import Control
from physics.errors import PhysicsInputError
from physics.fabric import get_fabric
from physics.integrators import make_integrator
from physics.integrators.base import StepReport
from physics.material import Material
from tests.physics.collision.scenes import panel

COTTON = Material.from_fabric(get_fabric("cotton"))
EMT = COTTON.tensile_warp[1]
N, SIZE, RADIUS = 32, 0.25, 0.05  # particles per side, cloth [m], sphere [m]
SPEED, DT, STEPS = 2.4, 1 / 60, 6  # [m/s], [s]
_MODEL = []


def _largest_strain(max_strain_change: float) -> tuple[float, int]:
    """(largest thread strain over the run [-], steps the control halved)."""
    if not _MODEL:
        _MODEL.append(panel(N, SIZE, (-SIZE / 2, RADIUS + 0.01, -SIZE / 2), (1, 0, 0),
                            (0, 0, 1), material=COTTON).finalize())
    model = _MODEL[0]
    integ = make_integrator("implicit", model, max_strain_change=max_strain_change)
    state = model.state()
    v = np.zeros((model.particle_count, 3))
    v[:, 1] = -SPEED
    state.v.from_numpy(v)
    attach_colliders(integ, make_colliders(model, [{"kind": "sphere", "center": (0, 0, 0),
                                                    "radius": RADIUS}]))
    idx = np.arange(N * N).reshape(N, N)
    e = np.concatenate([np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
                        np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], 1)])
    x0 = model.initial_positions
    l0 = np.linalg.norm(x0[e[:, 0]] - x0[e[:, 1]], axis=1)
    worst = 0.0
    for _ in range(STEPS):
        rep = integ.step(state, Control(), DT)
        assert rep.status != "nan", rep
        x = state.x.to_numpy()
        worst = max(worst, float((np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) / l0).max()
                                 - 1.0))
    return worst, integ.halvings


def test_halving_keeps_the_impact_within_twice_emt():
    worst, halvings = _largest_strain(0.05)
    assert halvings > 0
    assert worst < 2.0 * EMT  # EMT = 2.29 %


def test_without_it_one_step_stretches_the_rim_far_past_emt():
    worst, halvings = _largest_strain(0.0)
    assert halvings == 0
    assert worst > 5.0 * EMT  # the scene needs the control


LIMIT = 0.1  # max_strain_change of the scripted runs [-]


def _scripted(growth_per_step, steps: int = 6):
    """Run the control over ``steps`` steps of DT with the solver replaced by a script: a
    substep of size h starting at time t grows the strain by growth_per_step(t)·h/DT (the
    growth proportional to the substep, as at an impact; by growth_per_step(t, h) where it
    takes two arguments). Returns the attempts, as
    (start time in units of DT/8, size in those units, rejected), and the halvings."""
    integ = make_integrator("implicit", panel(2, 0.1, (0, 0, 0), (1, 0, 0),
                                              (0, 0, 1)).finalize(),
                            max_strain_change=LIMIT)
    clock = [0.0]
    attempts = []

    def step(state, control, dt, *, check, accept_from):
        integ._growth = growth_per_step(clock[0], dt)
        rejected = check and not integ._acceptable(integ._growth, accept_from)
        attempts.append((round(clock[0] / DT * 8), round(dt / DT * 8), rejected))
        if rejected:
            return None
        clock[0] += dt
        return StepReport(dt=dt)

    integ._step = step
    if growth_per_step.__code__.co_argcount == 1:
        rate = growth_per_step

        def growth_per_step(t, h):
            return rate(t) * h / DT

    integ._keep = integ._undo = lambda state: None
    for _ in range(steps):
        integ.step(None, None, DT)
    return attempts, integ.halvings


def test_substeps_that_would_fail_doubled_are_not_doubled():
    # Every full step would grow by 1.2 L, every half step by 0.6 L: once halved, the
    # control keeps halves (doubled they fail) instead of retrying full steps.
    attempts, halvings = _scripted(lambda t: 1.2 * LIMIT)
    assert halvings == 1
    assert [size for _, size, rejected in attempts if not rejected] == [4] * 12


def test_halves_double_again_where_the_growth_allows():
    # After the impact (the first step) the growth drops to 0.2 L a step: the control
    # returns to full steps.
    attempts, halvings = _scripted(lambda t: 1.2 * LIMIT if t < DT else 0.2 * LIMIT)
    assert halvings == 1
    assert attempts[-1] == (40, 8, False)


def test_a_rejected_substep_cut_short_by_the_step_end_is_retried_smaller():
    # Halves from the start; the growth drops, so two clean halves (at 0.5 and 1.0 DT)
    # double the substeps at the second step's middle, where its end cuts the full size to
    # a half; there the growth jumps to 3 L a step. The rejected half must be retried
    # finer (a quarter: 0.75 L), not as the same half again.
    def growth(t):
        if t < 0.5 * DT - 1e-12:
            return 1.2 * LIMIT
        return 0.2 * LIMIT if t < 1.5 * DT - 1e-12 else 3.0 * LIMIT

    attempts, _ = _scripted(growth, steps=2)
    assert [a for a in attempts if a[0] == 12] == [(12, 4, True), (12, 2, False)], attempts


def test_growth_that_does_not_shrink_with_the_substep_is_accepted_after_one_retry():
    # From the second step on, every substep grows by 1.3 L whatever its size (as where
    # the self-repulsion clears an overlap): the half that retries a rejected full step
    # grows as much, so halving does not help; it is accepted, not halved again down to
    # the finest level (three rejections for one substep before this rule).
    attempts, halvings = _scripted(lambda t, h: 0.2 * LIMIT * h / DT if t < DT - 1e-12
                                   else 1.3 * LIMIT, steps=2)
    assert halvings == 1
    assert attempts[1:3] == [(8, 8, True), (8, 4, False)], attempts


def test_bad_limit():
    with pytest.raises(PhysicsInputError, match="max_strain_change"):
        make_integrator("implicit", panel(2, 0.1, (0, 0, 0), (1, 0, 0), (0, 0, 1)).finalize(),
                        max_strain_change=-1.0)
