"""Two-phase (write, then gather) assembly of the implicit system (physics.forces.assembly).

Reference: the system assembled in numpy from every interaction's local forces and Jacobians
(read from the force's own ``evaluate`` by a test kernel) with ``np.add.at`` into a dense matrix
at their particles' rows and columns (both triangles: the system stores only the upper one,
so this also checks that every interaction's blocks are symmetric), and the external forces
from their formulas with numpy vertex normals. Two panels joined by a seam carry every
interaction kind: stretch, shear, bending, seam pairs (open, sewn and closing) and seam
bending.
"""

import numpy as np
import taichi as ti

from physics.forces.assembly import gather_plan
from physics.forces.external import ExternalForces
from physics.forces.seam import CLOSING, GAIN, OPEN, OPEN_DAMPING_RATE, SEWN
from tests.physics.finite_differences import scratch_fields
from tests.physics.test_sewing import facing_panels

DT = 1.0 / 60.0  # [s]
COEFFS = {"a_v": -DT, "a_x": -DT * DT, "b_f": DT, "b_x": DT * DT}
GRAVITY = (0.0, -9.80665, 0.0)  # [m/s²]
REL_TOL = 1e-12


@ti.kernel
def _local_terms(force: ti.template(), x: ti.template(), v: ti.template(), F: ti.template(),
                 jx: ti.template(), jv: ti.template()):
    """Every interaction's (F, ∂F/∂x, ∂F/∂v) (solver form, psd=True) into matrix fields."""
    force.prepare(x)
    for k in range(force.count):
        F[k], jx[k], jv[k] = force.evaluate(k, x, v, True)


_CACHE: dict = {}


def _scene():
    """Model, its external forces and random (x, v) in Taichi fields, built once per process
    (Taichi limits how many fields a process allocates)."""
    if not _CACHE:
        model, _ = facing_panels(4, 0.06, 0.02, offset=(0.0, 0.01), seam_bending=True)
        seam = model.seams.force
        p = seam.params_np()
        p[GAIN] = 7.0
        p[OPEN_DAMPING_RATE] = 15.0
        seam.set_params(p)
        seam.sewn.from_numpy(np.array([OPEN, SEWN, CLOSING, SEWN], dtype=np.int32))
        seam.rest_length.from_numpy(np.full(seam.count, 0.01))
        rng = np.random.default_rng(7)
        x0 = model.initial_positions + rng.normal(scale=3e-3, size=model.initial_positions.shape)
        v0 = rng.normal(scale=0.1, size=x0.shape)
        x, v, f = scratch_fields(model.particle_count)
        x.from_numpy(x0)
        v.from_numpy(v0)
        local = {id(force): tuple(ti.Matrix.field(rows, cols, float, force.count)
                                  for rows, cols in ((force.arity, 3), (3 * force.arity,) * 2,
                                                     (3 * force.arity,) * 2))
                 for force in model.forces}
        _CACHE.update(model=model, external=ExternalForces(model), x=x, v=v, f=f, x0=x0,
                      v0=v0, local=local)
    return _CACHE


def _assemble(scene) -> tuple[np.ndarray, np.ndarray]:
    """The implicit integrator's force assembly (all interactions, then external forces):
    the system as a dense matrix, and its right-hand side."""
    sys = scene["model"].system
    sys.clear()
    for force in scene["model"].forces:
        force.assemble(scene["x"], scene["v"], sys, psd=True, **COEFFS)
    scene["external"].assemble(scene["x"], scene["v"], sys, GRAVITY, a_m=1.0,
                               a_v=COEFFS["a_v"], b_f=COEFFS["b_f"])
    return sys.to_dense(), sys.rhs.to_numpy()


def _numpy_normals(x: np.ndarray, tris: np.ndarray) -> np.ndarray:
    nrm = np.zeros_like(x)
    cross = np.cross(x[tris[:, 1]] - x[tris[:, 0]], x[tris[:, 2]] - x[tris[:, 0]])
    for p in range(3):
        np.add.at(nrm, tris[:, p], cross)
    return nrm / np.linalg.norm(nrm, axis=1, keepdims=True)


def _reference(scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dense matrix, rhs, f): the system and the explicit forces summed in numpy, every
    interaction's blocks added at their particles' rows and columns."""
    model, x0, v0 = scene["model"], scene["x0"], scene["v0"]
    n = model.particle_count
    blocks = np.zeros((n, n, 3, 3))
    rhs = np.zeros((n, 3))
    f = np.zeros((n, 3))
    for force in model.forces:
        fields = scene["local"][id(force)]
        _local_terms(force, scene["x"], scene["v"], *fields)
        F, jx, jv = (field.to_numpy() for field in fields)
        idx, q = force.indices, force.arity
        for p in range(q):
            jxv = np.zeros((force.count, 3))
            for r in range(q):
                bx = jx[:, 3 * p:3 * p + 3, 3 * r:3 * r + 3]
                bv = jv[:, 3 * p:3 * p + 3, 3 * r:3 * r + 3]
                np.add.at(blocks, (idx[:, p], idx[:, r]), COEFFS["a_v"] * bv + COEFFS["a_x"] * bx)
                jxv += np.einsum("kij,kj->ki", bx, v0[idx[:, r]])
            np.add.at(rhs, idx[:, p], COEFFS["b_f"] * F[:, p] + COEFFS["b_x"] * jxv)
            np.add.at(f, idx[:, p], F[:, p])
    # External: gravity, air drag F = −k A (n·v) n, mass on the diagonal.
    nrm = _numpy_normals(x0, model.triangles_np)
    c = model.material.air_drag * model.area_np
    m = model.mass_np
    diag = np.arange(n)
    blocks[diag, diag] += m[:, None, None] * np.eye(3) \
        + COEFFS["a_v"] * (-c[:, None, None] * np.einsum("ki,kj->kij", nrm, nrm))
    drag = -c[:, None] * np.sum(nrm * v0, axis=1, keepdims=True) * nrm
    rhs += COEFFS["b_f"] * (m[:, None] * np.asarray(GRAVITY) + drag)
    return blocks.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n), rhs, f


def test_gather_plan_orders_entries_by_target_then_entry():
    entry, target, ptr = gather_plan(np.array([2, 0, 2, 1, 0, 2]))
    assert target.tolist() == [0, 1, 2]
    assert ptr.tolist() == [0, 2, 3, 6]
    # Target 0 sums entries 1, 4; target 1 entry 3; target 2 entries 0, 2, 5, in that order.
    assert entry.tolist() == [1, 4, 3, 0, 2, 5]


def test_gathered_system_matches_numpy_reference():
    scene = _scene()
    blocks, rhs = _assemble(scene)
    ref_blocks, ref_rhs, _ = _reference(scene)
    kinds = {type(force).__name__ for force in scene["model"].forces}
    assert {"StretchForce", "ShearForce", "BendingForce", "SeamForce",
            "SeamBendingForce"} <= kinds
    assert np.abs(ref_blocks).max() > 0 and np.abs(ref_rhs).max() > 0
    assert np.abs(blocks - ref_blocks).max() <= REL_TOL * np.abs(ref_blocks).max()
    assert np.abs(rhs - ref_rhs).max() <= REL_TOL * np.abs(ref_rhs).max()


def test_explicit_forces_match_numpy_reference():
    scene = _scene()
    f = scene["f"]
    f.fill(0.0)
    for force in scene["model"].forces:
        force.accumulate_forces(scene["x"], scene["v"], f)
    _, _, ref = _reference(scene)
    assert np.abs(ref).max() > 0
    assert np.abs(f.to_numpy() - ref).max() <= REL_TOL * np.abs(ref).max()


def test_assembly_is_bit_identical_on_reassembly():
    """The same bits again, also after an assembly with other coefficients in between (every
    buffer entry is rewritten, nothing is left over from an earlier assembly)."""
    scene = _scene()
    blocks1, rhs1 = _assemble(scene)
    sys = scene["model"].system
    sys.clear()
    for force in scene["model"].forces:
        force.assemble(scene["x"], scene["v"], sys, a_v=1.0, a_x=2.0, b_f=3.0, b_x=4.0,
                       psd=True)
    assert not np.array_equal(sys.to_dense(), blocks1)
    blocks2, rhs2 = _assemble(scene)
    assert np.array_equal(blocks1, blocks2) and np.array_equal(rhs1, rhs2)


def test_vertex_normals_match_numpy():
    scene = _scene()
    scene["external"].compute_normals(scene["x"])
    ref = _numpy_normals(scene["x0"], scene["model"].triangles_np)
    assert np.abs(scene["external"].normals.to_numpy() - ref).max() <= 1e-14
