"""Crossing guard candidates: one pass of the guard puts back exactly the particles that an
all-pairs numpy search finds crossing a cloth triangle in the step (not one of their own or a
neighbour's), each by the earliest crossing, to d/2 on its side of that triangle's plane.

The guard searches in a frame that moves with the step's mean displacement, each triangle
listed in every cell its swept box overlaps, or binned by centroid where that box spans more
cells ("fast" triangles). Two scenes: two rumpled layers pushed through each other (every
triangle in the per-cell lists), and a small patch plunged through a layer from high above
(its triangles fast: the layer's particle under it finds them by centroid)."""

import numpy as np
import pytest

from physics.builder import ClothBuilder, rectangle_grid
from physics.collision import SelfContact, self_contact
from tests.physics.cloth_fixtures import TEST_MATERIAL
from tests.physics.collision.scenes import crossings

DT = 1.0 / 60.0
N = 9  # particles per side of a layer (spacing 2.5 cm)
SIZE = 0.2  # layer size [m]
GAP = 0.003  # the upper layer starts this far above the lower one [m]
DROP = 0.008  # and ends this far lower [m]
NOISE = 0.002  # rumpling [m]
PATCH = 0.02  # side of the plunged patch [m]
PLUNGE = 0.15  # it moves down this far in the step, about four cells [m]
BELOW = 0.005  # and ends this far under the layer [m]


def _layers():
    """Two rumpled layers; in the step the upper one moves down through the lower one."""
    rng = np.random.default_rng(3)
    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(SIZE, SIZE, N, N)
    x0, x1 = [], []
    for y in (0.0, GAP):
        pos = np.stack([rest[:, 0] + 0.4 * y, np.full(len(rest), y), rest[:, 1]], 1)
        pos = pos + rng.normal(scale=NOISE, size=pos.shape)
        b.add_grid(rest, pos, (N, N))
        x0.append(pos)
        end = pos + rng.normal(scale=0.2 * NOISE, size=pos.shape)
        if y > 0.0:
            end[:, 1] -= DROP
        x1.append(end)
    return b.finalize(), np.concatenate(x0), np.concatenate(x1)


def _plunge():
    """A small 3×3 patch plunged in one step from high above a layer to just under it (its
    swept triangles span more cells than the per-cell lists take); the layer stays put, one
    of its particles under the patch."""
    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(SIZE, SIZE, N, N)
    layer = np.stack([rest[:, 0], np.zeros(len(rest)), rest[:, 1]], 1)
    layer[:, 1] += np.random.default_rng(5).normal(scale=0.1 * NOISE, size=len(rest))
    b.add_grid(rest, layer, (N, N))
    rest = rectangle_grid(PATCH, PATCH, 3, 3)
    centre = layer[(N // 2) * N + N // 2] + [0.003, 0.0, -0.002]
    patch = np.stack([rest[:, 0] - 0.5 * PATCH + centre[0], np.full(9, PLUNGE - BELOW),
                      rest[:, 1] - 0.5 * PATCH + centre[2]], 1)
    b.add_grid(rest, patch, (3, 3))
    x0 = np.concatenate([layer, patch])
    x1 = x0.copy()
    x1[N * N:, 1] -= PLUNGE
    return b.finalize(), x0, x1


@pytest.mark.parametrize("scene", ["layers", "plunge"])
def test_one_pass_puts_back_every_crossing_particle(scene, monkeypatch):
    model, x0, x1 = _layers() if scene == "layers" else _plunge()
    guard = SelfContact(model)
    d = guard.min_distance
    monkeypatch.setattr(self_contact, "GUARD_PASSES", 1)
    state = model.state()
    state.x_prev.from_numpy(x0)
    state.x.from_numpy(x1)
    state.v.fill(0.0)
    guard.after_step(state, DT)
    put_back = guard.stuck.to_numpy() == 1
    x2 = state.x.to_numpy()

    row_ptr = model.system.row_ptr.to_numpy()
    col = model.system.col.to_numpy()
    tris = model.triangles_np

    def own(i, t):  # a triangle sharing an interaction with i is i's neighbourhood
        return bool(np.isin(tris[t], col[row_ptr[i]:row_ptr[i + 1]]).any())

    pi, pt, ptime, ps1 = crossings(x0, x1, tris, eps=1e-6, skip=own)
    want = np.zeros(model.particle_count, bool)
    want[pi] = True
    np.testing.assert_array_equal(put_back, want)
    assert guard.last_stats.crossings == want.sum()
    for i in np.flatnonzero(want):
        k = np.flatnonzero(pi == i)
        k = k[np.argmin(ptime[k])]  # the earliest crossing
        a, b, c = x1[tris[pt[k]]]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        a0, b0, c0 = x0[tris[pt[k]]]
        side = np.sign(np.dot(x0[i] - a0, np.cross(b0 - a0, c0 - a0)))
        np.testing.assert_allclose(x2[i], x1[i] + (side * 0.5 * d - ps1[k]) * n, atol=1e-12)
    np.testing.assert_array_equal(x2[~want], x1[~want])
    if scene == "layers":  # many crossings, every triangle in the per-cell lists
        assert want.sum() >= 40 and guard.fast[None] == 0
    else:  # the patch through the layer, and the layer's particle under it through the
        # patch's (fast) triangles
        assert want[N * N:].all() and want[(N // 2) * N + N // 2]
        assert guard.fast[None] == 8
