"""Warp/weft strain from the flat pattern and the deformed shape (app.strain)."""

import numpy as np
import pytest

from app.strain import ThreadLayout, particle_strain, strain_summary, triangle_strain


def _grid(n=5, size=0.2):
    u = np.linspace(0, size, n)
    rest = np.array([(a, b) for b in u for a in u])
    tris = []
    for r in range(n - 1):
        for c in range(n - 1):
            k = r * n + c
            tris += [(k, k + 1, k + n + 1), (k, k + n + 1, k + n)]
    return rest, np.array(tris)


def test_stretch_along_the_grain_is_warp_strain():
    rest, tris = _grid()
    grain = np.tile([1.0, 0.0], (len(tris), 1))
    x = np.column_stack([1.1 * rest[:, 0], rest[:, 1], np.zeros(len(rest))])
    warp, weft, area = triangle_strain(rest, x, tris, grain)
    assert np.allclose(warp, 0.1) and np.allclose(weft, 0.0)
    assert np.isclose(area.sum(), 0.04)
    # The same stretch seen with the grain turned 90 degrees is weft strain.
    warp2, weft2, _ = triangle_strain(rest, x, tris, np.tile([0.0, 1.0], (len(tris), 1)))
    assert np.allclose(warp2, 0.0) and np.allclose(weft2, 0.1)


def test_rigid_motion_and_bending_give_no_strain():
    rest, tris = _grid()
    grain = np.tile([np.cos(0.3), np.sin(0.3)], (len(tris), 1))
    a = 0.7
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    x = np.column_stack([rest, np.zeros(len(rest))]) @ rot.T + [0.3, 1.0, -0.2]
    s = strain_summary(rest, x, tris, grain)
    assert max(abs(v) for v in s.values()) < 1e-12
    # Rolled onto a cylinder of radius R (isometric): cells stay close to unstrained.
    R = 0.1
    x = np.column_stack([R * np.sin(rest[:, 0] / R), rest[:, 1], R * np.cos(rest[:, 0] / R)])
    pw, pf = particle_strain(rest, x, tris, grain)
    chord = 2 * R * np.sin(0.05 / (2 * R)) / 0.05 - 1  # straight cells on the arc
    assert np.all(pw >= chord - 1e-9) and np.all(pw <= 1e-9)
    assert np.all(pf >= chord - 1e-9) and np.all(pf <= 1e-9)


def _cloth(n=5, size=0.04):
    from physics.builder import ClothBuilder, rectangle_grid
    from tests.physics.cloth_fixtures import TEST_MATERIAL

    b = ClothBuilder(TEST_MATERIAL)
    rest = rectangle_grid(size, size, n, n)
    b.add_grid(rest, np.stack([rest[:, 0], np.zeros(len(rest)), rest[:, 1]], axis=1), (n, n))
    model = b.finalize()
    return model, ThreadLayout.from_model(model)


def test_threads_stretched_along_the_warp_carry_the_strain():
    model, threads = _cloth()
    x = model.initial_positions.copy()
    x[:, 0] *= 1.1  # the warp (x) threads 10 % longer, the weft ones as they were
    s = threads.summary(x)
    assert s["warp_max"] == pytest.approx(0.1) and s["warp_mean"] == pytest.approx(0.1)
    assert abs(s["weft_max"]) < 1e-12 and abs(s["weft_mean"]) < 1e-12
    assert s["shear_max_deg"] < 1e-6 and s["crossings_past_45_deg"] == 0


def test_sheared_threads_are_not_stretched():
    # Turning the weft lines through 50°: every crossing's angle changes by 50°, no thread
    # changes its length.
    from tests.physics.cloth_fixtures import stretched_and_sheared

    model, threads = _cloth()
    a = np.radians(50.0)
    x = stretched_and_sheared(model.initial_positions, 0.0, a)
    assert np.abs(threads.strain(x)).max() < 1e-12
    np.testing.assert_allclose(np.abs(threads.shear(x)), a, rtol=1e-9)
    s = threads.summary(x)
    assert s["shear_max_deg"] == pytest.approx(50.0)
    assert s["crossings_past_45_deg"] == len(threads.triples)


def test_threads_past_the_emt_name_their_panel():
    from tests.physics.cloth_fixtures import TEST_MATERIAL

    model, threads = _cloth()
    x = model.initial_positions.copy()
    emt = (TEST_MATERIAL.tensile_warp[1], TEST_MATERIAL.tensile_weft[1])
    panel_of = np.zeros(len(x), int)
    assert threads.overloaded(x, emt, panel_of, ["front"]) == []
    x[:, 0] *= 1.0 + 1.5 * emt[0]  # warp threads at 1.5 × EMT
    lines = threads.overloaded(x, emt, panel_of, ["front"])
    assert len(lines) == 1 and lines[0].startswith("panel front: 20 thread segments")
    assert f"up to {150 * emt[0]:.1f} % along the warp" in lines[0]
