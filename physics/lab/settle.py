"""Settling a lab scene: implicit steps under gravity until every particle is at rest.

:func:`settle` is the one loop every lab scene uses: the cantilever and hanging strips settle
once from the model's start; the drape test adds colliders (self-contact, the support disc);
the KES scenes keep one integrator and one state and settle again after every load increment
(``integrator=``, ``state=``, ``control=`` with gravity off).
"""

import math
from dataclasses import dataclass

import numpy as np

from physics.collision import attach_colliders
from physics.control import Control
from physics.errors import PhysicsInputError
from physics.integrators import make_integrator


@dataclass
class SettleResult:
    """The state at rest (or at the step cap) and what the solver did on the way."""

    positions: np.ndarray  # (n, 3) float [m]
    steps: int
    settled: bool
    max_speed: float  # [m/s] at the last check
    cg_iterations: np.ndarray  # (steps,) int


def make_settle_integrator(model, *, tolerance: float, max_iterations: int,
                           colliders: list | tuple = (), preconditioner: str = "block-jacobi"):
    """The implicit integrator :func:`settle` uses, with ``colliders`` attached (built
    collider objects, e.g. from :func:`physics.collision.make_colliders`) and CG
    preconditioned by ``preconditioner`` (physics.linalg.pcg.PRECONDITIONERS)."""
    integrator = make_integrator("implicit", model, tolerance=tolerance,
                                 max_iterations=max_iterations, preconditioner=preconditioner)
    attach_colliders(integrator, list(colliders))
    return integrator


def settle(model, *, dt: float, max_steps: int, settle_speed: float, min_steps: int,
           tolerance: float, max_iterations: int, label: str, colliders: list | tuple = (),
           integrator=None, state=None, control: Control | None = None,
           blowup_speed: float = math.inf) -> SettleResult:
    """Step ``model`` with the implicit integrator until all particles are slower than
    ``settle_speed`` [m/s] (checked from step ``min_steps``) or ``max_steps`` is reached.

    Parameters
    ----------
    model : ClothModel
    dt : float, time step [s]
    max_steps, min_steps : int, step cap and the first step the speed is checked at
    settle_speed : float [m/s]
    tolerance, max_iterations : CG relative residual and iteration cap (ignored when
        ``integrator`` is given)
    label : str, names the scene in the error message
    colliders : built colliders attached to a new integrator (ignored with ``integrator``)
    integrator : an existing implicit integrator to reuse (its colliders as attached)
    state : ClothState to continue from (default a fresh ``model.state()`` at rest)
    control : Control (default gravity on)
    blowup_speed : float [m/s], a particle faster than this (checked every step when finite)
        means the integration has blown up

    Raises PhysicsInputError naming ``label`` if the integration produces NaN or a particle
    exceeds ``blowup_speed``.
    """
    if integrator is None:
        integrator = make_settle_integrator(model, tolerance=tolerance,
                                            max_iterations=max_iterations, colliders=colliders)
    state = model.state() if state is None else state
    control = Control() if control is None else control
    iterations = []
    speed = math.inf
    settled = False
    for step in range(1, max_steps + 1):
        report = integrator.step(state, control, dt)
        iterations.append(report.cg_iterations)
        if report.status == "nan":
            raise PhysicsInputError(f"{label} blew up at step {step} (dt = {dt} s)")
        if step >= min_steps or math.isfinite(blowup_speed):
            speed = float(np.linalg.norm(state.v.to_numpy(), axis=1).max())
            if not speed <= blowup_speed:
                raise PhysicsInputError(f"{label} blew up at step {step}: a particle at "
                                        f"{speed:.3g} m/s (dt = {dt} s)")
            if step >= min_steps and speed < settle_speed:
                settled = True
                break
    return SettleResult(state.x.to_numpy(), len(iterations), settled, speed,
                        np.asarray(iterations))
