"""Sewing around a body: lifted attraction targets (physics.seam_lift) and zipped pairs
(physics.sewing, the *closing* state) — Jacobians against finite differences and the motions
they must produce."""

import numpy as np
import trimesh

from physics.builder import ClothBuilder, rectangle_grid
from physics.collision import make_colliders
from physics.control import Control
from physics.forces.seam import CLOSING, GAIN, OPEN, OPEN_DAMPING_RATE, SEWN
from physics.integrators import make_integrator
from physics.seam_lift import SeamLift
from tests.physics.cloth_fixtures import TEST_MATERIAL
from tests.physics.finite_differences import assembled_jacobian, central_difference, forces
from tests.physics.test_sewing import EPS_V, EPS_X, facing_panels

_MODELS: dict = {}


def _model():
    """Facing panels: pairs 0 and 2 closing (rest lengths set), 1 and 3 open with lifts."""
    if "m" not in _MODELS:
        model, _ = facing_panels(4, 0.06, 0.02, offset=(0.0, 0.01), tolerance=4e-3)
        f = model.seams.force
        p = f.params_np()
        p[GAIN] = 7.0
        p[OPEN_DAMPING_RATE] = 15.0
        f.set_params(p)
        f.sewn.from_numpy(np.array([CLOSING, OPEN, CLOSING, OPEN], dtype=np.int32))
        f.rest_length.from_numpy(np.array([0.012, 0.0, 0.03, 0.0]))  # stretched, compressed
        f.lift.from_numpy(np.array([[0, 0, 0], [0.0, 0.01, 0.006], [0, 0, 0],
                                    [0.003, -0.002, 0.0]]))
        rng = np.random.default_rng(3)
        x0 = model.initial_positions + rng.normal(scale=3e-3, size=model.initial_positions.shape)
        _MODELS["m"] = (model, x0)
    return _MODELS["m"]


def test_lifted_and_closing_pairs_jacobians_match_finite_differences():
    model, x0 = _model()
    force = model.seams.force
    v0 = np.random.default_rng(4).normal(scale=0.1, size=x0.shape)
    J = assembled_jacobian(model, force, x0, v0, "x")
    J_fd = central_difference(lambda x: forces(force, x, v0), x0, EPS_X)
    assert np.linalg.norm(J - J_fd) / np.linalg.norm(J_fd) < 1e-3
    Jv = assembled_jacobian(model, force, x0, v0, "v")
    Jv_fd = central_difference(lambda v: forces(force, x0, v), v0, EPS_V)
    assert np.linalg.norm(Jv - Jv_fd) / np.linalg.norm(Jv_fd) < 1e-3
    # The solver's form stays symmetric negative semi-definite.
    Jp = assembled_jacobian(model, force, x0, v0, "x", psd=True)
    assert np.abs(Jp - Jp.T).max() < 1e-12 * np.abs(Jp).max()
    eig = np.linalg.eigvalsh(0.5 * (Jp + Jp.T))
    assert eig.max() < 1e-9 * np.abs(eig).max()


def test_lifted_attraction_pulls_both_toward_the_lifted_target():
    model, x0 = _model()
    f = forces(model.seams.force, x0, np.zeros_like(x0)).reshape(-1, 3)
    a, b = model.seams.force.indices[1]
    target = 0.5 * (x0[a] + x0[b]) + np.array([0.0, 0.01, 0.006])
    for i in (a, b):
        d = target - x0[i]
        assert np.dot(f[i], d) / (np.linalg.norm(f[i]) * np.linalg.norm(d)) > 0.999
        # the damping is velocity-only and v = 0: |F| = g m (far outside the smoothing length)
        m = model.mass_np[i]
        assert np.linalg.norm(f[i]) > 0.99 * 7.0 * m


def _without_attraction(model):
    """(seams, state, control, integrator) of ``model``, no gravity, every pair open and not
    attracted, the seams updated once."""
    seams = model.seams
    state, control = model.state(), Control()
    control.set_gravity(False)
    seams.reset()
    seams.enable_attraction(False)
    integ = make_integrator("implicit", model)
    seams.update(state)
    return seams, state, control, integ


def test_zipped_pairs_are_pulled_shut_at_the_closing_speed():
    """Panels 3 cm apart, no attraction: zipped, they close as the rest length shrinks
    (3 cm at 0.1 m/s: about 0.3 s) and are sewn."""
    model, _ = facing_panels(3, 0.04, 0.03, tolerance=3e-3)
    seams, state, control, integ = _without_attraction(model)
    assert seams.start_closing(state, 0.1) == seams.pair_count
    gaps = []
    for _ in range(30):  # 0.5 s
        integ.step(state, control, 1.0 / 60.0)
        gaps.append(seams.update(state)[1])
    assert np.all(seams.force.sewn.to_numpy()[:seams.pair_count] == SEWN)
    i_half = 9  # 0.15 s: rest length 1.5 cm, the gap must have followed it down
    assert 0.005 < gaps[i_half] < 0.025
    assert gaps[-1] < 1e-3


def test_zipping_one_seam_leaves_the_others_to_the_attraction():
    """Facing panels 3 cm apart with two seams (their x = 0 and x = size edges): zipping
    seam 1 alone switches its pairs only; with no attraction those close and are sewn at the
    closing speed while seam 0's pairs stay open where they were."""
    n, size, gap = 3, 0.04, 0.03
    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(size, size, n, n)
    z = np.zeros((n * n, 1))
    oa = b.add_grid(rest, np.hstack([rest, z]), (n, n))
    ob = b.add_grid(rest, np.hstack([rest, z + gap]), (n, n))
    left, right = np.arange(n) * n, np.arange(n) * n + (n - 1)
    b.add_seam("left", oa + left, ob + left)
    b.add_seam("right", oa + right, ob + right)
    model = b.finalize(sewing_tolerance=3e-3)
    seams, state, control, integ = _without_attraction(model)
    assert seams.start_closing(state, 0.1, [1]) == n
    for _ in range(30):  # 0.5 s: 3 cm at 0.1 m/s takes 0.3 s
        integ.step(state, control, 1.0 / 60.0)
        seams.update(state)
    sewn = seams.force.sewn.to_numpy()[:seams.pair_count]
    assert np.all(sewn[seams.seam_of_np == 1] == SEWN)
    assert np.all(sewn[seams.seam_of_np == 0] == OPEN)
    assert list(seams.open_counts()) == [n, 0]
    assert seams.open_seams() == ["left"]


def test_seam_lift_moves_targets_out_of_the_body():
    """A sphere between the two panels: every pair's midpoint is inside it, so every target is
    lifted to the sphere's surface + clearance, along the ray from the centre."""
    model, _ = facing_panels(3, 0.04, 0.10)
    centre = model.initial_positions.mean(axis=0)
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.045)
    sphere.apply_translation(centre)
    body = make_colliders(model, [{"kind": "body", "vertices": sphere.vertices,
                                   "faces": sphere.faces}])[0]
    lift = SeamLift(model.seams, body, clearance=0.01)
    state = model.state()
    model.seams.reset()
    assert lift.update(state) == model.seams.pair_count
    x = model.initial_positions
    pairs = model.seams.force.indices
    target = 0.5 * (x[pairs[:, 0]] + x[pairs[:, 1]]) + model.seams.force.lift.to_numpy()[:3]
    r = np.linalg.norm(target - centre, axis=1)
    assert np.allclose(r, 0.045 + 0.01, atol=2e-3)  # the icosphere is within 1 mm of round
    # A sewn pair is never lifted.
    model.seams.force.sewn.from_numpy(np.array([SEWN, OPEN, OPEN], dtype=np.int32))
    assert lift.update(state) == 2
    assert np.all(model.seams.force.lift.to_numpy()[0] == 0)
