"""Frictional shear hysteresis at thread crossings (KES-FB1's 2HG): a Jenkins element per corner.

The shear force per unit length is F_s = G·γ + F_f (G's part is physics.forces.shear), with
γ = φ − φ0 the change of the angle between warp and weft at a crossing. F_f comes from the
threads' friction at the crossings: a Coulomb slider carrying at most HG = 2HG/2 in series
with a spring K_f = HG/γ_y (physics.forces.slider). Past the yield angle γ_y the force is
G·γ ± HG, a loop of full width 2HG at every angle past it (the model's 2HG5 equals its 2HG;
real fabrics' 2HG5 is usually larger: the slider is a constant friction).

Per crossing triple (o, a, b) as the shear force: q = γ = acos(c) − φ0, ∇γ = −∇c/√(1 − c²)
(c the cosine, physics.forces.angle); spring energy ½ k_f (γ − γ_p)², k_f = K_f·A [N·m/rad]
as k = G·A; the slip limit is γ_y [rad].
"""


import taichi as ti

from physics.forces.shear import crossing_angle
from physics.forces.slider import SliderSet


@ti.data_oriented
class ShearFriction(SliderSet):
    """Crossing triples (o, a, b) with a slider each.

    Parameters
    ----------
    indices : (k, 3) int, (crossing, warp neighbour, weft neighbour)
    rest_angle : (k,) float [rad], φ0
    stiffness : (k,) float [N·m/rad], k_f = K_f·A
    limit : (k,) float [rad], γ_y
    """

    def __init__(self, indices, rest_angle, stiffness, limit):
        super().__init__(indices, stiffness, limit)
        self.per_interaction(rest_angle=rest_angle)

    @ti.func
    def measure(self, k, x: ti.template()):
        """γ = φ − φ0 [rad] and its gradient (row p = ∂γ/∂x_p) [rad/m]."""
        phi, dphi, ddphi, grad, hess = crossing_angle(x[self.idx[k, 0]], x[self.idx[k, 1]],
                                                      x[self.idx[k, 2]])
        return phi - self.rest_angle[k], dphi * grad
