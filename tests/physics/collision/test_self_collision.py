"""Self-collision: half of a cloth strip lying on the floor is folded over the other half;
no particle crosses a cloth triangle in any step (numpy reference count, all pairs)."""

import numpy as np

from physics.builder import ClothBuilder, rectangle_grid
from tests.physics.cloth_fixtures import TEST_MATERIAL
from tests.physics.collision.scenes import cloth_crossings, simulate

WIDTH, LENGTH = 0.3, 0.6
COLS, ROWS = 8, 16
SPIN = 4.0  # initial angular velocity of the upright half about the fold line [rad/s]

def _l_shaped_strip():
    thk = TEST_MATERIAL.thickness
    rest = rectangle_grid(WIDTH, LENGTH, ROWS, COLS)
    u, w = rest[:, 0], rest[:, 1]
    half = LENGTH / 2
    up = w > half
    pos = np.stack([u, np.where(up, thk + 0.02 + (w - half), thk), np.where(up, half, w)], 1)
    vel = np.zeros_like(pos)
    vel[up, 2] = -SPIN * (pos[up, 1] - thk)
    b = ClothBuilder(TEST_MATERIAL)
    b.add_grid(rest, pos, (ROWS, COLS))
    return b.finalize(), vel

def test_fold_onto_itself_without_crossing():
    model, vel = _l_shaped_strip()
    tris = model.triangles_np
    crossings = []
    guard_fixes = []

    def each(k, state, colliders):
        crossings.append(cloth_crossings(state.x_prev.to_numpy(), state.x.to_numpy(), tris))
        guard_fixes.append(colliders[0].last_stats.crossings)

    def run():
        state = model.state()
        state.v.from_numpy(vel)
        return state

    specs = [{"kind": "self"}, {"kind": "plane", "point": (0, 0, 0), "normal": (0, 1, 0)}]
    state, colliders = simulate(model, specs, steps=60, dt=1 / 60, each=each,
                                initial_velocity=vel)
    x = state.x.to_numpy()
    tip = x[(ROWS - 1) * COLS:, 2]
    # Folded: the free end came down over the flat half and both layers lie on the floor.
    assert np.all(tip < LENGTH / 2 - 0.05)
    assert x[:, 1].max() < 0.1
    assert sum(crossings) == 0


def test_guard_puts_a_crossing_particle_back():
    """Two panels; the upper one is moved through the lower one in a single step."""
    import taichi as ti  # noqa: F401  (fields below)

    from physics.collision import SelfContact

    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(0.2, 0.2, 5, 5)
    b.add_grid(rest, np.stack([rest[:, 0], np.zeros(25), rest[:, 1]], 1), (5, 5))
    small = rectangle_grid(0.05, 0.05, 2, 2) + [0.062, 0.071]  # off the big grid's diagonals
    b.add_grid(small, np.stack([small[:, 0], np.full(4, 0.01), small[:, 1]], 1), (2, 2))
    model = b.finalize()
    state = model.state()
    x0 = model.initial_positions.copy()
    x1 = x0.copy()
    x1[25:, 1] = -0.01  # the small panel passed through the big one
    state.x_prev.from_numpy(x0)
    state.x.from_numpy(x1)
    assert cloth_crossings(x0, x1, model.triangles_np) >= 4
    guard = SelfContact(model, min_distance=0.004)
    guard.after_step(state, 1 / 60)
    x2 = state.x.to_numpy()
    assert guard.last_stats.crossings >= 4
    assert cloth_crossings(x0, x2, model.triangles_np) == 0
    assert np.all(x2[25:, 1] > 0.0)  # the small panel is back above the big one


def test_guard_lets_a_tangled_particle_through_after_it_holds_it_for_a_while():
    """A particle pushed through the same triangle step after step (what a tangle's elastic
    pull does) is put back GUARD_RELEASE_STEPS times in a row, then let through once; a
    particle the guard holds only now and then is never let through."""
    from physics.collision import SelfContact
    from physics.collision.self_contact import GUARD_RELEASE_STEPS

    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(0.2, 0.2, 5, 5)
    b.add_grid(rest, np.stack([rest[:, 0], np.zeros(25), rest[:, 1]], 1), (5, 5))
    small = rectangle_grid(0.05, 0.05, 2, 2) + [0.062, 0.071]
    b.add_grid(small, np.stack([small[:, 0], np.full(4, 0.01), small[:, 1]], 1), (2, 2))
    model = b.finalize()
    state = model.state()
    x0 = model.initial_positions.copy()
    guard = SelfContact(model, min_distance=0.004)

    def push_through() -> float:
        x1 = x0.copy()
        x1[25:, 1] = -0.01
        state.x_prev.from_numpy(x0)
        state.x.from_numpy(x1)
        guard.after_step(state, 1 / 60)
        return float(state.x.to_numpy()[25:, 1].min())

    held = [push_through() > 0.0 for _ in range(GUARD_RELEASE_STEPS)]
    assert all(held)  # put back every time so far
    assert push_through() < 0.0  # let through once
    assert push_through() > 0.0  # and guarded again from then on
    for _ in range(3 * GUARD_RELEASE_STEPS):  # held every other step: never let through
        state.x_prev.from_numpy(x0)
        state.x.from_numpy(x0)
        guard.after_step(state, 1 / 60)
        assert push_through() > 0.0
