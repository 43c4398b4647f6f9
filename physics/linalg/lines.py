"""Thread-line preconditioner: additive Schwarz over the grid rows and columns of each panel.

Cloth resists stretching along its threads far more than shear or bending, so the system
matrix A = M − h ∂F/∂v − h² ∂F/∂x couples each particle strongly to its two neighbours along
each thread and weakly to everything else. A point (block-Jacobi) preconditioner cannot see
modes such as one thread line sliding along itself against its neighbours (cheap in energy,
stiff in every diagonal block); CG then needs hundreds of iterations. Here every thread line
(a grid row or a grid column of a panel, in the flat pattern's index space) is a subdomain;
the preconditioner is

    M⁻¹ = S (Σ_lines R_lᵀ Ã_l⁻¹ R_l) S,   Ã = S A S + (I − S),

with S the Baraff–Witkin constraint filter and Ã_l the block-tridiagonal part of Ã on line l
(3×3 blocks: each particle and its neighbours along the thread; the bending blocks two apart
are left out). Each Ã_l is factored once per solve by a block LDLᵀ (Thomas) sweep, serial
along the line and parallel over lines; applying M⁻¹ is one forward and one backward sweep per
line and a gather of each particle's two line values (one row line, one column line), no
atomics. Where a pivot block is not positive definite the line is cut there (the coupling is
dropped), so M⁻¹ stays symmetric positive definite on the filtered space. Particles outside
any grid are one-particle lines (block-Jacobi). Units: those of A⁻¹ (A's blocks in kg).
"""

import numpy as np
import taichi as ti

from physics.linalg.bsr import storage_entries
from physics.linalg.filter import apply_filter, filter_matrix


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


@ti.data_oriented
class LinePreconditioner:
    """Block-tridiagonal solves along thread lines (see the module docstring).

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
        # Block A[order[k], order[k − 1]] as its storage entry code (physics.linalg.bsr:
        # 2·slot + transposed), −1 at each line's start or if absent.
        row_ptr = np.asarray(row_ptr, dtype=np.int64)
        col = np.asarray(col, dtype=np.int64)
        key = np.repeat(np.arange(n), np.diff(row_ptr)) * n + col  # sorted (CSR, sorted cols)
        prev = np.concatenate([[0], order[:-1]]).astype(np.int64)
        want = order.astype(np.int64) * n + prev
        pos = np.clip(np.searchsorted(key, want), 0, len(key) - 1)
        lower = np.where(key[pos] == want, storage_entries(row_ptr, col)[pos], -1)
        lower[line_ptr[:-1]] = -1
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
        self.place = ti.Vector.field(2, ti.i32, n)
        self.inv_pivot = ti.Matrix.field(3, 3, float, m)  # D_k⁻¹ of the block LDLᵀ
        self.factor_l = ti.Matrix.field(3, 3, float, m)  # L_k = E_k D_{k−1}⁻¹
        self.y = ti.Vector.field(3, float, m)  # per line position: the line solve's values
        self.line_ptr.from_numpy(line_ptr)
        self.order.from_numpy(order)
        self.lower.from_numpy(lower.astype(np.int32))
        self.place.from_numpy(where.T.copy())

    @ti.kernel
    def factor(self, A: ti.template(), kind: ti.template(), normal: ti.template()):
        """Block LDLᵀ of every line's block-tridiagonal Ã_l (once per solve)."""
        for l in range(self.line_count):
            inv_prev = ti.Matrix.zero(float, 3, 3)
            s_prev = ti.Matrix.zero(float, 3, 3)
            for k in range(self.line_ptr[l], self.line_ptr[l + 1]):
                i = self.order[k]
                s = filter_matrix(kind[i], normal[i])
                d = s @ A.blocks[A.diag_slot[i]] @ s + ti.Matrix.identity(float, 3) - s
                lk = ti.Matrix.zero(float, 3, 3)
                code = self.lower[k]
                if code >= 0:
                    e = s @ A.block(code) @ s_prev
                    lk = e @ inv_prev
                    d_cut = d
                    d = d - lk @ e.transpose()
                    if not (d[0, 0] > 0 and d.determinant() > 0
                            and (d[0, 0] * d[1, 1] - d[0, 1] * d[1, 0]) > 0):
                        d = d_cut  # not positive definite: cut the line here
                        lk = ti.Matrix.zero(float, 3, 3)
                inv = ti.Matrix.identity(float, 3)
                if d.determinant() > 0:
                    inv = d.inverse()
                self.inv_pivot[k] = inv
                self.factor_l[k] = lk
                inv_prev = inv
                s_prev = s

    @ti.func
    def sweep(self, r: ti.template(), kind: ti.template(), normal: ti.template(), count):
        """y = Ã_l⁻¹ S r on the first ``count`` lines (all or none; a top-level loop)."""
        for l in range(count):
            a, b = self.line_ptr[l], self.line_ptr[l + 1]
            z_prev = ti.Vector.zero(float, 3)
            for k in range(a, b):  # forward: z_k = S r_k − L_k z_{k−1}; store D_k⁻¹ z_k
                i = self.order[k]
                z = apply_filter(kind[i], normal[i], r[i]) - self.factor_l[k] @ z_prev
                self.y[k] = self.inv_pivot[k] @ z
                z_prev = z
            y_next = ti.Vector.zero(float, 3)
            for t in range(b - a):  # backward: y_k = D_k⁻¹ z_k − L_{k+1}ᵀ y_{k+1}
                k = b - 1 - t
                yk = self.y[k]
                if k + 1 < b:
                    yk -= self.factor_l[k + 1].transpose() @ y_next
                self.y[k] = yk
                y_next = yk

    @ti.func
    def gathered(self, i, kind, normal):
        """(M⁻¹ r)_i = S_i (y_row(i) + y_col(i)) after :meth:`sweep`."""
        p = self.place[i]
        return apply_filter(kind, normal, self.y[p[0]] + self.y[p[1]])

