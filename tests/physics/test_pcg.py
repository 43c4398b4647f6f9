"""The fused PCG (physics.linalg.pcg) against a dense solve, and the force-based stop.

One implicit step of a pinned 8×8 cloth: the block-sparse system is solved by the PCG and by
numpy on the filtered dense matrix (pinned rows and columns removed).
"""

import numpy as np
import pytest
import taichi as ti

from physics.control import STANDARD_GRAVITY, Control
from physics.integrators import make_integrator
from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth

N = 8
H = 1.0 / 30.0


@pytest.fixture(scope="module")
def rig():
    b, _ = flat_cloth(TEST_MATERIAL, 0.3, N, pins=(0, N - 1))
    model = b.finalize()
    tight = make_integrator("implicit", model, tolerance=1e-12, max_iterations=5000,
                            warm_start=False)
    loose = make_integrator("implicit", model, tolerance=1e-12, max_iterations=5000,
                            warm_start=False, force_tolerance=0.05)
    return model, tight, loose


def _one_step(model, integ):
    """Δv of one step from rest, and the dense system it solved."""
    state = model.state()
    control = Control()
    rep = integ.step(state, control, H)
    return state.dv.to_numpy(), rep


def test_pcg_matches_dense_solve(rig):
    model, tight, _ = rig
    dv, rep = _one_step(model, tight)
    assert rep.converged
    A = model.system.to_dense()
    b = model.system.rhs.to_numpy().ravel()
    free = np.repeat(~model.pinned_np, 3)
    ref = np.zeros_like(b)
    ref[free] = np.linalg.solve(A[np.ix_(free, free)], b[free])
    assert np.abs(dv.ravel() - ref).max() <= 1e-8 * np.abs(ref).max()
    assert np.all(dv[model.pinned_np] == 0.0)


def test_force_tolerance_bounds_the_velocity_error(rig):
    """Stopping at ‖r‖ ≤ ε g h ‖m‖ bounds the error by ‖r‖/λ_min(A) ≤ ε g h ‖m‖ / m_min,
    since A = M − h ∂F/∂v − h² ∂F/∂x ⪰ M (the solver's Jacobians are negative
    semi-definite)."""
    model, tight, loose = rig
    ref, rep_t = _one_step(model, tight)
    dv, rep_l = _one_step(model, loose)
    assert rep_l.converged and rep_l.cg_iterations < rep_t.cg_iterations
    m = model.mass_np[~model.pinned_np]
    bound = 0.05 * STANDARD_GRAVITY * H * np.sqrt(np.sum(m ** 2)) / m.min()
    err = np.linalg.norm(dv - ref)
    assert err <= bound
    assert err > 0.0  # it did stop early


def test_force_tolerance_must_not_be_negative(rig):
    from physics.errors import PhysicsInputError

    with pytest.raises(PhysicsInputError, match="force_tolerance"):
        make_integrator("implicit", rig[0], force_tolerance=-1.0)


@ti.data_oriented
class _Coupling:
    """A symmetric coupling y_i += c·p_j over fixed particle pairs (no diagonal): a stand-in
    for self-repulsion's neighbour lists, with both the fused gather and matvec_add."""

    def __init__(self, n: int, pairs: np.ndarray, c: float):
        self.n, self.c = n, c
        nbr = np.full((n, 2), -1, dtype=np.int32)
        cnt = np.zeros(n, dtype=np.int32)
        for a, b in pairs:
            nbr[a, cnt[a]] = b
            cnt[a] += 1
            nbr[b, cnt[b]] = a
            cnt[b] += 1
        self.nbr = ti.field(ti.i32, (n, 2))
        self.cnt = ti.field(ti.i32, n)
        self.nbr.from_numpy(nbr)
        self.cnt.from_numpy(cnt)
        self.dense = np.zeros((3 * n, 3 * n))
        for a, b in pairs:
            for k in range(3):
                self.dense[3 * a + k, 3 * b + k] = self.dense[3 * b + k, 3 * a + k] = c

    @ti.func
    def row_gather(self, i, p):
        acc = ti.Vector.zero(float, 3)
        for s in range(self.cnt[i]):
            acc += self.c * p[self.nbr[i, s]]
        return acc

    @ti.kernel
    def _matvec(self, p: ti.template(), q: ti.template()):
        for i in range(self.n):
            q[i] += self.row_gather(i, p)

    def matvec_add(self, p, q) -> None:
        self._matvec(p, q)


class _Unfused:
    """The same term seen through matvec_add only (the per-iteration launch path)."""

    def __init__(self, term):
        self.term = term

    def matvec_add(self, p, q) -> None:
        self.term.matvec_add(p, q)


def test_fused_term_gives_the_solve_of_the_coupled_system(rig):
    """A term with a row gather is fused into the CG loop: the solution is that of (A + C),
    the same as through matvec_add, to the solver's tolerance."""
    model, tight, _ = rig
    n = model.particle_count
    pairs = np.array([(i, n - 1 - i) for i in range(n // 2)])
    A0 = None
    out = {}
    for name in ("fused", "unfused"):
        state = model.state()
        tight.assemble(state, Control(), H)
        A0 = model.system.to_dense()
        diag = float(np.min(np.diag(A0)))
        term = _Coupling(n, pairs, 0.2 * diag)
        tight.pcg.extra_terms = [term] if name == "fused" else [_Unfused(term)]
        rep = tight.pcg.solve(model.system, state.dv, state.cons_kind, state.cons_normal)
        tight.pcg.extra_terms = []
        assert rep.converged
        out[name] = state.dv.to_numpy().ravel()
    b = model.system.rhs.to_numpy().ravel()
    free = np.repeat(~model.pinned_np, 3)
    M = A0 + term.dense
    ref = np.zeros_like(b)
    ref[free] = np.linalg.solve(M[np.ix_(free, free)], b[free])
    scale = np.abs(ref).max()
    assert np.abs(out["fused"] - ref).max() <= 1e-8 * scale
    assert np.abs(out["fused"] - out["unfused"]).max() <= 1e-8 * scale
    uncoupled = np.linalg.solve(A0[np.ix_(free, free)], b[free])
    assert np.abs(ref[free] - uncoupled).max() > 1e-3 * scale  # the coupling matters
