"""``drapesim bench``: the drop scene's figures and JSON keys, the on-sphere test, errors."""

import importlib.util
import json

import numpy as np
import pytest

from app.bench.drop import SPHERE_RADIUS, on_sphere
from app.cli import main

KEYS = {"scene", "particles", "steps", "simulated_s", "wall_s_per_sim_s", "ms_per_step",
        "cg_iterations_median", "compile_s", "peak_rss_mb", "max_penetration_m", "on_sphere"}


def test_drop_prints_figures_and_writes_json(tmp_path, capsys):
    out = tmp_path / "drop.json"
    assert main(["bench", "drop", "--n", "10", "--json", str(out), "--arch", "cpu"]) == 0
    text = capsys.readouterr().out
    for word in ("particles", "triangles", "time step", "wall s per sim s", "force assembly",
                 "CG solve", "collision", "CG iterations", "solves per step", "compile/warm-up",
                 "peak RSS", "max_penetration_m", "on_sphere"):
        assert word in text, word
    data = json.loads(out.read_text())
    assert KEYS <= set(data)
    assert data["scene"] == "drop" and data["particles"] == 100
    assert data["triangles"] == 2 * 9 * 9
    # 2 s at 30 frames per second, substeps per frame: the scene as issue 7 fixes it.
    assert data["simulated_s"] == pytest.approx(2.0)
    assert data["steps"] == 60 * data["substeps"]
    assert data["dt"] == pytest.approx(1.0 / (30 * data["substeps"]))
    # Wall time per simulated second is the per-step time times the step rate.
    assert data["wall_s_per_sim_s"] == pytest.approx(
        data["ms_per_step"] * 1e-3 * data["steps"] / data["simulated_s"], rel=1e-9)
    # The four phases cover the step (they are laps of one clock inside it).
    split = sum(data["ms_per_step_split"].values())
    assert 0.8 * data["ms_per_step"] <= split <= 1.01 * data["ms_per_step"]
    assert data["cg_iterations_max"] >= data["cg_iterations_median"] >= 1
    # Every step solves at least once; each halving the step-size control made costs one
    # rejected attempt and leaves at least two substeps in its place.
    assert data["solves_per_step"] >= 1.0 + 2 * data["halved_steps"] / data["steps"] - 1e-12
    assert data["ms_per_solve"] == pytest.approx(
        data["ms_per_step"] / data["solves_per_step"], rel=1e-9)
    assert data["compile_s"] > 0 and data["peak_rss_mb"] > 10
    # Physics: the sphere stops the cloth at the thickness offset, friction holds it on top.
    assert 0.0 <= data["max_penetration_m"] < 1e-3
    assert data["on_sphere"] is True
    assert data["final_max_speed_m_s"] < 0.5


def _cap(n=21, shift=0.0, thickness=5e-4):
    """A cloth lying on the top of the sphere out to 60°, hanging straight down beyond [m]."""
    u, v = np.meshgrid(np.linspace(-0.5, 0.5, n), np.linspace(-0.5, 0.5, n))
    rho = np.hypot(u, v)
    r = SPHERE_RADIUS + thickness
    ang = np.minimum(rho / r, np.pi / 3)
    hang = np.maximum(rho - r * np.pi / 3, 0.0)
    scale = np.where(rho > 0, 1.0 / np.maximum(rho, 1e-12), 0.0)
    x = np.stack([u * scale * r * np.sin(ang), r * np.cos(ang) - hang,
                  v * scale * r * np.sin(ang)], axis=-1).reshape(-1, 3)
    x[:, 0] += shift
    return x


def test_on_sphere_tells_draped_from_slid_off():
    thk = 5e-4
    stays, offset, gap = on_sphere(_cap(thickness=thk), thk)
    assert stays and offset < 1e-9 and abs(gap) < 1e-9
    # Slid sideways by more than the radius: nothing rests on top any more.
    assert not on_sphere(_cap(shift=0.3, thickness=thk), thk)[0]
    # Fallen below the sphere.
    fallen = _cap(thickness=thk) - np.array([0.0, 1.0, 0.0])
    assert not on_sphere(fallen, thk)[0]
    # Hovering 2 cm above the top is not resting on it.
    assert not on_sphere(_cap(thickness=thk) + np.array([0.0, 0.02, 0.0]), thk)[0]


def test_seeds_perturb_the_start_by_a_nanometre():
    """Seed 0 is the scene's exact start; other seeds move every coordinate by offsets of
    PERTURBATION's scale, different for different seeds (the runs of ``--repeat``)."""
    from types import SimpleNamespace

    from app.bench.drop import PERTURBATION, drop_positions, start_positions

    _, x0 = drop_positions(32)
    model = SimpleNamespace(initial_positions=x0)
    np.testing.assert_array_equal(start_positions(model, 0), x0)
    d1 = start_positions(model, 1) - x0
    d2 = start_positions(model, 2) - x0
    assert 0.8 * PERTURBATION < np.sqrt(np.mean(d1 ** 2)) < 1.2 * PERTURBATION
    assert np.abs(d1).max() < 6 * PERTURBATION and np.abs(d1 - d2).max() > PERTURBATION


@pytest.mark.parametrize("argv, word", [
    (["bench", "drop", "--n", "2"], "--n"),
    (["bench", "drop", "--repeat", "0"], "--repeat"),
    (["bench", "drop", "--substeps", "0"], "--substeps"),
    (["bench", "drop", "--force-tolerance", "-0.1"], "--force-tolerance"),
    (["bench", "dress", "--n", "10"], "--spacing"),
    (["bench", "drop", "--seed", "-1"], "--seed"),
])
def test_bad_input_one_line_exit_2(capsys, argv, word):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("drapesim: error:") and word in err[0], err


@pytest.mark.skipif(importlib.util.find_spec("app.pipeline") is None,
                    reason="app.pipeline is not there yet")
def test_viewer_scene_reports_frame_rate(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("app.bench.pipeline_scenes.VIEWER_FRAMES", 2)
    out = tmp_path / "viewer.json"
    assert main(["bench", "viewer", "--spacing", "0.12", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert KEYS - {"max_penetration_m", "on_sphere"} <= set(data)
    assert data["scene"] == "viewer" and data["particles"] > 20
    # Two displayed frames of 1/30 s each, every step timed.
    assert data["simulated_s"] == pytest.approx(2 / 30)
    assert data["steps"] == 2 * data["substeps"]
    assert data["frames_per_wall_s"] > 0


@pytest.mark.skipif(importlib.util.find_spec("app.pipeline") is not None,
                    reason="app.pipeline exists: dress/viewer are real scenes")
@pytest.mark.parametrize("scene", ["dress", "viewer"])
def test_pipeline_scenes_say_not_available(capsys, scene):
    assert main(["bench", scene]) == 2
    err = capsys.readouterr().err.strip()
    assert "not available" in err and scene in err
