"""Block-sparse (3×3 blocks, CSR by particle row) matrices held in Taichi fields.

The sparsity pattern is fixed when the cloth model is finalized: row ``i`` lists every particle
that shares an interaction with particle ``i`` (and ``i`` itself). Interactions write their
Jacobian blocks into precomputed slots; the matrix-vector product is a per-row gather over the
row's slots, so the CG loop needs no atomics.
"""


import numpy as np
import taichi as ti


def build_pattern(particle_count: int, groups: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Compute the CSR pattern and the slot of every (row, col) pair used by interactions.

    Parameters
    ----------
    particle_count : int
        Number of particles (block rows).
    groups : list of (k, q) int arrays
        For each interaction kind, its particle index tuples (q particles per interaction).

    Returns
    -------
    row_ptr : (n + 1,) int32
    col : (nnz,) int32, column of each block, sorted within a row
    diag_slot : (n,) int32, slot of the diagonal block of each row
    slots : list of (k, q, q) int32, per interaction the slot of block (a, b)
    """
    rows = [np.arange(particle_count)]
    cols = [np.arange(particle_count)]
    for idx in groups:
        if len(idx) == 0:
            continue
        q = idx.shape[1]
        for a in range(q):
            for b in range(q):
                rows.append(idx[:, a])
                cols.append(idx[:, b])
    r = np.concatenate(rows).astype(np.int64)
    c = np.concatenate(cols).astype(np.int64)
    key = np.unique(r * particle_count + c)
    ur, uc = key // particle_count, key % particle_count
    row_ptr = np.zeros(particle_count + 1, dtype=np.int64)
    np.add.at(row_ptr, ur + 1, 1)
    row_ptr = np.cumsum(row_ptr)
    diag_slot = np.searchsorted(key, np.arange(particle_count) * (particle_count + 1))
    slots = []
    for idx in groups:
        q = idx.shape[1] if len(idx) else 0
        s = np.zeros((len(idx), q, q), dtype=np.int32)
        for a in range(q):
            for b in range(q):
                s[:, a, b] = np.searchsorted(key, idx[:, a].astype(np.int64) * particle_count
                                             + idx[:, b])
        slots.append(s)
    return (row_ptr.astype(np.int32), uc.astype(np.int32), diag_slot.astype(np.int32), slots)


@ti.data_oriented
class BlockSparseMatrix:
    """A square matrix of 3×3 blocks with a fixed CSR pattern, plus a right-hand side.

    Attributes
    ----------
    blocks : (nnz,) 3×3 float field, the block values
    rhs : (n,) 3-vector float field, the right-hand side of the linear system
    """

    def __init__(self, row_ptr: np.ndarray, col: np.ndarray, diag_slot: np.ndarray):
        self.n = len(row_ptr) - 1
        self.nnz = len(col)
        self.row_ptr = ti.field(ti.i32, self.n + 1)
        self.col = ti.field(ti.i32, self.nnz)
        self.diag_slot = ti.field(ti.i32, self.n)
        self.blocks = ti.Matrix.field(3, 3, float, self.nnz)
        self.rhs = ti.Vector.field(3, float, self.n)
        self.row_ptr.from_numpy(row_ptr.astype(np.int32))
        self.col.from_numpy(col.astype(np.int32))
        self.diag_slot.from_numpy(diag_slot.astype(np.int32))

    @ti.kernel
    def clear(self):
        for k in range(self.blocks.shape[0]):
            self.blocks[k] = ti.Matrix.zero(float, 3, 3)
        for i in range(self.rhs.shape[0]):
            self.rhs[i] = ti.Vector.zero(float, 3)

    @ti.kernel
    def add_diagonal(self, values: ti.template(), scale: float):
        """blocks[i, i] += scale * values[i] * I for a per-particle scalar field."""
        for i in range(self.n):
            self.blocks[self.diag_slot[i]] += scale * values[i] * ti.Matrix.identity(float, 3)

    @ti.func
    def row_product(self, i, x):
        """(A x)_i as a gather over row i's blocks."""
        acc = ti.Vector.zero(float, 3)
        for k in range(self.row_ptr[i], self.row_ptr[i + 1]):
            acc += self.blocks[k] @ x[self.col[k]]
        return acc

    @ti.kernel
    def matvec(self, x: ti.template(), y: ti.template()):
        """y = A x."""
        for i in range(self.n):
            y[i] = self.row_product(i, x)

    def to_dense_rows(self) -> np.ndarray:
        """Row sums of |blocks| per scalar row, (3n, 3n) collapsed to (3n,) (for bounds)."""
        blocks = np.abs(self.blocks.to_numpy())
        row_ptr = self.row_ptr.to_numpy()
        rows = np.repeat(np.arange(self.n), np.diff(row_ptr))
        out = np.zeros((self.n, 3))
        np.add.at(out, rows, blocks.sum(axis=2))
        return out.ravel()

    def to_dense(self) -> np.ndarray:
        """The matrix as a dense (3n, 3n) numpy array (tests and debugging only)."""
        blocks = self.blocks.to_numpy()
        row_ptr = self.row_ptr.to_numpy()
        col = self.col.to_numpy()
        dense = np.zeros((3 * self.n, 3 * self.n))
        for i in range(self.n):
            for k in range(row_ptr[i], row_ptr[i + 1]):
                j = col[k]
                dense[3 * i:3 * i + 3, 3 * j:3 * j + 3] += blocks[k]
        return dense
