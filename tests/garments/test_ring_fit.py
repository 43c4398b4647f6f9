"""The fit diagnostic of imported patterns (garments.fit_import.ring_girth_fit): a closed
ring of panels compared with the body's girth at every level it covers, on synthetic bodies
whose girth is known (cylinders) and rings of known circumference. Fast: no simulation."""

import numpy as np
import pytest

from garments.fit_import import leg_girths, ring_fit_line, ring_girth_fit
from garments.landmarks import hull_perimeter

HEIGHTS = np.arange(0.30, 1.40, 0.02)


def _circle(r: float, cx: float = 0.0, n: int = 256) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(t), r * np.sin(t)], axis=1)


def _rect(w: float, y0: float, y1: float) -> np.ndarray:
    """Closed outline (x, world y) [m] of a w wide panel from y0 to y1."""
    return np.array([[0, y0], [w, y0], [w, y1], [0, y1], [0, y0]], float)


def _cylinder_girths(r: float) -> np.ndarray:
    return np.array([hull_perimeter(_circle(r)) for _ in HEIGHTS])


def test_ring_shorter_than_a_cylinder_needs_the_stretch_of_the_difference():
    """Two 45 cm panels sewn into a 90 cm ring round a 15 cm radius cylinder (girth
    2π·0.15 = 94.25 cm): 4.72 % short at every level from its hem up to 3 cm below the
    armpit."""
    girth = 2.0 * np.pi * 0.15
    fit = ring_girth_fit([_rect(0.45, 0.60, 1.10)] * 2, HEIGHTS, _cylinder_girths(0.15),
                         armpit=1.00)
    assert fit["shortfall"] == pytest.approx(girth / 0.90 - 1.0, abs=1e-4)
    assert fit["least"] == pytest.approx(fit["shortfall"], abs=1e-9)
    lo, hi = fit["y_range"]
    assert lo == pytest.approx(0.61, abs=1e-9) and 0.96 <= hi < 0.97
    assert not fit["leg"]
    line = ring_fit_line(["back", "front"], {**fit, "level": "the hip"})
    assert line.startswith("ring back+front is 4.7 % shorter than the body at the hip (y = ")
    assert "the fabric must stretch that much" in line


def test_loose_ring_has_no_shortfall():
    fit = ring_girth_fit([_rect(0.50, 0.60, 1.10)] * 2, HEIGHTS, _cylinder_girths(0.15),
                         armpit=1.40)
    assert fit["shortfall"] == pytest.approx(2.0 * np.pi * 0.15 / 1.0 - 1.0, abs=1e-4)
    assert fit["shortfall"] < 0


def test_ring_is_compared_only_where_its_seams_close_it():
    """A skirt ring whose second side seam stops at 0.80 m (a slit above) is closed, and so
    compared with the body, only below it; a cone-shaped body makes the level matter: the
    narrower panels' shortfall is largest at the top of the closed part."""
    girths = 2.0 * np.pi * (0.10 + 0.05 * (HEIGHTS - 0.30))  # widening upwards
    rings = [_rect(0.35, 0.60, 1.10)] * 2
    closed = ((0.60, 1.10), (0.60, 1.10))
    slit = ((0.60, 0.80), (0.60, 0.80))
    fit = ring_girth_fit(rings, HEIGHTS, girths, 1.40, spans=[closed, slit])
    assert fit["y_range"][1] < 0.80
    y = fit["y"]
    assert y == fit["y_range"][1]
    assert fit["shortfall"] == pytest.approx(np.interp(y, HEIGHTS, girths) / 0.70 - 1.0,
                                             abs=1e-9)
    assert ring_girth_fit(rings, HEIGHTS, girths, 1.40, spans=[slit]) is None  # 1 of 2 seams


def test_trouser_ring_is_compared_per_leg_below_the_crotch():
    """Trousers round a 20 cm radius torso above the 0.80 m crotch and two 8 cm radius legs
    below it: four panels, 24 cm wide on the legs (48 cm per leg round a 50.27 cm leg: 4.72 %
    short) and 35 cm above (140 cm round a 125.7 cm torso: loose). The shortfall is the legs',
    not that of both legs' common hull."""
    crotch = 0.80
    loops = [np.vstack([_circle(0.08, -0.1), _circle(0.08, 0.1)]) if y < crotch
             else _circle(0.20) for y in HEIGHTS]
    girths = [hull_perimeter(lp) for lp in loops]
    legs = leg_girths((list(HEIGHTS), loops, 1.3), 0.0, crotch)
    assert legs[1][1][0] == pytest.approx(2.0 * np.pi * 0.08, rel=1e-3)
    panel = np.array([[0, 0.3], [0.24, 0.3], [0.24, 0.8], [0.35, 0.8], [0.35, 1.1], [0, 1.1],
                      [0, 0.3]])
    fit = ring_girth_fit([panel] * 4, HEIGHTS, girths, 1.30, sides=[-1, -1, 1, 1],
                         crotch=crotch, legs=legs)
    assert fit["leg"] and fit["y"] < crotch - 0.05
    assert fit["shortfall"] == pytest.approx(legs[1][1][0] / 0.48 - 1.0, abs=1e-4)
    above = [s for y, s in fit["profile"] if y > crotch]
    assert above and max(above) == pytest.approx(girths[-1] / 1.40 - 1.0, abs=1e-4)
    assert not any(crotch - 0.05 < y < crotch + 0.02 for y, _ in fit["profile"])
