"""The thread-line and two-level preconditioners (physics.linalg.lines, physics.linalg.coarse).

PCG is only correct with a symmetric positive definite preconditioner on the filtered space;
these check that on a cloth with pinned and contact-filtered particles, that PCG with each
converges to the same Δv as block-Jacobi, and that they cut the iterations of a stiff cloth.
"""

import numpy as np
import pytest

from physics.builder import ClothBuilder, rectangle_grid
from physics.control import Control
from physics.integrators import make_integrator
from physics.state import FIXED, NORMAL
from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth

H = 1.0 / 60.0
NEW = ("lines", "two-level")


def _draped(n: int, size: float, seed: int, cols: int | None = None):
    """A pinned cloth of n rows and ``cols`` (default n) columns, crumpled out of plane, a
    band of particles in contact (filtered along tilted normals): (model, state)."""
    cols = n if cols is None else cols
    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(size * (cols - 1) / (n - 1), size, n, cols)
    b.add_grid(rest, np.stack([rest[:, 0], np.ones(len(rest)), rest[:, 1]], axis=1),
               (n, cols))
    b.pin([0, cols - 1])
    model = b.finalize()
    rng = np.random.default_rng(seed)
    state = model.state()
    x = model.initial_positions.copy()
    x[:, 1] -= 0.2 * size * np.outer(np.sin(np.linspace(0.0, np.pi, n)),
                                     np.sin(np.linspace(0.0, np.pi, cols))).ravel()
    x += 0.01 * size * rng.standard_normal(x.shape)
    state.x.from_numpy(x)
    state.v.from_numpy(0.1 * rng.standard_normal(x.shape))
    kind = np.where(model.pinned_np, FIXED, 0).astype(np.int32)
    contact = (np.arange(n * cols) // cols == n // 2) & ~model.pinned_np
    kind[contact] = NORMAL
    normal = np.zeros((n * cols, 3))
    normal[:, 1] = 1.0
    normal[:, 0] = rng.uniform(-0.5, 0.5, n * cols)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    state.cons_kind.from_numpy(kind)
    state.cons_normal.from_numpy(normal)
    return model, state


def _filter(kind: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The filter S as (n, 3, 3) blocks."""
    s = np.tile(np.eye(3), (len(kind), 1, 1))
    s[kind == NORMAL] -= np.einsum("ki,kj->kij", normal[kind == NORMAL], normal[kind == NORMAL])
    s[kind == FIXED] = 0.0
    return s


def _solver(model, name: str, **options):
    return make_integrator("implicit", model, preconditioner=name, warm_start=False, **options)


@pytest.fixture(scope="module")
def small():
    model, state = _draped(8, 0.3, seed=1)
    integ = _solver(model, "block-jacobi", tolerance=1e-11, max_iterations=5000)
    integ.assemble(state, Control(), H)
    return model, state, integ


@pytest.fixture(scope="module")
def odd():
    """7 rows of 8: the sweeps take the last row line on its own, its neighbour (the first
    column line) being shorter (physics.linalg.lines.line_pairs)."""
    model, state = _draped(7, 0.3, seed=2, cols=8)
    integ = _solver(model, "block-jacobi", tolerance=1e-11, max_iterations=5000)
    integ.assemble(state, Control(), H)
    return model, state, integ


@pytest.mark.parametrize("name", NEW)
def test_preconditioner_is_spd_on_the_filtered_space(small, name):
    model, state, _ = small
    pcg = _solver(model, name).pcg
    n = model.particle_count
    columns = [pcg.apply_preconditioner(model.system, e.reshape(n, 3), state.cons_kind,
                                        state.cons_normal, positions=state.x).ravel()
               for e in np.eye(3 * n)]
    m = np.array(columns).T
    assert np.abs(m - m.T).max() <= 1e-9 * np.abs(m).max()
    s = _filter(state.cons_kind.to_numpy(), state.cons_normal.to_numpy())
    # Orthonormal basis of range(S): per particle, eigenvectors of S_i with eigenvalue 1.
    basis = []
    for i, si in enumerate(s):
        w, v = np.linalg.eigh(si)
        for k in np.flatnonzero(w > 0.5):
            col = np.zeros(3 * n)
            col[3 * i:3 * i + 3] = v[:, k]
            basis.append(col)
    q = np.array(basis).T
    eig = np.linalg.eigvalsh(q.T @ m @ q)
    assert eig.min() > 1e-8 * eig.max()
    # ... and M⁻¹ maps into range(S): nothing along a contact normal or at a pin.
    assert np.abs(m - q @ (q.T @ m)).max() <= 1e-9 * np.abs(m).max()


@pytest.mark.parametrize("name", NEW)
def test_pcg_converges_to_the_block_jacobi_solution(small, name):
    model, state, ref_integ = small
    args = (model.system, state.dv, state.cons_kind, state.cons_normal)
    state.dv.fill(0.0)
    ref_rep = ref_integ.pcg.solve(*args, positions=state.x)
    ref = state.dv.to_numpy()
    state.dv.fill(0.0)
    rep = _solver(model, name, tolerance=1e-11, max_iterations=5000).pcg.solve(
        *args, positions=state.x)
    assert ref_rep.converged and rep.converged
    assert np.abs(state.dv.to_numpy() - ref).max() <= 1e-6 * np.abs(ref).max()


@pytest.mark.parametrize("name", ("block-jacobi", "two-level"))
def test_an_unreachable_tolerance_stops_with_the_solution(small, name):
    """Asked for a relative residual of 1e-30, far below float64 rounding, the solve stops
    once rounding takes over (the residual grows again) and keeps its solution: left to run
    to the cap, the recursive residual grew without bound and the velocities went to NaN."""
    model, state, ref_integ = small
    args = (model.system, state.dv, state.cons_kind, state.cons_normal)
    state.dv.fill(0.0)
    assert ref_integ.pcg.solve(*args, positions=state.x).converged
    ref = state.dv.to_numpy()
    state.dv.fill(0.0)
    rep = _solver(model, name, tolerance=1e-30, max_iterations=3000).pcg.solve(
        *args, positions=state.x)
    assert not rep.converged and rep.iterations < 3000
    assert rep.residual < 1e-12
    assert np.abs(state.dv.to_numpy() - ref).max() <= 1e-6 * np.abs(ref).max()


@pytest.mark.parametrize("cloth", ("small", "odd"))
@pytest.mark.parametrize("two_apart", (True, False))
def test_line_solves_invert_each_thread_lines_band(request, cloth, two_apart):
    """"lines" is Σ_l R_lᵀ B_l⁻¹ R_l over the grid's rows and columns, B_l the restriction of
    Ã = S A S + (I − S) to line l within two particles along it (the bending triples'
    reach: the whole restriction) or, with ``two_apart`` cleared, within one; built here in
    numpy from the dense matrix, on the crumpled, pinned, contact-filtered 8×8 and 7×8
    cloths (lines swept two at a time, and one on its own)."""
    from physics.linalg.lines import thread_lines

    model, state, _ = request.getfixturevalue(cloth)
    n = model.particle_count
    pcg = _solver(model, "lines").pcg
    pcg.lines.two_apart = two_apart
    columns = [pcg.apply_preconditioner(model.system, e.reshape(n, 3), state.cons_kind,
                                        state.cons_normal).ravel() for e in np.eye(3 * n)]
    got = np.array(columns).T
    s = _filter(state.cons_kind.to_numpy(), state.cons_normal.to_numpy())
    big_s = np.zeros((3 * n, 3 * n))
    for i in range(n):
        big_s[3 * i:3 * i + 3, 3 * i:3 * i + 3] = s[i]
    a = model.system.to_dense()
    a_t = big_s @ a @ big_s + np.eye(3 * n) - big_s
    line_ptr, order = thread_lines(n, model.grids)
    reach = 2 if two_apart else 1
    want = np.zeros((3 * n, 3 * n))
    for l in range(len(line_ptr) - 1):
        line = order[line_ptr[l]:line_ptr[l + 1]]
        dof = (3 * line[:, None] + np.arange(3)).ravel()
        band = a_t[np.ix_(dof, dof)]
        pos = np.repeat(np.arange(len(line)), 3)
        band = np.where(np.abs(pos[:, None] - pos[None, :]) <= reach, band, 0.0)
        assert np.linalg.eigvalsh(band).min() > 0.0  # no line is cut
        want[np.ix_(dof, dof)] += np.linalg.inv(band)
    want = big_s @ want @ big_s
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def test_lines_take_the_blocks_two_apart_where_bending_outweighs_the_mass():
    """bending_rate2 is B/(ρ_A l̄⁴) on a uniform grid (k = B·A/l̄² with the node's area share
    A, m = ρ_A A: the same at every node), and a step of h factors the lines with the blocks
    two apart exactly when h² times it reaches TWO_APART_FROM."""
    import dataclasses

    from physics.integrators.implicit_euler import TWO_APART_FROM, bending_rate2

    material = dataclasses.replace(TEST_MATERIAL, bending_weft=TEST_MATERIAL.bending_warp)
    b, _ = flat_cloth(material, 0.3, 10)
    model = b.finalize()
    spacing = 0.3 / 9
    rate = bending_rate2(model)
    assert rate == pytest.approx(
        material.bending_warp / (material.area_density * spacing ** 4), rel=1e-9)
    integ = make_integrator("implicit", model, preconditioner="lines")
    state = model.state()
    h = (TWO_APART_FROM / rate) ** 0.5
    for dt, expected in ((1.02 * h, True), (h / 1.02, False)):
        integ.step(state, Control(), dt)
        assert integ.pcg.lines.two_apart is expected


def test_fewer_iterations_on_a_stiff_cloth():
    """32×32 particles over 1 m, h = 1/60 s (stiff threads against light particles): the line
    solves take the thread couplings exactly, the coarse level the motions of whole patches."""
    model, state = _draped(32, 1.0, seed=2)
    iterations = {}
    for name in ("block-jacobi",) + NEW:
        integ = _solver(model, name, tolerance=1e-6, max_iterations=5000)
        integ.assemble(state, Control(), H)
        state.dv.fill(0.0)
        rep = integ.pcg.solve(model.system, state.dv, state.cons_kind, state.cons_normal,
                              positions=state.x)
        assert rep.converged
        iterations[name] = rep.iterations
    assert iterations["lines"] * 2 <= iterations["block-jacobi"], iterations
    assert iterations["two-level"] * 2 <= iterations["lines"], iterations


@pytest.mark.parametrize("name", ("block-jacobi",) + NEW)
def test_one_launch_solve_is_the_per_iteration_solve(small, name):
    """The whole solve in one launch (serial loops) and one launch per iteration run the same
    iterations: the same Δv to rounding, the same count, and the cap holds in both."""
    model, state, _ = small
    args = (model.system, state.dv, state.cons_kind, state.cons_normal)
    for cap in (5000, 5):
        pcg = _solver(model, name, tolerance=1e-11, max_iterations=cap).pcg
        out = {}
        for single in (True, False):
            pcg.single_launch = single
            state.dv.fill(0.0)
            out[single] = (pcg.solve(*args, positions=state.x), state.dv.to_numpy())
        (one, dv_one), (per, dv_per) = out[True], out[False]
        assert one.converged == per.converged == (cap == 5000)
        assert abs(one.iterations - per.iterations) <= 1
        assert one.iterations <= cap and per.iterations <= cap
        tol = 1e-6 if cap == 5000 else 1e-9
        assert np.abs(dv_one - dv_per).max() <= tol * np.abs(dv_per).max()


def test_coarse_solve_by_factor_is_the_solve_by_inverse():
    """The coarse level applied by banded Cholesky substitutions (CPU) and by its inverse (GPU
    path) give the same preconditioner, and the coarse level does change it. 24×24 particles
    in 4×4 patches: 36 patches, A_c banded (reverse Cuthill–McKee) well inside its size. The
    factor is kept in float32 (the inverse in the field type): the two agree to float32's
    rounding, 1e-6 of the largest entry, where the coarse level changes it by 1e-3 or more."""
    from physics.linalg.coarse import CoarseSpace

    model, state = _draped(24, 0.6, seed=4)
    pattern = (model.system.row_ptr.to_numpy(), model.system.col.to_numpy())
    _solver(model, "block-jacobi").assemble(state, Control(), H)
    r = np.random.default_rng(3).standard_normal((model.particle_count, 3))
    out = {}
    for factored in (True, False):
        pcg = _solver(model, "two-level").pcg
        pcg.coarse = CoarseSpace(model.particle_count, model.grids, *pattern, size=4,
                                 factored=factored)
        out[factored] = pcg.apply_preconditioner(model.system, r, state.cons_kind,
                                                 state.cons_normal, positions=state.x)
        assert pcg.coarse.patch_count == 36
        if factored:
            assert pcg.coarse.kd < pcg.coarse.m // 3
    lines = _solver(model, "lines").pcg.apply_preconditioner(
        model.system, r, state.cons_kind, state.cons_normal)
    scale = np.abs(out[False]).max()
    assert np.abs(out[True] - out[False]).max() <= 1e-6 * scale
    assert np.abs(out[True] - lines).max() > 1e-3 * scale


def _skew(d: np.ndarray) -> np.ndarray:
    """[d]×, the matrix of d × ·."""
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


@pytest.mark.parametrize("scatter", [True, False])
def test_coarse_level_is_the_galerkin_product_of_rigid_patch_motions(scatter):
    """The coarse level's matrix is Pᵀ S A S P and its correction P A_c⁻¹ Pᵀ r, with P the
    filtered rigid motions of the patches, P_i = S_i [I | −[d_i]×], d_i the particle's offset
    from its patch centroid over the patch radius, built here in numpy from that definition
    (the kernels spell the products out block by block), assembled either way: each stored
    fine block added into its coarse block (one CPU thread) or a gather per coarse block.
    12×12 particles in 4×4 patches, pinned and contact-filtered particles among them."""
    from physics.linalg.coarse import DOF, CoarseSpace

    model, state = _draped(12, 0.4, seed=5)
    pattern = (model.system.row_ptr.to_numpy(), model.system.col.to_numpy())
    _solver(model, "block-jacobi").assemble(state, Control(), H)
    pcg = _solver(model, "two-level").pcg
    coarse = pcg.coarse = CoarseSpace(model.particle_count, model.grids, *pattern, size=4,
                                      scatter=scatter)
    r = np.random.default_rng(6).standard_normal((model.particle_count, 3))
    two = pcg.apply_preconditioner(model.system, r, state.cons_kind, state.cons_normal,
                                   positions=state.x)
    lines = _solver(model, "lines").pcg.apply_preconditioner(
        model.system, r, state.cons_kind, state.cons_normal)
    x = state.x.to_numpy()
    kind, normal = state.cons_kind.to_numpy(), state.cons_normal.to_numpy()
    s = _filter(kind, normal)
    patch = coarse.patch.to_numpy()
    assert (patch >= 0).all() and coarse.patch_count == 9
    p = np.zeros((3 * model.particle_count, coarse.m))
    for i, a in enumerate(patch):
        members = patch == a
        centre = x[members].mean(axis=0)
        radius = np.sqrt(np.mean(np.sum((x[members] - centre) ** 2, axis=1)))
        t = np.hstack([np.eye(3), -_skew((x[i] - centre) / radius)])
        p[3 * i:3 * i + 3, DOF * a:DOF * a + DOF] = s[i] @ t
    a_c = p.T @ model.system.to_dense() @ p
    blocks = coarse.blocks.to_numpy()
    got = np.zeros((coarse.patch_count, DOF, coarse.patch_count, DOF))
    got[coarse.block_rows, :, coarse.block_cols, :] = blocks  # the blocks (a, b), a ≤ b
    assert (coarse.block_rows <= coarse.block_cols).all()
    got[coarse.block_cols, :, coarse.block_rows, :] = np.transpose(blocks, (0, 2, 1))
    got = got.reshape(coarse.m, coarse.m)
    assert np.abs(got - a_c).max() <= 1e-10 * np.abs(a_c).max()
    a_c = 0.5 * (a_c + a_c.T) + 1e-10 * np.diag(a_c).max() * np.eye(coarse.m)
    correction = (p @ np.linalg.solve(a_c, p.T @ r.ravel())).reshape(-1, 3)
    assert np.abs(correction).max() > 1e-3 * np.abs(lines).max()
    # to float32's rounding: the banded factor is stored in float32 (physics.linalg.coarse)
    assert np.abs(two - lines - correction).max() <= 1e-6 * np.abs(correction).max()


def test_a_coarse_matrix_that_fails_to_factor_is_retried_from_itself():
    """Where the banded Cholesky fails (A_c indefinite by rounding), the diagonal is raised and
    the factorisation tried again on A_c itself, not on what the failed try left of it: the
    factor kept is that of A_c + (1e-10 + 1e-7 + 1e-4)·max(diag)·I, the first raise that
    makes it positive definite (to the float32 the factor is stored in)."""
    from physics.linalg.coarse import CoarseSpace

    model, _ = _draped(12, 0.4, seed=5)
    pattern = (model.system.row_ptr.to_numpy(), model.system.col.to_numpy())
    coarse = CoarseSpace(model.particle_count, model.grids, *pattern, size=4, factored=True)
    m, kd = coarse.m, coarse.kd
    dense = np.eye(m)
    dense[10:, 10:] += 0.1 * (np.eye(m - 10, k=1) + np.eye(m - 10, k=-1))  # a band
    dense[4:6, 4:6] = [[1.0, 1.0], [1.0, 1.0 - 1e-6]]  # an eigenvalue of −5e-7
    ab = np.zeros((m, kd + 1)).T  # LAPACK's lower band storage, as the coarse level keeps it
    for k in range(kd + 1):
        ab[k, :m - k] = np.diag(dense, -k)
    assert -1e-6 < np.linalg.eigvalsh(dense).min() < -1e-7  # the third try factors it
    coarse._factor_band(ab)
    assert coarse.active[None] == 1
    band = coarse.band.to_numpy().astype(np.float64)  # band[j, k] = L[j + k, j]
    low = np.zeros((m, m))
    for k in range(kd + 1):
        low[np.arange(k, m), np.arange(m - k)] = band[:m - k, k]
    raised = dense + (1e-10 + 1e-7 + 1e-4) * np.eye(m)
    assert np.abs(low @ low.T - raised).max() <= 1e-5


def test_lines_are_swept_in_pairs_of_one_length():
    """Every line once, in order; a pair is two neighbouring lines of one length."""
    from physics.linalg.lines import line_pairs

    lengths = [5, 5, 3, 5, 5, 5, 1, 1, 2]
    pairs = line_pairs(np.concatenate([[0], np.cumsum(lengths)]))
    assert pairs.tolist() == [[0, 1], [2, -1], [3, 4], [5, -1], [6, 7], [8, -1]]
    assert line_pairs(np.array([0])).shape == (0, 2)
