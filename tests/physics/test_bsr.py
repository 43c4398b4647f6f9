"""The symmetric block-sparse matrix (physics.linalg.bsr): upper-triangle storage and its
products, against a dense matrix built from the same random blocks."""

import numpy as np
import pytest

from physics.linalg.bsr import BlockSparseMatrix, build_pattern, storage_entries

N = 12  # particles


def _pattern():
    """A pattern with chains, a triangle fan and a far pair (particle 11 with 0)."""
    rng = np.random.default_rng(3)
    pairs = np.array([[i, i + 1] for i in range(N - 1)] + [[11, 0]])
    triples = np.array([rng.permutation(N)[:3] for _ in range(6)])
    return build_pattern(N, [pairs, triples])


def test_storage_entries_point_lower_blocks_at_their_transpose():
    row_ptr, col, diag, _ = _pattern()
    code = storage_entries(row_ptr, col)
    rows = np.repeat(np.arange(N), np.diff(row_ptr))
    upper = col >= rows
    assert (code[upper] % 2 == 0).all() and (code[~upper] % 2 == 1).all()
    assert np.array_equal(code[upper] // 2, np.arange(upper.sum()))  # CSR order of the upper
    key = {(r, c): k for k, (r, c) in enumerate(zip(rows, col, strict=True))}
    for k in np.flatnonzero(~upper):
        assert code[k] // 2 == code[key[(col[k], rows[k])]] // 2
    assert np.array_equal(code[[key[(i, i)] for i in range(N)]] // 2, diag)


@pytest.mark.parametrize("scatter", [True, False], ids=["one-thread", "gather"])
def test_products_match_the_dense_matrix(scatter):
    row_ptr, col, diag, _ = _pattern()
    A = BlockSparseMatrix(row_ptr, col, diag)
    A.scatter = scatter  # before the first kernel compiles
    rng = np.random.default_rng(5)
    blocks = rng.normal(size=(A.stored, 3, 3))
    blocks[diag] += np.transpose(blocks[diag], (0, 2, 1))  # a symmetric matrix's diagonal
    A.blocks.from_numpy(blocks)
    dense = A.to_dense()
    assert np.array_equal(dense, dense.T)  # stored once, both triangles from it
    rows = np.repeat(np.arange(N), np.diff(row_ptr))
    present = np.zeros((N, N), dtype=bool)
    present[rows, col] = True
    blockwise = np.abs(dense).reshape(N, 3, N, 3).sum(axis=(1, 3)) > 0
    assert np.array_equal(blockwise, present)  # every entry of the pattern, nothing else
    x, y = _fields()
    xv = rng.normal(size=(N, 3))
    x.from_numpy(xv)
    y.from_numpy(rng.normal(size=(N, 3)))  # whatever y held before
    A.matvec(x, y)
    ref = (dense @ xv.ravel()).reshape(N, 3)
    assert np.abs(y.to_numpy() - ref).max() <= 1e-13 * np.abs(ref).max()


_FIELDS = []


def _fields():
    import taichi as ti

    if not _FIELDS:
        _FIELDS.extend([ti.Vector.field(3, float, N), ti.Vector.field(3, float, N)])
    return _FIELDS


def test_diag_slot_must_be_each_rows_first_stored_block():
    row_ptr, col, diag, _ = _pattern()
    with pytest.raises(ValueError, match="diag_slot"):
        BlockSparseMatrix(row_ptr, col, diag[::-1].copy())
