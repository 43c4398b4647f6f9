"""Acceptance of the main job (issue 5): every dress variant and the default shirt, sewn and
draped on the built-in mannequin at a coarse spacing.

Physical facts checked per run (from the run's own metrics.json and trajectory):
all seams sewn (largest seam gap below half the spacing), no particle inside the body at the
end, the cloth at rest, the garment held up by the body (lowest point above the floor, top at
the shoulders), no NaN. And bending across seams off vs on: both sew, and the seam lines
differ measurably (RMS distance of the seam particles and the mean across-seam bend).
"""

import numpy as np
import pytest

from app.pipeline import run_scene
from app.run_output import load_run
from app.scene import Scene
from garments.drafts import default_variant, list_garments

SPACING = 0.03  # [m] coarse, as the issue allows

_RUNS: dict = {}


def _run(tmp_path_factory, garment: str, variant: str | None, cross: bool = True):
    variant = variant or default_variant(garment)  # one run of the default, however named
    key = (garment, variant, cross)
    if key not in _RUNS:
        scene = Scene()
        scene.garment.name = garment
        scene.garment.variant = variant
        scene.simulation.spacing = SPACING
        scene.simulation.cross_seam_bending = cross
        out = tmp_path_factory.mktemp(f"{garment}-{variant}-{int(cross)}")
        result = run_scene(scene, out, progress=False)
        _RUNS[key] = (result.metrics, load_run(out))
    return _RUNS[key]


CASES = [("dress", v) for v in list_garments()["dress"]] + [("shirt", None)]


@pytest.mark.parametrize("garment, variant", CASES)
def test_garment_sews_and_drapes_on_the_mannequin(tmp_path_factory, garment, variant):
    m, run = _run(tmp_path_factory, garment, variant)
    label = f"{garment} {variant}"
    print(f"{label}: {m['particles']} particles, sewn in {m['stages']['sew']['time_s']:.2f} s, "
          f"settled {m['settled']} at {m['settle_time_s']}, gap {m['max_seam_gap_m'] * 1e3:.2f}"
          f" mm, inside {m['particles_inside_body']}, wall {m['wall_s']:.0f} s")
    assert not m["nan"] and np.isfinite(run.positions).all()
    assert m["seams_open"] == 0, m["open_seams"]
    assert m["max_seam_gap_m"] < 0.5 * SPACING
    assert m["particles_inside_body"] == 0
    assert m["settled"]
    x = run.positions[-1]
    levels = m["body_levels"]
    assert x[:, 1].min() > 0.01  # above the floor
    assert levels["shoulder_y"] - 0.03 <= x[:, 1].max() <= levels["neck_y"] + 0.06
    assert m["held_up"]


def _seam_bend(run, m) -> float:
    """Mean turning angle [rad] of the threads crossing the seams in the final pose."""
    x = run.positions[-1].astype(float)
    pairs = run.seam_pairs
    # the particle one node into each panel: the nearest in-panel particle (flat) that is on
    # no seam, so never the next particle along the seam
    on_seam = np.zeros(len(run.rest), bool)
    on_seam[pairs.ravel()] = True
    angles = []
    for a, b in pairs:
        ia = _inner(run, a, on_seam)
        ib = _inner(run, b, on_seam)
        u = x[a] - x[ia]
        w = x[ib] - x[b]
        c = u @ w / (np.linalg.norm(u) * np.linalg.norm(w))
        angles.append(np.arccos(np.clip(c, -1, 1)))
    return float(np.mean(angles))


def _inner(run, i: int, on_seam: np.ndarray) -> int:
    same = np.flatnonzero((run.panel_of == run.panel_of[i]) & ~on_seam)
    d = np.linalg.norm(run.rest[same] - run.rest[i], axis=1)
    return int(same[np.argmin(d)])


def test_bending_across_seams_changes_the_seam_lines(tmp_path_factory):
    m_on, run_on = _run(tmp_path_factory, "dress", None, cross=True)
    m_off, run_off = _run(tmp_path_factory, "dress", None, cross=False)
    assert m_on["seams_open"] == 0 and m_off["seams_open"] == 0
    bend_on, bend_off = _seam_bend(run_on, m_on), _seam_bend(run_off, m_off)
    seam = np.unique(run_on.seam_pairs.ravel())
    moved = np.linalg.norm(run_on.positions[-1][seam] - run_off.positions[-1][seam], axis=1)
    rms = float(np.sqrt(np.mean(moved ** 2)))
    print(f"mean bend across seams: on {np.degrees(bend_on):.1f} deg, off "
          f"{np.degrees(bend_off):.1f} deg; seam lines {rms * 1e3:.1f} mm apart (RMS)")
    # The issue asks for seam metrics that differ measurably. Which way the mean bend goes is
    # not a physical law for one chaotic drape: it was 47.1 (on) vs 53.2 deg (off), then
    # 49.4 vs 48.7 deg after a change that only reordered float sums. The seam lines must
    # move by more than the 1 mm that sewn pairs are held within.
    assert rms > 1e-3
    assert abs(bend_on - bend_off) > np.radians(0.1)
