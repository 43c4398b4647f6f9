"""Deterministic two-phase assembly of interaction terms into shared per-slot / per-particle sums.

Many interactions add into the same system block or right-hand-side entry. Adding them from a
parallel loop (``blocks[slot] += ...``) makes Taichi use atomic float adds, whose order — and so
the last bits of every sum — depends on thread timing. Instead:

1. **write**: interaction k puts each of its terms (a q×q set of 3×3 blocks, q 3-vectors) into
   its own entries of a buffer, stored in interaction order (entry (k, p, r) at (k·q + p)·q + r:
   one interaction's entries are contiguous, so the writes stream; nothing is shared, so
   nothing is atomic);
2. **gather**: one thread per target (a block slot or a particle) sums that target's entries,
   read through a list fixed once from the sparsity pattern (ascending entry order), onto
   the target's current value.

The writes are the larger half of the traffic (a store to a line not in cache reads it first):
written in interaction order they are sequential, and the gather's reads are the scattered
ones. (The buffer was once stored in target order, the writes scattered: the shear's write
phase, nine 3×3 blocks per crossing, was the costliest assembly kernel of the drop scene.)

Every float sum then runs over the same entries in the same code path whatever the number of
threads, so the result is the same bit for bit. (With Taichi's default fast math, LLVM may
split a target's sum into partial sums, e.g. vectorised, so it is not always strictly left to
right in interaction order; the split depends on the compiled kernel and the entry count only.)
"""

import numpy as np
import taichi as ti


def gather_plan(targets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR gather lists for entries that add into ``targets``.

    Parameters
    ----------
    targets : (E,) int, the target (slot or particle) of every entry, entries numbered as they
        are stored and in the order their sums must take (interaction-major: entry (k, p, r)
        is (k·q + p)·q + r); −1: the entry is not summed anywhere (a block below the
        diagonal of a symmetric matrix, physics.linalg.bsr)

    Returns
    -------
    entry : (E',) int32, the summed entries grouped by target, ascending within each target
    target : (T,) int32, the distinct targets, ascending
    ptr : (T + 1,) int32, target t sums entries entry[ptr[t]] .. entry[ptr[t + 1] − 1]
    """
    targets = np.asarray(targets, dtype=np.int64).ravel()
    entry = np.argsort(targets, kind="stable").astype(np.int32)
    entry = entry[targets[entry] >= 0]
    targets = targets[targets >= 0]
    target, counts = np.unique(targets, return_counts=True)
    ptr = np.zeros(len(target) + 1, dtype=np.int32)
    np.cumsum(counts, out=ptr[1:])
    return entry, target.astype(np.int32), ptr


def load_gather_plan(plan: tuple[np.ndarray, np.ndarray, np.ndarray], entry_field,
                     target_field, ptr_field) -> int:
    """Copy a :func:`gather_plan` into Taichi fields; returns the number of targets.

    ``entry_field``, ``target_field`` and ``ptr_field`` may be longer than the plan
    (worst-case sized: the unused tail gets empty lists).
    """
    entry, target, ptr = plan
    e = np.zeros(entry_field.shape[0], dtype=np.int32)
    e[:len(entry)] = entry
    entry_field.from_numpy(e)
    t = np.zeros(target_field.shape[0], dtype=np.int32)
    t[:len(target)] = target
    p = np.full(ptr_field.shape[0], ptr[-1], dtype=np.int32)
    p[:len(ptr)] = ptr
    target_field.from_numpy(t)
    ptr_field.from_numpy(p)
    return len(target)


@ti.func
def write_interaction(k, q: ti.template(), idx: ti.template(), F, jac_x, jac_v, v: ti.template(),
                      block_buf: ti.template(), force_buf: ti.template(), a_v: float,
                      a_x: float, b_f: float, b_x: float):
    """Phase 1: write interaction ``k``'s (q particles) system terms into its buffer entries.

    Parameters
    ----------
    k : interaction index; ``idx[k, p]`` its particles
    F : (q, 3) matrix, force on each particle [N]
    jac_x : (3q, 3q) matrix, ∂F/∂x [N/m]
    jac_v : (3q, 3q) matrix, ∂F/∂v [N·s/m]
    block_buf, force_buf : entries (k·q + p)·q + r and k·q + p receive
        a_v·∂F_p/∂v_r + a_x·∂F_p/∂x_r and b_f·F_p + b_x·Σ_r (∂F_p/∂x_r) v_r
    """
    for p in ti.static(range(q)):
        jxv = ti.Vector.zero(float, 3)
        for r in ti.static(range(q)):
            bx = ti.Matrix.zero(float, 3, 3)
            bv = ti.Matrix.zero(float, 3, 3)
            for i, j in ti.static(ti.ndrange(3, 3)):
                bx[i, j] = jac_x[3 * p + i, 3 * r + j]
                bv[i, j] = jac_v[3 * p + i, 3 * r + j]
            block_buf[(k * q + p) * q + r] = a_v * bv + a_x * bx
            jxv += bx @ v[idx[k, r]]
        fp = ti.Vector([F[p, 0], F[p, 1], F[p, 2]])
        force_buf[k * q + p] = b_f * fp + b_x * jxv


@ti.func
def write_forces(k, q: ti.template(), F, force_buf: ti.template()):
    """Phase 1 for the explicit integrators: force p of interaction k into entry k·q + p."""
    for p in ti.static(range(q)):
        force_buf[k * q + p] = ti.Vector([F[p, 0], F[p, 1], F[p, 2]])


@ti.func
def gather_target(t, target: ti.template(), ptr: ti.template(), entry: ti.template(),
                  buf: ti.template(), out: ti.template()):
    """Phase 2 for target t: out[target[t]] += its buffer entries, added in ascending entry
    order onto the current value (one writer per target: call from a loop over t)."""
    s = target[t]
    acc = out[s]
    for e in range(ptr[t], ptr[t + 1]):
        acc += buf[entry[e]]
    out[s] = acc
