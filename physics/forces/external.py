"""External forces (§4): gravity M g and a linearised air drag normal to the cloth.

Air drag on a particle with area share A and unit normal n: F = −k_air A (n·v) n, so
∂F/∂v = −k_air A nnᵀ (the normal is held fixed over the step). k_air [kg/(m²·s)] is the
linearised normal drag ρ C_d v_ref/2; it damps flapping without slowing sliding.
"""


import numpy as np
import taichi as ti

from physics.forces.assembly import gather_plan, gather_target, load_gather_plan


@ti.data_oriented
class ExternalForces:
    """Gravity and air drag for one model; owns the per-particle normal field."""

    def __init__(self, model):
        self.model = model
        n = model.particle_count
        tris = np.asarray(model.triangles_np, dtype=np.int32).reshape(-1, 3)
        m = max(len(tris), 1)
        self.normals = ti.Vector.field(3, float, n)
        self.gravity = ti.Vector.field(3, float, ())
        # Vertex normals as a gather (fixed summation order on any number of threads): each
        # triangle writes its normal once per corner, each particle sums its corners.
        self.corner_entry = ti.field(ti.i32, 3 * m)  # corner entries grouped by particle
        self.corner_normal = ti.Vector.field(3, float, 3 * m)
        self.corner_target = ti.field(ti.i32, 3 * m)
        self.corner_ptr = ti.field(ti.i32, 3 * m + 1)
        self.corner_targets = 0
        self._corners = gather_plan(tris) if len(tris) else None
        self.air_drag = model.material.air_drag

    def _fill_corners(self) -> None:
        """Copy the corner gather lists into their fields (once, at the first use: a
        from_numpy in __init__ would close the fields' SNode tree early)."""
        plan, self._corners = self._corners, None
        self.corner_targets = load_gather_plan(plan, self.corner_entry, self.corner_target,
                                               self.corner_ptr)

    @ti.kernel
    def _compute_normals(self, x: ti.template(), corner_targets: ti.i32):
        for i in range(self.normals.shape[0]):
            self.normals[i] = ti.Vector.zero(float, 3)
        for t in range(self.model.triangle_count):
            tri = self.model.triangles[t]
            nrm = (x[tri[1]] - x[tri[0]]).cross(x[tri[2]] - x[tri[0]])
            for p in ti.static(range(3)):
                self.corner_normal[3 * t + p] = nrm
        for c in range(corner_targets):
            gather_target(c, self.corner_target, self.corner_ptr, self.corner_entry,
                          self.corner_normal, self.normals)
        for i in range(self.normals.shape[0]):
            nn = self.normals[i].norm()
            if nn > 0:
                self.normals[i] /= nn

    def compute_normals(self, x) -> None:
        """Area-weighted vertex normals of the model's triangles (unit length; zero for a
        particle on no triangle)."""
        if self._corners is not None:
            self._fill_corners()
        self._compute_normals(x, self.corner_targets)

    @ti.kernel
    def _accumulate(self, v: ti.template(), f: ti.template(), k_air: float):
        for i in range(f.shape[0]):
            n = self.normals[i]
            f[i] += self.model.mass[i] * self.gravity[None] \
                - k_air * self.model.area[i] * n.dot(v[i]) * n

    @ti.kernel
    def _assemble(self, v: ti.template(), blocks: ti.template(), rhs: ti.template(),
                  diag_slot: ti.template(), a_m: float, a_v: float, b_f: float, k_air: float):
        for i in range(v.shape[0]):
            n = self.normals[i]
            c = k_air * self.model.area[i]
            force = self.model.mass[i] * self.gravity[None] - c * n.dot(v[i]) * n
            blocks[diag_slot[i]] += a_m * self.model.mass[i] * ti.Matrix.identity(float, 3) \
                - a_v * c * n.outer_product(n)
            rhs[i] += b_f * force

    def set_gravity(self, g) -> None:
        self.gravity[None] = [float(g[0]), float(g[1]), float(g[2])]

    def accumulate_forces(self, x, v, f, gravity) -> None:
        """f += M g + air drag [N]."""
        self.set_gravity(gravity)
        self.compute_normals(x)
        self._accumulate(v, f, self.air_drag)

    def assemble(self, x, v, system, gravity, *, a_m: float, a_v: float, b_f: float) -> None:
        """blocks_ii += a_m·m_i I + a_v·∂F_i/∂v_i; rhs_i += b_f·F_i."""
        self.set_gravity(gravity)
        self.compute_normals(x)
        self._assemble(v, system.blocks, system.rhs, system.diag_slot, a_m, a_v, b_f,
                       self.air_drag)
