"""The Baraff–Witkin constraint filter S_i of one particle (Baraff & Witkin 1998, §5.3).

S_i is the identity for a free particle, I − nnᵀ for a contact along the unit normal n and 0
for a pinned particle; the solvers apply it to velocity changes and residuals.
"""

import taichi as ti

from physics.state import FIXED, FREE, NORMAL


@ti.func
def apply_filter(kind, normal, vec):
    """S_i vec."""
    out = vec
    if kind == FIXED:
        out = ti.Vector.zero(float, 3)
    elif kind == NORMAL:
        out = vec - normal.dot(vec) * normal
    return out


@ti.func
def filter_matrix(kind, normal):
    """S_i as a 3×3 matrix."""
    s = ti.Matrix.identity(float, 3)
    if kind == FIXED:
        s = ti.Matrix.zero(float, 3, 3)
    elif kind == NORMAL:
        s = s - normal.outer_product(normal)
    return s


@ti.func
def filter_block(blk, kind_i, normal_i, kind_j, normal_j):
    """S_i B S_j for the 3×3 block B coupling particles i and j, the products skipped where
    a filter is the identity (a free particle)."""
    out = blk
    if kind_i != FREE:
        out = filter_matrix(kind_i, normal_i) @ out
    if kind_j != FREE:
        out = out @ filter_matrix(kind_j, normal_j)
    return out
