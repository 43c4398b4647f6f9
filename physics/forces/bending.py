"""Out-of-plane bending of a thread (§2): the turning angle θ between consecutive segments.

For a thread through particles a, b, c: E = ½ k (2 tan(θ/2))² = 2k(1 − cos θ)/(1 + cos θ),
which is ½ k θ² at small angles, i.e. a bending moment linear in curvature (κ ≈ θ/l̄), as a
continuum plate gives; 2 tan(θ/2) is the discrete curvature of Bergou et al. 2008 ("Discrete
elastic rods"), smooth at θ = 0 where θ itself is not. With bending rigidity B [N·m] (per unit
width) and the node's share A of the cloth area, k = B·A/l̄² [N·m] (energy ½B κ² A).
With c = cos θ: E' = −4k/(1 + c)², E'' = 8k/(1 + c)³.
Damping: on the bending velocity u = v_b − (v_a + v_c)/2, F_b = −c_b u, F_a = F_c = c_b u/2,
with c_b = β_b·4k/l̄² (the stiffness of the mid-node offset); always dissipative.

Solver form (the implicit step's Jacobian): E = ½ k |κ|² with the curvature binormal
κ = 2 e1 × e2 / (|e1||e2| + e1·e2) (|κ| = 2 tan(θ/2), e1 = x_b − x_a, e2 = x_c − x_b), and
∂F/∂x ≈ −k Jᵀ J, J = ∂κ/∂x (3×9, Gauss–Newton: the exact Hessian less k Σ κ_c ∇²κ_c, which
vanishes where the thread is straight): negative semi-definite at any angle, and three
rank-one terms, which the assembly writes as 27 numbers a triple instead of 81 blocks'
entries. The forces are the exact ones in both forms.
"""


import taichi as ti

from physics.forces.angle import MIN_LENGTH, angle_geometry, cosine_energy_terms
from physics.forces.interaction import InteractionSet

MIN_ONE_PLUS_COS = 0.1  # 1 + cos θ is clamped here (θ ≤ 154°) to keep forces finite
DAMPING_WEIGHTS = (-0.5, 1.0, -0.5)  # the bending velocity u = Σ_p s_p v_p


@ti.func
def _skew(e):
    """[e]×, the matrix of δ ↦ e × δ."""
    return ti.Matrix([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])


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
    rank = 3  # solver form: ∂F/∂x = −k Σ_c ∇κ_c ∇κ_cᵀ, ∂F/∂v = −c_b (s sᵀ ⊗ I)
    damping_pattern = DAMPING_WEIGHTS

    def __init__(self, indices, stiffness, damping):
        super().__init__(indices)
        self.per_interaction(stiffness=stiffness, damping=damping)

    @ti.func
    def _forces(self, k, x: ti.template(), v: ti.template()):
        """(F, c, ∇c, ∇²c, k): the exact forces (elastic and damping) and the cosine's
        derivatives they come from."""
        a = self.idx[k, 0]
        b = self.idx[k, 1]
        c_ = self.idx[k, 2]
        c, grad, hess = angle_geometry(x[a], x[b], x[c_], (-1.0, 1.0, 0.0), (0.0, -1.0, 1.0))
        opc = ti.max(1.0 + c, MIN_ONE_PLUS_COS)
        stiff = self.stiffness[k]
        F = 4.0 * stiff / (opc * opc) * grad  # −E'(c) ∇c
        cb = self.damping[k]
        u = v[b] - 0.5 * (v[a] + v[c_])
        for p, i in ti.static(ti.ndrange(3, 3)):
            F[p, i] -= cb * DAMPING_WEIGHTS[p] * u[i]
        return F, c, grad, hess, stiff

    @ti.func
    def evaluate_low_rank(self, k, x: ti.template(), v: ti.template()):
        """(F, G, k, c_b): the exact forces and the rows of J = ∂κ/∂x (G row 3c + p: ∂κ_c/∂x_p,
        see the module docstring) [1/m]."""
        F, _c, _grad, _hess, stiff = self._forces(k, x, v)
        e1 = x[self.idx[k, 1]] - x[self.idx[k, 0]]
        e2 = x[self.idx[k, 2]] - x[self.idx[k, 1]]
        l1 = ti.max(e1.norm(), MIN_LENGTH)
        l2 = ti.max(e2.norm(), MIN_LENGTH)
        n = e1.cross(e2)
        den = ti.max(l1 * l2 + e1.dot(e2), MIN_ONE_PLUS_COS * l1 * l2)
        # ∂κ/∂e1 = (2/D)(−[e2]×) − (2/D²) n ⊗ ∂D/∂e1, ∂κ/∂e2 = (2/D)[e1]× − (2/D²) n ⊗ ∂D/∂e2
        j1 = -2.0 / den * _skew(e2) - 2.0 / (den * den) * n.outer_product(l2 / l1 * e1 + e2)
        j2 = 2.0 / den * _skew(e1) - 2.0 / (den * den) * n.outer_product(l1 / l2 * e2 + e1)
        jp = (-j1, j1 - j2, j2)  # e1 = x_b − x_a, e2 = x_c − x_b
        G = ti.Matrix.zero(float, 9, 3)
        for c, p, i in ti.static(ti.ndrange(3, 3, 3)):
            G[3 * c + p, i] = jp[p][c, i]
        return F, G, stiff, self.damping[k]

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        """(F, ∂F/∂x, ∂F/∂v) as 9×9 Jacobians: ∂F/∂x exact (``psd=False``,
        −E''∇c∇cᵀ − E'∇²c) or the solver form −k JᵀJ of :meth:`evaluate_low_rank`."""
        F, c, grad, hess, stiff = self._forces(k, x, v)
        jx = ti.Matrix.zero(float, 9, 9)
        if ti.static(psd):
            _, G, _, _ = self.evaluate_low_rank(k, x, v)
            J = ti.Matrix.zero(float, 3, 9)  # ∂κ/∂x
            for cc, p, i in ti.static(ti.ndrange(3, 3, 3)):
                J[cc, 3 * p + i] = G[3 * cc + p, i]
            jx = -stiff * J.transpose() @ J
        else:
            opc = ti.max(1.0 + c, MIN_ONE_PLUS_COS)
            de = -4.0 * stiff / (opc * opc)
            dde = 8.0 * stiff / (opc * opc * opc)
            _, jx = cosine_energy_terms(de, dde, grad, hess, True)
        cb = self.damping[k]
        jv = ti.Matrix.zero(float, 9, 9)
        for p, i in ti.static(ti.ndrange(3, 3)):
            for r in ti.static(range(3)):
                jv[3 * p + i, 3 * r + i] = -cb * DAMPING_WEIGHTS[p] * DAMPING_WEIGHTS[r]
        return F, jx, jv
