"""Thread-line preconditioner: additive Schwarz over the grid rows and columns of each panel.

Cloth resists stretching along its threads far more than shear or bending, so the system
matrix A = M − h ∂F/∂v − h² ∂F/∂x couples each particle strongly to its two neighbours along
each thread and weakly to everything else. A point (block-Jacobi) preconditioner cannot see
modes such as one thread line sliding along itself against its neighbours (cheap in energy,
stiff in every diagonal block); CG then needs hundreds of iterations. Here every thread line
(a grid row or a grid column of a panel, in the flat pattern's index space) is a subdomain;
the preconditioner is

    M⁻¹ = S (Σ_lines R_lᵀ Ã_l⁻¹ R_l) S,   Ã = S A S + (I − S),

with S the Baraff–Witkin constraint filter and Ã_l the block-pentadiagonal part of Ã on line
l (3×3 blocks: each particle, its neighbours along the thread and the particles two along,
which the thread's bending triples couple to it): on a grid cloth away from contact, the
whole restriction of Ã to the line; or, where :attr:`LinePreconditioner.two_apart` is
cleared, its block-tridiagonal part (the bending blocks two apart left out). Each Ã_l is
factored once per solve by a block LDLᵀ (two sub-diagonals, or one), serial along the line
and parallel over lines; applying M⁻¹ is one forward and one backward sweep per line and a
gather of each particle's two line values (one row line, one column line), no atomics. Where
a pivot block is not positive definite the line is cut there (the couplings across are
dropped), so M⁻¹ stays symmetric positive definite on the filtered space. Particles outside
any grid are one-particle lines (block-Jacobi). Units: those of A⁻¹ (A's blocks in kg).

Why the blocks two apart: with h = 1/30 s the bending of a thread outweighs the particle's
mass in the out-of-plane blocks 70-fold at 1 m / 64 particles and 1,100-fold at 1 m / 128
(cotton; the bending stiffness per particle goes as 1/spacing², the mass as spacing²). The
thread's bending stencil along the line is then a discrete fourth derivative, (1, −4, 6, −4, 1)
times k/l̄², whose tridiagonal part (−4, 6, −4) is no approximation of it (its smooth modes
go negative): at N = 128 the line solves without the outer blocks took 35 CG iterations in
the drop scene's second free-fall step where these take 14 (a scipy replay of the same
system, whose tridiagonal variant reproduced the solver's 35), 79 against 27 at the impact.
Where the mass still counts (N = 64) they save no iterations and cost two more 3×3 products
a line position: the integrator chooses (physics.integrators.implicit_euler.TWO_APART_FROM).
"""

import numpy as np
import taichi as ti

from physics.linalg.bsr import storage_entries
from physics.linalg.filter import apply_filter, filter_block, filter_matrix
from physics.state import FREE


def thread_lines(particle_count: int, grids) -> tuple[np.ndarray, np.ndarray]:
    """Particle sequences of every row line and every column line, flattened.

    Parameters
    ----------
    particle_count : int
    grids : iterable of physics.particle_grid.ParticleGrid (a row or column the outline
        interrupts gives one line per run of particles)

    Returns
    -------
    line_ptr : (L + 1,) int32, line l is order[line_ptr[l]:line_ptr[l + 1]]
    order : (2n,) int32, every particle once in a row line and once in a column line
    """
    row_lines, col_lines = [], []
    covered = np.zeros(particle_count, dtype=bool)
    for grid in grids:
        covered[grid.ids[grid.ids >= 0]] = True
        row_lines.extend(grid.row_runs())
        col_lines.extend(grid.column_runs())
    singles = [np.array([i]) for i in np.flatnonzero(~covered)]
    lines = row_lines + singles + col_lines + singles
    lengths = np.array([len(x) for x in lines], dtype=np.int64)
    line_ptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32)
    order = np.concatenate(lines).astype(np.int32) if lines else np.zeros(0, np.int32)
    return line_ptr, order


def _line_blocks(order: np.ndarray, line_ptr: np.ndarray, row_ptr: np.ndarray,
                 col: np.ndarray, back: int) -> np.ndarray:
    """For every line position k, the storage entry code (physics.linalg.bsr: 2·slot +
    transposed) of block A[order[k], order[k − back]]; −1 where the pattern has no such block
    or k − back lies before the line's start."""
    n = len(row_ptr) - 1
    row_ptr = np.asarray(row_ptr, dtype=np.int64)
    col = np.asarray(col, dtype=np.int64)
    key = np.repeat(np.arange(n), np.diff(row_ptr)) * n + col  # sorted (CSR, sorted cols)
    order = order.astype(np.int64)
    prev = np.concatenate([np.zeros(back, np.int64), order[:-back]])[:len(order)]
    want = order * n + prev
    pos = np.clip(np.searchsorted(key, want), 0, len(key) - 1)
    code = np.where(key[pos] == want, storage_entries(row_ptr, col)[pos], -1)
    first = np.repeat(line_ptr[:-1].astype(np.int64), np.diff(line_ptr))  # each k's line start
    code[np.arange(len(order)) - back < first] = -1
    return code


def line_pairs(line_ptr: np.ndarray) -> np.ndarray:
    """(P, 2) int32: the lines taken two at a time by the sweeps, each pair two neighbouring
    lines of one length (second −1: a line on its own), every line once, in line order.

    A line's forward and backward substitutions are each a chain of dependent 3×3 products
    (position k needs k − 1), so one line at a time runs at the latency of that chain; two
    independent lines in one loop overlap theirs."""
    lengths = np.diff(np.asarray(line_ptr, dtype=np.int64))
    out = []
    l = 0
    while l < len(lengths):
        if l + 1 < len(lengths) and lengths[l + 1] == lengths[l]:
            out.append((l, l + 1))
            l += 2
        else:
            out.append((l, -1))
            l += 1
    return np.array(out, dtype=np.int32).reshape(-1, 2)


@ti.data_oriented
class LinePreconditioner:
    """Block-pentadiagonal solves along thread lines (see the module docstring).

    Parameters
    ----------
    particle_count : int
    grids : iterable of physics.particle_grid.ParticleGrid
    row_ptr, col : the block-sparse matrix's CSR pattern (physics.linalg.bsr.build_pattern)
    """

    def __init__(self, particle_count: int, grids, row_ptr: np.ndarray, col: np.ndarray):
        line_ptr, order = thread_lines(particle_count, grids)
        n = particle_count
        m = len(order)
        # Blocks A[order[k], order[k − 1]] and A[order[k], order[k − 2]] as their storage
        # entry codes (physics.linalg.bsr: 2·slot + transposed), −1 where absent or before
        # the line's start.
        lower = _line_blocks(order, line_ptr, row_ptr, col, 1)
        lower2 = _line_blocks(order, line_ptr, row_ptr, col, 2)
        # Each particle's place in its row line (first half) and column line (second half).
        where = np.zeros((2, n), dtype=np.int32)
        half = m // 2
        where[0, order[:half]] = np.arange(half)
        where[1, order[half:]] = np.arange(half, m)
        self.n = n
        self.line_count = len(line_ptr) - 1
        self.line_ptr = ti.field(ti.i32, self.line_count + 1)
        self.order = ti.field(ti.i32, m)
        self.lower = ti.field(ti.i32, m)
        self.lower2 = ti.field(ti.i32, m)
        self.place = ti.Vector.field(2, ti.i32, n)
        self.inv_pivot = ti.Matrix.field(3, 3, float, m)  # D_k⁻¹ of the block LDLᵀ
        self.factor_l = ti.Matrix.field(3, 3, float, m)  # L_{k,k−1} (unit lower L)
        self.factor_l2 = ti.Matrix.field(3, 3, float, m)  # L_{k,k−2}
        self.y = ti.Vector.field(3, float, m)  # per line position: the line solve's values
        self.use_two_apart = ti.field(ti.i32, ())  # as factored last
        pairs = line_pairs(line_ptr)
        self.pair_count = len(pairs)
        self.pairs = ti.Vector.field(2, ti.i32, max(len(pairs), 1))
        #: Factor with the blocks two apart (pentadiagonal); the caller may clear it where
        #: they do not pay (see the module docstring).
        self.two_apart = True
        self.line_ptr.from_numpy(line_ptr)
        self.order.from_numpy(order)
        self.lower.from_numpy(lower.astype(np.int32))
        self.lower2.from_numpy(lower2.astype(np.int32))
        self.place.from_numpy(where.T.copy())
        if len(pairs):
            self.pairs.from_numpy(pairs)

    def factor(self, A, kind, normal) -> None:
        """Factor every line's Ã_l (once per solve): block-pentadiagonal while
        :attr:`two_apart` is set, block-tridiagonal otherwise."""
        self._factor(A, kind, normal, 1 if self.two_apart else 0)

    @ti.kernel
    def _factor(self, A: ti.template(), kind: ti.template(), normal: ti.template(),
                two_apart: ti.i32):
        """Block LDLᵀ of every line's block-pentadiagonal Ã_l (block-tridiagonal where
        ``two_apart`` is 0: the blocks two apart left out, L_{k,k−2} = 0).

        With E_k = Ã[k, k−1], F_k = Ã[k, k−2] (line positions) and L unit lower triangular:
        L_{k,k−2} = F_k D_{k−2}⁻¹, G_k = E_k − F_k L_{k−1,k−2}ᵀ, L_{k,k−1} = G_k D_{k−1}⁻¹,
        D_k = Ã[k, k] − L_{k,k−1} G_kᵀ − L_{k,k−2} F_kᵀ. A cut at k (D_k not positive
        definite) restarts the line there: D_k = Ã[k, k], and nothing couples across it.
        """
        self.use_two_apart[None] = two_apart  # read by the sweeps
        for l in range(self.line_count):
            inv_1 = ti.Matrix.zero(float, 3, 3)  # D⁻¹ one and two positions back
            inv_2 = ti.Matrix.zero(float, 3, 3)
            l_prev = ti.Matrix.zero(float, 3, 3)  # L_{k−1,k−2}
            i_1 = 0  # the particles one and two positions back
            i_2 = 0
            start = self.line_ptr[l]  # where the current (uncut) piece of the line begins
            for k in range(self.line_ptr[l], self.line_ptr[l + 1]):
                i = self.order[k]
                d = A.blocks[A.diag_slot[i]]
                if kind[i] != FREE:
                    s = filter_matrix(kind[i], normal[i])
                    d = s @ d @ s + ti.Matrix.identity(float, 3) - s
                l1 = ti.Matrix.zero(float, 3, 3)
                l2 = ti.Matrix.zero(float, 3, 3)
                code = self.lower[k]
                if code >= 0 and k - 1 >= start:
                    g = filter_block(A.block(code), kind[i], normal[i], kind[i_1], normal[i_1])
                    code2 = self.lower2[k]
                    f = ti.Matrix.zero(float, 3, 3)
                    if two_apart != 0 and code2 >= 0 and k - 2 >= start:
                        f = filter_block(A.block(code2), kind[i], normal[i], kind[i_2],
                                         normal[i_2])
                        l2 = f @ inv_2
                        g -= f @ l_prev.transpose()
                    l1 = g @ inv_1
                    dk = d - l1 @ g.transpose() - l2 @ f.transpose()
                    if dk[0, 0] > 0 and dk.determinant() > 0 and (
                            dk[0, 0] * dk[1, 1] - dk[0, 1] * dk[1, 0]) > 0:
                        d = dk
                    else:  # not positive definite: cut the line here
                        l1 = ti.Matrix.zero(float, 3, 3)
                        l2 = ti.Matrix.zero(float, 3, 3)
                        start = k
                inv = ti.Matrix.identity(float, 3)
                if d.determinant() > 0:
                    inv = d.inverse()
                self.inv_pivot[k] = inv
                self.factor_l[k] = l1
                self.factor_l2[k] = l2
                inv_2 = inv_1
                inv_1 = inv
                l_prev = l1
                i_2 = i_1
                i_1 = i

    @ti.func
    def sweep(self, r: ti.template(), kind: ti.template(), normal: ti.template(), count):
        """y = Ã_l⁻¹ S r on every line when ``count`` > 0, none otherwise (a top-level loop),
        two lines at a time (:func:`line_pairs`)."""
        two_apart = self.use_two_apart[None]
        for p in range(self.pair_count if count > 0 else 0):
            la, lb = self.pairs[p][0], self.pairs[p][1]
            a = self.line_ptr[la]
            length = self.line_ptr[la + 1] - a
            if lb < 0:
                z_1 = ti.Vector.zero(float, 3)
                z_2 = ti.Vector.zero(float, 3)
                for s in range(length):
                    z = self._forward(a + s, r, kind, normal, z_1, z_2, two_apart)
                    z_2 = z_1
                    z_1 = z
                y_1 = ti.Vector.zero(float, 3)
                y_2 = ti.Vector.zero(float, 3)
                for t in range(length):
                    y = self._backward(a + length - 1 - t, a + length, y_1, y_2, two_apart)
                    y_2 = y_1
                    y_1 = y
            else:
                b = self.line_ptr[lb]
                za_1 = ti.Vector.zero(float, 3)
                za_2 = ti.Vector.zero(float, 3)
                zb_1 = ti.Vector.zero(float, 3)
                zb_2 = ti.Vector.zero(float, 3)
                for s in range(length):
                    za = self._forward(a + s, r, kind, normal, za_1, za_2, two_apart)
                    zb = self._forward(b + s, r, kind, normal, zb_1, zb_2, two_apart)
                    za_2 = za_1
                    za_1 = za
                    zb_2 = zb_1
                    zb_1 = zb
                ya_1 = ti.Vector.zero(float, 3)
                ya_2 = ti.Vector.zero(float, 3)
                yb_1 = ti.Vector.zero(float, 3)
                yb_2 = ti.Vector.zero(float, 3)
                for t in range(length):
                    ya = self._backward(a + length - 1 - t, a + length, ya_1, ya_2, two_apart)
                    yb = self._backward(b + length - 1 - t, b + length, yb_1, yb_2, two_apart)
                    ya_2 = ya_1
                    ya_1 = ya
                    yb_2 = yb_1
                    yb_1 = yb

    @ti.func
    def _forward(self, k, r: ti.template(), kind: ti.template(), normal: ti.template(), z_1,
                 z_2, two_apart):
        """Forward step at line position k: z_k = S r_k − L_{k,k−1} z_{k−1} − L_{k,k−2} z_{k−2}
        (returned), y_k = D_k⁻¹ z_k."""
        i = self.order[k]
        z = apply_filter(kind[i], normal[i], r[i]) - self.factor_l[k] @ z_1
        if two_apart != 0:
            z -= self.factor_l2[k] @ z_2
        self.y[k] = self.inv_pivot[k] @ z
        return z

    @ti.func
    def _backward(self, k, end, y_1, y_2, two_apart):
        """Backward step at line position k (the line ends before ``end``):
        y_k = D_k⁻¹ z_k − L_{k+1,k}ᵀ y_{k+1} − L_{k+2,k}ᵀ y_{k+2} (stored and returned)."""
        yk = self.y[k]
        if k + 1 < end:
            yk -= self.factor_l[k + 1].transpose() @ y_1
        if two_apart != 0 and k + 2 < end:
            yk -= self.factor_l2[k + 2].transpose() @ y_2
        self.y[k] = yk
        return yk

    @ti.func
    def gathered(self, i, kind, normal):
        """(M⁻¹ r)_i = S_i (y_row(i) + y_col(i)) after :meth:`sweep`."""
        p = self.place[i]
        return apply_filter(kind, normal, self.y[p[0]] + self.y[p[1]])

