"""Stretch and compression along the warp and weft threads (§2).

Between neighbouring particles a, b of a thread with rest length l0 the force on a is
F_a = f(l)·n, n = (x_b − x_a)/l, with f = w_warp·T_warp(ε) + w_weft·T_weft(ε), ε = l/l0 − 1,
where T is the fabric's tensile law (tension per unit width [N/m], physics.tensile) and
w_warp = w·cos²β, w_weft = w·sin²β project the thread's width w [m] onto the grain directions
(β is the angle between the thread and the warp). Exact Jacobian:
∂F_a/∂x_b = f'(l) nnᵀ + (f/l)(I − nnᵀ), f'(l) = (w_warp T'_warp + w_weft T'_weft)/l0.
Damping along the thread (Rayleigh, stiffness proportional): F_a = β_s f'(l) (n·(v_b − v_a)) n.
"""


import numpy as np
import taichi as ti

from physics.forces.interaction import InteractionSet
from physics.forces.tensile_law import blended_tension

MIN_LENGTH = 1e-12  # [m]


@ti.data_oriented
class StretchForce(InteractionSet):
    """Thread springs. Per spring: rest length [m], warp and weft widths [m].

    Parameters
    ----------
    indices : (k, 2) int, particle pairs
    rest_length : (k,) float [m]
    width_warp, width_weft : (k,) float [m], projected widths (w·cos²β, w·sin²β)
    laws : (2, 4) float, tensile law (F_m [N/m], EMT [-], exponent n, floor α) warp then weft
    damping_time : float or (k,) float [s], stiffness-proportional damping β_s per spring
    """

    arity = 2

    def __init__(self, indices, rest_length, width_warp, width_weft, laws, damping_time):
        super().__init__(indices)
        n = max(self.count, 1)
        self.rest_length = ti.field(float, n)
        self.width = ti.Vector.field(2, float, n)
        self.laws = ti.Vector.field(4, float, 2)
        self.damping_time = ti.field(float, n)
        if self.count:
            self.damping_time.from_numpy(
                np.broadcast_to(np.asarray(damping_time, dtype=np.float64), (self.count,)).copy())
            self.rest_length.from_numpy(np.asarray(rest_length, dtype=np.float64))
            self.width.from_numpy(np.stack([width_warp, width_weft], axis=1).astype(np.float64))
        self.laws.from_numpy(np.asarray(laws, dtype=np.float64).reshape(2, 4))
        self._largest = ti.field(ti.f64, ())

    def max_strain_change(self, x_new, x_old) -> float:
        """Largest growth of a thread's tensile strain from x_old to x_new,
        max(ε_new, 0) − max(ε_old, 0) [-] (step-size control: in compression the law is soft
        and linear, and a relaxing thread is over-stiff in the linearisation, which is safe)."""
        if not self.count:
            return 0.0
        self._strain_change(x_new, x_old)
        return float(self._largest[None])

    @ti.kernel
    def _strain_change(self, x_new: ti.template(), x_old: ti.template()):
        self._largest[None] = 0.0
        for k in range(self.count):
            a = self.idx[k, 0]
            b = self.idx[k, 1]
            l0 = self.rest_length[k]
            e_new = ti.max((x_new[b] - x_new[a]).norm() / l0 - 1.0, 0.0)
            e_old = ti.max((x_old[b] - x_old[a]).norm() / l0 - 1.0, 0.0)
            ti.atomic_max(self._largest[None], ti.cast(e_new - e_old, ti.f64))

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        a = self.idx[k, 0]
        b = self.idx[k, 1]
        d = x[b] - x[a]
        length = ti.max(d.norm(), MIN_LENGTH)
        nrm = d / length
        l0 = self.rest_length[k]
        strain = length / l0 - 1.0
        w = self.width[k]
        f, kl = blended_tension(strain, self.laws[0], self.laws[1], w[0], w[1])  # f, df/dε [N]
        kl /= l0  # df/dl [N/m]
        nn = nrm.outer_product(nrm)
        transverse = f / length
        if ti.static(psd):
            transverse = ti.max(transverse, 0.0)
        jab = kl * nn + transverse * (ti.Matrix.identity(float, 3) - nn)
        c = self.damping_time[k] * kl
        fd = c * nrm.dot(v[b] - v[a]) * nrm
        F = ti.Matrix.zero(float, 2, 3)
        jx = ti.Matrix.zero(float, 6, 6)
        jv = ti.Matrix.zero(float, 6, 6)
        for i in ti.static(range(3)):
            F[0, i] = f * nrm[i] + fd[i]
            F[1, i] = -f * nrm[i] - fd[i]
        for i, j in ti.static(ti.ndrange(3, 3)):
            jx[i, j] = -jab[i, j]
            jx[i, 3 + j] = jab[i, j]
            jx[3 + i, j] = jab[i, j]
            jx[3 + i, 3 + j] = -jab[i, j]
            jv[i, j] = -c * nn[i, j]
            jv[i, 3 + j] = c * nn[i, j]
            jv[3 + i, j] = c * nn[i, j]
            jv[3 + i, 3 + j] = -c * nn[i, j]
        return F, jx, jv
