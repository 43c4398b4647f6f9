"""What every integrator shares: the step report, colliders, phase timing and common kernels."""


import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import taichi as ti

from physics.forces.external import ExternalForces


@dataclass
class StepReport:
    """What one step did."""

    dt: float
    cg_iterations: int = 0
    cg_residual: float = 0.0
    converged: bool = True
    status: str = "ok"
    substeps: int = 1  # steps actually taken (more where the step-size control halved it)


class PhaseTimes:
    """Wall time per phase of the step (benchmarks): ``forces``, ``solve``, ``collision``,
    ``other``. Each lap synchronises the backend first, so asynchronous (GPU) kernels are
    charged to the phase that launched them."""

    def __init__(self):
        self.seconds: dict[str, float] = defaultdict(float)
        self.steps = 0
        self._t = 0.0

    def reset(self) -> None:
        self.seconds.clear()
        self.steps = 0

    def start(self) -> None:
        ti.sync()
        self._t = time.perf_counter()

    def lap(self, phase: str) -> None:
        """Charge the time since the last lap (or start) to ``phase`` [s]."""
        ti.sync()
        t = time.perf_counter()
        self.seconds[phase] += t - self._t
        self._t = t


@ti.data_oriented
class Integrator:
    """Base: owns the external forces; ``colliders`` are applied after every step.

    A collider has ``before_step(state, dt)`` (may set NORMAL constraints for the solver's
    filter) and ``after_step(state, dt)`` (projects positions and corrects velocities).
    """

    name = "base"

    def __init__(self, model):
        self.model = model
        self.external = ExternalForces(model)
        self.colliders: list = []
        # Terms whose couplings change every step (self-repulsion): the implicit solve
        # assembles them; the explicit integrators call their accumulate_forces.
        self.implicit_terms: list = []
        self.phase_times: PhaseTimes | None = None  # set to time the phases of each step
        self._timing_started = False  # a step made of several keeps one clock running

    def step(self, state, control, dt: float) -> StepReport:  # pragma: no cover - abstract
        raise NotImplementedError

    def _lap(self, phase: str) -> None:
        if self.phase_times is not None:
            self.phase_times.lap(phase)

    def _before(self, state, dt):
        if self.phase_times is not None and not self._timing_started:
            self.phase_times.start()
        state.x_prev.copy_from(state.x)
        self._lap("other")
        for c in self.colliders:
            c.before_step(state, dt)
        self._lap("collision")

    def _after(self, state, dt):
        self._lap("other")
        for c in self.colliders:
            c.after_step(state, dt)
        state.time += dt
        self._lap("collision")
        if self.model.stateful_forces:
            self.model.after_step(state.x)
            self._lap("forces")
        if self.phase_times is not None:
            self.phase_times.steps += 1

    @ti.kernel
    def _explicit_update(self, x: ti.template(), v: ti.template(), f: ti.template(),
                         dt: float, symplectic: ti.template()):
        for i in range(x.shape[0]):
            w = self.model.inv_mass[i]
            if ti.static(symplectic):
                v[i] += dt * w * f[i]
                x[i] += dt * v[i]
            else:
                x[i] += dt * v[i]
                v[i] += dt * w * f[i]
            if w == 0.0:
                v[i] = ti.Vector.zero(float, 3)

    def critical_time_step(self) -> float:
        """Stability limit of explicit stepping, 2/ω_max from Gershgorin bounds [s].

        ω_max² ≤ max_i Σ_j |K_ij| / m_i with K the elastic stiffness of the cloth stretched
        uniformly to the larger of the two EMT strains (the tensile law stiffens with strain,
        so the rest state would under-estimate it); damping adds the limit 2/max(M⁻¹C).
        """
        sys = self.model.system
        sys.clear()
        mat = self.model.material
        emt = max(mat.tensile_warp[1], mat.tensile_weft[1])
        x0 = self.model.initial_positions
        centre = x0.mean(axis=0)
        x = ti.Vector.field(3, float, self.model.particle_count)
        x.from_numpy(centre + (x0 - centre) * (1.0 + emt))
        v = ti.Vector.field(3, float, self.model.particle_count)
        for force in self.model.forces:
            force.assemble(x, v, sys, a_v=0.0, a_x=1.0, b_f=0.0, b_x=0.0, psd=True)
        kx = np.abs(sys.to_dense_rows())
        sys.clear()
        for force in self.model.forces:
            force.assemble(x, v, sys, a_v=1.0, a_x=0.0, b_f=0.0, b_x=0.0, psd=True)
        cv = np.abs(sys.to_dense_rows())
        m = np.repeat(self.model.mass_np, 3)
        w2 = float(np.max(kx / m))
        c_over_m = float(np.max(cv / m))
        limit = 2.0 / np.sqrt(w2)
        if c_over_m > 0:
            limit = min(limit, 2.0 / c_over_m)
        return limit
