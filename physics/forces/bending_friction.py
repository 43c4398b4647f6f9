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
|κ_s − κ_p| = θ_y = κ_y·l̄ (stick, slip, return map and deferred commits:
physics.forces.slider). m is refreshed from the positions at every commit. In-plane turning
of a thread (κb along the normal, κ_s = 0) meets no friction.

∂κ_s/∂e1 = (2 e2×m − κ_s(|e2| ê1 + e2))/D, ∂κ_s/∂e2 = (2 m×e1 − κ_s(|e1| ê2 + e1))/D,
D = |e1||e2| + e1·e2, e1 = x_b − x_a, e2 = x_c − x_b (m held fixed).
"""


import numpy as np
import taichi as ti

from physics.forces.angle import MIN_LENGTH
from physics.forces.bending import MIN_ONE_PLUS_COS
from physics.forces.slider import SliderSet


@ti.func
def signed_turning(xa, xb, xc, m):
    """κ_s = m·κb and its gradients (g1, g2) with respect to e1 = xb − xa and e2 = xc − xb."""
    e1 = xb - xa
    e2 = xc - xb
    l1 = ti.max(e1.norm(), MIN_LENGTH)
    l2 = ti.max(e2.norm(), MIN_LENGTH)
    # D = |e1||e2|(1 + cos θ), clamped as the bending force clamps 1 + cos θ.
    d = ti.max(l1 * l2 + e1.dot(e2), MIN_ONE_PLUS_COS * l1 * l2)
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
class BendingFriction(SliderSet):
    """Thread triples (a, b, c) with the particles (d, e) across the thread at b.

    Parameters
    ----------
    indices : (k, 3) int, the bending triples
    across_indices : (k, 2) int, (d, e): e − d points across the thread at b (d or e may be b
        itself on the cloth's edge)
    stiffness : (k,) float [N·m], k_f = K_f·A/l̄²
    limit : (k,) float [-], θ_y = κ_y·l̄, the slip limit of κ_s − κ_p
    """

    state_fields = ("frame",)

    def __init__(self, indices, across_indices, stiffness, limit):
        super().__init__(indices, stiffness, limit)
        n = max(self.count, 1)
        self.across_idx = ti.field(ti.i32, shape=(n, 2))
        self.frame = ti.Vector.field(3, float, n)  # m, lagged
        if self.count:
            self.across_idx.from_numpy(np.asarray(across_indices, dtype=np.int32).reshape(-1, 2))

    @ti.func
    def measure(self, k, x: ti.template()):
        """κ_s and its gradient (row p = ∂κ_s/∂x_p, m held fixed)."""
        ks, g1, g2 = signed_turning(x[self.idx[k, 0]], x[self.idx[k, 1]], x[self.idx[k, 2]],
                                    self.frame[k])
        grad = ti.Matrix.zero(float, 3, 3)
        for i in ti.static(range(3)):
            grad[0, i] = -g1[i]
            grad[1, i] = g1[i] - g2[i]
            grad[2, i] = g2[i]
        return ks, grad

    @ti.func
    def refresh(self, k, x: ti.template()):
        m = across(x[self.idx[k, 0]], x[self.idx[k, 1]], x[self.idx[k, 2]],
                   x[self.across_idx[k, 0]], x[self.across_idx[k, 1]])
        if m.norm() > 0.0:
            self.frame[k] = m
