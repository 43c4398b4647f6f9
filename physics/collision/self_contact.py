"""Self-collision of the cloth (§2, §6): hashed-grid repulsion and a point–triangle guard.

Particles and triangle centroids are binned each step in a hashed uniform grid (counting sort,
one table per kind). Three interactions use it:

* **Particle repulsion.** Two particles closer than the minimum distance d that share no
  interaction (their pair is not in the system's block pattern) repel with
  F_i = k (d − r) u − c ((v_i − v_j)·u) u, u = (x_i − x_j)/r. Its Jacobian blocks
  ∂F_i/∂x_i = −k uuᵀ (the positive semi-definite part), ∂F_i/∂x_j = +k uuᵀ, ∂F_i/∂v = ∓c uuᵀ
  enter the implicit solve: diagonals are assembled, the couplings (pairs change every step, so
  they are not in the fixed pattern) are applied by ``matvec_add`` as a per-particle gather
  over each particle's neighbour list (both ends list the pair, so the operator is symmetric).
* **Point–triangle repulsion.** A particle closer than d to a cloth triangle it is not a corner
  of is pushed along the triangle's normal by the same law (acting on the particle only, with
  its diagonal Jacobian); the triangle's corners get the mirror push from their own tests.
* **Seams.** Particles sewn together (directly, or through a chain of seam pairs where three
  or four panels meet at a corner) sit at one point once sewn; they form one *group* (union of
  the model's seam pairs) and never repel each other, and a particle ignores every triangle
  with a corner in its group or sharing an interaction with it — otherwise the repulsion and
  the guard would push a sewn seam apart against its spring, step after step.
* **Crossing guard** (``after_step``). A particle whose signed distance to a nearby triangle's
  plane changes sign during the step while it passes inside the triangle (point and triangle
  interpolated linearly at the sign change) is put back on its side at distance d/2 and its
  normal velocity relative to the triangle is removed. "Nearby": triangles whose swept box
  meets the particle's, both boxes taken in the frame that moves with the step's mean
  displacement W (corners at the start of the step and at their end less W: a crossing is
  the same event in any frame moving uniformly, and in this one a cloth that falls or
  slides as a whole sweeps small boxes). Later passes re-test only what the previous pass
  moved: a particle it moved against every nearby triangle, any other particle against the
  nearby triangles with a moved corner (the others give the previous pass's answer: no
  crossing).
* **Tangles.** A particle the guard has put back in each of the last GUARD_RELEASE_STEPS
  steps is on the wrong side of the cloth: an earlier tangle, which the cloth's own forces
  pull it out of, through the triangle, every step (seen: a trouser leg's particle put back
  by 22 mm, with 1.2 m/s removed, in 75 steps in a row, the leg jittering and never at rest).
  Its next step is left unguarded, so it crosses back, and its count starts again.

Search ranges. Particle pairs: the ±1 cell range around a particle is cut to the cells that
overlap x ± d. Point–triangle repulsion: every triangle is listed in the bucket of each cell
that its box grown by d overlaps (at most MAX_CELL_SPAN cells per axis; larger triangles on
one list that every particle checks), so a particle reads its own cell's bucket only: a
triangle within d of it has it inside that grown box. (Binned by centroid with a ±1 cell
search, 8–27 buckets a particle, the search was 90 % of the repulsion kernel on the drop scene
at N = 128: 18 of 20 ms.) Crossing guard: every triangle is listed in the bucket of each
cell its swept box overlaps, and a particle reads the buckets of the cells its own swept box
overlaps (at most GUARD_REACH cells from its end position): a crossing point lies in both
boxes. (Binned by centroid, with the cells around the particle's box searched, the guard
was the costliest collision kernel of the drop scene, 2.5–3.4 ms a step at N = 64; now
1.4.) A triangle whose box spans more than MAX_CELL_SPAN cells on an axis is "fast": those
are binned by centroid at the end of the step, ``reach`` is the largest distance per axis
from such a centroid to its box, and a particle searches the cells around its box (at most
GUARD_REACH from its end position) cut to those overlapping it ± reach. Cells are visited
in the same order, so the candidates and every sum are those of the uncut ranges.
"""

import time

import numpy as np
import taichi as ti

from physics.collision.diagnostics import CollisionStats
from physics.collision.geometry import closest_point_triangle

GUARD_PASSES = 3  # passes of the crossing guard per step
GUARD_REACH = 2  # cells searched either side of a particle's end position, at most
SLACK = 1e-9  # added to the reach against rounding at a range's edge [m]
#: The repulsion lists a triangle in every cell its box grown by d overlaps, when that box
#: spans at most this many cells per axis (a cloth triangle about a spacing across and
#: d ≤ ¼ spacing spans one or two in a cell of 1.2 spacing + d); a larger one (a thread
#: stretched far, in a step that will be rejected) goes on a list every particle checks.
#: The guard lists swept boxes the same way (larger ones: "fast", binned by centroid).
MAX_CELL_SPAN = 3
#: Coordinates are clamped to ±CELL_LIMIT [m] (and NaN read as 0) before they are binned: a
#: particle flung far away (or to NaN) inside a step that the pipeline will reject must not
#: turn into a cell index that overflows int32, whose wrapped range made the crossing guard
#: loop for ever (seen at the start of a drape).
CELL_LIMIT = 1e4
#: Consecutive guarded steps after which a particle is let through once (see Tangles).
GUARD_RELEASE_STEPS = 30


#: Bucket strides of the cell hash along y and z (x: 1).
HASH_STRIDE_Y = 7919
HASH_STRIDE_Z = 104729


@ti.func
def _hash(c, mask):
    """Bucket of cell c: c_x + 7919 c_y + 104729 c_z modulo the table size. Linear, so cells
    side by side along x get consecutive buckets, and a particle's cells lie next to its
    grid neighbour's in the tables (their starts and their item lists): the search reads
    memory in the order the particles come, where a scrambling hash (Teschner et al.'s
    XOR of three primes, used before) sent every cell to a random place in tables larger
    than a core's cache at N = 128 (64 Ki buckets). Cells far apart may share a bucket, as
    with any hash: the searches test every item they read. Taichi's kernel profiler, drop
    scene seed 0, taking turns with the XOR hash, relative to the CG kernel's time (which the
    hash does not touch): the guard 20 % and the repulsion 18–27 % faster at N = 64 and 128."""
    h = c[0] + c[1] * HASH_STRIDE_Y + c[2] * HASH_STRIDE_Z
    return h & mask


@ti.func
def _inside_tri(p, a, b, c, eps):
    """Is the projection of p on the plane of abc inside abc (barycentric slack eps)?"""
    e1 = b - a
    e2 = c - a
    n = e1.cross(e2)
    nn = n.norm_sqr()
    ok = False
    if nn > 0.0:
        w = p - a
        v = e1.cross(w).dot(n) / nn
        u = w.cross(e2).dot(n) / nn
        ok = u >= -eps and v >= -eps and u + v <= 1.0 + eps
    return ok


@ti.func
def _unit_normal(a, b, c):
    """(unit normal of abc, 1) or (zero vector, 0) for a degenerate triangle."""
    n = (b - a).cross(c - a)
    ln = n.norm()
    ok = 0
    if ln > 0.0:
        n /= ln
        ok = 1
    return n, ok


def seam_groups(model) -> np.ndarray:
    """(n,) int32: particles joined by seam pairs (transitively) share the smallest index of
    their group; every other particle is its own group."""
    parent = np.arange(model.particle_count)
    seams = getattr(model, "seams", None)
    if seams is not None and seams.pair_count:

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a, b in seams.pairs_np():
            ra, rb = find(int(a)), find(int(b))
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
        parent = np.array([find(i) for i in range(len(parent))])
    return parent.astype(np.int32)


@ti.data_oriented
class SelfContact:
    """Self-repulsion (an implicit term) plus the crossing guard (a collider).

    Parameters
    ----------
    model : ClothModel
    min_distance : float or None, repulsion distance d [m]; default max(thickness, ¼ spacing)
    stiffness : float or None, k [N/m]; default m̄/h² (pushes an overlap apart in about a step)
    damping : float or None, c [N·s/m]; default m̄/h
    max_neighbours : int, neighbour list length per particle
    point_triangle : bool, also repel particles from nearby cloth triangles
    """

    name = "self"

    def __init__(self, model, *, min_distance: float | None = None,
                 stiffness: float | None = None, damping: float | None = None,
                 max_neighbours: int = 32, point_triangle: bool = True):
        self.model = model
        n = model.particle_count
        self.n = n
        tris = model.triangles_np
        self.tri_count = len(tris)
        rest = np.asarray(model.rest)
        spacing = float(np.median(np.linalg.norm(rest[tris[:, 1]] - rest[tris[:, 0]], axis=1)))
        self.spacing = spacing
        d = float(min_distance) if min_distance else max(model.material.thickness, 0.25 * spacing)
        self.min_distance = d
        self.cell = 1.2 * spacing + d
        self.inv_cell = 1.0 / self.cell  # cells per metre: _cell multiplies (no division)
        self.stiffness = stiffness
        self.damping = damping
        self.mean_mass = float(np.mean(model.mass_np))
        self.k = 0.0
        self.c = 0.0
        self.K = int(max_neighbours)
        self.point_triangle = bool(point_triangle)
        table = 1
        while table < 2 * max(n, self.tri_count):
            table *= 2
        self.table = table
        self.mask = table - 1
        # Hashed grids: particles, and triangles listed in every cell their box overlaps.
        self.p_key = ti.field(ti.i32, n)
        self.p_start = ti.field(ti.i32, table + 1)
        self.p_fill = ti.field(ti.i32, table)
        self.p_items = ti.field(ti.i32, n)
        m = max(self.tri_count, 1)
        self.t_start = ti.field(ti.i32, table + 1)
        self.t_fill = ti.field(ti.i32, table)
        # Items: the repulsion's lists (boxes grown by d), then each guard pass's (swept).
        self.t_items = ti.field(ti.i32, m * MAX_CELL_SPAN ** 3)
        self.t_large = ti.field(ti.i32, m)  # triangles spanning more cells (the repulsion)
        # The guard's fast triangles (swept boxes spanning more cells), binned by centroid.
        self.g_key = ti.field(ti.i32, m)
        self.g_start = ti.field(ti.i32, table + 1)
        self.g_fill = ti.field(ti.i32, table)
        self.g_items = ti.field(ti.i32, m)
        self.fast = ti.field(ti.i32, ())  # how many
        self.shift = ti.Vector.field(3, float, ())  # the guard frame's displacement W [m]
        self.t_lo = ti.Vector.field(3, float, m)  # box of the triangle [m]
        self.t_hi = ti.Vector.field(3, float, m)
        self.reach = ti.Vector.field(3, float, ())  # fast triangles: centroid to box [m]
        # Guard: unit normals at the start / end of the step, and what the last pass moved.
        self.t_n0 = ti.Vector.field(3, float, m)
        self.t_n1 = ti.Vector.field(3, float, m)
        self.t_ok = ti.field(ti.i32, m)
        self.t_moved = ti.field(ti.i32, m)
        self.b_moved = ti.field(ti.i32, table)
        self.p_moved = ti.field(ti.i32, n)
        self.guarded = ti.field(ti.i32, n)  # put back by the guard in this step
        self.stuck = ti.field(ti.i32, n)  # ... in this many steps in a row
        # Neighbour lists (gather operator).
        self.nbr_count = ti.field(ti.i32, n)
        self.tri_contact = ti.field(ti.i32, n)
        self.overflow = ti.field(ti.i32, n)
        self.nbr = ti.field(ti.i32, (n, self.K))
        self.nbr_u = ti.Vector.field(3, float, (n, self.K))
        self.nbr_w = ti.field(float, (n, self.K))
        self.x_new = ti.Vector.field(3, float, n)
        self.v_new = ti.Vector.field(3, float, n)
        self.last_stats = CollisionStats()
        self.pair_count = 0  # neighbour-list entries of the last assembly (both ends)
        self.tri_contacts = 0
        self.large_triangles = 0  # triangles on the list of large ones in the last assembly
        self._assemble_seconds = 0.0
        self.group = ti.field(ti.i32, n)
        self.group.from_numpy(seam_groups(model))

    # -- hashed grids -------------------------------------------------------------------------
    @ti.func
    def _cell(self, p):
        q = ti.select(p == p, p, 0.0)  # NaN → 0
        return ti.floor(ti.math.clamp(q, -CELL_LIMIT, CELL_LIMIT) * self.inv_cell, ti.i32)

    @ti.func
    def _cell_range(self, c_lo, c_hi, lo, hi):
        """(first cell, cells per axis) of the cells c_lo..c_hi (inclusive) that overlap the
        box [lo, hi] (none along an axis: 0 cells). Searches visit them in three nested
        loops, x fastest (no integer divisions, which finding the k-th cell of the range
        takes)."""
        c0 = ti.max(c_lo, self._cell(lo))
        ext = ti.max(ti.min(c_hi, self._cell(hi)) - c0 + 1, 0)
        return c0, ext

    @ti.kernel
    def _build_particles(self, x: ti.template()):
        for b in range(self.table):
            self.p_fill[b] = 0
        for i in range(self.n):
            h = _hash(self._cell(x[i]), self.mask)
            self.p_key[i] = h
            ti.atomic_add(self.p_fill[h], 1)
        self._scatter(self.p_key, self.p_start, self.p_fill, self.p_items, self.n)

    @ti.func
    def _box_cells(self, t, margin):
        """(first cell, cells per axis, small) of the cells triangle t's box (t_lo, t_hi)
        grown by ``margin`` [m] overlaps; small: it spans at most MAX_CELL_SPAN per axis."""
        mm = ti.Vector.one(float, 3) * margin
        c0 = self._cell(self.t_lo[t] - mm)
        ext = self._cell(self.t_hi[t] + mm) - c0 + 1
        return c0, ext, (ext <= MAX_CELL_SPAN).all()

    @ti.func
    def _in_cells(self, t, c0, ext, what: ti.template()):
        """For the bucket h of every cell of the range (nested loops: no divisions to find
        the cells): ``"count"`` one more item in t_fill[h]; ``"list"`` triangle t into the
        bucket's next slot of t_items (call serially, after counting and
        :meth:`_bucket_starts`); ``"mark"`` b_moved[h] = 1 (the guard's moved buckets)."""
        for iz in range(ext[2]):
            for iy in range(ext[1]):
                for ix in range(ext[0]):
                    h = _hash(c0 + ti.Vector([ix, iy, iz]), self.mask)
                    if ti.static(what == "count"):
                        ti.atomic_add(self.t_fill[h], 1)
                    elif ti.static(what == "list"):
                        slot = self.t_fill[h]
                        self.t_fill[h] = slot + 1
                        self.t_items[slot] = t
                    else:
                        self.b_moved[h] = 1

    @ti.kernel
    def _build_triangles(self, x: ti.template(), x_prev: ti.template()):
        """The guard's triangles, in the frame that moves by W (the mean displacement of the
        step, W·t at time t ∈ [0, 1]): swept boxes over the corners at x_prev and x − W, each
        triangle in the bucket of every cell its box overlaps (fast ones, spanning more than
        MAX_CELL_SPAN cells an axis, binned by centroid at x − W instead); and the unit
        normals at both ends of the step."""
        ti.loop_config(serialize=True)  # one sum, in particle order
        for _ in range(1):
            acc = ti.Vector.zero(float, 3)
            for i in range(self.n):
                acc += x[i] - x_prev[i]
            w = acc / ti.max(self.n, 1)
            if not ((w == w).all() and (ti.abs(w) < CELL_LIMIT).all()):
                w = ti.Vector.zero(float, 3)  # a step gone to NaN: any frame will do
            self.shift[None] = w
        for b in range(self.table):
            self.t_fill[b] = 0
            self.g_fill[b] = 0
        self.reach[None] = ti.Vector.zero(float, 3)
        self.fast[None] = 0
        for t in range(self.tri_count):
            w = self.shift[None]
            tri = self.model.triangles[t]
            a = x[tri[0]]
            b = x[tri[1]]
            c = x[tri[2]]
            a0 = x_prev[tri[0]]
            b0 = x_prev[tri[1]]
            c0 = x_prev[tri[2]]
            n0, ok0 = _unit_normal(a0, b0, c0)
            n1, ok1 = _unit_normal(a, b, c)
            self.t_n0[t] = n0
            self.t_n1[t] = n1
            self.t_ok[t] = ok0 * ok1
            lo = ti.min(ti.min(ti.min(a, b), c) - w, ti.min(ti.min(a0, b0), c0))
            hi = ti.max(ti.max(ti.max(a, b), c) - w, ti.max(ti.max(a0, b0), c0))
            self.t_lo[t] = lo - SLACK
            self.t_hi[t] = hi + SLACK
            first, ext, small = self._box_cells(t, 0.0)
            if small:
                self._in_cells(t, first, ext, "count")
            else:
                cen = (a + b + c) / 3.0 - w
                ti.atomic_max(self.reach[None], ti.max(hi - cen, cen - lo))  # order-free
                h = _hash(self._cell(cen), self.mask)
                self.g_key[t] = h
                ti.atomic_add(self.g_fill[h], 1)
                ti.atomic_add(self.fast[None], 1)
        self._bucket_starts(self.t_start, self.t_fill, self.table)
        self._bucket_starts(self.g_start, self.g_fill, self.table if self.fast[None] else 0)
        ti.loop_config(serialize=True)  # every bucket lists its triangles in index order
        for t in range(self.tri_count):
            first, ext, small = self._box_cells(t, 0.0)
            if small:
                self._in_cells(t, first, ext, "list")
            else:
                h = self.g_key[t]
                slot = self.g_fill[h]
                self.g_fill[h] = slot + 1
                self.g_items[slot] = t

    @ti.kernel
    def _build_contact_triangles(self, x: ti.template()) -> ti.i32:
        """The repulsion's triangle lists: each triangle (its box at x) in the bucket of every
        cell its box grown by d overlaps, so that a particle finds every triangle within d of
        it in its own cell's bucket (ascending triangle order, duplicates possible where two
        cells share a bucket); triangles spanning more cells in t_large. Returns their count."""
        for b in range(self.table):
            self.t_fill[b] = 0
        for t in range(self.tri_count):
            tri = self.model.triangles[t]
            a = x[tri[0]]
            b = x[tri[1]]
            c = x[tri[2]]
            self.t_lo[t] = ti.min(ti.min(a, b), c)
            self.t_hi[t] = ti.max(ti.max(a, b), c)
            first, ext, small = self._box_cells(t, self.min_distance)
            if small:
                self._in_cells(t, first, ext, "count")
        self._bucket_starts(self.t_start, self.t_fill, self.table)
        large = 0
        ti.loop_config(serialize=True)  # every bucket lists its triangles in index order
        for t in range(self.tri_count):
            first, ext, small = self._box_cells(t, self.min_distance)
            if small:
                self._in_cells(t, first, ext, "list")
            else:
                self.t_large[large] = t
                large += 1
        return large

    @ti.func
    def _bucket_starts(self, start, fill, buckets):
        """start = exclusive prefix of the bucket counts in fill; fill = start (each bucket's
        next free slot, for the scatter that follows), over the first ``buckets`` buckets
        (the table, or 0 where there is nothing to sort). Two top-level loops, the first
        serial."""
        ti.loop_config(serialize=True)
        for b in range(buckets):
            if b == 0:
                start[0] = 0
            start[b + 1] = start[b] + fill[b]
        for b in range(buckets):
            fill[b] = start[b]

    @ti.func
    def _scatter(self, key, start, fill, items, count):
        """Counting sort of items by bucket: start = exclusive prefix of the counts in fill."""
        self._bucket_starts(start, fill, self.table)
        # Serial scatter: every cell lists its items in index order, so the neighbour lists and
        # the order forces are summed in are the same in every run (a parallel scatter's order
        # depends on thread timing, and float sums on their order).
        ti.loop_config(serialize=True)
        for i in range(count):
            slot = fill[key[i]]
            fill[key[i]] = slot + 1
            items[slot] = i

    @ti.func
    def _near_triangle(self, system, i, tri):
        """True when triangle ``tri`` has a corner that is i, in i's seam group, or shares an
        interaction with i (such a triangle is i's own neighbourhood, not a collision).
        Cheapest tests first (Taichi does not short-circuit ``and`` / ``or``)."""
        gi = self.group[i]
        near = False
        for c in ti.static(range(3)):
            if tri[c] == i or self.group[tri[c]] == gi:
                near = True
        for c in ti.static(range(3)):
            if not near:
                if self._coupled(system, i, tri[c]):
                    near = True
        return near

    @ti.func
    def _coupled(self, system, i, j):
        """True when i and j share an interaction (binary search in row i of the pattern)."""
        lo = system.row_ptr[i]
        hi = system.row_ptr[i + 1] - 1
        found = False
        while lo <= hi:
            mid = (lo + hi) // 2
            cm = system.col[mid]
            if cm == j:
                found = True
                lo = hi + 1
            elif cm < j:
                lo = mid + 1
            else:
                hi = mid - 1
        return found

    # -- repulsion: lists, forces, Jacobians -------------------------------------------------
    @ti.func
    def _nearer_triangle(self, system, i, x: ti.template(), v: ti.template(), t, best, best_n,
                         best_vt):
        """Point–triangle candidate t of particle i: when t is nearer than ``best`` [m] (and
        not i's own neighbourhood), its distance, unit normal direction and the velocity of
        its closest point replace (best, best_n, best_vt)."""
        xi = x[i]
        dd = ti.Vector.one(float, 3) * self.min_distance
        if (xi >= self.t_lo[t] - dd).all() and (xi <= self.t_hi[t] + dd).all():
            tri = self.model.triangles[t]
            if tri[0] != i and tri[1] != i and tri[2] != i:
                cp, bary = closest_point_triangle(xi, x[tri[0]], x[tri[1]], x[tri[2]])
                dist = (xi - cp).norm()
                if dist < best and dist > 1e-12:
                    if not self._near_triangle(system, i, tri):
                        best = dist
                        best_n = (xi - cp) / dist
                        best_vt = (bary[0] * v[tri[0]] + bary[1] * v[tri[1]]
                                   + bary[2] * v[tri[2]])
        return best, best_n, best_vt

    @ti.kernel
    def _repulsion(self, x: ti.template(), v: ti.template(), system: ti.template(),
                   f: ti.template(), a_x: float, a_v: float, b_f: float, b_x: float,
                   assemble: ti.template(), point_triangle: ti.template(),
                   large: ti.i32) -> ti.types.vector(
                       3, ti.i32):
        """Neighbour lists and forces. With ``assemble``: system.rhs += b_f F + b_x ∂F/∂x v,
        diagonal += a_x ∂F/∂x + a_v ∂F/∂v (a_x = −h², a_v = −h); else f += F.
        Returns (neighbour-list entries, point–triangle contacts, overflowing pairs)."""
        d = self.min_distance
        k = self.k
        c = self.c
        dd = ti.Vector([d, d, d])
        one = ti.Vector.one(ti.i32, 3)
        for i in range(self.n):
            xi = x[i]
            ci = self._cell(xi)
            gi = self.group[i]
            cnt = 0
            overflow = 0
            force = ti.Vector.zero(float, 3)
            dxv = ti.Vector.zero(float, 3)
            diag = ti.Matrix.zero(float, 3, 3)
            c0, ext = self._cell_range(ci - one, ci + one, xi - dd, xi + dd)
            for iz in range(ext[2]):
                for iy in range(ext[1]):
                    for ix in range(ext[0]):
                        h = _hash(c0 + ti.Vector([ix, iy, iz]), self.mask)
                        for e in range(self.p_start[h], self.p_start[h + 1]):
                            j = self.p_items[e]
                            r_vec = xi - x[j]
                            r = r_vec.norm()
                            if r < d and r > 1e-12 and j != i:
                                if self.group[j] != gi:
                                    if not self._coupled(system, i, j):
                                        dup = False
                                        for q in range(cnt):
                                            if self.nbr[i, q] == j:
                                                dup = True
                                        if not dup:
                                            if cnt < self.K:
                                                u = r_vec / r
                                                uu = u.outer_product(u)
                                                rel = v[i] - v[j]
                                                force += k * (d - r) * u - c * rel.dot(u) * u
                                                dxv += -k * (uu @ rel)
                                                diag += -(a_x * k + a_v * c) * uu
                                                self.nbr[i, cnt] = j
                                                self.nbr_u[i, cnt] = u
                                                self.nbr_w[i, cnt] = a_x * k + a_v * c
                                                cnt += 1
                                            else:
                                                overflow += 1
            # Point–triangle repulsion (one-sided, diagonal Jacobian).
            best = d
            best_n = ti.Vector.zero(float, 3)
            best_vt = ti.Vector.zero(float, 3)
            if ti.static(point_triangle):
                h = _hash(ci, self.mask)
                for e in range(self.t_start[h], self.t_start[h + 1]):
                    best, best_n, best_vt = self._nearer_triangle(
                        system, i, x, v, self.t_items[e], best, best_n, best_vt)
                for e in range(large):
                    best, best_n, best_vt = self._nearer_triangle(
                        system, i, x, v, self.t_large[e], best, best_n, best_vt)
            if best < d:
                u = best_n
                uu = u.outer_product(u)
                rel = v[i] - best_vt
                force += k * (d - best) * u - c * rel.dot(u) * u
                dxv += -k * (uu @ v[i])
                diag += -(a_x * k + a_v * c) * uu
                self.tri_contact[i] = 1
            else:
                self.tri_contact[i] = 0
            self.nbr_count[i] = cnt
            self.overflow[i] = overflow
            if ti.static(assemble):
                system.rhs[i] += b_f * force + b_x * dxv
                system.blocks[system.diag_slot[i]] += diag
            else:
                f[i] += force
        totals = ti.Vector.zero(ti.i32, 3)
        ti.loop_config(serialize=True)
        for i in range(self.n):
            totals += ti.Vector([self.nbr_count[i], self.tri_contact[i], self.overflow[i]])
        return totals

    @ti.func
    def row_gather(self, i, p):
        """Row i of the couplings' product (off-diagonal −h² ∂F/∂x − h ∂F/∂v) p, a gather
        over i's neighbour list (the PCG fuses it into its matrix-vector loop)."""
        acc = ti.Vector.zero(float, 3)
        for s in range(self.nbr_count[i]):
            j = self.nbr[i, s]
            u = self.nbr_u[i, s]
            acc += self.nbr_w[i, s] * u.dot(p[j]) * u
        return acc

    @ti.kernel
    def _matvec(self, p: ti.template(), q: ti.template()):
        for i in range(self.n):
            q[i] += self.row_gather(i, p)

    def _coefficients(self, dt: float) -> None:
        self.k = float(self.stiffness) if self.stiffness is not None else self.mean_mass / dt ** 2
        self.c = float(self.damping) if self.damping is not None else self.mean_mass / dt

    def _lists(self, state, system, f, a_x: float, a_v: float, b_f: float, b_x: float,
               assemble: bool) -> None:
        self._build_particles(state.x)
        large = self._build_contact_triangles(state.x) if self.point_triangle else 0
        self.large_triangles = large
        totals = self._repulsion(state.x, state.v, system, f, a_x, a_v, b_f, b_x, assemble,
                                 self.point_triangle, large)
        self.pair_count = int(totals[0])
        self.tri_contacts = int(totals[1])

    # -- implicit-term interface ------------------------------------------------------------------
    def assemble(self, state, system, dt: float) -> None:
        """Add h F + h² ∂F/∂x v to system.rhs and −h² ∂F/∂x − h ∂F/∂v to the diagonal."""
        t0 = time.perf_counter()
        self._coefficients(dt)
        self._lists(state, system, state.f, -dt * dt, -dt, dt, dt * dt, True)
        self._assemble_seconds = time.perf_counter() - t0

    def matvec_add(self, p, q) -> None:
        """q += (off-diagonal part of −h² ∂F/∂x − h ∂F/∂v) p, a gather over neighbour lists
        (nothing to add while no pair is in contact). The PCG uses :meth:`row_gather`
        inside its own loop instead."""
        if self.pair_count:
            self._matvec(p, q)

    def accumulate_forces(self, state, f, dt: float) -> None:
        """f += F (explicit integrators) [N]."""
        t0 = time.perf_counter()
        self._coefficients(dt)
        self._lists(state, self.model.system, f, 0.0, 0.0, 0.0, 0.0, False)
        self._assemble_seconds = time.perf_counter() - t0

    # -- crossing guard (collider interface) ------------------------------------------------------
    @ti.func
    def _scan(self, i, c0, ext, start: ti.template(), items: ti.template(),
              x: ti.template(), x_prev: ti.template(), plo, phi, retest, best_t, best_n,
              best_s1, best_side, best_tri):
        """:meth:`_crossing` for the triangles in the buckets of a cell range (those with a
        moved triangle only, unless ``retest``), listed by ``start`` / ``items``."""
        for iz in range(ext[2]):
            for iy in range(ext[1]):
                for ix in range(ext[0]):
                    h = _hash(c0 + ti.Vector([ix, iy, iz]), self.mask)
                    if retest != 0 or self.b_moved[h] != 0:
                        for e in range(start[h], start[h + 1]):
                            best_t, best_n, best_s1, best_side, best_tri = self._crossing(
                                i, items[e], x, x_prev, plo, phi, retest, best_t, best_n,
                                best_s1, best_side, best_tri)
        return best_t, best_n, best_s1, best_side, best_tri

    @ti.func
    def _crossing(self, i, t, x: ti.template(), x_prev: ti.template(), plo, phi, retest,
                  best_t, best_n, best_s1, best_side, best_tri):
        """Crossing test of particle i against triangle t (retest: i moved in the last pass,
        so t is tested even if none of its corners moved). plo, phi: i's swept box in the
        guard's frame. An earlier crossing than best_t replaces (best_t, its normal, signed
        distance at the end, side at the start, triangle)."""
        # Nested: Taichi evaluates both sides of ``and``; the box test rejects the most.
        if (phi >= self.t_lo[t]).all() and (plo <= self.t_hi[t]).all():
            if (retest != 0 or self.t_moved[t] != 0) and self.t_ok[t] != 0:
                best_t, best_n, best_s1, best_side, best_tri = self._crossing_test(
                    i, t, x, x_prev, best_t, best_n, best_s1, best_side, best_tri)
        return best_t, best_n, best_s1, best_side, best_tri

    @ti.func
    def _crossing_test(self, i, t, x: ti.template(), x_prev: ti.template(), best_t, best_n,
                       best_s1, best_side, best_tri):
        """The narrow phase of :meth:`_crossing`. A triangle with a corner at i is skipped
        before its plane is tested (:meth:`_near_triangle` would reject it; i lies in its
        plane, so rounding alone can make the signed distances differ in sign: every one of
        a particle's six triangles passes the box test, and such a sign change sent it
        through the inside test)."""
        tri = self.model.triangles[t]
        if tri[0] != i and tri[1] != i and tri[2] != i:
            xi = x[i]
            pi = x_prev[i]
            a0 = x_prev[tri[0]]
            a1 = x[tri[0]]
            n0 = self.t_n0[t]
            n1 = self.t_n1[t]
            s0 = (pi - a0).dot(n0)
            s1 = (xi - a1).dot(n1)
            if s0 * s1 < 0.0 or (s1 == 0.0 and s0 != 0.0):
                tt = s0 / (s0 - s1)
                if tt < best_t:
                    pt = pi + tt * (xi - pi)
                    b0 = x_prev[tri[1]]
                    c0 = x_prev[tri[2]]
                    at = a0 + tt * (a1 - a0)
                    bt = b0 + tt * (x[tri[1]] - b0)
                    ct = c0 + tt * (x[tri[2]] - c0)
                    if _inside_tri(pt, at, bt, ct, 1e-6):
                        if not self._near_triangle(self.model.system, i, tri):
                            best_t = tt
                            best_n = n1
                            best_s1 = s1
                            best_side = 1.0 if s0 > 0.0 else -1.0
                            best_tri = t
        return best_t, best_n, best_s1, best_side, best_tri

    @ti.kernel
    def _guard(self, x: ti.template(), x_prev: ti.template(), v: ti.template(),
               first_pass: ti.i32) -> ti.i32:
        """One pass: particles the last pass moved (p_moved = 1, every particle in the first
        pass) are tested against every triangle near them, the others only against triangles
        with a moved corner. Search in the guard's frame (:meth:`_build_triangles`); the
        tests themselves are the same in any frame that moves uniformly."""
        later = 0 if first_pass else 1  # the first pass needs no marks: it tests everything
        for b in range(self.table * later):
            self.b_moved[b] = 0
        for t in range(self.tri_count * later):
            tri = self.model.triangles[t]
            moved = self.p_moved[tri[0]] | self.p_moved[tri[1]] | self.p_moved[tri[2]]
            self.t_moved[t] = moved
            if moved != 0:  # b_moved gets the same value from every writer
                first, ext, small = self._box_cells(t, 0.0)
                if small:
                    self._in_cells(t, first, ext, "mark")
                else:
                    self.b_moved[self.g_key[t]] = 1
        found = 0
        reach = self.reach[None] + SLACK
        w = self.shift[None]
        fast = self.fast[None]
        for i in range(self.n):
            xi = x[i]
            out_x = xi
            out_v = v[i]
            moved = 0
            retest = 1 if first_pass else self.p_moved[i]
            if self.model.inv_mass[i] > 0.0 and self.stuck[i] < GUARD_RELEASE_STEPS:
                pi = x_prev[i]
                plo = ti.min(xi - w, pi)
                phi = ti.max(xi - w, pi)
                best_t = 2.0
                best_n = ti.Vector.zero(float, 3)
                best_s1 = 0.0
                best_side = 1.0
                best_tri = -1
                mid = self._cell(xi - w)
                # Triangles listed in every cell they overlap: the cells of i's own box.
                c0, ext = self._cell_range(mid - GUARD_REACH, mid + GUARD_REACH, plo, phi)
                best_t, best_n, best_s1, best_side, best_tri = self._scan(
                    i, c0, ext, self.t_start, self.t_items, x, x_prev, plo, phi,
                    retest, best_t, best_n, best_s1, best_side, best_tri)
                # Fast triangles, by centroid: the cells around i's box, cut to it ± reach.
                if fast > 0:
                    c0, ext = self._cell_range(
                        ti.max(self._cell(plo) - 1, mid - GUARD_REACH),
                        ti.min(self._cell(phi) + 1, mid + GUARD_REACH), plo - reach,
                        phi + reach)
                    best_t, best_n, best_s1, best_side, best_tri = self._scan(
                        i, c0, ext, self.g_start, self.g_items, x, x_prev, plo, phi,
                        retest, best_t, best_n, best_s1, best_side, best_tri)
                if best_t <= 1.0:
                    found += 1
                    moved = 1
                    self.guarded[i] = 1
                    tri = self.model.triangles[best_tri]
                    _, bary = closest_point_triangle(xi, x[tri[0]], x[tri[1]], x[tri[2]])
                    best_vt = bary[0] * v[tri[0]] + bary[1] * v[tri[1]] + bary[2] * v[tri[2]]
                    out_x = xi + (best_side * 0.5 * self.min_distance - best_s1) * best_n
                    rel = out_v - best_vt
                    out_v = out_v - rel.dot(best_n) * best_n
            self.x_new[i] = out_x
            self.v_new[i] = out_v
            self.p_moved[i] = moved
        for i in range(self.n):
            x[i] = self.x_new[i]
            v[i] = self.v_new[i]
        return found

    def before_step(self, state, dt: float) -> None:
        """Nothing: the repulsion is part of the solve (``assemble``)."""

    def reset(self) -> None:
        """Forget the crossing guard's history (a scene restarted from its start); everything
        else is rebuilt every step."""
        self.stuck.fill(0)
        self.guarded.fill(0)

    @ti.kernel
    def _count_guarded(self):
        for i in range(self.n):
            self.stuck[i] = self.stuck[i] + 1 if self.guarded[i] != 0 else 0
            self.guarded[i] = 0

    def after_step(self, state, dt: float) -> None:
        """Crossing guard: up to GUARD_PASSES passes over the particles."""
        t0 = time.perf_counter()
        crossings = 0
        for k in range(GUARD_PASSES):
            self._build_triangles(state.x, state.x_prev)
            found = self._guard(state.x, state.x_prev, state.v, int(k == 0))
            crossings += found
            if found == 0:
                break
        self._count_guarded()
        self.last_stats = CollisionStats(
            crossings=crossings, self_contacts=self.pair_count // 2 + self.tri_contacts,
            seconds=time.perf_counter() - t0 + self._assemble_seconds)
