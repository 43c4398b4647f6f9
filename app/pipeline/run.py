"""One whole run: prepare → sew → drape → write the output folder (app.run_output format).

Nothing is written before the scene has been prepared (so a bad scene leaves the output
folder untouched); every file is written to a temporary name and renamed when complete. A run
that diverges writes ``failed_state.npz`` (the last good positions and velocities) and its
``frames.jsonl`` so far, and stops with one error line.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.pipeline.setup import Setup, prepare
from app.pipeline.simulation import DRAPE, SEW, GarmentSimulation, SimulationDiverged, StageLog
from app.run_output import (
    FrameLog,
    garment_obj,
    obj_text,
    trajectory_bytes,
    write_atomic,
)
from app.scene import Scene
from app.strain import ThreadLayout

#: Garment lowest point must stay this far above the floor to count as held up [m].
FLOOR_CLEARANCE = 0.01


@dataclass
class RunResult:
    """What :func:`run_scene` returns: the metrics (as in metrics.json) and the folder."""

    metrics: dict
    folder: Path


def _cg_summary(cg: list) -> dict:
    if not cg:
        return {"total": 0, "median": 0, "max": 0}
    return {"total": int(sum(cg)), "median": float(np.median(cg)), "max": int(max(cg))}


def _stage_metrics(log: StageLog, report: dict, strain: dict) -> dict:
    return {"time_s": round(log.end_time - log.start_time, 9), "frames": log.frames,
            "steps": log.steps, "retries": log.retries, "wall_s": round(log.wall_s, 3),
            "cg_iterations": _cg_summary(log.cg), "max_penetration_m": log.max_depth,
            **report, "strain": strain}


#: The level above each support level a garment's top may reach and still hang from it.
_NEXT_LEVEL = {"hip_y": "waist_y", "waist_y": "bust_y", "bust_y": "neck_y"}


def _held_up(x: np.ndarray, levels: dict, support: dict | None = None) -> dict:
    """Is the garment held by the body? Its lowest point above the floor and its top at the
    level it hangs from: by default (drafts) the shoulders, between 3 cm below the shoulder
    level and 6 cm above the neck base. An imported pattern says where it hangs from
    (``support``, :func:`garments.fit_import.support_of`): ``level`` (``shoulder_y``, or
    ``bust_y`` / ``waist_y`` / ``hip_y``, where the top must lie between 3 cm below that level
    and the next landmark up), ``above_neck`` (a hood: no upper bound) and ``reaches_floor``
    (hems placed down to the floor may rest on it)."""
    support = support or {}
    lowest, top = float(x[:, 1].min()), float(x[:, 1].max())
    level = support.get("level", "shoulder_y")
    if level == "shoulder_y":
        low = levels.get("shoulder_y", levels.get("neck_y", top))
        high = levels.get("neck_y", low) + 0.06
    else:
        low = levels.get(level, top)
        high = levels.get(_NEXT_LEVEL.get(level, ""), np.inf)
    if support.get("above_neck"):
        high = np.inf
    floor_ok = lowest > FLOOR_CLEARANCE or bool(support.get("reaches_floor"))
    return {"lowest_point_y_m": lowest, "highest_point_y_m": top,
            "held_up": bool(floor_ok and low - 0.03 <= top <= high)}


class _Recorder:
    """Collects output frames and the per-stage end figures while the simulation runs."""

    def __init__(self, setup: Setup, sim: GarmentSimulation):
        self.setup, self.sim = setup, sim
        self.threads = ThreadLayout.from_model(setup.model)
        self.positions: list[np.ndarray] = []
        self.times: list[float] = []
        self.stages: list[str] = []
        self.stage_end: dict[str, dict] = {}

    def strain(self, x: np.ndarray) -> dict:
        return self.threads.summary(x)

    def seam_report(self) -> dict:
        sim = self.sim
        if sim.seams is None:
            return {"seams_open": 0, "open_seams": [], "open_pairs": 0, "max_seam_gap_m": 0.0}
        open_seams = sim.seams.open_seams()
        return {"seams_open": len(open_seams), "open_seams": open_seams,
                "open_pairs": int(sim.open_pairs), "max_seam_gap_m": float(sim.max_gap)}

    def close_stage(self, name: str, x: np.ndarray) -> None:
        inside, depth = self.sim.inside_body()
        ke, vmax, _ = self.sim._kinetic()
        self.stage_end[name] = {**self.seam_report(), "particles_inside_body": inside,
                                "deepest_inside_m": depth, "kinetic_energy_j": ke,
                                "max_speed_m_s": vmax, "strain": self.strain(x)}

    def add(self, x: np.ndarray, t: float, stage: str) -> None:
        self.positions.append(x.astype(np.float32))
        self.times.append(t)
        self.stages.append(stage)


def _metrics(setup: Setup, sim: GarmentSimulation, rec: _Recorder, x: np.ndarray,
             wall: float) -> dict:
    inside, depth = sim.inside_body()
    seams = rec.seam_report()
    stages = {}
    for name in (SEW, DRAPE):
        if name in sim.stages and name in rec.stage_end:
            end = dict(rec.stage_end[name])
            strain = end.pop("strain")
            stages[name] = _stage_metrics(sim.stages[name], end, strain)
    info = setup.info
    cg_all = sum((log.cg for log in sim.stages.values()), [])
    return {
        "garment": setup.scene.label,
        "fabric": setup.fabric.name,
        "particles": int(setup.model.particle_count),
        "triangles": int(len(info.triangles)),
        "panels": list(info.panel_names),
        "seams_total": len(info.seam_names),
        "seam_pairs_total": int(sim.seams.pair_count) if sim.seams is not None else 0,
        **seams,
        "particles_inside_body": inside,
        "max_penetration_m": max(depth, float(sim.max_depth)),
        "settled": bool(sim.settled),
        "settle_time_s": sim.settle_time,
        **_held_up(x, setup.body_levels, (setup.pattern.style or {}).get("support")),
        "fit_warnings": list((setup.pattern.style or {}).get("fit_warnings", []))
        + rec.threads.overloaded(x, (setup.model.material.tensile_warp[1],
                                     setup.model.material.tensile_weft[1]),
                                 info.panel_of, info.panel_names),
        "wall_s": round(wall, 3),
        "simulated_s": round(float(sim.simulated_time), 9),
        "frames": len(rec.positions),
        "dt_s": sim.dt,
        "fps": setup.scene.simulation.fps,
        "spacing_m": setup.scene.simulation.spacing,
        "cross_seam_bending": setup.scene.simulation.cross_seam_bending,
        "cg_iterations": _cg_summary(cg_all),
        "fabric_area_m2": float(setup.model.area_np.sum()),
        "body_levels": setup.body_levels,
        "strain": rec.strain(x),
        "nan": bool(not np.isfinite(x).all()),
        "stages": stages,
    }


def _write_outputs(folder: Path, setup: Setup, rec: _Recorder, x: np.ndarray,
                   metrics: dict) -> None:
    info = setup.info
    pm = setup.pattern_mesh
    write_atomic(folder / "garment.obj", garment_obj(x, info.triangles, pm.rest, info.panel_of,
                                                    info.panel_names))
    write_atomic(folder / "body.obj", obj_text(setup.body_vertices, setup.body_faces,
                                               header="drapesim body as simulated [m]"))
    pairs = (np.concatenate(info.seam_pairs) if info.seam_pairs
             else np.zeros((0, 2), np.int64))
    write_atomic(folder / "trajectory.npz", trajectory_bytes(
        positions=np.stack(rec.positions), times=np.asarray(rec.times, float),
        stages=np.asarray(rec.stages), triangles=info.triangles.astype(np.int32),
        panel_of=info.panel_of.astype(np.int32), panel_names=np.asarray(info.panel_names),
        rest=np.asarray(pm.rest, float), grain=setup.grain,
        seam_pairs=pairs.astype(np.int32), body_vertices=setup.body_vertices.astype(np.float32),
        body_faces=setup.body_faces.astype(np.int32)))
    write_atomic(folder / "metrics.json", json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    setup.scene.save(folder / "scene.toml")


def run_scene(scene: Scene, folder: Path | None = None, *, progress: bool = True,
              on_frame=None) -> RunResult:
    """Simulate a scene and write its output folder.

    Parameters
    ----------
    scene : Scene (validated here)
    folder : output folder (default: the scene's ``output.folder``)
    progress : show a progress bar per stage on stderr
    on_frame : callable(frame, time, stage, positions) called for every output frame

    Returns
    -------
    RunResult
    """
    from app.progress import Progress

    folder = Path(folder) if folder is not None else scene.output_dir
    t_start = time.perf_counter()
    setup = prepare(scene)
    sim = GarmentSimulation(setup)
    rec = _Recorder(setup, sim)
    folder.mkdir(parents=True, exist_ok=True)
    log = FrameLog(folder / "frames.jsonl")
    x = sim.positions()
    rec.add(x, sim.simulated_time, sim.stage)
    if on_frame is not None:
        on_frame(0, sim.simulated_time, sim.stage, x)
    st = scene.stages
    limits = {SEW: st.sew_max_s, DRAPE: st.drape_max_s}
    bar = None
    current = None
    try:
        while not sim.done:
            if sim.stage != current:
                if bar is not None:
                    bar.close()
                current = sim.stage
                total = int(round(limits[current] * scene.simulation.fps))
                bar = Progress(current, total, unit="frames",
                               stream=None if progress else io.StringIO())
            stage_before = sim.stage
            report = sim.advance()
            x = sim.positions()
            rec.add(x, report.time, report.stage)
            log.write(report.as_dict())
            if on_frame is not None:
                on_frame(report.frame + 1, report.time, report.stage, x)
            bar.update(1, open=report.open_pairs, gap=f"{report.max_gap * 100:.1f}cm",
                       ke=f"{report.kinetic_energy:.1e}J", cg=report.cg_iterations
                       // max(report.steps, 1))
            if sim.stage != stage_before:
                rec.close_stage(stage_before, x)
    except SimulationDiverged:
        log.close()
        snap = sim.state.snapshot()
        write_atomic(folder / "failed_state.npz", trajectory_bytes(
            positions=snap["x"], velocities=snap["v"], time=np.array(snap["time"])))
        raise
    except BaseException:
        log.close(keep=False)
        raise
    finally:
        if bar is not None:
            bar.close()
    log.close()
    metrics = _metrics(setup, sim, rec, x, time.perf_counter() - t_start)
    _write_outputs(folder, setup, rec, x, metrics)
    return RunResult(metrics=metrics, folder=folder)
