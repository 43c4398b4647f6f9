"""Shear at thread crossings (§2): change of the angle between the warp and weft threads.

At a crossing o with warp neighbour a and weft neighbour b (one triple per cell corner), with
φ the angle between x_a − x_o and x_b − x_o and φ0 its rest value in the flat pattern:
E = ½ k (φ − φ0)², k = G·A [N·m/rad], G the shear rigidity [N/(m·rad)] and A the corner's share
of the cell area [m²]. φ = acos(c) with c the cosine (physics.forces.angle), so
E' = k(φ − φ0)φ', E'' = k(φ'² + (φ − φ0)φ''), φ' = −1/√(1 − c²), φ'' = −c/(1 − c²)^{3/2}.
Damping on the shear rate: F = −β_h k (∇φ·v) ∇φ.
"""


import taichi as ti

from physics.forces.angle import angle_geometry, cosine_energy_terms
from physics.forces.interaction import InteractionSet

COS_LIMIT = 1.0 - 1e-9


@ti.func
def crossing_angle(xo, xa, xb):
    """The angle φ [rad] between x_a − x_o and x_b − x_o (c = cos φ clamped to ±COS_LIMIT),
    dφ/dc, d²φ/dc², and c's gradient (3, 3) [1/m] and Hessian (9, 9) [1/m²]
    (physics.forces.angle.angle_geometry)."""
    c, grad, hess = angle_geometry(xo, xa, xb, (-1.0, 1.0, 0.0), (-1.0, 0.0, 1.0))
    c = ti.min(ti.max(c, -COS_LIMIT), COS_LIMIT)
    s2 = 1.0 - c * c
    return ti.acos(c), -1.0 / ti.sqrt(s2), -c / (s2 * ti.sqrt(s2)), grad, hess


@ti.data_oriented
class ShearForce(InteractionSet):
    """Crossing triples (o, a, b).

    Parameters
    ----------
    indices : (k, 3) int, (crossing, warp neighbour, weft neighbour)
    rest_angle : (k,) float [rad]
    stiffness : (k,) float [N·m/rad]
    damping_time : float [s]
    """

    arity = 3
    rank_one = True  # solver form: ∂F/∂x = −k ∇φ∇φᵀ, ∂F/∂v = −β_h k ∇φ∇φᵀ

    def __init__(self, indices, rest_angle, stiffness, damping_time):
        super().__init__(indices)
        self.per_interaction(rest_angle=rest_angle, stiffness=stiffness)
        self.damping_time = float(damping_time)

    @ti.func
    def evaluate_rank_one(self, k, x: ti.template(), v: ti.template()):
        """(F, ∇φ, k, β_h k): forces and the solver-form Jacobians −k ∇φ∇φᵀ (stiffness, the
        Gauss–Newton part of :meth:`evaluate`'s psd form) and −β_h k ∇φ∇φᵀ (damping)."""
        o = self.idx[k, 0]
        a = self.idx[k, 1]
        b = self.idx[k, 2]
        phi, dphi, _ddphi, grad, _hess = crossing_angle(x[o], x[a], x[b])
        stiff = self.stiffness[k]
        gphi = dphi * grad
        rate = self.velocity_along(k, gphi, v)
        cd = self.damping_time * stiff
        F = -(stiff * (phi - self.rest_angle[k]) + cd * rate) * gphi
        return F, gphi, stiff, cd

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        """The rank-one terms of :meth:`evaluate_rank_one` as 9×9 Jacobians; the exact ∂F/∂x
        (``psd=False``) adds the curvature of φ, −k γ (φ'' ∇c∇cᵀ + φ' ∇²c), γ = φ − φ0."""
        F, gphi, stiff, cd = self.evaluate_rank_one(k, x, v)
        jx = ti.Matrix.zero(float, 9, 9)
        jv = ti.Matrix.zero(float, 9, 9)
        for p, i in ti.static(ti.ndrange(3, 3)):
            for r, j in ti.static(ti.ndrange(3, 3)):
                jx[3 * p + i, 3 * r + j] = -stiff * gphi[p, i] * gphi[r, j]
                jv[3 * p + i, 3 * r + j] = -cd * gphi[p, i] * gphi[r, j]
        if ti.static(not psd):
            o = self.idx[k, 0]
            phi, dphi, ddphi, grad, hess = crossing_angle(x[o], x[self.idx[k, 1]],
                                                          x[self.idx[k, 2]])
            gamma = phi - self.rest_angle[k]
            _, curvature = cosine_energy_terms(stiff * gamma * dphi, stiff * gamma * ddphi,
                                               grad, hess, True)
            jx += curvature
        return F, jx, jv
