"""Friction hysteresis on one scalar measure per interaction: a Jenkins element.

A Coulomb slider in series with a spring of stiffness k_f, on a measure q(x) of the
interaction (a thread's signed curvature at a bending node, the shear angle at a thread
crossing): energy ½ k_f (q − q_p)² while the slider sticks, the slip q − q_p limited to
±q_y, so the generalised force k_f·(q − q_p) is at most k_f·q_y (the friction, HB or HG).
In a step a slider past its limit (a trial state, when commits are deferred) slips: a
constant force, no stiffness; every other one sticks (stiffness k_f ∇q ∇qᵀ, Gauss–Newton),
also one at its limit: the step predicts sticking and :meth:`SliderSet.commit`, the return
map, moves q_p back to within q_y of q after it. Deciding the slip from the velocity at the
start of the step instead (explicit Coulomb friction) made the Cusick drape with shear
friction chatter: 1.7 cm/s median speed after 180 steps, CG at its cap; predicting stick
only removes energy (the return map drops the spring's excess).

A dynamic simulation commits after every accepted step (``commit_each_step``); a
quasi-static load increment settled by large implicit steps, each one Newton iteration,
commits once it has settled (physics.model.ClothModel.defer_commits), so that every
iteration sees the trial slip against the last committed history and whether a slider slips
follows from where it is, not from the iterations' path.

The slip state (q_p, and whatever a subclass refreshes from the positions, such as a frame)
is internal state of the force: :meth:`SliderSet.reset` (called by
physics.model.ClothModel.state) relaxes every slider in the flat pattern (q_p = 0), where the
cloth was woven and cut.

Subclasses provide the ti.func ``measure(k, x)`` → (q, ∇q as a (3, 3) matrix, row p =
∂q/∂x_p) and may override ``refresh(k, x)`` (called before the measure when committing).
"""


import taichi as ti

from physics.forces.interaction import InteractionSet


@ti.data_oriented
class SliderSet(InteractionSet):
    """Triples with a slider each.

    Parameters
    ----------
    indices : (k, 3) int
    stiffness : (k,) float, k_f [units of the force per unit of q², e.g. N·m]
    limit : (k,) float, q_y [units of q], the slip limit of q − q_p
    """

    arity = 3
    #: Fields of the slip state beside q_p that ``refresh`` sets (e.g. a lagged frame).
    state_fields: tuple[str, ...] = ()

    def __init__(self, indices, stiffness, limit):
        super().__init__(indices)
        self.per_interaction(stiffness=stiffness, limit=limit, plastic=None)  # plastic: q_p
        self.commit_each_step = True

    @ti.func
    def refresh(self, k, x: ti.template()):
        pass

    @ti.func
    def evaluate(self, k, x: ti.template(), v: ti.template(), psd: ti.template()):
        q, grad = self.measure(k, x)
        stiff = self.stiffness[k]
        lim = self.limit[k]
        slip = q - self.plastic[k]
        sliding = ti.abs(slip) > lim
        force = stiff * ti.min(ti.max(slip, -lim), lim)  # ∂E/∂q
        kf = stiff
        if sliding:
            kf = 0.0
        F = -force * grad
        jx = ti.Matrix.zero(float, 9, 9)
        for p, i in ti.static(ti.ndrange(3, 3)):
            for r, j in ti.static(ti.ndrange(3, 3)):
                jx[3 * p + i, 3 * r + j] = -kf * grad[p, i] * grad[r, j]
        return F, jx, ti.Matrix.zero(float, 9, 9)

    @ti.kernel
    def _update(self, x: ti.template(), reset: ti.template()):
        for k in range(self.count):
            self.refresh(k, x)
            if ti.static(reset):
                self.plastic[k] = 0.0
            else:
                q, grad = self.measure(k, x)
                slip = q - self.plastic[k]
                lim = self.limit[k]
                if slip > lim:
                    self.plastic[k] = q - lim
                elif slip < -lim:
                    self.plastic[k] = q + lim

    def reset(self, x) -> None:
        """Back to the start at positions ``x`` [m]: q_p = 0 (relaxed in the flat pattern; a
        start away from it has the friction of a monotone load from flat to there)."""
        if self.count:
            self._update(x, True)

    def after_step(self, x) -> None:
        """After an accepted step (positions ``x`` [m]): :meth:`commit`, unless
        ``commit_each_step`` is off (quasi-static loading)."""
        if self.commit_each_step:
            self.commit(x)

    def commit(self, x) -> None:
        """Take positions ``x`` [m] as the new history: ``refresh``, then the return map."""
        if self.count:
            self._update(x, False)
    def snapshot(self) -> dict:
        """Copy of the slip state, to roll back with the cloth's state."""
        return {name: getattr(self, name).to_numpy()
                for name in ("plastic",) + self.state_fields}

    def restore(self, snap: dict) -> None:
        """Return to a :meth:`snapshot`."""
        for name, value in snap.items():
            getattr(self, name).from_numpy(value)
