"""The interactive viewer: its controls (off-screen), and a scripted run in a real window (Xvfb)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from app.render import SceneRenderer, vulkan
from app.viewer import COLOR_MODES, LiveSimulation, Viewer
from tests.app.dummy_sim import WavingCloth

REPO = Path(__file__).resolve().parents[2]


def test_dummy_simulation_satisfies_the_protocol():
    assert isinstance(WavingCloth(), LiveSimulation)


@pytest.fixture(scope="module")
def offscreen():
    if vulkan.vulkan_problem() is not None:
        pytest.skip(f"GGUI unavailable: {vulkan.vulkan_problem()}")
    with SceneRenderer(160, 120) as r:
        yield r


def test_viewer_controls(offscreen):
    sim = WavingCloth(6, 6)
    viewer = Viewer(sim, offscreen)
    # Framing covers the body and the garment.
    lo = np.minimum(sim.body.bounds[0], sim.vertices().min(0))
    assert np.allclose(offscreen.camera.target, 0.5 * (lo + np.maximum(
        sim.body.bounds[1], sim.vertices().max(0))))
    viewer.step()
    assert sim.advance_calls == 1
    viewer.apply("pause")
    viewer.step()
    viewer.step()
    assert sim.advance_calls == 1  # paused
    viewer.apply("step")
    viewer.step()
    viewer.step()
    assert sim.advance_calls == 2  # exactly one step while paused
    viewer.apply("pause")
    viewer.step()
    assert sim.advance_calls == 3
    seen = []
    for _ in range(len(COLOR_MODES)):
        seen.append(viewer.color_mode)
        viewer.apply("color")
    assert sorted(seen) == sorted(COLOR_MODES) and viewer.color_mode == seen[0]
    viewer.apply("gravity")
    assert sim.gravity is False
    viewer.apply("gravity")
    assert sim.gravity is True
    viewer.apply("body")
    assert viewer.show_body is False
    viewer.apply("reset")
    assert sim.frame == 0
    viewer.apply("back")
    assert offscreen.camera.azimuth == pytest.approx(180.0)
    viewer.apply("quit")
    assert viewer.quit
    with pytest.raises(ValueError):
        viewer.apply("fly")


SCRIPT = """
    import json, sys
    sys.path.insert(0, {repo!r})
    from app.arch import init_taichi
    init_taichi("cpu")
    from app.viewer import run_viewer
    from tests.app.dummy_sim import WavingCloth
    sim = WavingCloth()
    script = {{10: "color", 20: "body", 30: "gravity", 40: "pause", 45: "step", 50: "pause",
              60: "side", 70: "color", 80: "reset", 90: "body"}}
    result = run_viewer(sim, width=640, height=400, quit_after=100, script=script)
    result["advance_calls"] = sim.advance_calls
    print("fps", round(result["fps"], 1), file=sys.stderr)
    print(json.dumps(result))
"""


def test_viewer_runs_100_frames_in_a_window_and_closes_cleanly(tmp_path):
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        pytest.skip("xvfb-run is not installed")
    if vulkan.vulkan_problem() is not None:
        pytest.skip(f"GGUI unavailable: {vulkan.vulkan_problem()}")
    script = tmp_path / "view.py"
    script.write_text(textwrap.dedent(SCRIPT.format(repo=str(REPO))))
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    proc = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1280x800x24", sys.executable, str(script)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["frames"] == 100
    assert result["fps"] > 1.0
    # Paused for frames 40..49 with one single step: 100 - 10 + 1 advances.
    assert result["advance_calls"] == 91
    assert "fps" in proc.stderr
    print(f"viewer: {result['fps']:.1f} fps at 640x400 under Xvfb, first frame "
          f"{result['first_frame_s']:.2f} s")


def test_drapesim_view_sews_a_dress_live_for_100_frames(tmp_path):
    """The real command: `drapesim view dress --quit-after 100` under Xvfb prints its fps and
    exits 0 (coarse spacing to keep it short)."""
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        pytest.skip("xvfb-run is not installed")
    if vulkan.vulkan_problem() is not None:
        pytest.skip(f"GGUI unavailable: {vulkan.vulkan_problem()}")
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    proc = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1280x800x24", sys.executable, "-m", "app", "view",
         "dress", "--spacing", "0.08", "--no-self-collision", "--quit-after", "100",
         "--size", "640x400"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = proc.stdout.strip().splitlines()[-1]
    assert line.startswith("viewer: 100 frames") and "fps" in line
    print(line)


def test_live_quality_sews_and_drapes_like_the_offline_run():
    """The viewer's live quality (one solver step per frame, 1 % CG residual) is a coarser
    solve, not different physics: the dress still sews every seam, ends with no particle
    inside the body and comes to rest; ``full`` leaves the offline settings alone."""
    from app.pipeline import GarmentSimulation, prepare
    from app.pipeline.live import LIVE_CG_TOLERANCE, apply_quality
    from app.scene import Scene

    full = apply_quality(Scene().validate(), "full")
    assert full.simulation.dt == Scene().simulation.dt
    kept = apply_quality(Scene().validate(), "live", keep_dt=True)
    assert kept.simulation.dt == Scene().simulation.dt
    scene = Scene()
    scene.simulation.spacing = 0.06
    scene = apply_quality(scene.validate(), "live")
    assert scene.simulation.cg_tolerance == LIVE_CG_TOLERANCE
    sim = GarmentSimulation(prepare(scene))
    assert sim.steps_per_frame == 1
    while not sim.done:
        sim.advance()
    inside, _ = sim.inside_body()
    print(f"live quality: open pairs {sim.open_pairs}, gap {sim.max_gap * 1e3:.1f} mm, "
          f"settled at {sim.settle_time}, inside {inside}")
    assert sim.open_pairs == 0
    assert sim.settled
    assert inside == 0
