"""Preconditioned conjugate gradients with the Baraff–Witkin constraint filter.

Solves A Δv = b for a :class:`physics.linalg.bsr.BlockSparseMatrix` where each particle's
velocity change is filtered by S_i: identity (free), I − nnᵀ (contact along normal n) or 0
(pinned) — Baraff & Witkin 1998, "Large steps in cloth simulation", §5.3 (modified PCG).
Stops when ‖S(b − AΔv)‖ ≤ tol·‖S b‖, at the iteration cap, or when rounding has taken over
(the residual, once near the float type's floor, has grown DIVERGENCE-fold squared).
All vectors live in fields allocated once; reductions accumulate in float64. On a CPU backend
the whole solve is one kernel launch (serial loops); elsewhere each iteration is one launch
of parallel loops.
"""


from dataclasses import dataclass

import numpy as np
import taichi as ti

from physics.linalg.backend import on_cpu
from physics.linalg.filter import apply_filter

# Slots of the scalar field.
DELTA, DELTA_OLD, CQ, RR, BB, TOL2, DONE, ITERS, ALPHA, BETA, RR_MIN, FLOOR2 = range(12)
SCALAR_COUNT = 12
#: A solve stops (DONE = 3, not converged, with its last iterate) once rounding has taken
#: over: its smallest ‖r‖ so far is within FLOOR·ε·‖S b‖ (ε of the field type) and ‖r‖² has
#: grown DIVERGENCE-fold over it since. (In float32 at the physics default tolerance, 1e-5, a
#: contact scene's residual reached its floor, 1.4e-5 of ‖b‖, in two iterations, then grew, the
#: recursive residual no longer orthogonal, to 1e+25 in 40 and NaN by 80; float64 does the
#: same when asked for less than its own floor, about 1e-15.) Above the floor the residual's
#: norm is not monotone in PCG and may grow as much: a 4-particle patch landing on a slope
#: went from 5e-7 to 7e-5 of ‖b‖ in its second iteration, and converged.
DIVERGENCE = 1e4
FLOOR = 1e3
CHECK_EVERY = 4  # iterations between reads of the residual from Python (at first)
MAX_CHECK_EVERY = 16  # ... and at most, for long solves
# "jacobi": inverse of the diagonal entries; "block-jacobi": inverse of each particle's 3×3
# diagonal block (exact for the stiff along-thread blocks nnᵀ of any orientation); "lines":
# block-tridiagonal (or pentadiagonal) solves along every thread line (physics.linalg.lines;
# needs the grids); "two-level": "lines" plus a coarse correction by rigid patch motions
# (physics.linalg.coarse, needs the positions); "none".
PRECONDITIONERS = ("jacobi", "block-jacobi", "lines", "two-level", "none")


@dataclass
class SolveReport:
    """What one linear solve did."""

    iterations: int
    residual: float  # relative residual ‖S(b − AΔv)‖ / ‖S b‖
    converged: bool


@ti.data_oriented
class PCGSolver:
    """PCG over a block-sparse matrix (its row-by-row product), buffers allocated once.

    Parameters
    ----------
    n : int, number of particles
    tolerance : float, relative residual to reach
    max_iterations : int, iteration cap
    preconditioner : one of PRECONDITIONERS
    lines : physics.linalg.lines.LinePreconditioner, required by "lines" and "two-level"
    coarse : physics.linalg.coarse.CoarseSpace, required by "two-level"
    single_launch : bool or None, run the whole solve in one kernel launch, its loops serial
        (see :meth:`_iterate_all`); None (default) chooses it on the CPU backends, where it
        was the faster path at every size measured, also against two threads (drop scene,
        N = 128 on the 2-core development machine: 3.5 against 4.0 ms per iteration), and
        the per-iteration launches (parallel loops) on a GPU. Terms that are not fused
        (``matvec_add`` from Python) need the per-iteration launches and get them either way.
    """

    def __init__(self, n: int, *, tolerance: float = 1e-5, max_iterations: int = 500,
                 preconditioner: str = "block-jacobi", lines=None, coarse=None,
                 single_launch: bool | None = None):
        if preconditioner not in PRECONDITIONERS:
            raise ValueError(f"unknown preconditioner {preconditioner!r}")
        if preconditioner in ("lines", "two-level") and lines is None:
            raise ValueError(f"the {preconditioner!r} preconditioner needs lines=...")
        if preconditioner == "two-level" and coarse is None:
            raise ValueError("the 'two-level' preconditioner needs coarse=...")
        self.use_lines = preconditioner in ("lines", "two-level")
        self.use_coarse = preconditioner == "two-level"
        self.lines = lines if self.use_lines else None
        self.coarse = coarse if self.use_coarse else None
        self.n = n
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.preconditioner = preconditioner
        self.single_launch = on_cpu() if single_launch is None else bool(single_launch)
        self.r = ti.Vector.field(3, float, n)
        self.s = ti.Vector.field(3, float, n)
        self.c = ti.Vector.field(3, float, n)
        self.q = ti.Vector.field(3, float, n)
        self.qx = ti.Vector.field(3, float, n)  # the extra terms' product (A_extra p)
        self.inv_diag = ti.Matrix.field(3, 3, float, n)
        self.scalars = ti.field(ti.f64, SCALAR_COUNT)
        # (FLOOR·ε)² of the vectors' float type: the rounding floor of ‖r‖² / ‖S b‖²
        eps = float(np.finfo(np.float32 if self.r.dtype == ti.f32 else np.float64).eps)
        self._floor2 = (FLOOR * eps) ** 2
        # Implicit terms whose couplings change every step: objects with matvec_add(p, y),
        # y += (term) p, called before every iteration's launch; a term that also has the
        # ti.func ``row_gather(i, p)`` (its row i of the product, a gather) is instead fused
        # into the iteration's matrix-vector loop (one launch and one pass over the
        # particles fewer per iteration). At most one term is fused; terms whose
        # ``couples_particles`` is False (diagonal only) are skipped.
        self.extra_terms: list = []

    @ti.kernel
    def _prepare(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                 normal: ti.template(), mode: ti.template()):
        for i in range(self.n):
            d = ti.Matrix.identity(float, 3)
            blk = A.blocks[A.diag_slot[i]]
            if ti.static(mode == "jacobi"):
                for j in ti.static(range(3)):
                    d[j, j] = 1.0 / blk[j, j] if blk[j, j] > 0 else 1.0
            elif ti.static(mode == "block-jacobi"):
                if blk.determinant() > 0:
                    d = blk.inverse()
            self.inv_diag[i] = d
            x[i] = apply_filter(kind[i], normal[i], x[i])

    @ti.kernel
    def _residual(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                  normal: ti.template(), extra: ti.template(), pos: ti.template(),
                  fused: ti.template(), term: ti.template()):
        for k in ti.static(range(SCALAR_COUNT)):
            self.scalars[k] = 0.0
        # The reductions run serially, in particle order: a parallel float sum's order (and
        # its last bits) depends on thread timing, and with it the tolerance and the solve.
        A.clear_product(self.q, self.n)  # q: the product's partial sums (free until then)
        ti.loop_config(serialize=True)
        for i in range(self.n):
            ax = A.product_row(i, x, self.q)
            if ti.static(fused):
                ax += term.row_gather(i, x)
            if ti.static(extra):
                ax += self.qx[i]
                self.qx[i] = ti.Vector.zero(float, 3)
            r = apply_filter(kind[i], normal[i], A.rhs[i] - ax)
            b = apply_filter(kind[i], normal[i], A.rhs[i])
            self.r[i] = r
            if ti.static(not self.use_lines):
                s = self.inv_diag[i] @ r
                self.s[i] = s
                self.c[i] = apply_filter(kind[i], normal[i], s)
                self.scalars[DELTA] += ti.cast(r.dot(s), ti.f64)
            self.scalars[RR] += ti.cast(r.dot(r), ti.f64)
            self.scalars[BB] += ti.cast(b.dot(b), ti.f64)
        if ti.static(self.use_lines):
            self.lines.sweep(self.r, kind, normal, self.lines.line_count)
            if ti.static(self.use_coarse):
                self.coarse.restrict_and_solve(self.r, pos, kind, normal, 1)
            ti.loop_config(serialize=True)
            for i in range(self.n):
                s = self.lines.gathered(i, kind[i], normal[i])
                if ti.static(self.use_coarse):
                    s += self.coarse.prolonged(i, pos, kind, normal)
                self.s[i] = s
                self.c[i] = s
                self.scalars[DELTA] += ti.cast(self.r[i].dot(s), ti.f64)
        self.scalars[RR_MIN] = self.scalars[RR]

    @ti.kernel
    def _iterate(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                 normal: ti.template(), extra: ti.template(), pos: ti.template(),
                 fused: ti.template(), term: ti.template()):
        """One PCG iteration in one launch (see :meth:`_iteration`)."""
        self._iteration(A, x, kind, normal, extra, pos, fused, term)

    @ti.kernel
    def _iterate_all(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                     normal: ti.template(), pos: ti.template(), fused: ti.template(),
                     term: ti.template(), cap: ti.f64):
        """The whole solve in one launch: iterations until DONE is set or ITERS reaches cap.

        The loop around the iterations makes every loop inside them serial (one task, no
        thread-pool dispatch and no Python between iterations): for the CPU, where the
        launches and dispatches of :meth:`_iterate` cost as much as the arithmetic on one
        thread (Taichi's kernel profiler on the drop scene at N = 64: about 0.5 ms of each
        1.1 ms iteration outside the loops' tasks) and two threads did not speed the loops.
        """
        while self.scalars[DONE] == 0.0 and self.scalars[ITERS] < cap:
            self._iteration(A, x, kind, normal, False, pos, fused, term)

    @ti.func
    def _iteration(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                   normal: ti.template(), extra: ti.template(), pos: ti.template(),
                   fused: ti.template(), term: ti.template()):
        """One PCG iteration (three loops, parallel at a kernel's top level, serial steps
        between).

        q = S(A c + q_extra); α = δ/(c·q); x += α c; r −= α q; s = P⁻¹ r; δ = r·s;
        β = δ/δ_old; c = S(s + β c). ``q_extra`` (self.qx, the extra terms' product of c,
        filled before the launch) is cleared for the next iteration; a ``fused`` term adds its
        row gather ``term.row_gather(i, c)`` in the same loop. Once DONE is set every
        loop is empty, so iterations launched past convergence cost only their launch.
        """
        m = self.n if self.scalars[DONE] == 0.0 else 0
        self.scalars[CQ] = 0.0
        A.clear_product(self.q, m)
        for i in range(m):
            ac = A.product_row(i, self.c, self.q)
            if ti.static(fused):
                ac += term.row_gather(i, self.c)
            if ti.static(extra):
                ac += self.qx[i]
                self.qx[i] = ti.Vector.zero(float, 3)
            qi = apply_filter(kind[i], normal[i], ac)
            self.q[i] = qi
            self.scalars[CQ] += ti.cast(self.c[i].dot(qi), ti.f64)
        if m > 0:
            # not positive definite along c, or NaN (written so: fast math folds NaN tests
            # such as x != x, not this comparison): stop
            if not self.scalars[CQ] > 0.0:
                self.scalars[DONE] = 2.0
            else:
                self.scalars[ALPHA] = self.scalars[DELTA] / self.scalars[CQ]
                self.scalars[DELTA_OLD] = self.scalars[DELTA]
                self.scalars[DELTA] = 0.0
                self.scalars[RR] = 0.0
                self.scalars[ITERS] += 1.0
        m2 = self.n if self.scalars[DONE] == 0.0 else 0
        alpha = ti.cast(self.scalars[ALPHA], float)
        for i in range(m2):
            x[i] += alpha * self.c[i]
            r = self.r[i] - alpha * self.q[i]
            self.r[i] = r
            if ti.static(not self.use_lines):
                s = self.inv_diag[i] @ r
                self.s[i] = s
                self.scalars[DELTA] += ti.cast(r.dot(s), ti.f64)
            self.scalars[RR] += ti.cast(r.dot(r), ti.f64)
        if m2 > 0:
            self._stop_test()
        if ti.static(self.use_lines):
            live = self.scalars[DONE] == 0.0
            self.lines.sweep(self.r, kind, normal, self.lines.line_count if live else 0)
            if ti.static(self.use_coarse):
                self.coarse.restrict_and_solve(self.r, pos, kind, normal, live)
            m2 = self.n if live else 0
            for i in range(m2):
                s = self.lines.gathered(i, kind[i], normal[i])
                if ti.static(self.use_coarse):
                    s += self.coarse.prolonged(i, pos, kind, normal)
                self.s[i] = s
                self.scalars[DELTA] += ti.cast(self.r[i].dot(s), ti.f64)
            if m2 > 0:
                self.scalars[BETA] = self.scalars[DELTA] / self.scalars[DELTA_OLD]
        elif m2 > 0 and self.scalars[DONE] == 0.0:
            self.scalars[BETA] = self.scalars[DELTA] / self.scalars[DELTA_OLD]
        m3 = self.n if self.scalars[DONE] == 0.0 else 0
        beta = ti.cast(self.scalars[BETA], float)
        for i in range(m3):
            self.c[i] = apply_filter(kind[i], normal[i], self.s[i] + beta * self.c[i])

    @ti.func
    def _stop_test(self):
        """After an iteration's residual: DONE = 1 at the tolerance; 3 once the smallest ‖r‖²
        so far is at the rounding floor (FLOOR2) and ‖r‖² has grown DIVERGENCE-fold over it;
        else keep the smallest. (A NaN residual is left to the next iteration's c·q test:
        Taichi compiles with fast math, under which ``rr != rr`` folds to False.)"""
        rr = self.scalars[RR]
        low = self.scalars[RR_MIN]
        if rr <= self.scalars[TOL2]:
            self.scalars[DONE] = 1.0
        elif low <= self.scalars[FLOOR2] and rr > DIVERGENCE * low:
            self.scalars[DONE] = 3.0
        else:
            self.scalars[RR_MIN] = ti.min(low, rr)

    @ti.kernel
    def _apply(self, kind: ti.template(), normal: ti.template(), pos: ti.template()):
        """self.s = M⁻¹ self.r (the preconditioner alone, after _prepare / factor / build)."""
        if ti.static(self.use_lines):
            self.lines.sweep(self.r, kind, normal, self.lines.line_count)
            if ti.static(self.use_coarse):
                self.coarse.restrict_and_solve(self.r, pos, kind, normal, 1)
        for i in range(self.n):
            s = ti.Vector.zero(float, 3)
            if ti.static(self.use_lines):
                s = self.lines.gathered(i, kind[i], normal[i])
                if ti.static(self.use_coarse):
                    s += self.coarse.prolonged(i, pos, kind, normal)
            else:
                s = apply_filter(kind[i], normal[i], self.inv_diag[i] @ self.r[i])
            self.s[i] = s

    def apply_preconditioner(self, A, r: np.ndarray, kind, normal, *,
                             positions=None) -> np.ndarray:
        """M⁻¹ r for an (n, 3) array r, M⁻¹ built from A as :meth:`solve` builds it (the
        filter included: the result is S M⁻¹ S r). For tests and analysis; resets nothing
        that :meth:`solve` relies on. Units: those of A⁻¹ r."""
        if self.use_coarse and positions is None:
            raise ValueError("the 'two-level' preconditioner needs positions=...")
        self.s.fill(0.0)
        self._prepare(A, self.s, kind, normal, self.preconditioner)
        pos = positions if self.use_coarse else self.s
        if self.use_lines:
            self.lines.factor(A, kind, normal)
        if self.use_coarse:
            self.coarse.build(A, pos, kind, normal)
        self.r.from_numpy(np.asarray(r, dtype=np.float64).reshape(self.n, 3))
        self._apply(kind, normal, pos)
        return self.s.to_numpy()

    @ti.kernel
    def _set_tolerance(self, tol2: ti.f64, floor2: ti.f64):
        self.scalars[TOL2] = tol2
        self.scalars[FLOOR2] = floor2
        self.scalars[DONE] = 0.0

    @ti.kernel
    def _zero_extra(self):
        for i in range(self.n):
            self.qx[i] = ti.Vector.zero(float, 3)

    def solve(self, A, x, kind, normal, *, absolute_tolerance: float = 0.0,
              positions=None) -> SolveReport:
        """Solve A x = A.rhs in place (x holds the initial guess), filtered by (kind, normal).

        Stops when ‖S(b − A x)‖ ≤ max(tolerance·‖S b‖, absolute_tolerance) (units of b).
        ``positions`` (the particles' current positions [m]) is needed by "two-level".
        """
        if self.use_coarse and positions is None:
            raise ValueError("the 'two-level' preconditioner needs positions=...")
        pos = positions if self.use_coarse else x
        fused = [t for t in self.extra_terms if hasattr(t, "row_gather")][:1]
        term = fused[0] if fused else self
        rest = [t for t in self.extra_terms
                if t is not term and getattr(t, "couples_particles", True)]
        extra = bool(rest)
        self._prepare(A, x, kind, normal, self.preconditioner)
        if self.use_lines:
            self.lines.factor(A, kind, normal)
        if self.use_coarse:
            self.coarse.build(A, pos, kind, normal)
        if extra:
            self._zero_extra()
            for t in rest:
                t.matvec_add(x, self.qx)
        self._residual(A, x, kind, normal, extra, pos, bool(fused), term)
        bb = self.scalars[BB]
        if bb == 0.0:
            return SolveReport(0, 0.0, True)
        tol2 = max(self.tolerance ** 2 * bb, absolute_tolerance ** 2)
        self._set_tolerance(tol2, self._floor2 * bb)
        rr = self.scalars[RR]
        it = 0
        done = rr <= tol2
        if not done and self.single_launch and not extra:
            self._iterate_all(A, x, kind, normal, pos, bool(fused), term,
                              float(self.max_iterations))
            # two element reads (a to_numpy of the scalars costs ~20 of them here)
            rr, it = self.scalars[RR], int(self.scalars[ITERS])
            done = True
        while not done and it < self.max_iterations:
            # Long solves are checked less often (a launch past convergence costs ~2 launches).
            chunk = min(max(CHECK_EVERY, it // 8), MAX_CHECK_EVERY, self.max_iterations - it)
            for _ in range(chunk):
                for t in rest:
                    t.matvec_add(self.c, self.qx)
                self._iterate(A, x, kind, normal, extra, pos, bool(fused), term)
            flags = self.scalars.to_numpy()
            rr = flags[RR]
            it = int(flags[ITERS]) if flags[DONE] != 0.0 else it + chunk
            done = flags[DONE] != 0.0
        residual = (rr / bb) ** 0.5
        return SolveReport(it, residual, rr <= tol2)
