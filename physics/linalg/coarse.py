"""Coarse space of the two-level preconditioner: rigid motions of patches of each panel.

Each grid (panel) is cut into patches of about ``size × size`` particles in the flat pattern's
index space. Patch I moves rigidly, u_i = t_I + θ_I × (x_i − x̄_I)/ρ_I for i ∈ I (x the current
positions [m], x̄_I the patch centroid, ρ_I its RMS radius, so that all six coarse unknowns are
velocities [m/s]); filtered, P_i = S_i [I | −[(x_i − x̄_I)/ρ_I]×]. The coarse matrix

    A_c = Pᵀ (S A S) P

is rebuilt every solve (A changes every step): on one CPU thread a pass over the stored fine
blocks in storage order, each added into its coarse 6×6 block (a, b), a ≤ b (A_c is
symmetric: the lower blocks are their transposes), elsewhere a Taichi gather over the fine
blocks of each coarse block (no atomics); numpy scatters it into a matrix, decouples the
unknowns the filter removed, adds 1e-10 of the largest diagonal entry and factors it. On a
CPU backend ("factored") the
patches are numbered so that A_c is banded, the matrix is LAPACK's band storage (a kernel
writes it into a numpy array) and the banded Cholesky pbtrf factors it (about m·kd²
multiply-adds for half-bandwidth kd); elsewhere it is dense and inverted (potrf + potri on
one thread: 3.2 ms for 384 coarse unknowns on this 2-core machine, and 1.7 ms of numpy to
make the inverse symmetric). Should that fail, the solve runs without the coarse correction
("lines" alone). Applying A_c⁻¹ in the CG loop is a restriction (a gather per patch), the
coarse solve and a prolongation (a gather per particle). The coarse solve is a forward and a
backward substitution in the band (serial; 2·m·kd multiply-adds) or a dense matrix-vector
product parallel over rows (m²).
"""

import numpy as np
import taichi as ti
from scipy.linalg import lapack
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee
from threadpoolctl import ThreadpoolController

from physics.linalg.backend import on_cpu, one_thread
from physics.linalg.bsr import storage_entries
from physics.linalg.filter import apply_filter, filter_block

DOF = 6  # coarse unknowns per patch: three translations, three rotations
REGULARISATION = 1e-10  # relative to A_c's largest diagonal entry, keeps A_c⁻¹ defined

#: The BLAS libraries loaded in this process (threadpoolctl finds them once). LAPACK runs on
#: one thread: at a few hundred unknowns its threads cost more (tens of ms on a loaded 2-core
#: machine) than the factorisation itself (about 4 ms for 384 unknowns).
_BLAS = ThreadpoolController()


def patches(particle_count: int, grids, size: int) -> np.ndarray:
    """Patch number of every particle (−1 outside every grid).

    Parameters
    ----------
    particle_count : int
    grids : iterable of physics.particle_grid.ParticleGrid
    size : int, particles per patch side (≥ 2)
    """
    agg = np.full(particle_count, -1, dtype=np.int64)
    count = 0
    for grid in grids:
        rows, cols = grid.rows, grid.cols
        # Patches of about `size` particles; a remainder smaller than size/2 joins its neighbour.
        pr = max(1, int(round(rows / size)))
        pc = max(1, int(round(cols / size)))
        r = np.minimum(np.arange(rows) * pr // rows, pr - 1)
        c = np.minimum(np.arange(cols) * pc // cols, pc - 1)
        patch = r[:, None] * pc + c[None, :]
        present = grid.ids >= 0
        # Patches the outline leaves empty get no number.
        used, local = np.unique(patch[present], return_inverse=True)
        agg[grid.ids[present]] = count + local
        count += len(used)
    return agg


def banded_order(agg: np.ndarray, rows: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, int]:
    """A numbering of the patches that keeps A_c banded, and the half-bandwidth it gives: the
    narrower of :func:`patches`' own (row by row within each grid: a k×k grid of patches
    has bandwidth k + 1) and reverse Cuthill–McKee's (for patches joined across grids by
    seams; on one grid it is about twice as wide as row by row).

    Parameters
    ----------
    agg : (n,) int, patch of every particle (−1 outside every grid)
    rows, col : (nnz,) int, row and column particle of every block of the fine matrix

    Returns
    -------
    rank : (patches,) int, the new number of every patch
    bandwidth : int, the largest |rank[a] − rank[b]| over coupled patches a, b
    """
    nagg = int(agg.max()) + 1
    ok = (agg[rows] >= 0) & (agg[col] >= 0)
    a, b = agg[rows[ok]], agg[col[ok]]
    graph = csr_matrix((np.ones(len(a)), (a, b)), shape=(nagg, nagg))
    perm = reverse_cuthill_mckee(graph, symmetric_mode=True)
    rcm = np.empty(nagg, dtype=np.int64)
    rcm[perm] = np.arange(nagg)
    best = None
    for rank in (np.arange(nagg), rcm):
        width = int(np.abs(rank[a] - rank[b]).max()) if len(a) else 0
        if best is None or width < best[1]:
            best = (rank, width)
    return best


def band_cholesky_flops(m: int, kd: int) -> float:
    """Multiply-adds of a Cholesky factorisation of an m×m matrix of half-bandwidth kd
    (m·(kd+1)² for a narrow band, m³/3 for a full one)."""
    w = min(kd + 1, m)
    return m * w * w * (1.0 - 2.0 * w / (3.0 * m))


def _factor_regularised(factor, raise_diagonal, eps: float):
    """``factor()`` (a LAPACK call returning (result, info)) on one BLAS thread; where it
    fails, the diagonal is raised by eps·10³, then by eps·10⁶ more, … (three retries).
    Returns the result, or None if every try failed."""
    with _BLAS.limit(limits=1, user_api="blas"):
        for _ in range(4):
            out, info = factor()
            if info == 0:
                return out
            eps *= 1e3
            raise_diagonal(eps)
    return None


@ti.data_oriented
class CoarseSpace:
    """Rigid patch motions as the coarse level (see the module docstring).

    Parameters
    ----------
    particle_count : int
    grids : iterable of physics.particle_grid.ParticleGrid
    row_ptr, col : the fine matrix's CSR block pattern
    size : int, particles per patch side (at least; larger where the coarse level would
        otherwise cost more than a dense one of ``max_unknowns`` unknowns)
    max_unknowns : int, the inverse's cap on 6 × patches (the dense factorisation grows as
        its cube); the factored (banded) level may have more unknowns, as long as its
        factorisation costs no more than the dense one of max_unknowns
    factored : bool or None, solve with the banded Cholesky factor (serial substitutions)
        rather than multiply by the inverse (parallel rows); None (default): factored on a
        CPU backend. The patches are numbered so that A_c is banded (:func:`banded_order`;
        half-bandwidth ``kd`` unknowns): the 16×16 patches of the drop scene at N = 128
        factor as a band of kd = 107 rather than a dense 1,536 (with the 600-unknown cap
        of the dense level they were 10×10 patches of 13×13 particles, and CG took 1.7
        times the iterations of N = 64; now about the same number).
    scatter : bool or None, assemble A_c by adding each stored fine block into its coarse
        block in storage order (:meth:`_assemble_scatter`, needs the loop's iterations in
        order) rather than by a gather per coarse block (:meth:`_assemble`, parallel over
        the coarse blocks); None (default): scatter on one CPU thread
        (physics.linalg.backend.one_thread). Drop scene at N = 128, one captured system:
        1.28 ms against 1.94 (0.29 against 0.41 at N = 64); the two differ by rounding
        (1e-15 of the largest entry).
    """

    def __init__(self, particle_count: int, grids, row_ptr: np.ndarray, col: np.ndarray,
                 size: int = 8, max_unknowns: int = 600, factored: bool | None = None,
                 scatter: bool | None = None):
        self.factored = on_cpu() if factored is None else bool(factored)
        self.scatter = one_thread() if scatter is None else bool(scatter)
        grids = list(grids)
        largest = max((max(g.rows, g.cols) for g in grids), default=1)
        n = particle_count
        row_ptr = np.asarray(row_ptr, dtype=np.int64)
        col = np.asarray(col, dtype=np.int64)
        rows = np.repeat(np.arange(n), np.diff(row_ptr))
        budget = band_cholesky_flops(max_unknowns, max_unknowns)
        while True:
            agg = patches(particle_count, grids, size)
            if not (agg >= 0).any():
                raise ValueError("the two-level preconditioner needs at least one particle "
                                 "grid")
            rank, bandwidth = banded_order(agg, rows, col)
            m = DOF * (int(agg.max()) + 1)
            kd = min(DOF * (bandwidth + 1) - 1, m - 1)
            cost = band_cholesky_flops(m, kd) if self.factored else m
            if cost <= (budget if self.factored else max_unknowns) or size >= largest:
                break
            size += 1
        inside = agg >= 0
        agg[inside] = rank[agg[inside]]
        self.size = size
        self.kd = kd
        nagg = int(agg.max()) + 1
        # A_c is symmetric: its blocks (a, b) with a ≤ b only (the upper triangle of patches;
        # block (b, a) is the transpose), so the assembly reads half the fine blocks.
        ok = (agg[rows] >= 0) & (agg[col] >= 0) & (agg[rows] <= agg[col])
        fine = np.flatnonzero(ok)
        ckey = agg[rows[fine]] * nagg + agg[col[fine]]
        order = np.argsort(ckey, kind="stable")
        fine, ckey = fine[order], ckey[order]
        ukey, start = np.unique(ckey, return_index=True)
        members = np.flatnonzero(agg >= 0)
        members = members[np.argsort(agg[members], kind="stable")]
        member_ptr = np.concatenate([[0], np.cumsum(np.bincount(agg[members],
                                                                minlength=nagg))])
        self.n = n
        self.patch_count = nagg
        self.m = DOF * nagg
        self.block_count = len(ukey)  # blocks (a, b), a ≤ b
        self.block_rows = (ukey // nagg).astype(np.int64)
        self.block_cols = (ukey % nagg).astype(np.int64)
        self.patch = ti.field(ti.i32, n)
        self.member_ptr = ti.field(ti.i32, nagg + 1)
        self.members = ti.field(ti.i32, max(len(members), 1))
        # the gather's lists (fine entries by coarse block), or the scatter's targets
        gathered = 0 if self.scatter else len(fine)
        self.fine_ptr = ti.field(ti.i32, self.block_count + 1)
        self.fine_slot = ti.field(ti.i32, max(gathered, 1))
        self.fine_row = ti.field(ti.i32, max(gathered, 1))
        self.fine_col = ti.field(ti.i32, max(gathered, 1))
        # scatter: the stored (upper) fine blocks in storage order, each added into its
        # coarse block (_assemble_scatter): 4·block + how, −1 outside every patch.
        upper = col >= rows
        ui, uj = rows[upper], col[upper]
        self.up_target = ti.field(ti.i32, max(int(upper.sum()), 1) if self.scatter else 1)
        self.blocks = ti.Matrix.field(DOF, DOF, float, self.block_count)
        self.centre = ti.Vector.field(3, float, nagg)
        self.radius = ti.field(float, nagg)
        self.d = ti.Vector.field(3, float, n)  # each particle's offset in its patch [-]
        # A_c⁻¹ (m × m), or (factored) the columns of its Cholesky factor L within the band,
        # band[j, k] = L[j + k, j] (m × (kd + 1)), float32 (LAPACK factors in float64; the
        # substitutions read the factor twice per CG iteration and accumulate in float64:
        # at N = 128 the band is 1.3 MB in float64, more than a core's L2, and the coarse
        # level cost 0.40 ms of each 1.73 ms iteration, 0.13 of 1.37 in float32 — the
        # two-level less the lines-only figure of benchmarks/cg_breakdown.py, each in one
        # process; 1,454 against 1,464 CG iterations in the drop scene's seed 0. Rounding
        # the factor changes the preconditioner, which stays symmetric positive definite and
        # fixed within a solve, as PCG needs); active: 0 while there is no correction.
        if self.factored:
            self.band = ti.field(ti.f32, (self.m, self.kd + 1))
            self.block_row = ti.field(ti.i32, max(self.block_count, 1))
            self.block_col = ti.field(ti.i32, max(self.block_count, 1))
            # LAPACK's band storage of A_c, (kd + 1) × m in Fortran order (the transpose of a
            # C-ordered m × (kd + 1) array, which the kernels write and read): handed to
            # LAPACK in C order, the band was first copied into Fortran order, 0.4 of the
            # 1.2 ms of dpbtrf at N = 128. The factorisation overwrites a copy (_work), so
            # that a failed one can be retried from the band.
            self._ab = np.zeros((self.m, self.kd + 1)).T
            self._work = np.zeros((self.m, self.kd + 1)).T
        else:
            self.dense = ti.field(float, (self.m, self.m))
        self.active = ti.field(ti.i32, ())
        self.rc = ti.field(float, self.m)  # restricted residual Pᵀ r
        self.ec = ti.field(float, self.m)  # coarse correction A_c⁻¹ Pᵀ r
        self.patch.from_numpy(agg.astype(np.int32))
        self.member_ptr.from_numpy(member_ptr.astype(np.int32))
        if len(members):
            self.members.from_numpy(members.astype(np.int32))
        if self.factored and self.block_count:
            self.block_row.from_numpy(self.block_rows.astype(np.int32))
            self.block_col.from_numpy(self.block_cols.astype(np.int32))
        if gathered:
            self.fine_ptr.from_numpy(np.append(start, len(fine)).astype(np.int32))
        if self.scatter and upper.any():
            pa, pb = agg[ui], agg[uj]
            lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
            cb = np.searchsorted(ukey, lo * nagg + hi)
            how = np.where(pa < pb, 0, np.where(pa > pb, 1, np.where(ui == uj, 3, 2)))
            code = np.where((pa >= 0) & (pb >= 0), 4 * cb + how, -1)
            self.up_target.from_numpy(code.astype(np.int32))
        if gathered:
            self.fine_slot.from_numpy(storage_entries(row_ptr, col)[fine].astype(np.int32))
            self.fine_row.from_numpy(rows[fine].astype(np.int32))
            self.fine_col.from_numpy(col[fine].astype(np.int32))

    @ti.func
    def offset(self, i):
        """d_i = (x_i − x̄_I)/ρ_I, particle i's place in its patch I (dimensionless), at the
        positions x of the last :meth:`build` (kept per particle: restriction, prolongation
        and assembly read it, a division each time otherwise); the patch's basis is
        P_i = S_i T_i, T_i = [I | −[d_i]×] (θ × d = −[d]× θ), whose structure they spell out
        (a fraction of the multiply-adds of the 3×6 matrix products)."""
        return self.d[i]

    @ti.func
    def restricted(self, i, x, kind, normal, r):
        """P_iᵀ r = T_iᵀ S_i r = (S_i r, d_i × S_i r), a 6-vector."""
        s = apply_filter(kind[i], normal[i], r)
        w = self.offset(i).cross(s)
        return ti.Vector([s[0], s[1], s[2], w[0], w[1], w[2]])

    @ti.kernel
    def _centres(self, x: ti.template()):
        for a in range(self.patch_count):
            c = ti.Vector.zero(float, 3)
            b0, b1 = self.member_ptr[a], self.member_ptr[a + 1]
            for k in range(b0, b1):
                c += x[self.members[k]]
            c /= ti.max(b1 - b0, 1)
            r2 = 0.0
            for k in range(b0, b1):
                r2 += (x[self.members[k]] - c).norm_sqr()
            self.centre[a] = c
            self.radius[a] = ti.max(ti.sqrt(r2 / ti.max(b1 - b0, 1)), 1e-9)
        for i in range(self.n):
            a = self.patch[i]
            if a >= 0:
                self.d[i] = (x[i] - self.centre[a]) / self.radius[a]

    @ti.kernel
    def _assemble(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                  normal: ti.template()):
        for b in range(self.block_count):
            acc = ti.Matrix.zero(float, DOF, DOF)
            for k in range(self.fine_ptr[b], self.fine_ptr[b + 1]):
                i, j = self.fine_row[k], self.fine_col[k]
                # P_iᵀ A_ij P_j = T_iᵀ B T_j with B = S_i A_ij S_j, from the blocks of
                # T = [I | −[d]×]: the top rows are B T_j = [B | −B[d_j]×] (row r of
                # −B[d]× is d × row r of B), the bottom rows [d_i]× B T_j (column c is
                # d_i × column c of the top).
                blk = filter_block(A.block(self.fine_slot[k]), kind[i], normal[i], kind[j],
                                   normal[j])
                acc += self._t_transpose_times(self.offset(i), self._times_t(blk, self.offset(j)))
            self.blocks[b] = acc

    @ti.func
    def _times_t(self, blk, dj):
        """B T_j = [B | −B[d_j]×] (3×6; row r of −B[d]× is d × row r of B)."""
        top = ti.Matrix.zero(float, 3, DOF)
        for r in ti.static(range(3)):
            rot = dj.cross(ti.Vector([blk[r, 0], blk[r, 1], blk[r, 2]]))
            for c in ti.static(range(3)):
                top[r, c] = blk[r, c]
                top[r, 3 + c] = rot[c]
        return top

    @ti.func
    def _t_transpose_times(self, di, top):
        """T_iᵀ W for a 3×6 W: the top rows W, the bottom rows [d_i]× W (column c is d_i ×
        column c of W) (6×6)."""
        m = ti.Matrix.zero(float, DOF, DOF)
        for c in ti.static(range(DOF)):
            low = di.cross(ti.Vector([top[0, c], top[1, c], top[2, c]]))
            for r in ti.static(range(3)):
                m[r, c] = top[r, c]
                m[3 + r, c] = low[r]
        return m

    @ti.kernel
    def _assemble_scatter(self, A: ti.template(), x: ti.template(), kind: ti.template(),
                          normal: ti.template()):
        """The blocks of :meth:`_assemble` on one thread: every stored fine block B_ij
        (i ≤ j) once, in storage order, M = P_iᵀ B P_j added to its coarse block (a, b) as
        M (a < b), Mᵀ (a > b: the block (b, a) gets P_jᵀ B_ijᵀ P_i), M + Mᵀ (one patch, i ≠ j:
        the fine pattern holds B_ij and its transpose) or M (i = j). A row's consecutive
        blocks with the same target share T_iᵀ: their B T_j are summed first."""
        for c in range(self.block_count):
            self.blocks[c] = ti.Matrix.zero(float, DOF, DOF)
        for _ in range(1):
            for i in range(self.n):
                di = self.offset(i)
                top = ti.Matrix.zero(float, 3, DOF)  # Σ S_i B S_j T_j over the run
                run = -1  # the run's target code
                for k in range(A.up_ptr[i], A.up_ptr[i + 1] + 1):
                    code = -1
                    if k < A.up_ptr[i + 1]:
                        code = self.up_target[k]
                    if code != run and run >= 0:
                        self._add_term(run, di, top)
                        top = ti.Matrix.zero(float, 3, DOF)
                    run = code
                    if code >= 0:
                        j = A.up_col[k]
                        blk = filter_block(A.blocks[k], kind[i], normal[i], kind[j], normal[j])
                        top += self._times_t(blk, self.offset(j))

    @ti.func
    def _add_term(self, code, di, top):
        """Coarse block code >> 2 += T_iᵀ W (W = top, 3×6), as code & 3 says (see
        :meth:`_assemble_scatter`)."""
        m = self._t_transpose_times(di, top)
        how = code & 3
        if how == 1:
            m = m.transpose()
        elif how == 2:
            m += m.transpose()
        self.blocks[code >> 2] += m

    def build(self, A, x, kind, normal) -> None:
        """Rebuild A_c = Pᵀ S A S P for the current matrix and positions, and factor (or
        invert) it."""
        self._centres(x)
        if self.scatter:
            self._assemble_scatter(A, x, kind, normal)
        else:
            self._assemble(A, x, kind, normal)
        if self.factored:
            self._ab.fill(0.0)
            self._to_band(self._ab.T)
            if not np.isfinite(self._ab).all():
                self._deactivate()  # no system: no correction
                return
            self._factor_band(self._ab)
        else:
            blocks = self.blocks.to_numpy()
            if not np.isfinite(blocks).all():
                self._deactivate()  # no system: no correction
                return
            self._invert_dense(blocks)

    @ti.kernel
    def _to_band(self, ab_t: ti.types.ndarray()):
        """A_c into the transpose of LAPACK's lower band storage, ab_t[j, i − j] = A_c[i, j]
        (i ≥ j; zero before): an upper block (a, b), a < b, gives the entries below the
        diagonal as its transpose, a diagonal block the mean of its two triangles (a Taichi
        kernel writing the numpy array: no field copied out and scattered in numpy)."""
        for b in range(self.block_count):
            blk = self.blocks[b]
            ra = self.block_row[b]
            rb = self.block_col[b]
            for p in ti.static(range(DOF)):
                for q in ti.static(range(DOF)):
                    if ra == rb:
                        if ti.static(p > q):
                            ab_t[DOF * ra + q, p - q] = 0.5 * (blk[p, q] + blk[q, p])
                        elif ti.static(p == q):
                            ab_t[DOF * ra + p, 0] = blk[p, p]
                    else:
                        i = DOF * ra + p
                        ab_t[i, DOF * rb + q - i] = blk[p, q]

    @ti.kernel
    def _load_band(self, out_t: ti.types.ndarray()):
        """band = out_t, the transpose of the factor in LAPACK's band storage."""
        for j in range(self.m):
            for k in range(self.kd + 1):
                self.band[j, k] = ti.cast(out_t[j, k], ti.f32)

    def _factor_band(self, ab: np.ndarray) -> None:
        """Decouple the filtered unknowns and regularise the band ab ((kd + 1) × m, as
        ``_ab``) in place, and factor it (in ``_work``) into ``band``."""
        diag = ab[0].copy()
        top = float(diag.max())
        if not top > 0.0:
            self._deactivate()  # every patch filtered out: no correction
            return
        # Unknowns the filter removed (pins, contact normals): decouple them (their columns of
        # P are zero, or nearly so, and so is their correction).
        gone = np.flatnonzero(diag <= 1e-12 * top)
        if len(gone):
            ab[1:, gone] = 0.0  # their columns below the diagonal ...
            k = np.arange(1, self.kd + 1)[:, None]
            c = gone[None, :] - k
            keep = c >= 0
            ab[np.broadcast_to(k, c.shape)[keep], c[keep]] = 0.0  # ... and their rows
            diag[gone] = top
        eps = REGULARISATION * top
        ab[0] = diag + eps

        def raise_diagonal(e: float) -> None:
            ab[0] += e

        work = self._work

        def factor():
            work[...] = ab  # Fortran order to Fortran order: a plain copy
            return lapack.dpbtrf(work, lower=1, overwrite_ab=1)

        out = _factor_regularised(factor, raise_diagonal, eps)
        if out is None:
            self._deactivate()  # not positive definite: this solve runs on "lines" alone
            return
        out_t = out.T  # C-ordered where LAPACK's result is Fortran-ordered (no copy)
        self._load_band(out_t if out_t.flags.c_contiguous else np.ascontiguousarray(out_t))
        self.active[None] = 1

    def _invert_dense(self, blocks: np.ndarray) -> None:
        nagg = self.patch_count
        dense = np.zeros((nagg, DOF, nagg, DOF))
        dense[self.block_rows, :, self.block_cols, :] = blocks  # a ≤ b; a = b counted twice
        dense = dense.reshape(self.m, self.m)
        dense = dense + dense.T
        patch_of = np.repeat(np.arange(nagg), DOF)
        dense[patch_of[:, None] == patch_of[None, :]] *= 0.5
        diag = np.diag(dense).copy()
        top = float(diag.max())
        if not top > 0.0:
            self._deactivate()  # every patch filtered out: no correction
            return
        gone = diag <= 1e-12 * top  # decoupled, as in _factor_band
        dense[gone, :] = 0.0
        dense[:, gone] = 0.0
        diag[gone] = top
        eps = REGULARISATION * top
        dense[np.diag_indices(self.m)] = diag + eps

        def invert():
            chol, info = lapack.dpotrf(dense, lower=1, clean=1)
            return lapack.dpotri(chol, lower=1) if info == 0 else (chol, info)

        def raise_diagonal(e: float) -> None:
            dense[np.diag_indices(self.m)] += e

        out = _factor_regularised(invert, raise_diagonal, eps)
        if out is None:
            self._deactivate()  # not positive definite: this solve runs on "lines" alone
            return
        out = np.tril(out)
        self.dense.from_numpy(out + np.tril(out, -1).T)
        self.active[None] = 1

    def _deactivate(self) -> None:
        """No coarse correction until the next successful build (ec stays 0)."""
        self.active[None] = 0
        self.ec.fill(0.0)

    @ti.func
    def restrict_and_solve(self, r: ti.template(), x: ti.template(), kind: ti.template(),
                           normal: ti.template(), live):
        """ec = A_c⁻¹ Pᵀ r (two top-level loops; empty when ``live`` is 0)."""
        on = live and self.active[None] != 0
        na = self.patch_count if on else 0
        for a in range(na):
            acc = ti.Vector.zero(float, DOF)
            for k in range(self.member_ptr[a], self.member_ptr[a + 1]):
                i = self.members[k]
                acc += self.restricted(i, x, kind, normal, r[i])
            for d in ti.static(range(DOF)):
                self.rc[DOF * a + d] = acc[d]
        if ti.static(self.factored):
            for _ in range(1 if on else 0):  # one serial task: L y = rc, then Lᵀ ec = y
                for q in range(self.m):
                    self.ec[q] = self.rc[q]
                for q in range(self.m):  # column by column: y_q, then take it from below
                    yq = self.ec[q] / self.band[q, 0]
                    self.ec[q] = yq
                    for k in range(1, ti.min(self.kd, self.m - 1 - q) + 1):
                        self.ec[q + k] -= self.band[q, k] * yq
                for t in range(self.m):  # row by row of Lᵀ, from the last
                    p = self.m - 1 - t
                    acc = self.ec[p]
                    for k in range(1, ti.min(self.kd, self.m - 1 - p) + 1):
                        acc -= self.band[p, k] * self.ec[p + k]
                    self.ec[p] = acc / self.band[p, 0]
        else:
            mm = self.m if on else 0
            for p in range(mm):
                acc = 0.0
                for q in range(self.m):
                    acc += self.dense[p, q] * self.rc[q]
                self.ec[p] = acc

    @ti.func
    def prolonged(self, i, x, kind, normal):
        """(P ec)_i (zero outside every grid)."""
        out = ti.Vector.zero(float, 3)
        a = self.patch[i]
        if a >= 0:
            # S_i T_i e = S_i (e_t + e_θ × d_i)
            et = ti.Vector([self.ec[DOF * a], self.ec[DOF * a + 1], self.ec[DOF * a + 2]])
            er = ti.Vector([self.ec[DOF * a + 3], self.ec[DOF * a + 4], self.ec[DOF * a + 5]])
            out = apply_filter(kind[i], normal[i], et + er.cross(self.offset(i)))
        return out
