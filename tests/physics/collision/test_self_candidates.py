"""Self-repulsion candidates: the cut cell ranges (x ± d for pairs, x ± (d + reach) for
triangles) find every particle pair and, for each particle, the nearest triangle that an
all-pairs numpy search finds, in two rumpled layers closer than the repulsion distance: the
same neighbour lists, contact flags and forces F = Σ k (d − r) u (at rest, no damping).
Also with one particle of the lower layer pulled far along it, so that its triangles span
more cells than the per-cell lists take (the list of large triangles)."""

import numpy as np
import pytest

from physics.builder import ClothBuilder, rectangle_grid
from physics.collision import SelfContact
from physics.collision.geometry import closest_point_triangle_naive
from tests.physics.cloth_fixtures import TEST_MATERIAL

SIZE, N = 0.2, 9  # layer size [m], particles per side (spacing 2.5 cm, d = 6.25 mm)
GAP = 0.003  # the upper layer lies this far above the lower one [m]
SHIFT = 0.004  # and this far sideways (pairs at about 5 mm, under d) [m]
NOISE = 0.002  # rumpling of both layers [m]
DT = 1.0 / 60.0
K = 50.0  # repulsion stiffness [N/m]
PULL = 0.1  # the pulled particle moves this far along x, four spacings [m]


def _rumpled_layers(pulled: bool = False):
    rng = np.random.default_rng(7)
    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(SIZE, SIZE, N, N)
    for y, shift in ((0.0, 0.0), (GAP, SHIFT)):
        pos = np.stack([rest[:, 0] + shift, np.full(len(rest), y), rest[:, 1]], 1)
        pos = pos + rng.normal(scale=NOISE, size=pos.shape)
        if pulled and y == 0.0:
            pos[(N // 2) * N + N // 2, 0] += PULL
        b.add_grid(rest, pos, (N, N))
    return b.finalize()


def _coupled(model):
    row_ptr = model.system.row_ptr.to_numpy()
    col = model.system.col.to_numpy()
    return [set(col[row_ptr[i]:row_ptr[i + 1]]) for i in range(model.particle_count)]


@pytest.mark.parametrize("pulled", [False, True], ids=["rumpled", "pulled"])
def test_candidates_match_an_all_pairs_search(pulled):
    model = _rumpled_layers(pulled)
    rep = SelfContact(model, stiffness=K, damping=0.0)
    d = rep.min_distance
    state = model.state()
    x = model.initial_positions
    state.f.fill(0.0)
    rep.accumulate_forces(state, state.f, DT)
    force = state.f.to_numpy()
    counts = rep.nbr_count.to_numpy()
    nbr = rep.nbr.to_numpy()
    contact = rep.tri_contact.to_numpy()
    coupled = _coupled(model)
    tris = model.triangles_np
    pairs = tri_hits = pulled_hits = 0
    centre = (N // 2) * N + N // 2  # the pulled particle (the lower layer is built first)
    for i in range(model.particle_count):
        r = np.linalg.norm(x - x[i], axis=1)
        want = {j for j in np.nonzero((r < d) & (r > 1e-12))[0] if j not in coupled[i]}
        assert set(nbr[i, :counts[i]]) == want, i
        pairs += len(want)
        want_f = sum((K * (d - r[j]) * (x[i] - x[j]) / r[j] for j in want), np.zeros(3))
        lo = x[tris].min(axis=1) - d
        hi = x[tris].max(axis=1) + d
        near = np.all((x[i] >= lo) & (x[i] <= hi), axis=1)
        best, best_cp = d, None
        for t in np.nonzero(near)[0]:
            if any(j == i or j in coupled[i] for j in tris[t]):
                continue
            cp = closest_point_triangle_naive(x[i], *x[tris[t]])
            dist = np.linalg.norm(x[i] - cp)
            if 1e-12 < dist < best:
                best, best_cp, best_t = dist, cp, t
        assert bool(contact[i]) == (best_cp is not None), i
        if best_cp is not None:
            want_f += K * (d - best) * (x[i] - best_cp) / best
            tri_hits += 1
            pulled_hits += int(centre in tris[best_t])
        np.testing.assert_allclose(force[i], want_f, rtol=1e-9, atol=1e-12 * K * d)
    # The scene does test something: many pairs and point–triangle contacts.
    assert pairs >= 20 and tri_hits >= 40
    assert rep.pair_count == pairs
    # Pulled: its triangles span more cells than the per-cell lists take, and some particles
    # have one of them as their nearest triangle (found through the list of large ones).
    assert (rep.large_triangles > 0) == pulled
    assert pulled_hits > 0 or not pulled
