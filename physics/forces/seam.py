"""Seam pairs (§7): sewing attraction while open, a stiff zero-length spring once sewn.

For a seam pair (a, b) with d = x_b − x_a, l = |d|:

* **open** — a gravity-like pull of every particle toward the midpoint of the pair,
  F_a = g m_a d/s, F_b = −g m_b d/s with s = √(l² + ε²): a constant acceleration g [m/s²]
  (the sewing gain, ramped by :class:`physics.sewing.SeamSet`) while l ≫ ε, and a linear
  spring of stiffness g m/ε near contact, so the pull vanishes smoothly at l = 0 instead of
  flipping direction (chattering). With J = g (I − d dᵀ/s²)/s (positive definite, since
  l < s): ∂F_a/∂x_a = −m_a J, ∂F_a/∂x_b = m_a J, ∂F_b/∂x_a = m_b J, ∂F_b/∂x_b = −m_b J.
  Unequal masses make that Jacobian unsymmetric; the solver form (``psd``) puts √(m_a m_b)
  on the off-diagonal blocks, which gives −(√m_a, −√m_b)(√m_a, −√m_b)ᵀ ⊗ J: symmetric and
  negative semi-definite, with the exact diagonal blocks the Jacobi preconditioner reads.
  A dashpot on the relative velocity, F_a = c_o (v_b − v_a), c_o = m̄·r (r [1/s], m̄ the
  mean mass), caps the closing speed near g/r so the panels do not slam.

  *Lifted target.* Where the midpoint of an open pair lies inside the body (front and back
  shoulder seams start on either side of the shoulder), the pull toward it would press both
  particles into the body. Each pair has an offset δ (field ``lift``, set per step by
  :class:`physics.seam_lift.SeamLift`, zero otherwise) that moves its target to
  (x_a + x_b)/2 + δ, just outside the body: a is pulled along e_a = d + 2δ, b along
  e_b = −d + 2δ (both = ±d when δ = 0), F_a = g m_a e_a/s_a, s_a = √(|e_a|² + ε²), and
  likewise b. δ is held constant within a step, so ∂F_a/∂x_a = −m_a J_a, ∂F_a/∂x_b = m_a J_a,
  ∂F_b/∂x_a = m_b J_b, ∂F_b/∂x_b = −m_b J_b with J = g (I − u uᵀ)/s per side; the solver form
  uses J̄ = (J_a + J_b)/2 in all four blocks (symmetric, negative semi-definite as above).
* **sewn** — a zero-length spring F_a = k_s (x_b − x_a) with Rayleigh damping
  F_a = c_s (v_b − v_a), c_s = β_s k_s; ∂F_a/∂x_a = −k_s I, ∂F_a/∂x_b = k_s I (symmetric).
* **closing** — a pair the attraction could not bring together (the body or the fabric holds
  it) is zipped: a spring of stiffness k_c (slot ``CLOSING_STIFFNESS``, default k_s: it must win
  against the fabric where a seam junction is short of length) with a rest length L that
  starts at the pair's gap and shrinks at a set speed (physics.sewing.SeamSet.start_closing),
  F_a = k_c (l − L) u, u = d/l; ∂F_a/∂x_b = k_c [u uᵀ + (1 − L/l)(I − u uᵀ)] (the solver
  form clamps 1 − L/l at 0), ∂F_a/∂x_a = −∂F_a/∂x_b. It becomes sewn within the tolerance.

The sewn flag of each pair lives in the field ``sewn`` (set by the seam set's update kernel).
Parameters that change at run time sit in the small field ``params`` (see the slot names).
:class:`SeamBendingForce` is thread bending across a seam, switched on by its pair's flag.
"""


import numpy as np
import taichi as ti

from physics.forces.bending import BendingForce
from physics.forces.interaction import InteractionSet

# Slots of ``SeamForce.params``.
GAIN, SMOOTHING, SEAM_STIFFNESS, SEAM_DAMPING, OPEN_DAMPING_RATE, CLOSING_STIFFNESS = range(6)
PARAM_COUNT = 6
# States of a pair (``SeamForce.sewn``).
OPEN, SEWN, CLOSING = 0, 1, 2


@ti.data_oriented
class SeamForce(InteractionSet):
    """Seam pairs (a, b).

    Parameters
    ----------
    indices : (k, 2) int, particle pairs (a, b)
    mass : (k, 2) float, masses of a and b [kg]
    seam_stiffness : float, k_s of a sewn pair [N/m]
    seam_damping : float, c_s of a sewn pair [N·s/m]
    smoothing : float, ε, length below which the attraction turns into a spring [m]
    """

    arity = 2

    def __init__(self, indices, mass, seam_stiffness: float, seam_damping: float,
                 smoothing: float):
        super().__init__(indices)
        n = max(self.count, 1)
        self.mass = ti.Vector.field(2, float, n)
        self.sewn = ti.field(ti.i32, n)
        self.params = ti.field(float, PARAM_COUNT)
        self.lift = ti.Vector.field(3, float, n)  # target offset δ of open pairs [m]
        self.rest_length = ti.field(float, n)  # rest length L of closing pairs [m]
        if self.count:
            self.mass.from_numpy(np.asarray(mass, dtype=np.float64).reshape(-1, 2))
        values = np.zeros(PARAM_COUNT)
        values[SMOOTHING] = smoothing
        values[SEAM_STIFFNESS] = seam_stiffness
        values[SEAM_DAMPING] = seam_damping
        values[CLOSING_STIFFNESS] = seam_stiffness
        self.params.from_numpy(values)

    def set_params(self, values: np.ndarray) -> None:
        """Write all run-time parameters at once ((PARAM_COUNT,) float, slots above)."""
        self.params.from_numpy(np.asarray(values, dtype=np.float64))

    def params_np(self) -> np.ndarray:
        """The run-time parameters as a numpy array."""
        return self.params.to_numpy()

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        a = self.idx[k, 0]
        b = self.idx[k, 1]
        d = x[b] - x[a]
        dv = v[b] - v[a]
        eye = ti.Matrix.identity(float, 3)
        m = self.mass[k]
        # Per-block weights: F_a = wa·(...), F_b = −wb·(...); jac blocks aa, ab, ba, bb.
        fa = ti.Vector.zero(float, 3)
        fb = ti.Vector.zero(float, 3)
        kaa = ti.Matrix.zero(float, 3, 3)
        kab = ti.Matrix.zero(float, 3, 3)
        kba = ti.Matrix.zero(float, 3, 3)
        kbb = ti.Matrix.zero(float, 3, 3)
        c = 0.0
        if self.sewn[k] == CLOSING:
            kc = self.params[CLOSING_STIFFNESS]
            c = self.params[SEAM_DAMPING] * kc / self.params[SEAM_STIFFNESS]
            length = ti.max(d.norm(), 1e-12)
            u = d / length
            uu = u.outer_product(u)
            lateral = 1.0 - self.rest_length[k] / length
            if ti.static(psd):
                lateral = ti.max(lateral, 0.0)
            fa = kc * (length - self.rest_length[k]) * u
            fb = -fa
            kab = kc * (uu + lateral * (eye - uu))
            kba = kab
            kaa = -kab
            kbb = -kab
        elif self.sewn[k] == SEWN:
            ks = self.params[SEAM_STIFFNESS]
            c = self.params[SEAM_DAMPING]
            fa = ks * d
            fb = -fa
            kaa = -ks * eye
            kab = ks * eye
            kba = ks * eye
            kbb = -ks * eye
        else:
            g = self.params[GAIN]
            eps = self.params[SMOOTHING]
            ea = d + 2.0 * self.lift[k]
            eb = -d + 2.0 * self.lift[k]
            sa = ti.sqrt(ea.dot(ea) + eps * eps)
            sb = ti.sqrt(eb.dot(eb) + eps * eps)
            ua = ea / sa
            ub = eb / sb
            ja = g * (eye - ua.outer_product(ua)) / sa
            jb = g * (eye - ub.outer_product(ub)) / sb
            fa = g * m[0] * ua
            fb = g * m[1] * ub
            kaa = -m[0] * ja
            kab = m[0] * ja
            kba = m[1] * jb
            kbb = -m[1] * jb
            if ti.static(psd):
                jm = 0.5 * (ja + jb)
                off = ti.sqrt(m[0] * m[1])
                kaa = -m[0] * jm
                kab = off * jm
                kba = off * jm
                kbb = -m[1] * jm
            c = 0.5 * (m[0] + m[1]) * self.params[OPEN_DAMPING_RATE]
        fa += c * dv
        fb -= c * dv
        F = ti.Matrix.zero(float, 2, 3)
        jx = ti.Matrix.zero(float, 6, 6)
        jv = ti.Matrix.zero(float, 6, 6)
        for i in ti.static(range(3)):
            F[0, i] = fa[i]
            F[1, i] = fb[i]
            jv[i, i] = -c
            jv[i, 3 + i] = c
            jv[3 + i, i] = c
            jv[3 + i, 3 + i] = -c
        for i, j in ti.static(ti.ndrange(3, 3)):
            jx[i, j] = kaa[i, j]
            jx[i, 3 + j] = kab[i, j]
            jx[3 + i, j] = kba[i, j]
            jx[3 + i, 3 + j] = kbb[i, j]
        return F, jx, jv


@ti.data_oriented
class SeamBendingForce(BendingForce):
    """Bending triples across seams (§8), active only once their seam pair is sewn.

    The same thread bending as :class:`physics.forces.bending.BendingForce` (energy, Jacobians
    and damping), multiplied by the sewn flag of one seam pair per triple: before the pair is
    sewn its two sides may be far apart, and a bend measured across the open gap would only
    fight the attraction.

    Parameters
    ----------
    indices : (t, 3) int, triples (a, b, c), b at the seam
    stiffness : (t,) float [N·m]; damping : (t,) float [N·s/m] (as BendingForce)
    pair : (t,) int, the seam pair (row of the SeamForce) that switches each triple on
    seams : SeamForce, whose ``sewn`` field is read
    """

    arity = 3

    def __init__(self, indices, stiffness, damping, pair, seams: SeamForce):
        super().__init__(indices, stiffness, damping)
        self.seams = seams
        self.pair = ti.field(ti.i32, max(self.count, 1))
        if self.count:
            self.pair.from_numpy(np.asarray(pair, dtype=np.int32).ravel())

    @ti.func
    def _on(self, k):
        """1 once triple k's seam pair is sewn, else 0."""
        on = 0.0
        if self.seams.sewn[self.pair[k]] == SEWN:
            on = 1.0
        return on

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        F, jx, jv = BendingForce.evaluate(self, k, x, v, psd)
        on = self._on(k)
        return on * F, on * jx, on * jv

    @ti.func
    def evaluate_low_rank(self, k, x: ti.template(), v: ti.template()):
        F, G, w_x, w_v = BendingForce.evaluate_low_rank(self, k, x, v)
        on = self._on(k)
        return on * F, G, on * w_x, on * w_v
