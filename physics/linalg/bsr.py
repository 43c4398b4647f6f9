"""Symmetric block-sparse matrices (3×3 blocks, CSR by particle row) held in Taichi fields.

The sparsity pattern is fixed when the cloth model is finalized: row ``i`` lists every particle
that shares an interaction with particle ``i`` (and ``i`` itself). The system matrix is
symmetric, so only its upper triangle is stored: block (i, j) for j ≥ i, in CSR order (the
*storage slots*); block (j, i) is its transpose. Interactions write their Jacobian blocks into
the slots of their upper-triangle pairs (the others are the transposes of those).

The matrix-vector product reads each stored block once. On one CPU thread
(physics.linalg.backend.one_thread) it runs the rows in order, row i adding B_ij x_j to its
own sum and B_ijᵀ x_i into row j's (j > i, not reached yet), so that row i's sum is complete
when the loop reaches it: no atomics, a fixed order. Elsewhere it is a gather over the full
pattern, each entry reading its stored block or that block's transpose. (The drop scene at
N = 128: 113,410 stored blocks for 210,436 in the full pattern; the product on one thread
in 0.33-0.37 ms against 0.52-0.72 for the full gather, side by side on the development VM,
whose CG is bound by the bytes it streams.)
"""


import numpy as np
import taichi as ti

from physics.linalg.backend import one_thread


def storage_entries(row_ptr: np.ndarray, col: np.ndarray) -> np.ndarray:
    """For every entry of the full CSR pattern, 2·slot + t: its block is stored block ``slot``
    (t = 0) or that block's transpose (t = 1, an entry below the diagonal).

    Storage slots number the upper-triangle entries (col ≥ row) in CSR order.

    Parameters
    ----------
    row_ptr : (n + 1,) int, col : (nnz,) int — the full pattern, columns sorted within a row
    """
    row_ptr = np.asarray(row_ptr, dtype=np.int64)
    col = np.asarray(col, dtype=np.int64)
    n = len(row_ptr) - 1
    rows = np.repeat(np.arange(n), np.diff(row_ptr))
    upper = col >= rows
    slot_of_upper = np.cumsum(upper) - 1  # slot of each upper entry
    key = rows * n + col
    # The upper entry (col, row) of a lower entry (row, col): its position in the sorted keys.
    mirror = np.searchsorted(key, col * n + rows)
    slot = np.where(upper, slot_of_upper, slot_of_upper[np.minimum(mirror, len(key) - 1)])
    return (2 * slot + (~upper)).astype(np.int64)


def build_pattern(particle_count: int, groups: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Compute the CSR pattern and the storage slot of every (row, col) pair of interactions.

    Parameters
    ----------
    particle_count : int
        Number of particles (block rows).
    groups : list of (k, q) int arrays
        For each interaction kind, its particle index tuples (q particles per interaction).

    Returns
    -------
    row_ptr : (n + 1,) int32, the full pattern's row starts
    col : (nnz,) int32, column of each block, sorted within a row
    diag_slot : (n,) int32, storage slot of the diagonal block of each row
    slots : list of (k, q, q) int32, per interaction the storage slot of block (a, b), or −1
        where that block is below the diagonal (its transpose, block (b, a), is the one
        added)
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
    entry = storage_entries(row_ptr, uc)
    stored = np.where(entry % 2 == 0, entry // 2, -1)  # −1: below the diagonal
    diag_slot = stored[np.searchsorted(key, np.arange(particle_count) * (particle_count + 1))]
    slots = []
    for idx in groups:
        q = idx.shape[1] if len(idx) else 0
        s = np.zeros((len(idx), q, q), dtype=np.int32)
        for a in range(q):
            for b in range(q):
                s[:, a, b] = stored[np.searchsorted(key, idx[:, a].astype(np.int64)
                                                    * particle_count + idx[:, b])]
        slots.append(s)
    return (row_ptr.astype(np.int32), uc.astype(np.int32), diag_slot.astype(np.int32), slots)


@ti.data_oriented
class BlockSparseMatrix:
    """A symmetric matrix of 3×3 blocks with a fixed CSR pattern, plus a right-hand side.

    Attributes
    ----------
    row_ptr, col : the full pattern (every particle pair sharing an interaction, both ways)
    entry : (nnz,) int field, 2·slot + t of each full-pattern entry (:func:`storage_entries`)
    blocks : (stored,) 3×3 float field, the upper triangle's blocks, by storage slot
    up_ptr, up_col : the upper triangle's CSR pattern (row i's slots up_ptr[i] .. up_ptr[i+1]−1,
        the first its diagonal)
    rhs : (n,) 3-vector float field, the right-hand side of the linear system
    scatter : bool, the one-thread product (see the module docstring)
    """

    def __init__(self, row_ptr: np.ndarray, col: np.ndarray, diag_slot: np.ndarray):
        row_ptr = np.asarray(row_ptr, dtype=np.int64)
        col = np.asarray(col, dtype=np.int64)
        self.n = len(row_ptr) - 1
        self.nnz = len(col)
        entry = storage_entries(row_ptr, col)
        rows = np.repeat(np.arange(self.n), np.diff(row_ptr))
        upper = col >= rows
        self.stored = int(upper.sum())
        up_ptr = np.concatenate([[0], np.cumsum(np.bincount(rows[upper], minlength=self.n))])
        if not np.array_equal(np.asarray(diag_slot), up_ptr[:-1]):
            raise ValueError("diag_slot is not the first stored block of each row")
        self.scatter = one_thread()
        self.row_ptr = ti.field(ti.i32, self.n + 1)
        self.col = ti.field(ti.i32, self.nnz)
        self.entry = ti.field(ti.i32, self.nnz)
        self.up_ptr = ti.field(ti.i32, self.n + 1)
        self.up_col = ti.field(ti.i32, self.stored)
        self.diag_slot = ti.field(ti.i32, self.n)
        self.blocks = ti.Matrix.field(3, 3, float, self.stored)
        self.rhs = ti.Vector.field(3, float, self.n)
        self.row_ptr.from_numpy(row_ptr.astype(np.int32))
        self.col.from_numpy(col.astype(np.int32))
        self.entry.from_numpy(entry.astype(np.int32))
        self.up_ptr.from_numpy(up_ptr.astype(np.int32))
        self.up_col.from_numpy(col[upper].astype(np.int32))
        self.diag_slot.from_numpy(up_ptr[:-1].astype(np.int32))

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
    def block(self, e):
        """The block of storage entry code e = 2·slot + t: stored block ``slot``, transposed
        when t = 1."""
        b = self.blocks[e >> 1]
        if e & 1:
            b = b.transpose()
        return b

    @ti.func
    def row_product(self, i, x):
        """(A x)_i as a gather over row i of the full pattern (any row, any order)."""
        acc = ti.Vector.zero(float, 3)
        for k in range(self.row_ptr[i], self.row_ptr[i + 1]):
            acc += self.block(self.entry[k]) @ x[self.col[k]]
        return acc

    @ti.func
    def clear_product(self, y: ti.template(), m):
        """Before a loop of :meth:`product_row` over rows 0 .. m−1 into y: y = 0 there (the
        one-thread product adds into rows not reached yet; the gather needs nothing)."""
        if ti.static(self.scatter):
            for i in range(m):
                y[i] = ti.Vector.zero(float, 3)

    @ti.func
    def product_row(self, i, x: ti.template(), y: ti.template()):
        """(A x)_i, called for i = 0, 1, … in order from one loop after :meth:`clear_product`
        on y: on one thread y[i] holds the earlier rows' B_jiᵀ x_j and row i adds its
        B_ijᵀ x_i into y[j], j > i; elsewhere a gather (y untouched). The caller may then
        overwrite y[i]."""
        acc = ti.Vector.zero(float, 3)
        if ti.static(self.scatter):
            k0 = self.up_ptr[i]
            xi = x[i]
            acc = y[i] + self.blocks[k0] @ xi
            for k in range(k0 + 1, self.up_ptr[i + 1]):
                j = self.up_col[k]
                b = self.blocks[k]
                acc += b @ x[j]
                y[j] += b.transpose() @ xi
        else:
            acc = self.row_product(i, x)
        return acc

    @ti.kernel
    def matvec(self, x: ti.template(), y: ti.template()):
        """y = A x."""
        self.clear_product(y, self.n)
        for i in range(self.n):
            y[i] = self.product_row(i, x, y)

    def _full_blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, blocks) of every entry of the full pattern, as numpy arrays."""
        stored = self.blocks.to_numpy()
        entry = self.entry.to_numpy()
        row_ptr = self.row_ptr.to_numpy()
        blocks = stored[entry >> 1]
        t = (entry & 1).astype(bool)
        blocks[t] = np.transpose(blocks[t], (0, 2, 1))
        rows = np.repeat(np.arange(self.n), np.diff(row_ptr))
        return rows, self.col.to_numpy(), blocks

    def to_dense_rows(self) -> np.ndarray:
        """Row sums of |blocks| per scalar row, (3n, 3n) collapsed to (3n,) (for bounds)."""
        rows, _, blocks = self._full_blocks()
        out = np.zeros((self.n, 3))
        np.add.at(out, rows, np.abs(blocks).sum(axis=2))
        return out.ravel()

    def to_dense(self) -> np.ndarray:
        """The matrix as a dense (3n, 3n) numpy array (tests and debugging only)."""
        rows, cols, blocks = self._full_blocks()
        dense = np.zeros((3 * self.n, 3 * self.n))
        for i, j, b in zip(rows, cols, blocks, strict=True):
            dense[3 * i:3 * i + 3, 3 * j:3 * j + 3] += b
        return dense
