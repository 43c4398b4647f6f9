"""Linearised implicit Euler (§5; Baraff & Witkin 1998, "Large steps in cloth simulation").

With h the step, M the mass matrix and F(x, v) all forces, one Newton step of backward Euler:

    (M − h ∂F/∂v − h² ∂F/∂x) Δv = h (F + h ∂F/∂x v),   v⁺ = v + Δv,   x⁺ = x + h v⁺

solved matrix-free (block-sparse gather) by PCG with the constraint filter for pinned and
contact particles (physics.linalg.pcg), preconditioned by block Jacobi or by thread-line solves
and a coarse level of rigid patch motions ("two-level", physics.linalg.lines and
physics.linalg.coarse). The solve is warm-started from the last Δv.
∂F/∂x uses the positive semi-definite variant of each force's Jacobian.

Step-size control (as in Baraff & Witkin's "Large steps": a step is retried at half size
when a stretch changed too much): with ``max_strain_change`` set, a step after which some
thread's tensile strain grew by more than that is undone before the colliders respond and
retried in substeps as many halvings finer as should bring the growth under the limit (at
least one, at most ``max_halvings`` in all); the substeps after it stay as fine, and two
clean substeps in a row (each grew by at most half the limit) double them again. One Newton
step linearises the threads where they are: a thread turned through a large angle within one
step (a cloth falling past the rim of its contact with a sphere at a few cm per step, with
threads under a cm long) is seen as barely stretched, and the next step finds it stretched
far into the stiff part of the tensile law.
"""


import math

import numpy as np
import taichi as ti

from physics.control import STANDARD_GRAVITY
from physics.errors import PhysicsInputError
from physics.integrators.base import Integrator, StepReport
from physics.linalg.coarse import CoarseSpace
from physics.linalg.lines import LinePreconditioner
from physics.linalg.pcg import PCGSolver

#: A retry (half the rejected substep's size or less) that still grows by at least this
#: share of what the rejected attempt grew shows a growth that does not come from the
#: substep's size (if it did, half the size would halve it), which finer substeps would not
#: bring under the limit either: it is accepted, and so are the step's other substeps, up
#: to SIZE_INDEPENDENT_CAP times the limit, at the size the rejected one had. (At N = 128
#: the drop scene's corner folds grew threads by 0.128, 0.134 and 0.137 at 1, ½ and ¼ of a
#: frame, L = 0.1: three rejected solves for one substep and finer ones after it.)
SIZE_INDEPENDENT_GROWTH = 0.75
SIZE_INDEPENDENT_CAP = 2.0
#: The thread-line preconditioner factors its lines with the bending's blocks two apart
#: (physics.linalg.lines: pentadiagonal, two more 3×3 products a line position per CG
#: iteration) when a thread's bending outweighs the particles' mass this much in a step of
#: h: h²·median(k / (l̄² m)) ≥ TWO_APART_FROM (k the triple's stiffness [N·m], l̄ its rest
#: length, m its middle particle's mass), h the step's size as ``step`` is given it, one
#: form for all the substeps the step-size control may cut it into. The drop scene (cotton,
#: h = 1/30 s) gives 1.6 at N = 64, 8.5 at N = 96, 27 at N = 128; whole runs, seeds 0–2, both
#: forms taking turns in one process: N = 64 1.29 / 1.17 s pentadiagonal / tridiagonal (CG
#: iterations about the same), N = 96 3.19 / 3.25, N = 128 7.01 / 7.68 (1,481 / 1,833
#: iterations: the free fall and the impact). Chosen per substep instead (h halved at the
#: impact, 27/4 and 27/16 at N = 128) it gave 1,622–1,717 iterations at N = 128 seed 0
#: against 1,465. The default dress (3 cm spacing, h = 1/60 s) is far below.
TWO_APART_FROM = 5.0


def bending_rate2(model) -> float:
    """median(k / (l̄² m)) over the model's bending triples [1/s²] (0 without any): the
    squared rate at which a thread's bending stiffness k [N·m] over rest length l̄ [m]
    moves its middle particle of mass m [kg]; times h², its weight against the mass in a
    step's matrix (see TWO_APART_FROM)."""
    bending = model.bending
    idx = np.asarray(bending.indices)
    if not len(idx):
        return 0.0
    k = bending.stiffness.to_numpy()[:len(idx)]
    rest = np.asarray(model.rest, dtype=np.float64)
    lbar = 0.5 * (np.linalg.norm(rest[idx[:, 1]] - rest[idx[:, 0]], axis=1)
                  + np.linalg.norm(rest[idx[:, 2]] - rest[idx[:, 1]], axis=1))
    mass = model.mass_np[idx[:, 1]]
    ok = (lbar > 0.0) & (mass > 0.0)
    if not ok.any():
        return 0.0
    return float(np.median(k[ok] / (lbar[ok] ** 2 * mass[ok])))


def _merged(reports: list[StepReport], dt: float) -> StepReport:
    """One report for consecutive steps that together took dt."""
    bad = [r.status for r in reports if r.status != "ok"]
    return StepReport(dt=dt, cg_iterations=sum(r.cg_iterations for r in reports),
                      cg_residual=max(r.cg_residual for r in reports),
                      converged=all(r.converged for r in reports),
                      status="nan" if "nan" in bad else (bad[0] if bad else "ok"),
                      substeps=sum(r.substeps for r in reports))


@ti.data_oriented
class ImplicitEuler(Integrator):
    """Default integrator.

    Parameters
    ----------
    model : ClothModel
    tolerance : float, relative CG residual
    max_iterations : int, CG cap per step
    preconditioner : "block-jacobi" (default: inverse 3×3 diagonal blocks), "two-level"
        ("lines" plus rigid patch motions as a coarse level, physics.linalg.coarse; what the
        garment pipeline uses, app.scene ``cg_preconditioner``), "lines" (block-tridiagonal
        solves along the thread lines of every grid, pentadiagonal where the bending
        outweighs the mass, TWO_APART_FROM; physics.linalg.lines), "jacobi"
        (diagonal entries) or "none". Block Jacobi stays the default here: on the drop scene
        at N = 64 the cloth slid off the sphere with "two-level" (it stays with block Jacobi),
        and the lab's figures were taken with it.
    warm_start : bool, start CG from the previous Δv
    force_tolerance : float, also stop CG once the residual force per particle is below this
        fraction of the particle's weight (RMS, ‖r‖ ≤ ε·g·h·‖m‖ with g = 9.80665 m/s²); 0
        (default) keeps the relative tolerance alone. The residual r = b − AΔv is the impulse
        [N·s] the step leaves unbalanced: ε = 1e-2 leaves at most 1 % of gravity's pull,
        a velocity error ≤ ε·g·h on the softest modes.
    """

    name = "implicit"

    def __init__(self, model, *, tolerance: float = 1e-5, max_iterations: int = 500,
                 preconditioner: str = "block-jacobi", warm_start: bool = True,
                 force_tolerance: float = 0.0, max_strain_change: float = 0.0,
                 max_halvings: int = 3):
        super().__init__(model)
        if not max_strain_change >= 0.0:
            raise PhysicsInputError(
                f"max_strain_change must be >= 0, got {max_strain_change!r}")
        self.max_strain_change = float(max_strain_change)
        self.max_halvings = int(max_halvings)
        self.halvings = 0  # steps rejected by the step-size control so far
        self._growth = 0.0  # the last checked step's largest strain change [-]
        self.reset_control()
        n = model.particle_count
        if self.max_strain_change > 0.0:  # the start of a step, to undo it (x is in x_prev)
            self._v0 = ti.Vector.field(3, float, n)
            self._dv0 = ti.Vector.field(3, float, n)
            self._kind0 = ti.field(ti.i32, n)
            self._normal0 = ti.Vector.field(3, float, n)
        if not force_tolerance >= 0.0:
            raise PhysicsInputError(f"force_tolerance must be >= 0, got {force_tolerance!r}")
        self.force_tolerance = float(force_tolerance)
        free = model.mass_np[~model.pinned_np]
        self._mass_norm = float(np.sqrt(np.sum(free ** 2)))  # ‖m‖ over free particles [kg]
        lines = coarse = None
        if preconditioner in ("lines", "two-level"):
            pattern = (model.system.row_ptr.to_numpy(), model.system.col.to_numpy())
            lines = LinePreconditioner(model.particle_count, model.grids, *pattern)
            if preconditioner == "two-level":
                coarse = CoarseSpace(model.particle_count, model.grids, *pattern)
        self.pcg = PCGSolver(model.particle_count, tolerance=tolerance,
                             max_iterations=max_iterations, preconditioner=preconditioner,
                             lines=lines, coarse=coarse)
        self._bending_rate2 = bending_rate2(model)
        self.warm_start = warm_start

    def assemble(self, state, control, dt: float) -> None:
        """Fill the model's block-sparse system for one step from the current state."""
        sys = self.model.system
        sys.clear()
        for force in self.model.forces:
            force.assemble(state.x, state.v, sys, a_v=-dt, a_x=-dt * dt, b_f=dt, b_x=dt * dt,
                           psd=True)
        self.external.assemble(state.x, state.v, sys, control.gravity, a_m=1.0, a_v=-dt,
                               b_f=dt)
        self._lap("forces")
        for term in self.implicit_terms:
            term.assemble(state, sys, dt)
        self._lap("collision")

    def step(self, state, control, dt: float) -> StepReport:
        if self.pcg.lines is not None:  # one form for the step and all its substeps
            self.pcg.lines.two_apart = dt * dt * self._bending_rate2 >= TWO_APART_FROM
        if self.max_strain_change <= 0.0:
            return self._step(state, control, dt, check=False)
        # The step is taken in substeps of dt / 2^level, counted in units of the smallest,
        # dt / 2^max_halvings, so that they add up to dt exactly. A substep whose strain grew
        # by g > L (L = max_strain_change) is undone and retried k levels finer, k the
        # halvings that bring g under L if the growth is proportional to the substep (as it
        # is at an impact: 58, 31 and 15 % for 1/30, 1/60 and 1/120 s at N = 128), k =
        # ⌈log₂(g/L)⌉, at least 1, counted from the size the substep had (one that the
        # step's end cut short is finer than its level). The substeps after it stay as fine,
        # within the step as across steps, and two clean ones in a row double them again,
        # clean meaning a growth of at most L/2, which the double size should keep under L
        # (a substep that grew by more than that was, doubled, rejected: on the drop scene
        # at N = 128 four of its seven rejections came after substeps that grew by 0.10 to
        # 0.15 with L = 0.10, at the finest level, which is never rejected). Every failed
        # attempt costs a solve, and so does a substep smaller than it need be. A growth that
        # does not shrink with the substep is accepted after one retry (see
        # SIZE_INDEPENDENT_GROWTH).
        top = self.max_halvings
        unit = dt / 2 ** top
        left = 2 ** top
        if self.phase_times is not None:  # the copies that undo a step are "other" time
            self.phase_times.start()
            self._timing_started = True
        reports = []
        retry_from = math.inf  # a retry growing by at least this much is accepted
        rejected_level = 0
        size_independent = False  # this step's growth was shown not to come from the size
        try:
            while left > 0:
                level = self._level
                units = min(2 ** (top - level), left)
                check = level < top
                if check:
                    self._keep(state)
                rep = self._step(state, control, units * unit, check=check,
                                 accept_from=0.0 if size_independent else retry_from)
                g = self._growth / self.max_strain_change
                if rep is None:
                    self.halvings += 1
                    retry_from = SIZE_INDEPENDENT_GROWTH * self._growth
                    rejected_level = top - (units.bit_length() - 1)  # units: a power of 2
                    self._undo(state)
                    need = math.ceil(math.log2(g)) if math.isfinite(g) else top
                    self._level = min(rejected_level + max(need, 1), top)
                    self._clean = 0
                    continue
                reports.append(rep)
                left -= units
                if retry_from < math.inf and g > 1.0:  # a retry accepted over the limit
                    size_independent = True
                    self._level = rejected_level
                    self._clean = 0
                else:
                    self._clean = self._clean + 1 if g <= 0.5 else 0
                    if level > 0 and self._clean >= 2:
                        self._level = level - 1
                        self._clean = 0
                retry_from = math.inf
        finally:
            self._timing_started = False
        self._lap("other")
        return _merged(reports, dt)

    def reset_control(self) -> None:
        """Forget the step-size control's history (a scene restarted from its start)."""
        self._level = 0
        self._clean = 0

    def _keep(self, state) -> None:
        """Keep what a step changes before the colliders respond, besides x (which _before
        keeps in x_prev): v, Δv and the contact flags and normals (one launch)."""
        self._keep_kernel(state.v, state.dv, state.cons_kind, state.cons_normal)

    def _undo(self, state) -> None:
        """Back to the start of the rejected step (the colliders have not responded yet: their
        contact flags are still those of the step before, and x is where they left it)."""
        self._undo_kernel(state.v, state.dv, state.cons_kind, state.cons_normal, state.x,
                          state.x_prev)

    @ti.kernel
    def _keep_kernel(self, v: ti.template(), dv: ti.template(), kind: ti.template(),
                     normal: ti.template()):
        for i in range(v.shape[0]):
            self._v0[i] = v[i]
            self._dv0[i] = dv[i]
            self._kind0[i] = kind[i]
            self._normal0[i] = normal[i]

    @ti.kernel
    def _undo_kernel(self, v: ti.template(), dv: ti.template(), kind: ti.template(),
                     normal: ti.template(), x: ti.template(), x_prev: ti.template()):
        for i in range(v.shape[0]):
            v[i] = self._v0[i]
            dv[i] = self._dv0[i]
            kind[i] = self._kind0[i]
            normal[i] = self._normal0[i]
            x[i] = x_prev[i]

    def _acceptable(self, growth: float, accept_from: float = math.inf) -> bool:
        """Whether a substep whose largest thread strain grew by ``growth`` [-] is kept: at
        most ``max_strain_change``, or from ``accept_from`` up to SIZE_INDEPENDENT_CAP times
        it (a growth the substep's size does not make). NaN is not."""
        return growth <= self.max_strain_change or (
            accept_from <= growth <= SIZE_INDEPENDENT_CAP * self.max_strain_change)

    def _step(self, state, control, dt: float, *, check: bool,
              accept_from: float = math.inf) -> StepReport | None:
        """One linearised step; None (nothing responded yet) when ``check`` finds the largest
        change of a thread's strain not :meth:`_acceptable` (the change, measured on every
        step while ``max_strain_change`` is set, is left in ``self._growth`` [-])."""
        self._before(state, dt)
        self.assemble(state, control, dt)
        if not self.warm_start:
            state.dv.fill(0.0)
        self.pcg.extra_terms = self.implicit_terms
        atol = self.force_tolerance * STANDARD_GRAVITY * dt * self._mass_norm
        rep = self.pcg.solve(self.model.system, state.dv, state.cons_kind, state.cons_normal,
                             absolute_tolerance=atol, positions=state.x)
        self._lap("solve")
        self._integrate(state.x, state.v, state.dv, dt)
        if self.max_strain_change > 0.0:
            self._growth = self.model.stretch.max_strain_change(state.x, state.x_prev)
            if check and not self._acceptable(self._growth, accept_from):
                self._lap("other")
                return None
        self._after(state, dt)
        status = "ok" if rep.converged else "cg-not-converged"
        if not math.isfinite(rep.residual):
            status = "nan"
        return StepReport(dt=dt, cg_iterations=rep.iterations, cg_residual=rep.residual,
                          converged=rep.converged, status=status)

    @ti.kernel
    def _integrate(self, x: ti.template(), v: ti.template(), dv: ti.template(), dt: float):
        for i in range(x.shape[0]):
            if self.model.inv_mass[i] == 0.0:
                v[i] = ti.Vector.zero(float, 3)
                dv[i] = ti.Vector.zero(float, 3)
            else:
                v[i] += dv[i]
                x[i] += dt * v[i]
