"""What every collider shares (§6): contact flags, the Baraff–Witkin constraints, friction.

A collider is applied by the integrator around each step:

* ``before_step(state, dt)``: particles in contact at the end of the previous step are
  constrained for the implicit solve's filter (Baraff & Witkin 1998, §5.3): a SLIDING contact
  gets ``cons_kind = NORMAL`` (its velocity change stays tangent to the surface,
  ``cons_normal = n``), a STICKING one ``cons_kind = FIXED`` with its velocity zeroed (static
  friction holds it where it is for the whole step). Pins (FIXED constraints this collider did
  not set) are never touched, and a contact is kept only while the particle is where this
  collider's ``after_step`` left it (a restored snapshot or a reset state starts free).
  Impacts are predicted (``predict``, on by default): a free particle whose free flight
  x → x + h·v would cross the surface (or end within the thickness) gets a NORMAL
  constraint along the normal at the crossing and the velocity that brings it there at the
  end of the step, so its neighbours feel the impact in the same solve.
* ``assemble(state, system, dt)`` (an implicit term, added by
  :func:`physics.collision.attach_colliders`): kinetic friction of the sliding contacts enters
  the linear system, so the solve cannot undo it (next section).
* ``after_step(state, dt)``: each particle's motion segment x_prev → x is tested against the
  collider (continuous: a crossing found anywhere on the segment counts), and against the
  surface within ``thickness + margin`` of x. A particle that crossed, or is closer than the
  cloth thickness, is put back outside at the thickness offset and the velocity component into
  the surface is removed; a contact that stays constrained (the surface pushed on it) is put
  on the offset surface. Then each contact's friction state for the next step is decided.

Friction inside the implicit solve
----------------------------------
Coulomb friction applied as a velocity/position correction after the step does not hold a
draped cloth: the next solve sees the elastic forces again and undoes the sticking particles'
sideways correction, step after step, and the cloth creeps off a sphere. So friction is part
of the solve, as Baraff & Witkin's constraints and Bridson et al.'s (2002) static/kinetic
split suggest, with the normal force f_n of a contact taken from the constraint impulse of the
previous step (λ = (A Δv − b)_i, the part of the residual the filter removed; f_n = λ_n / h):

* **Static (STICK).** A sticking particle is held by a FIXED constraint (Δv = 0 from v = 0:
  no creep at all). After the solve its constraint impulse λ has a normal part λ_n and a
  tangential part λ_t; if |λ_t| > μ_s λ_n the cone is left and the particle slides in the
  next step, in the direction −λ_t it is being pushed; if λ_n < 0 the cloth pulls it off and
  the contact is released.
* **Kinetic (SLIDE).** A sliding particle (NORMAL constraint) gets the Coulomb force
  F = −μ_k f_n t̂ (t̂ its tangential direction of motion, or the push direction when it has
  just broken free) with the Jacobian of v_t/|v_t|, ∂F/∂v = −μ_k f_n (P − t̂t̂ᵀ)/w
  (P = I − nnᵀ, w = max(|v_t|, V_EPS)): rhs += h F, diagonal block += h μ_k f_n (P − t̂t̂ᵀ)/w.
  Along t̂ the force is exactly μ_k f_n however stiff the cloth; across t̂ it damps turning.
  When friction would stop the particle within the step (the explicit prediction
  v_t·t̂ + (b_i·t̂)/m − h μ_k f_n/m < 0), the linearisation becomes the damping
  F = −μ_k f_n v⁺_t / w instead, which cannot reverse the motion. A sliding particle whose
  tangential velocity after the solve is below V_EPS (or turned against t̂) sticks next step.
* **Impacts.** Particles hitting the surface during the step get Bridson's impulse friction
  in ``after_step`` with the impact impulse j_n = m max(0, −v·n):

      |v_t| ≤ μ_s j_n / m  →  v_t = 0 (and it sticks next step)
      otherwise             v_t ← v_t (1 − μ_k j_n / (m |v_t|))

  and, for a particle that was in contact all step, the tangential displacement of the step
  is made consistent with the corrected velocity (x += h (v_t' − v_t), at most the distance
  actually moved); one that has just arrived moved freely until it touched. Without static
  friction (μ_s = 0) nothing sticks. A new contact's normal
  force, before any constraint impulse is known, is estimated from the forces pressing it in,
  f_n = max(0, −n·b_i)/h.

The explicit integrators (``use_filter = False``) have no constraints and no implicit terms:
for them friction is only the impulse friction above.
"""


import time

import taichi as ti

from physics.collision.diagnostics import CollisionStats
from physics.errors import PhysicsInputError
from physics.state import FIXED, FREE, NORMAL

# Contact flags per particle.
NO_CONTACT = 0
CONTACT = 1  # constrained in the next step (NORMAL when sliding, FIXED when sticking)
RELEASED = 2  # touching, but the constraint pulled last step: free in the next step

# Slots of the per-step statistics field.
STAT_CONTACTS, STAT_CROSSINGS, STAT_INSIDE, STAT_DEPTH, STAT_RELEASED, STAT_STICK = range(6)
STAT_COUNT = 8

DEFAULT_MARGIN = 1e-3  # proximity margin beyond the cloth thickness [m]
SHIFT_RECHECK = 0.1  # friction shifts above this fraction of the thickness are re-detected
V_EPS = 1e-3  # tangential speed below which a contact counts as at rest [m/s]
SAME_POSITION = 1e-9  # [m] a particle this close to where after_step left it has not moved
UNKNOWN_FORCE = -1.0  # normal force of a new contact: estimated from the forces at assembly


@ti.func
def contact_response(xp, x, v, n, target, ccd, m, mu_s, mu_k, dt, resting):
    """Position and velocity after contact with a surface of outward normal n.

    target is the surface point at the thickness offset [m]; ccd marks a crossing found on the
    motion segment (the particle is put at target); otherwise it is pushed along n up to the
    offset. Friction acts with the impact impulse m·max(0, −v·n) (sustained contact friction
    is in the implicit solve). ``resting``: the particle was in contact all step, so the
    friction's change of velocity also applies to the step's tangential displacement; a
    particle that has just arrived moved freely until it touched. Returns (x', v', length of
    the friction shift of x [m]).
    """
    xc = x
    if ccd:
        xc = target
    else:
        pen = (target - x).dot(n)
        if pen > 0.0:
            xc = x + pen * n
    vn = v.dot(n)
    vt = v - vn * n
    jn = 0.0
    if vn < 0.0:
        jn = m * (-vn)
        vn = 0.0
    speed = vt.norm()
    vt_new = vt
    if speed * m <= mu_s * jn:
        vt_new = ti.Vector.zero(float, 3)
    elif jn > 0.0:
        vt_new = vt * (1.0 - mu_k * jn / (m * speed))
    ls = 0.0
    if resting and not ccd:
        # Make the step's tangential displacement match the corrected velocity, by at most
        # the tangential distance the particle actually moved, then restore the offset.
        shift = dt * (vt_new - vt)
        moved = (x - xp) - (x - xp).dot(n) * n
        ls = shift.norm()
        lm = moved.norm()
        if ls > lm:
            shift *= lm / ls
            ls = lm
        xc += shift
        pen2 = (target - xc).dot(n)
        if pen2 > 0.0:
            xc += pen2 * n
    return xc, vt_new + vn * n, ls


@ti.func
def kinetic_friction(n, v, b, m, fn, mu, t_hint, dt):
    """Kinetic Coulomb friction of a sliding contact, linearised for the implicit solve.

    n : outward unit normal; v : velocity [m/s]; b : the particle's right-hand side so far
    (h·forces) [N·s]; m : mass [kg]; fn : normal force [N]; mu : μ_k; t_hint : direction to
    use when the particle is at rest (it has just broken free) [-]; dt : step [s].
    Returns (h·F [N·s], h·(−∂F/∂v) 3×3 [kg], direction t̂ used).
    """
    P = ti.Matrix.identity(float, 3) - n.outer_product(n)
    vt = P @ v
    speed = vt.norm()
    t = ti.Vector.zero(float, 3)
    if speed > V_EPS:
        t = vt / speed
    else:
        d = P @ t_hint
        if d.norm() > 1e-12:
            t = d.normalized()
        else:
            bt = P @ b
            if bt.norm() > 1e-30:
                t = bt.normalized()
    hf = ti.Vector.zero(float, 3)
    jac = ti.Matrix.zero(float, 3, 3)
    if fn > 0.0 and t.norm() > 0.0:
        f = mu * fn
        w = ti.max(speed, V_EPS)
        ahead = vt.dot(t) + (P @ b).dot(t) / m - dt * f / m
        if ahead >= 0.0:  # keeps sliding: exact Coulomb along t̂, damped turning across it
            hf = -dt * f * t
            jac = (dt * f / w) * (P - t.outer_product(t))
        else:  # friction stops it within the step: damping that cannot reverse the motion
            hf = -(dt * f / w) * vt
            jac = (dt * f / w) * P
    return hf, jac, t


@ti.data_oriented
class Collider:
    """Base of the body, sphere, plane and disc colliders (subclasses provide ``query``).

    Parameters
    ----------
    model : ClothModel, the cloth this collider acts on
    thickness : float, cloth thickness: particles are kept this far from the surface [m]
    margin : float, extra proximity distance within which a particle counts as in contact [m]
    friction_static, friction_kinetic : float, Coulomb coefficients μ_s ≥ μ_k ≥ 0 [-]
    use_filter : bool, constrain contacts for the implicit solver and put kinetic friction in
        its system (False for the explicit integrators, which do not filter);
        :func:`attach_colliders` sets it from the integrator
    predict : bool, constrain predicted impacts in the solve (with ``use_filter`` only)
    """

    name = "collider"

    def __init__(self, model, *, thickness: float, margin: float = DEFAULT_MARGIN,
                 friction_static: float = 0.5, friction_kinetic: float = 0.4,
                 use_filter: bool = True, predict: bool = True):
        for label, val in (("thickness", thickness), ("margin", margin)):
            if not (val >= 0.0 and val < 1.0):
                raise PhysicsInputError(f"collider {label} must be within [0, 1) m, got {val!r}")
        self.model = model
        self.n = model.particle_count
        self.thickness = float(thickness)
        self.margin = float(margin)
        self.mu = ti.field(float, 2)  # (μ_s, μ_k), a field so that it can change between steps
        self.set_friction(friction_static, friction_kinetic)
        self.use_filter = use_filter
        self.predict = predict
        self.contact = ti.field(ti.i32, self.n)
        self.contact_normal = ti.Vector.field(3, float, self.n)
        self.marked = ti.field(ti.i32, self.n)  # 1 where this collider set cons_kind
        self.marked_kind = ti.field(ti.i32, self.n)  # the kind it set there (NORMAL / FIXED)
        self.marked_normal = ti.Vector.field(3, float, self.n)  # the normal it set there
        self.predicted = ti.field(ti.i32, self.n)  # 1: an impact predicted for this step
        self.stick = ti.field(ti.i32, self.n)  # 1: static friction holds it next step
        self.normal_force = ti.field(float, self.n)  # f_n of the last step [N] (or UNKNOWN)
        self.slide_dir = ti.Vector.field(3, float, self.n)  # direction of kinetic friction
        self.x_after = ti.Vector.field(3, float, self.n)  # positions this collider left
        self.stats = ti.field(ti.f64, STAT_COUNT)
        self.last_stats = CollisionStats()
        self.steps = 0
        self._time_before = 0.0
        self._time_assemble = 0.0

    #: Per-particle fields that carry history from step to step (all start at zero).
    state_fields = ("contact", "contact_normal", "marked", "marked_kind", "marked_normal",
                    "predicted", "stick", "normal_force", "slide_dir", "x_after", "stats")

    def reset(self) -> None:
        """Forget every contact: as built, for a scene restarted from its start."""
        for name in self.state_fields:
            getattr(self, name).fill(0)
        self.steps = 0

    def set_friction(self, friction_static: float, friction_kinetic: float) -> None:
        """Change the Coulomb coefficients μ_s ≥ μ_k ≥ 0 [-] (e.g. between sewing and draping)."""
        if not (friction_static >= friction_kinetic >= 0.0):
            raise PhysicsInputError(
                f"friction needs static >= kinetic >= 0, got {friction_static}, "
                f"{friction_kinetic}")
        self.friction_static = float(friction_static)
        self.friction_kinetic = float(friction_kinetic)
        self.mu[0] = self.friction_static
        self.mu[1] = self.friction_kinetic

    # -- hooks called by the integrator ------------------------------------------------------
    def before_step(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        self._mark_constraints(state.x, state.cons_kind, state.cons_normal, state.v,
                               self.use_filter, self.use_filter and self.predict, dt)
        self._time_before = time.perf_counter() - t0

    def assemble(self, state, system, dt: float) -> None:
        """Implicit term: kinetic friction of the sliding contacts into ``system``."""
        t0 = time.perf_counter()
        self._friction(state.v, state.cons_kind, state.cons_normal, system, dt)
        self._time_assemble = time.perf_counter() - t0

    #: Friction couples no particle pair (the PCG skips this term's matvec_add).
    couples_particles = False

    def matvec_add(self, p, q) -> None:
        """Friction couples no particle pair: nothing off the diagonal."""

    def accumulate_forces(self, state, f, dt: float) -> None:
        """Explicit integrators: friction is the impulse friction of ``after_step`` only."""

    def after_step(self, state, dt: float) -> None:
        t0 = time.perf_counter()
        self._respond_all(state.x, state.x_prev, state.v, state.cons_kind,
                          self.model.system, state.dv, dt, self.use_filter)
        self._after_response(state, dt)
        self.x_after.copy_from(state.x)
        s = self._read_stats()  # one launch (a to_numpy costs about four of it here)
        self.steps += 1
        self.last_stats = CollisionStats(
            contacts=int(s[STAT_CONTACTS]), crossings=int(s[STAT_CROSSINGS]),
            inside=int(s[STAT_INSIDE]), max_depth=float(s[STAT_DEPTH]),
            released=int(s[STAT_RELEASED]), sticking=int(s[STAT_STICK]),
            seconds=time.perf_counter() - t0 + self._time_before + self._time_assemble)
        self._time_assemble = 0.0

    def _after_response(self, state, dt: float) -> None:
        """Extra work after the response (the body's exact inside test)."""

    # -- kernels ------------------------------------------------------------------------------
    @ti.kernel
    def _read_stats(self) -> ti.types.vector(STAT_COUNT, ti.f64):
        return ti.Vector([self.stats[k] for k in ti.static(range(STAT_COUNT))])

    @ti.kernel
    def _mark_constraints(self, x: ti.template(), kind: ti.template(), normal: ti.template(),
                          v: ti.template(), use_filter: ti.template(), predict: ti.template(),
                          dt: float):
        for i in range(self.n):
            self.predicted[i] = 0
            if self.marked[i] == 1:
                # Release only a constraint this collider set (another may own it now).
                if kind[i] == self.marked_kind[i] and \
                        (normal[i] - self.marked_normal[i]).norm() == 0.0:
                    kind[i] = FREE
                self.marked[i] = 0
            if kind[i] != FIXED:  # pins (FIXED set by someone else) are never touched
                # A contact holds only for the state this collider left (not after a
                # restore, a reset or a particle moved by someone else in between).
                if ti.static(use_filter) and self.contact[i] == CONTACT and \
                        (x[i] - self.x_after[i]).norm() <= SAME_POSITION:
                    nrm = self.contact_normal[i]
                    k = NORMAL
                    if self.stick[i] == 1:
                        k = FIXED
                        v[i] = ti.Vector.zero(float, 3)  # static friction: at rest all step
                    kind[i] = k
                    normal[i] = nrm
                    self.marked[i] = 1
                    self.marked_kind[i] = k
                    self.marked_normal[i] = nrm
            if ti.static(predict):
                if kind[i] == FREE and self.model.inv_mass[i] > 0.0:
                    self._predict(i, x, kind, normal, v, dt)

    @ti.func
    def _predict(self, i, x, kind, normal, v, dt):
        """Predicted impact: a free particle whose free flight x → x + h·v would cross the
        surface (or end within the thickness) is constrained for this step's solve along the
        surface normal there, with its velocity set to arrive on the offset surface (at the
        crossing point) at the end of the step; the solve moves it only along the surface."""
        found, ccd, target, nrm, dist = self.query(x[i], x[i] + dt * v[i])
        if found and (ccd or dist < self.thickness):
            arrive = (target - x[i]) / dt
            if arrive.dot(nrm) > v[i].dot(nrm):
                v[i] = arrive
                kind[i] = NORMAL
                normal[i] = nrm
                self.marked[i] = 1
                self.marked_kind[i] = NORMAL
                self.marked_normal[i] = nrm
                self.predicted[i] = 1
                self.normal_force[i] = UNKNOWN_FORCE
                self.slide_dir[i] = ti.Vector.zero(float, 3)

    @ti.kernel
    def _friction(self, v: ti.template(), kind: ti.template(), normal: ti.template(),
                  system: ti.template(), dt: float):
        mu = self.mu[1]
        for i in range(self.n):
            if self.marked[i] == 1 and self.marked_kind[i] == NORMAL and kind[i] == NORMAL \
                    and (normal[i] - self.marked_normal[i]).norm() == 0.0:
                n = self.marked_normal[i]
                b = system.rhs[i]
                fn = self.normal_force[i]
                if fn < 0.0:  # a new contact: the force pressing it in
                    fn = ti.max(0.0, -n.dot(b)) / dt
                hf, jac, t = kinetic_friction(n, v[i], b, self.model.mass[i], fn, mu,
                                              self.slide_dir[i], dt)
                self.slide_dir[i] = t
                system.rhs[i] += hf
                system.blocks[system.diag_slot[i]] += jac

    @ti.kernel
    def _respond_all(self, x: ti.template(), x_prev: ti.template(), v: ti.template(),
                     kind: ti.template(), system: ti.template(), dv: ti.template(), dt: float,
                     use_filter: ti.template()):
        for k in range(STAT_COUNT):
            self.stats[k] = 0.0
        thk = self.thickness
        mu_s = self.mu[0]
        mu_k = self.mu[1]
        for i in range(self.n):
            # In contact all step: it was at the end of the last one and no impact was
            # predicted for it (an impact moves the particle freely until it touches).
            resting = self.contact[i] == CONTACT and self.predicted[i] == 0
            self.contact[i] = NO_CONTACT
            self.stick[i] = 0
            m = self.model.mass[i]
            if self.model.inv_mass[i] > 0.0:
                xq = x[i]
                again = False
                # Pass 0 detects and responds; pass 1 (after a friction shift) detects again
                # from x_prev and only pushes out (one inlined copy of the query).
                for it in range(2):
                    if it == 0 or again:
                        found, ccd, target, nrm, dist = self.query(x_prev[i], xq)
                        if it == 1:
                            if found and ccd:
                                xq = target
                            elif found and dist < thk:
                                xq += (target - xq).dot(nrm) * nrm
                        elif found:
                            lam_n = 0.0
                            lam_t = ti.Vector.zero(float, 3)
                            constrained = False
                            stuck = False
                            if ti.static(use_filter):
                                if self.marked[i] == 1 and kind[i] == self.marked_kind[i]:
                                    constrained = True
                                    stuck = kind[i] == FIXED
                                    # The impulse the constraint exerted in the solve [N·s].
                                    res = system.row_product(i, dv) - system.rhs[i]
                                    nc = self.marked_normal[i]
                                    lam_n = nc.dot(res)
                                    lam_t = res - lam_n * nc
                            xn, vn, shift = contact_response(
                                x_prev[i], xq, v[i], nrm, target, ccd, m, mu_s, mu_k, dt,
                                resting)
                            flag = CONTACT
                            if constrained and lam_n < 0.0 and ccd == 0 and dist >= thk * 0.999:
                                flag = RELEASED
                                self.stats[STAT_RELEASED] += 1.0
                            if ti.static(use_filter) and flag == CONTACT:
                                # Constrained next step (Δv·n = 0): enter it at rest along n,
                                # or an outward velocity would carry it off unopposed.
                                vn -= vn.dot(nrm) * nrm
                                if constrained:
                                    # Pressed on the surface all step: on it, at the offset
                                    # (sliding along a tangent plane of a curved surface
                                    # drifts out into the margin).
                                    xn += (target - xn).dot(nrm) * nrm
                                self._next_friction(i, vn, nrm, lam_n, lam_t, constrained,
                                                    stuck, dt)
                            xq = xn
                            v[i] = vn
                            again = ccd == 0 and shift > SHIFT_RECHECK * thk
                            self.contact[i] = flag
                            self.contact_normal[i] = nrm
                            self.stats[STAT_CONTACTS] += 1.0
                            if ccd:
                                self.stats[STAT_CROSSINGS] += 1.0
                x[i] = xq

    @ti.func
    def _next_friction(self, i, v, nrm, lam_n, lam_t, constrained, stuck, dt):
        """Static or kinetic friction for contact i in the next step, and its normal force."""
        vt = v - v.dot(nrm) * nrm
        st = 0
        if stuck:
            st = 1
            if lam_t.norm() > self.mu[0] * lam_n:  # left the friction cone
                st = 0
                self.slide_dir[i] = -lam_t.normalized()
        elif constrained:
            d = self.slide_dir[i]
            if vt.norm() <= V_EPS or (d.norm() > 0.0 and vt.dot(d) <= 0.0):
                st = 1  # kinetic friction brought it to rest
        else:
            st = 1 if vt.norm() <= V_EPS else 0  # the impact friction stopped it
            self.slide_dir[i] = ti.Vector.zero(float, 3)
        if self.mu[0] <= 0.0:
            st = 0  # no static friction: nothing holds it
        if constrained:
            self.normal_force[i] = ti.max(lam_n, 0.0) / dt
        else:
            self.normal_force[i] = UNKNOWN_FORCE
        self.stick[i] = st
        if st == 1:
            self.stats[STAT_STICK] += 1.0

    # -- queries ------------------------------------------------------------------------------
    def contacts_np(self):
        """(n,) int contact flags of the last step (0 none, 1 contact, 2 released)."""
        return self.contact.to_numpy()

    def sticking_np(self):
        """(n,) int: 1 where static friction holds the contact in the next step."""
        return self.stick.to_numpy()
