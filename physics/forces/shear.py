"""Shear at thread crossings (§2): change of the angle between the warp and weft threads.

At a crossing o with warp neighbour a and weft neighbour b (one triple per cell corner), with
φ the angle between x_a − x_o and x_b − x_o and φ0 its rest value in the flat pattern:
E = ½ k (φ − φ0)², k = G·A [N·m/rad], G the shear rigidity [N/(m·rad)] and A the corner's share
of the cell area [m²]. φ = acos(c) with c the cosine (physics.forces.angle), so
E' = k(φ − φ0)φ', E'' = k(φ'² + (φ − φ0)φ''), φ' = −1/√(1 − c²), φ'' = −c/(1 − c²)^{3/2}.
Damping on the shear rate: F = −β_h k (∇φ·v) ∇φ.

Shear that follows the tension (``tension`` given, Material.shear_reference_tension > 0):
a woven fabric's shear resistance is the yarns' friction and interlacing at the crossings,
which the thread tension presses together, and KES-FB1 measures G under one tension,
W = 10 gf/cm across the specimen. So each crossing's k is scaled by
s = min(max(T/T_G, r), 1), T_G the tension from which the full G holds (half of W,
physics.material.FULL_SHEAR_TENSION_SHARE), T = T_a⁺ + T_b⁺ the tensions per width [N/m]
of its two arms (o–a, o–b: the tensile law at the arm's strain, projected on the grain as
the stretch force does; compression counts 0): G under the KES condition, less where the
cloth hangs slack (a draped specimen carries ~0.04 gf/cm), never below r·G. s is evaluated
with the forces at the start of the step and held through the step's solve (its derivative
is left out of the Jacobians, as a lagged coefficient), so the shear stays symmetric and
positive.
"""


from dataclasses import dataclass

import numpy as np
import taichi as ti

from physics.forces.angle import angle_geometry, cosine_energy_terms
from physics.forces.interaction import InteractionSet
from physics.forces.tensile_law import blended_tension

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


def _arms(indices: np.ndarray, tension: "ShearTension") -> tuple[np.ndarray, ...]:
    """The distinct arms of the crossings (o, a, b): their ends (u, 2), rest lengths (u,) [m]
    and warp weights (u,), and each crossing's two arms (k, 2) (o–a, o–b)."""
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    o = np.repeat(idx[:, :1], 2, axis=1)
    lo, hi = np.minimum(o, idx[:, 1:]), np.maximum(o, idx[:, 1:])
    top = int(idx.max()) + 1 if len(idx) else 1
    _, first, inv = np.unique((lo * top + hi).ravel(), return_index=True, return_inverse=True)
    length = np.asarray(tension.arm_length, dtype=np.float64).reshape(-1)
    warp = np.asarray(tension.arm_warp, dtype=np.float64).reshape(-1)
    if not (np.array_equal(length, length[first][inv])
            and np.array_equal(warp, warp[first][inv])):
        raise ValueError("a shared crossing arm has two rest lengths or grain weights")
    ends = np.stack([lo.ravel()[first], hi.ravel()[first]], axis=1)
    return ends, length[first], warp[first], inv.reshape(-1, 2)


@dataclass(frozen=True)
class ShearTension:
    """What a shear that follows the tension needs (see the module docstring).

    arm_length : (k, 2) float, rest lengths of the arms o–a and o–b [m]
    arm_warp : (k, 2) float, cos²β of each arm against the warp [-]
    laws : (2, 4) float, tensile laws warp then weft (physics.forces.tensile_law)
    reference : float, T_G [N/m]
    floor : float, r [-]
    """

    arm_length: np.ndarray
    arm_warp: np.ndarray
    laws: np.ndarray
    reference: float
    floor: float


@ti.data_oriented
class ShearForce(InteractionSet):
    """Crossing triples (o, a, b).

    Parameters
    ----------
    indices : (k, 3) int, (crossing, warp neighbour, weft neighbour)
    rest_angle : (k,) float [rad]
    stiffness : (k,) float [N·m/rad]
    damping_time : float [s]
    tension : ShearTension or None, scale k by the crossing's thread tension (None: k as given)
    """

    arity = 3
    rank = 1  # solver form: ∂F/∂x = −k ∇φ∇φᵀ, ∂F/∂v = −β_h k ∇φ∇φᵀ

    def __init__(self, indices, rest_angle, stiffness, damping_time,
                 tension: ShearTension | None = None):
        super().__init__(indices)
        self.per_interaction(rest_angle=rest_angle, stiffness=stiffness)
        self.damping_time = float(damping_time)
        self.follows_tension = tension is not None
        if tension is not None:
            ends, length, warp, arm_of = _arms(self.indices, tension)
            self.arm_count = len(ends)
            u = max(self.arm_count, 1)
            self.arm_ends = ti.Vector.field(2, ti.i32, u)
            self.arm_length = ti.field(float, u)
            self.arm_warp = ti.field(float, u)
            self.arm_tension = ti.field(float, u)  # T⁺ at the last prepare [N/m]
            self.arm_of = ti.Vector.field(2, ti.i32, max(self.count, 1))
            self.laws = ti.Vector.field(4, float, 2)
            if self.count:
                self.arm_ends.from_numpy(ends.astype(np.int32))
                self.arm_length.from_numpy(length)
                self.arm_warp.from_numpy(warp)
                self.arm_of.from_numpy(arm_of.astype(np.int32))
            self.laws.from_numpy(np.asarray(tension.laws, dtype=np.float64).reshape(2, 4))
            self.reference_tension = float(tension.reference)
            self.slack_ratio = float(tension.floor)

    @ti.func
    def prepare(self, x: ti.template()):
        """T⁺ of every arm at positions x, once per arm (a thread segment is an arm of up to
        four crossings)."""
        if ti.static(self.follows_tension):
            for u in range(self.arm_count):
                e = self.arm_ends[u]
                strain = (x[e[1]] - x[e[0]]).norm() / self.arm_length[u] - 1.0
                cw = self.arm_warp[u]
                t, _ = blended_tension(strain, self.laws[0], self.laws[1], cw, 1.0 - cw)
                self.arm_tension[u] = ti.max(t, 0.0)

    @ti.func
    def tension_scale(self, k):
        """s = min(max((T_a⁺ + T_b⁺)/T_G, r), 1) of crossing k at the positions of the last
        :meth:`prepare` [-]."""
        arms = self.arm_of[k]
        total = self.arm_tension[arms[0]] + self.arm_tension[arms[1]]
        return ti.min(ti.max(total / self.reference_tension, self.slack_ratio), 1.0)

    @ti.func
    def evaluate_low_rank(self, k, x: ti.template(), v: ti.template()):
        """(F, ∇φ, k, β_h k): forces and the solver-form Jacobians −k ∇φ∇φᵀ (stiffness, the
        Gauss–Newton part of :meth:`evaluate`'s psd form) and −β_h k ∇φ∇φᵀ (damping)."""
        o = self.idx[k, 0]
        a = self.idx[k, 1]
        b = self.idx[k, 2]
        phi, dphi, _ddphi, grad, _hess = crossing_angle(x[o], x[a], x[b])
        stiff = self.stiffness[k]
        if ti.static(self.follows_tension):
            stiff *= self.tension_scale(k)
        gphi = dphi * grad
        rate = self.velocity_along(k, gphi, v, 0)
        cd = self.damping_time * stiff
        F = -(stiff * (phi - self.rest_angle[k]) + cd * rate) * gphi
        return F, gphi, stiff, cd

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        """The rank-one terms of :meth:`evaluate_low_rank` as 9×9 Jacobians; the exact ∂F/∂x
        (``psd=False``) adds the curvature of φ, −k γ (φ'' ∇c∇cᵀ + φ' ∇²c), γ = φ − φ0."""
        F, gphi, stiff, cd = self.evaluate_low_rank(k, x, v)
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
