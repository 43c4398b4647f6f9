"""Out-of-plane bending of a thread (§2): the turning angle θ between consecutive segments.

For a thread through particles a, b, c: E = ½ k (2 tan(θ/2))² = 2k(1 − cos θ)/(1 + cos θ),
which is ½ k θ² at small angles, i.e. a bending moment linear in curvature (κ ≈ θ/l̄), as a
continuum plate gives; 2 tan(θ/2) is the discrete curvature of Bergou et al. 2008 ("Discrete
elastic rods"), smooth at θ = 0 where θ itself is not. With bending rigidity B [N·m] (per unit
width) and the node's share A of the cloth area, k = B·A/l̄² [N·m] (energy ½B κ² A).
With c = cos θ: E' = −4k/(1 + c)², E'' = 8k/(1 + c)³.
Damping: on the bending velocity u = v_b − (v_a + v_c)/2, F_b = −c_b u, F_a = F_c = c_b u/2,
with c_b = β_b·4k/l̄² (the stiffness of the mid-node offset); always dissipative.
"""


import taichi as ti

from physics.forces.angle import angle_geometry, cosine_energy_terms
from physics.forces.interaction import InteractionSet

MIN_ONE_PLUS_COS = 0.1  # 1 + cos θ is clamped here (θ ≤ 154°) to keep forces finite


@ti.data_oriented
class BendingForce(InteractionSet):
    """Thread triples (a, b, c), b in the middle.

    Parameters
    ----------
    indices : (k, 3) int
    stiffness : (k,) float [N·m], k = B·A/l̄²
    damping : (k,) float [N·s/m], c_b
    """

    arity = 3

    def __init__(self, indices, stiffness, damping):
        super().__init__(indices)
        self.per_interaction(stiffness=stiffness, damping=damping)

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        a = self.idx[k, 0]
        b = self.idx[k, 1]
        c_ = self.idx[k, 2]
        c, grad, hess = angle_geometry(x[a], x[b], x[c_], (-1.0, 1.0, 0.0), (0.0, -1.0, 1.0))
        opc = ti.max(1.0 + c, MIN_ONE_PLUS_COS)
        stiff = self.stiffness[k]
        de = -4.0 * stiff / (opc * opc)
        dde = 8.0 * stiff / (opc * opc * opc)
        F, jx = cosine_energy_terms(de, dde, grad, hess, True)
        cb = self.damping[k]
        u = v[b] - 0.5 * (v[a] + v[c_])
        wts = ti.Vector([-0.5, 1.0, -0.5])
        jv = ti.Matrix.zero(float, 9, 9)
        for p, i in ti.static(ti.ndrange(3, 3)):
            F[p, i] -= cb * wts[p] * u[i]
            for r in ti.static(range(3)):
                jv[3 * p + i, 3 * r + i] = -cb * wts[p] * wts[r]
        return F, jx, jv
