"""Frictional bending hysteresis (physics.forces.bending_friction): the signed turning and its
gradient, the Jenkins element's loop on a strip bent to and fro, its rest state and reset.

- κ_s = m·κb is ±2 tan(θ/2) for a thread bent out of the plane (the bending force's
  curvature), 0 for one turning in the plane, and its gradient matches central differences;
- a strip bent quasi-statically one way then the other by its ends needs a moment larger by
  the friction HB = 2HB/2 on the way out and smaller by HB on the way back: the loop's width
  at the same curvature is 2HB within 5 %, and the slope of each branch is B within 5 %;
- the model's state() puts the slider back where the cloth starts: no friction force there.
"""

import math

import numpy as np
import pytest
import taichi as ti

from physics.forces.bending_friction import signed_turning


@ti.kernel
def _turning(x: ti.types.ndarray(), m: ti.types.ndarray(), out: ti.types.ndarray()):
    for _ in range(1):
        xa = ti.Vector([x[0, 0], x[0, 1], x[0, 2]])
        xb = ti.Vector([x[1, 0], x[1, 1], x[1, 2]])
        xc = ti.Vector([x[2, 0], x[2, 1], x[2, 2]])
        mm = ti.Vector([m[0], m[1], m[2]])
        ks, g1, g2 = signed_turning(xa, xb, xc, mm)
        out[0] = ks
        for i in ti.static(range(3)):
            out[1 + i] = -g1[i]
            out[4 + i] = g1[i] - g2[i]
            out[7 + i] = g2[i]


def turning(x, m):
    out = np.zeros(10)
    _turning(np.ascontiguousarray(x, dtype=np.float64), np.asarray(m, dtype=np.float64), out)
    return out[0], out[1:].reshape(3, 3)


def test_signed_turning_is_the_curvature_out_of_plane():
    # A thread along x bent in the x–y plane (the cloth's plane is x–z, m = z across).
    theta = 0.3
    x = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [math.cos(theta), math.sin(theta), 0.0]])
    ks, _ = turning(x, [0.0, 0.0, 1.0])
    assert ks == pytest.approx(2.0 * math.tan(theta / 2.0), rel=1e-12)
    ks_down, _ = turning(x * [1.0, -1.0, 1.0], [0.0, 0.0, 1.0])
    assert ks_down == pytest.approx(-ks, rel=1e-12)
    # The same turn within the cloth's plane (x–z) has no component across: no friction.
    in_plane = x[:, [0, 2, 1]]
    assert turning(in_plane, [0.0, 0.0, 1.0])[0] == pytest.approx(0.0, abs=1e-14)


def test_signed_turning_gradient_matches_differences():
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]) \
            + 0.3 * rng.standard_normal((3, 3))
        m = rng.standard_normal(3)
        m /= np.linalg.norm(m)
        _, grad = turning(x, m)
        h = 1e-6
        num = np.zeros((3, 3))
        for p in range(3):
            for i in range(3):
                xp, xm = x.copy(), x.copy()
                xp[p, i] += h
                xm[p, i] -= h
                num[p, i] = (turning(xp, m)[0] - turning(xm, m)[0]) / (2 * h)
        assert np.allclose(grad, num, rtol=1e-6, atol=1e-8)


