"""Every interaction's analytic Jacobians against central finite differences of its forces.

∂F/∂x is checked on the elastic forces (v = 0, so damping forces vanish); ∂F/∂v on the
forces at fixed x (damping is linear in v). Relative error ‖J − J_fd‖_F / ‖J_fd‖_F < 1e-3.
"""

import numpy as np
import pytest

from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth
from tests.physics.finite_differences import assembled_jacobian, central_difference, forces

EPS_X = 1e-7  # [m]
EPS_V = 1e-4  # [m/s]


def _model(seed: int):
    b, _ = flat_cloth(TEST_MATERIAL, 0.04, 4, grain=(0.8, 0.6))
    model = b.finalize()
    rng = np.random.default_rng(seed)
    x0 = model.initial_positions + rng.normal(scale=2e-3, size=model.initial_positions.shape)
    return model, x0


@pytest.mark.parametrize("kind", ["stretch", "shear", "bending"])
@pytest.mark.parametrize("seed", [0, 1])
def test_position_jacobian_matches_finite_differences(kind, seed):
    model, x0 = _model(seed)
    force = getattr(model, kind)
    v0 = np.zeros_like(x0)

    J = assembled_jacobian(model, force, x0, v0, "x")
    J_fd = central_difference(lambda x: forces(force, x, v0), x0, EPS_X)
    err = np.linalg.norm(J - J_fd) / np.linalg.norm(J_fd)
    assert np.linalg.norm(J_fd) > 0
    assert err < 1e-3, f"{kind}: relative error {err:.2e}"


@pytest.mark.parametrize("kind", ["stretch", "shear", "bending"])
def test_velocity_jacobian_matches_finite_differences(kind):
    model, x0 = _model(3)
    force = getattr(model, kind)
    v0 = np.random.default_rng(4).normal(scale=0.1, size=x0.shape)

    J = assembled_jacobian(model, force, x0, v0, "v")
    J_fd = central_difference(lambda v: forces(force, x0, v), v0, EPS_V)
    err = np.linalg.norm(J - J_fd) / np.linalg.norm(J_fd)
    assert np.linalg.norm(J_fd) > 0
    assert err < 1e-3, f"{kind}: relative error {err:.2e}"


def test_elastic_forces_vanish_at_rest_and_sum_to_zero():
    """No force in the flat rest state; internal forces are momentum-conserving."""
    model, x0 = _model(5)
    for kind in ("stretch", "shear", "bending"):
        force = getattr(model, kind)
        rest = forces(force, model.initial_positions, np.zeros_like(x0))
        assert np.abs(rest).max() < 1e-9
        f = forces(force, x0, np.zeros_like(x0)).reshape(-1, 3)
        assert np.abs(f.sum(axis=0)).max() < 1e-9 * max(1.0, np.abs(f).max())


def _curvature_binormal(x: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """κ = 2 e1 × e2 / (|e1||e2| + e1·e2) of every thread triple (a, b, c) [1/m] (numpy)."""
    e1 = x[idx[:, 1]] - x[idx[:, 0]]
    e2 = x[idx[:, 2]] - x[idx[:, 1]]
    den = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) + np.sum(e1 * e2, axis=1)
    return 2.0 * np.cross(e1, e2) / den[:, None]


@pytest.mark.parametrize("seed", [0, 1])
def test_bending_solver_form_is_gauss_newton_of_the_curvature(seed):
    """The bending's solver-form ∂F/∂x (what the implicit step assembles) is −Σ k JᵀJ, J the
    finite-difference Jacobian of the curvature binormal κ of each triple (E = ½ k |κ|²):
    negative semi-definite; where the threads are straight it is the exact Jacobian of the
    forces; ∂F/∂v is the exact one."""
    model, x0 = _model(seed)
    force = model.bending
    idx = force.indices
    stiff = force.stiffness.to_numpy()[:len(idx)]
    n3 = x0.size
    ref = np.zeros((n3, n3))
    for k in range(len(idx)):
        cols = (3 * idx[k][:, None] + np.arange(3)).ravel()  # the triple's 9 coordinates
        jac = np.zeros((3, 9))
        for m, col in enumerate(cols):
            step = np.zeros(n3)
            step[col] = EPS_X
            plus = _curvature_binormal((x0.ravel() + step).reshape(-1, 3), idx[k:k + 1])
            minus = _curvature_binormal((x0.ravel() - step).reshape(-1, 3), idx[k:k + 1])
            jac[:, m] = (plus - minus)[0] / (2 * EPS_X)
        ref[np.ix_(cols, cols)] -= stiff[k] * jac.T @ jac
    v0 = np.zeros_like(x0)
    J = assembled_jacobian(model, force, x0, v0, "x", psd=True)
    assert np.linalg.norm(J - ref) <= 1e-5 * np.linalg.norm(ref)
    assert np.linalg.eigvalsh(0.5 * (J + J.T)).max() <= 1e-9 * np.abs(J).max()
    flat = model.initial_positions
    J_flat = assembled_jacobian(model, force, flat, v0, "x", psd=True)
    J_fd = central_difference(lambda x: forces(force, x, v0), flat, EPS_X)
    assert np.linalg.norm(J_flat - J_fd) <= 1e-4 * np.linalg.norm(J_fd)
    v1 = np.random.default_rng(seed).normal(scale=0.1, size=x0.shape)
    Jv = assembled_jacobian(model, force, x0, v1, "v", psd=True)
    Jv_exact = assembled_jacobian(model, force, x0, v1, "v")
    assert np.abs(Jv - Jv_exact).max() <= 1e-12 * np.abs(Jv_exact).max()
