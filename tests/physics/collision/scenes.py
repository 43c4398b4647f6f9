"""Small scenes and independent (numpy) checks for the collision tests."""

import numpy as np

from physics.builder import ClothBuilder, rectangle_grid
from physics.collision import attach_colliders, make_colliders
from physics.control import Control
from physics.integrators import make_integrator
from physics.state import FIXED, FREE
from tests.physics.cloth_fixtures import TEST_MATERIAL


def panel(n: int, size: float, origin, u_axis, v_axis, material=TEST_MATERIAL):
    """An n×n square panel spanning ``size`` along two unit axes from ``origin``."""
    b = ClothBuilder(material)
    rest = rectangle_grid(size, size, n, n)
    pos = (np.asarray(origin, float) + rest[:, :1] * np.asarray(u_axis, float)
           + rest[:, 1:] * np.asarray(v_axis, float))
    b.add_grid(rest, pos, (n, n))
    return b


_PANELS: dict[tuple, object] = {}


def shared_panel(n: int, size: float):
    """A cached n×n square panel model (flat in x, z at the origin) for tests that place it
    themselves (``simulate(positions=...)``) [m]."""
    if (n, size) not in _PANELS:
        _PANELS[(n, size)] = panel(n, size, (0, 0, 0), (1, 0, 0), (0, 0, 1)).finalize()
    return _PANELS[(n, size)]


_RIGS: dict[tuple, tuple] = {}


def _rig(model, integrator: str):
    """One integrator and one state per model and kind: Taichi compiles kernels per field
    and per object, so tests that reuse a model reuse these instead of recompiling."""
    key = (id(model), integrator)
    if key not in _RIGS:
        _RIGS[key] = (model, make_integrator(integrator, model), model.state())
    return _RIGS[key][1:]


def simulate(model, specs, *, steps: int, dt: float, positions=None, velocity=None,
             initial_velocity=None, gravity=True, integrator="implicit", each=None):
    """Run ``steps`` steps with colliders from ``specs``; ``each(k, state, colliders)``.

    positions : (n, 3) initial positions [m] (default the model's);
    velocity : (3,) uniform initial velocity; initial_velocity : (n, 3) per particle [m/s]
    """
    integ, state = _rig(model, integrator)
    x = model.initial_positions if positions is None else np.asarray(positions, float)
    v = np.zeros_like(x)
    if velocity is not None:
        v[:] = np.asarray(velocity, float)
    if initial_velocity is not None:
        v = np.asarray(initial_velocity, float)
    state.x.from_numpy(x)
    state.x_prev.from_numpy(x)
    state.v.from_numpy(v)
    state.dv.fill(0.0)
    state.cons_kind.from_numpy(np.where(model.pinned_np, FIXED, FREE).astype(np.int32))
    state.cons_normal.fill(0.0)
    state.time = 0.0
    integ.colliders.clear()
    integ.implicit_terms.clear()
    colliders = make_colliders(model, specs)
    attach_colliders(integ, colliders)
    control = Control()
    if not gravity:
        control.set_gravity(False)
    for k in range(steps):
        rep = integ.step(state, control, dt)
        assert rep.status in ("ok", "cg-not-converged"), rep
        if each is not None:
            each(k, state, colliders)
    return state, colliders


def segment_mesh_hits(p, q, vertices, faces) -> np.ndarray:
    """(k,) number of mesh triangles each segment p[i]→q[i] crosses (vectorised Möller–Trumbore,
    numpy reference)."""
    tri = np.asarray(vertices, float)[np.asarray(faces)]
    a, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    out = np.zeros(len(p), dtype=int)
    for i, (pi, qi) in enumerate(zip(p, q, strict=True)):
        d = qi - pi
        pv = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, pv)
        ok = np.abs(det) > 1e-18
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = pi - a
        u = np.einsum("ij,ij->i", s, pv) * inv
        qv = np.cross(s, e1)
        v = (qv @ d) * inv
        t = np.einsum("ij,ij->i", e2, qv) * inv
        out[i] = int(np.sum(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)))
    return out


def crossings(x0, x1, triangles, *, eps: float = 0.0, skip=None):
    """Particle–triangle crossings of one step (numpy reference, all pairs): the particle's
    signed distance to the triangle's plane (unit normals at the start and at the end of the
    step) changes sign and, at the linearly interpolated time of the sign change, the
    particle lies inside the interpolated triangle (barycentric slack ``eps``). A triangle
    with the particle as a corner never counts, nor one where ``skip(i, t)`` is true.

    Returns (particle, triangle, time in [0, 1], s1) arrays, s1 the particle's signed distance
    to the triangle's plane at the end of the step [m]."""
    tri = np.asarray(triangles)
    a0, b0, c0 = (x0[tri[:, k]] for k in range(3))
    a1, b1, c1 = (x1[tri[:, k]] for k in range(3))
    n0 = np.cross(b0 - a0, c0 - a0)
    n1 = np.cross(b1 - a1, c1 - a1)
    n0 /= np.linalg.norm(n0, axis=1, keepdims=True)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    out = []
    for i in range(len(x0)):
        keep = ~np.any(tri == i, axis=1)
        s0 = np.einsum("ij,ij->i", x0[i] - a0, n0)
        s1 = np.einsum("ij,ij->i", x1[i] - a1, n1)
        cand = np.flatnonzero(keep & (s0 * s1 < 0))
        if not len(cand):
            continue
        t = (s0[cand] / (s0[cand] - s1[cand]))[:, None]
        p = x0[i] + t * (x1[i] - x0[i])
        at = a0[cand] + t * (a1[cand] - a0[cand])
        bt = b0[cand] + t * (b1[cand] - b0[cand])
        ct = c0[cand] + t * (c1[cand] - c0[cand])
        e1, e2, w = bt - at, ct - at, p - at
        nn = np.cross(e1, e2)
        den = np.maximum(np.einsum("ij,ij->i", nn, nn), 1e-300)
        v = np.einsum("ij,ij->i", np.cross(e1, w), nn) / den
        u = np.einsum("ij,ij->i", np.cross(w, e2), nn) / den
        inside = (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps)
        for k in np.flatnonzero(inside):
            if skip is None or not skip(i, int(cand[k])):
                out.append((i, int(cand[k]), float(t[k, 0]), float(s1[cand[k]])))
    table = np.array(out, dtype=float).reshape(-1, 4)
    return table[:, 0].astype(int), table[:, 1].astype(int), table[:, 2], table[:, 3]


def cloth_crossings(x0, x1, triangles) -> int:
    """How many particle–triangle crossings the step from x0 to x1 has (:func:`crossings`)."""
    return len(crossings(x0, x1, triangles)[0])
