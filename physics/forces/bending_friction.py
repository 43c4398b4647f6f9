"""Frictional bending hysteresis of a thread (KES-FB2's 2HB): a Jenkins element per bending node.

The moment per unit width is M = B·κ + M_f (B's part is physics.forces.bending). M_f comes
from a Coulomb slider in series with a stiff spring K_f: while the slider sticks,
M_f = K_f·(κ − κ_p); once |M_f| reaches HB = 2HB/2 the slider slips and κ_p follows, so
|M_f| ≤ HB. Bent one way past the yield curvature κ_y = HB/K_f, M = B·κ + HB; back the other
way, B·κ − HB: a loop of full width 2HB, which is what KES-FB2 reports (at K = ±1 cm⁻¹), and
of slope B on both branches beyond κ_y (KES's B). The loop's area is the work the slider
dissipates; at rest the slider holds whatever moment it stuck at, as real cloth keeps a
crease, where a viscous stand-in would relax to zero.

Discretisation, per thread triple (a, b, c) as the bending force: the signed turning
κ_s = m·κb, with κb = 2 e1×e2/(|e1||e2| + e1·e2) the curvature binormal of Bergou et al.
2008 (|κb| = 2 tan(θ/2), the bending force's curvature; smooth through θ = 0) and m the unit
vector across the thread in the cloth's plane at b (from b's neighbours across, lagged: set
at the start of each step), along which κb points when the thread bends out of the plane.
Spring energy ½ k_f (κ_s − κ_p)², k_f = K_f·A/l̄² [N·m] as k = B·A/l̄²; the slider slips at
|κ_s − κ_p| = θ_y = κ_y·l̄. In a step, a node at its limit whose turning keeps going the way
it slips (g·v, the rate of κ_s) is sliding: a constant moment, no stiffness; every other
node sticks (stiffness k_f g gᵀ, Gauss–Newton). After each accepted step
:meth:`BendingFriction.after_step` updates m and moves κ_p back inside the limit (the
return map). In-plane turning of a thread (κb along the normal, κ_s = 0) meets no friction.

∂κ_s/∂e1 = (2 e2×m − κ_s(|e2| ê1 + e2))/D, ∂κ_s/∂e2 = (2 m×e1 − κ_s(|e1| ê2 + e1))/D,
D = |e1||e2| + e1·e2, e1 = x_b − x_a, e2 = x_c − x_b (m held fixed).

The slip state (κ_p, m) is internal state of the force: :meth:`reset` (called by
physics.model.ClothModel.state) relaxes the slider in the flat pattern (κ_p = 0).
"""


import numpy as np
import taichi as ti

from physics.forces.interaction import InteractionSet

MIN_DENOMINATOR = 0.1  # D ≥ this · |e1||e2| (θ ≤ 154°, as the bending force's clamp)
MIN_LENGTH = 1e-12  # [m]


@ti.func
def signed_turning(xa, xb, xc, m):
    """κ_s = m·κb and its gradients (g1, g2) with respect to e1 = xb − xa and e2 = xc − xb."""
    e1 = xb - xa
    e2 = xc - xb
    l1 = ti.max(e1.norm(), MIN_LENGTH)
    l2 = ti.max(e2.norm(), MIN_LENGTH)
    d = ti.max(l1 * l2 + e1.dot(e2), MIN_DENOMINATOR * l1 * l2)
    ks = 2.0 * m.dot(e1.cross(e2)) / d
    g1 = (2.0 * e2.cross(m) - ks * (l2 * e1 / l1 + e2)) / d
    g2 = (2.0 * m.cross(e1) - ks * (l1 * e2 / l2 + e1)) / d
    return ks, g1, g2


@ti.func
def across(xa, xb, xc, xd, xe):
    """Unit vector across the thread a–b–c at b, in the plane of the cloth: xe − xd without
    its component along the thread (zero when degenerate)."""
    t = xc - xa
    t = t / ti.max(t.norm(), MIN_LENGTH)
    w = xe - xd
    w -= w.dot(t) * t
    out = ti.Vector.zero(float, 3)
    if w.norm() > MIN_LENGTH:
        out = w / w.norm()
    return out


@ti.data_oriented
class BendingFriction(InteractionSet):
    """Thread triples (a, b, c) with the particles (d, e) across the thread at b.

    Parameters
    ----------
    indices : (k, 3) int, the bending triples
    across_indices : (k, 2) int, (d, e): e − d points across the thread at b (d or e may be b
        itself on the cloth's edge)
    stiffness : (k,) float [N·m], k_f = K_f·A/l̄²
    limit : (k,) float [-], θ_y = κ_y·l̄, the slip limit of κ_s − κ_p
    """

    arity = 3

    def __init__(self, indices, across_indices, stiffness, limit):
        super().__init__(indices)
        n = max(self.count, 1)
        self.across_idx = ti.field(ti.i32, shape=(n, 2))
        self.stiffness = ti.field(float, n)
        self.limit = ti.field(float, n)
        self.plastic = ti.field(float, n)  # κ_p [-]
        self.frame = ti.Vector.field(3, float, n)  # m, lagged
        self.commit_each_step = True
        if self.count:
            self.across_idx.from_numpy(np.asarray(across_indices, dtype=np.int32).reshape(-1, 2))
            self.stiffness.from_numpy(np.asarray(stiffness, dtype=np.float64))
            self.limit.from_numpy(np.asarray(limit, dtype=np.float64))

    @ti.func
    def _geometry(self, k, x: ti.template()):
        a = self.idx[k, 0]
        b = self.idx[k, 1]
        c = self.idx[k, 2]
        return signed_turning(x[a], x[b], x[c], self.frame[k])

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        ks, g1, g2 = self._geometry(k, x)
        grad = ti.Matrix.zero(float, 3, 3)
        for i in ti.static(range(3)):
            grad[0, i] = -g1[i]
            grad[1, i] = g1[i] - g2[i]
            grad[2, i] = g2[i]
        rate = 0.0
        for p in ti.static(range(3)):
            vp = v[self.idx[k, p]]
            rate += grad[p, 0] * vp[0] + grad[p, 1] * vp[1] + grad[p, 2] * vp[2]
        stiff = self.stiffness[k]
        lim = self.limit[k]
        slip = ks - self.plastic[k]
        # Past the limit (a trial state, when commits are deferred) or at it and turning on:
        # the slider slips, a moment of ±k_f·θ_y without stiffness. Otherwise it sticks.
        sliding = ti.abs(slip) > lim or (ti.abs(slip) >= lim * (1.0 - 1e-9) and rate * slip > 0.0)
        moment = stiff * ti.min(ti.max(slip, -lim), lim)  # ∂E/∂κ_s
        kf = stiff
        if sliding:
            kf = 0.0
        F = -moment * grad
        jx = ti.Matrix.zero(float, 9, 9)
        for p, i in ti.static(ti.ndrange(3, 3)):
            for r, j in ti.static(ti.ndrange(3, 3)):
                jx[3 * p + i, 3 * r + j] = -kf * grad[p, i] * grad[r, j]
        return F, jx, ti.Matrix.zero(float, 9, 9)

    @ti.kernel
    def _update(self, x: ti.template(), reset: ti.template()):
        for k in range(self.count):
            a = self.idx[k, 0]
            b = self.idx[k, 1]
            c = self.idx[k, 2]
            m = across(x[a], x[b], x[c], x[self.across_idx[k, 0]], x[self.across_idx[k, 1]])
            if m.norm() > 0.0:
                self.frame[k] = m
            ks, g1, g2 = self._geometry(k, x)
            if ti.static(reset):
                self.plastic[k] = 0.0
            else:
                slip = ks - self.plastic[k]
                lim = self.limit[k]
                if slip > lim:
                    self.plastic[k] = ks - lim
                elif slip < -lim:
                    self.plastic[k] = ks + lim

    def reset(self, x) -> None:
        """Back to the start: m from positions ``x`` [m] and the slider relaxed in the flat
        pattern (κ_p = 0), where the cloth was woven and cut: a start bent away from flat
        has the friction of a monotone bend from flat to there (with commits deferred the
        rest state is that of a monotone bend whatever the start, as the cantilever lab
        uses it)."""
        if self.count:
            self._update(x, True)

    def after_step(self, x) -> None:
        """After an accepted step (positions ``x`` [m]): :meth:`commit`, unless
        ``commit_each_step`` is off (quasi-static loading: see :meth:`commit`)."""
        if self.commit_each_step:
            self.commit(x)

    def commit(self, x) -> None:
        """Take positions ``x`` [m] as the new history: the frame m from them, then the return
        map (κ_p moved back to within θ_y of κ_s).

        A dynamic simulation commits after every step (``commit_each_step``, the default). A
        quasi-static load increment settled by large implicit steps, each one Newton
        iteration, should commit once it has settled: until then every iteration sees the
        trial slip against the last committed κ_p, so whether a node slips follows from
        where it is (a consistent return map), not from the iterations' path.
        """
        if self.count:
            self._update(x, False)
