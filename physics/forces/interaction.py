"""Base class of an interaction kind: index tuples, gather lists and the two generic kernels.

Both kernels assemble in two phases (physics.forces.assembly): every interaction writes its
terms into its own buffer entries, then one thread per block slot / particle sums them in
interaction order, so the result is the same bit for bit on any number of threads.
"""


import numpy as np
import taichi as ti

from physics.forces.assembly import (
    gather_plan,
    gather_target,
    load_gather_plan,
    write_forces,
    write_interaction,
)


def rank_codes(entry: np.ndarray, q: int) -> np.ndarray:
    """(E,) int32: buffer entries (k·q + p)·q + r (interaction k, particles p, r < q ≤ 4) as
    k·16 + p·4 + r, which a kernel takes apart with shifts and masks. Taken apart by
    division (k = e // q², p = (e // q) % q, r = e % q) in the low-rank gather, the
    divisions were a third of the shear's and the bending's assembly (drop scene, N = 64:
    shear 1.50–1.86 → 1.02–1.04 ms, bending 1.36–1.42 → 0.77–0.84, taking turns)."""
    if q > 4:
        raise ValueError(f"rank codes hold at most 4 particles an interaction, not {q}")
    e = np.asarray(entry, dtype=np.int64)
    return ((e // (q * q)) * 16 + ((e // q) % q) * 4 + e % q).astype(np.int32)


@ti.data_oriented
class InteractionSet:
    """``count`` interactions of ``arity`` particles each.

    Subclasses provide ``evaluate(k, x, v, psd)``, a ``ti.func`` returning
    ``(F, jac_x, jac_v)``: forces (arity, 3) [N], ∂F/∂x (3·arity)² [N/m] and ∂F/∂v [N·s/m].
    With ``psd=True`` ∂F/∂x is replaced by a negative semi-definite approximation where the
    exact one may be indefinite (what the CG solver needs); the exact form is what the
    finite-difference tests check.
    """

    arity = 2
    #: Subclasses whose solver-form Jacobians are of low rank set ``rank`` (R ≥ 1) and provide
    #: ``evaluate_low_rank(k, x, v)`` → (F, G, w_x, w_v), G an (R·q, 3) matrix whose rows
    #: ρq + p are the particle-p parts of R 3q-vectors g_ρ: ∂F/∂x = −w_x Σ_ρ g_ρ g_ρᵀ, and
    #: ∂F/∂v = −w_v Σ_ρ g_ρ g_ρᵀ, or, where ``damping_pattern`` gives q static weights s,
    #: ∂F/∂v = −w_v (s sᵀ ⊗ I). The psd assembly then writes G and one or two weights per
    #: interaction and the gather forms each block, where the general path writes q² blocks
    #: (the shear, R = 1: 10 numbers a crossing against 81; bending, R = 3: 29).
    rank = 0
    damping_pattern: tuple | None = None

    def __init__(self, indices: np.ndarray):
        indices = np.asarray(indices, dtype=np.int32).reshape(-1, self.arity)
        self.count = len(indices)
        self.indices = indices
        q = self.arity
        n = max(self.count, 1)
        # All fields at once, before the first from_numpy (one Taichi SNode tree).
        self.idx = ti.field(ti.i32, shape=(n, q))
        self.block_entry = ti.field(ti.i32, n * q * q)  # block entries grouped by slot
        # Low-rank sets: the same entries as (k, p, r) packed in bits, k·16 + p·4 + r.
        self.rank_code = ti.field(ti.i32, n * q * q if self.rank else 1)
        self.force_entry = ti.field(ti.i32, n * q)  # force entries grouped by particle
        self.block_buf = ti.Matrix.field(3, 3, float, n * q * q)  # low-rank sets: exact form
        r = self.rank
        self.rank_g = ti.Vector.field(3, float, n * q * r if r else 1)
        self.rank_w = ti.field(float, n if r else 1)
        damp = bool(r) and self.damping_pattern is not None
        self.damping_apart = damp  # ∂F/∂v = −w_v (s sᵀ ⊗ I), weighted on its own
        self.rank_wv = ti.field(float, n if damp else 1)  # the damping's weight
        self.pair_weight = ti.field(float, q * q if damp else 1)  # s_p s_r
        self.force_buf = ti.Vector.field(3, float, n * q)
        self.block_target = ti.field(ti.i32, n * q * q)  # block slots, ascending
        self.block_ptr = ti.field(ti.i32, n * q * q + 1)
        self.force_target = ti.field(ti.i32, n * q)  # particles, ascending
        self.force_ptr = ti.field(ti.i32, n * q + 1)
        self.block_targets = 0  # number of distinct slots (0 until set_slots)
        self.force_targets = 0
        if damp:
            sw = np.asarray(self.damping_pattern, dtype=np.float64)
            self.pair_weight.from_numpy(np.outer(sw, sw).ravel())
        if self.count:
            self.idx.from_numpy(indices)
            self.force_targets = load_gather_plan(gather_plan(indices), self.force_entry,
                                                  self.force_target, self.force_ptr)

    def per_interaction(self, **values) -> None:
        """One float field per keyword, an entry per interaction, filled from the (count,)
        arrays given (None: left at zero). All are allocated before the first is filled."""
        n = max(self.count, 1)
        for name in values:
            setattr(self, name, ti.field(float, n))
        if self.count:
            for name, value in values.items():
                if value is not None:
                    getattr(self, name).from_numpy(
                        np.asarray(value, dtype=np.float64).reshape(self.count))

    def set_slots(self, slots: np.ndarray) -> None:
        """Store the gather lists of the block slot of every (particle a, particle b) pair.

        ``slots`` : (count, q, q) int, storage slot in the system's matrix of block (a, b),
        or −1 for a block below the diagonal (the matrix stores its upper triangle; the
        interaction's block (b, a), its transpose, is the one added: physics.linalg.bsr).
        """
        if self.count:
            plan = gather_plan(np.asarray(slots).reshape(self.count, -1))
            self.block_targets = load_gather_plan(plan, self.block_entry, self.block_target,
                                                  self.block_ptr)
            if self.rank:
                code = np.zeros(self.rank_code.shape[0], dtype=np.int32)
                code[:len(plan[0])] = rank_codes(plan[0], self.arity)
                self.rank_code.from_numpy(code)

    @ti.func
    def prepare(self, x: ti.template()):
        """What several interactions share, computed once at positions x before their loop
        (nothing here; the shear's arm tensions). Every kernel that evaluates interactions
        calls it first, at its top level."""

    @ti.kernel
    def _accumulate(self, x: ti.template(), v: ti.template(), f: ti.template(),
                    force_targets: ti.i32):
        self.prepare(x)
        for k in range(self.count):
            F, jx, jv = self.evaluate(k, x, v, False)
            write_forces(k, self.arity, F, self.force_buf)
        for t in range(force_targets):
            gather_target(t, self.force_target, self.force_ptr, self.force_entry, self.force_buf, f)

    @ti.kernel
    def _assemble(self, x: ti.template(), v: ti.template(), blocks: ti.template(),
                  rhs: ti.template(), a_v: float, a_x: float, b_f: float, b_x: float,
                  psd: ti.template(), block_targets: ti.i32, force_targets: ti.i32):
        self.prepare(x)
        if ti.static(self.rank and psd):
            self._write_low_rank(x, v, a_v, a_x, b_f, b_x)
            for t in range(block_targets):
                self._gather_low_rank(t, blocks)
        else:
            for k in range(self.count):
                F, jx, jv = self.evaluate(k, x, v, psd)
                write_interaction(k, self.arity, self.idx, F, jx, jv, v, self.block_buf,
                                  self.force_buf, a_v, a_x, b_f, b_x)
            for t in range(block_targets):
                gather_target(t, self.block_target, self.block_ptr, self.block_entry,
                              self.block_buf, blocks)
        for t in range(force_targets):
            gather_target(t, self.force_target, self.force_ptr, self.force_entry, self.force_buf,
                          rhs)

    @ti.func
    def velocity_along(self, k, g, v: ti.template(), row: ti.template()):
        """Σ_p g_p · v[idx[k, p]]: the rate of a quantity whose gradient over interaction k's
        particles is g (rows row + p of the matrix g, p < q)."""
        rate = 0.0
        for p in ti.static(range(self.arity)):
            vp = v[self.idx[k, p]]
            rate += g[row + p, 0] * vp[0] + g[row + p, 1] * vp[1] + g[row + p, 2] * vp[2]
        return rate

    @ti.func
    def _write_low_rank(self, x: ti.template(), v: ti.template(), a_v: float, a_x: float,
                        b_f: float, b_x: float):
        """Phase 1 of a low-rank set: the g_ρ of every interaction and its block weight
        −(a_x w_x + a_v w_v) (under a damping pattern −a_x w_x, and −a_v w_v apart), and its
        forces b_f F_p + b_x (∂F_p/∂x) v = b_f F_p − b_x w_x Σ_ρ g_ρ,p (g_ρ·v)."""
        q = ti.static(self.arity)
        R = ti.static(self.rank)
        for k in range(self.count):
            F, g, w_x, w_v = self.evaluate_low_rank(k, x, v)
            if ti.static(not self.damping_apart):
                self.rank_w[k] = -(a_v * w_v + a_x * w_x)
            else:
                self.rank_w[k] = -a_x * w_x
                self.rank_wv[k] = -a_v * w_v
            jxv = ti.Matrix.zero(float, q, 3)
            for rho in ti.static(range(R)):
                gv = self.velocity_along(k, g, v, rho * q)
                for p in ti.static(range(q)):
                    gp = ti.Vector([g[rho * q + p, 0], g[rho * q + p, 1], g[rho * q + p, 2]])
                    self.rank_g[(k * R + rho) * q + p] = gp
                    for c in ti.static(range(3)):
                        jxv[p, c] += gv * gp[c]
            for p in ti.static(range(q)):
                fp = ti.Vector([F[p, 0], F[p, 1], F[p, 2]])
                jp = ti.Vector([jxv[p, 0], jxv[p, 1], jxv[p, 2]])
                self.force_buf[k * q + p] = b_f * fp - b_x * w_x * jp

    @ti.func
    def _gather_low_rank(self, t, blocks: ti.template()):
        """Phase 2 of a low-rank set for block slot t: Σ w_k Σ_ρ g_ρ,p g_ρ,rᵀ (+ w_v,k s_p s_r I
        under a damping pattern) over its entries (k, p, r) (their :func:`rank_codes`), in
        ascending entry order, onto the slot's current value."""
        q = ti.static(self.arity)
        R = ti.static(self.rank)
        s = self.block_target[t]
        acc = blocks[s]
        for e in range(self.block_ptr[t], self.block_ptr[t + 1]):
            code = self.rank_code[e]
            k = code >> 4
            p = (code >> 2) & 3
            r = code & 3
            outer = ti.Matrix.zero(float, 3, 3)
            for rho in ti.static(range(R)):
                base = (k * R + rho) * q
                outer += self.rank_g[base + p].outer_product(self.rank_g[base + r])
            acc += self.rank_w[k] * outer
            if ti.static(self.damping_apart):
                acc += self.rank_wv[k] * self.pair_weight[p * q + r] * ti.Matrix.identity(
                    float, 3)
        blocks[s] = acc

    def accumulate_forces(self, x, v, f) -> None:
        """f += forces of every interaction (elastic + damping) [N]."""
        if self.count:
            self._accumulate(x, v, f, self.force_targets)

    def assemble(self, x, v, system, *, a_v: float, a_x: float, b_f: float, b_x: float,
                 psd: bool = True) -> None:
        """Add a_v·∂F/∂v + a_x·∂F/∂x to the blocks and b_f·F + b_x·(∂F/∂x)v to the rhs."""
        if self.count:
            if not self.block_targets:
                raise RuntimeError("set_slots was not called: no block pattern to assemble into")
            self._assemble(x, v, system.blocks, system.rhs, a_v, a_x, b_f, b_x, psd,
                           self.block_targets, self.force_targets)
