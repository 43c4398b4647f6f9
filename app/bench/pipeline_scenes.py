"""The ``dress`` and ``viewer`` scenes, on the garment pipeline (app.pipeline).

* ``dress``: the default dress sewn and draped on the default mannequin at the default spacing
  (or ``--spacing``), start to settled. The first output frame compiles the kernels: it is
  timed as the warm-up and its steps are left out of the per-step figures; the start-to-settled
  wall time (``start_to_settled_wall_s``) includes it.
* ``viewer``: the viewer's loop without drawing (``LiveGarment.advance`` plus the vertex and
  colour read-back it does per displayed frame) for ``VIEWER_FRAMES`` frames after one warm-up
  frame, at the viewer's quality (``--quality``, app.pipeline.live.apply_quality: "live" by
  default, as ``drapesim view`` runs); ``frames_per_wall_s`` is the frame rate the viewer
  could show.
"""

from __future__ import annotations

import importlib.util
import time

from app.bench.result import BenchOptions, BenchResult
from app.bench.scenes import StepRecorder, register_scene, summarize_runs
from app.errors import UserError

VIEWER_FRAMES = 60  # displayed frames timed (2 s of simulation at 30 fps)


def _setup(scene_name: str, options: BenchOptions):
    if importlib.util.find_spec("app.pipeline") is None:
        raise UserError(f"bench scene {scene_name!r} is not available yet (it needs "
                        "app.pipeline)")
    if options.n is not None:
        raise UserError(f"--n is for the drop scene; {scene_name} takes --spacing")
    from app.pipeline import prepare
    from app.scene import Scene

    scene = Scene()
    if options.spacing is not None:
        scene.simulation.spacing = options.spacing
    if options.preconditioner is not None:
        scene.simulation.cg_preconditioner = options.preconditioner
    if options.tolerance is not None:
        scene.simulation.cg_tolerance = options.tolerance
    if options.force_tolerance is not None:
        scene.simulation.cg_force_tolerance = options.force_tolerance
    scene = scene.validate()
    if scene_name == "viewer":
        from app.pipeline.live import apply_quality

        apply_quality(scene, options.quality)
    return prepare(scene)


def _counts(setup) -> tuple[int, int]:
    return setup.model.particle_count, len(setup.info.triangles)


@register_scene("dress")
def dress(options: BenchOptions) -> BenchResult:
    """The default dress, sewn and draped until settled (or the stage limits)."""
    from app.pipeline import GarmentSimulation

    t0 = time.perf_counter()
    setup = _setup("dress", options)
    runs, walls, sims, settled, frames = [], [], [], [], 0
    compile_s = 0.0
    for k in range(options.repeat):
        t_start = time.perf_counter()
        sim = GarmentSimulation(setup)
        sim.advance()  # warm-up: compiles every kernel of this run's objects
        if k == 0:
            compile_s = time.perf_counter() - t0
        t_sim0 = sim.simulated_time
        with StepRecorder(sim.integrator) as rec:
            while not sim.done:
                sim.advance()
                frames += 1
        runs.append(rec.run)
        walls.append(time.perf_counter() - t_start)
        sims.append(sim.simulated_time - t_sim0)
        settled.append(bool(sim.settled))
    particles, triangles = _counts(setup)
    extra = {"start_to_settled_wall_s": sorted(walls)[len(walls) // 2],
             "settled": all(settled), "simulated_total_s": sim.simulated_time,
             "spacing_m": setup.scene.simulation.spacing,
             "settle_time_s": sim.settle_time if sim.settle_time is not None else -1.0}
    return summarize_runs("dress", runs, particles=particles, triangles=triangles,
                          dt=sim.dt, substeps=sim.steps_per_frame, compile_s=compile_s,
                          extra=extra, simulated_s=sorted(sims)[len(sims) // 2])


@register_scene("viewer")
def viewer(options: BenchOptions) -> BenchResult:
    """The viewer's simulation loop, no drawing: simulated frames per wall second."""
    from app.pipeline.live import LiveGarment

    t0 = time.perf_counter()
    setup = _setup("viewer", options)
    live = LiveGarment(setup)
    live.advance()
    live.vertices()
    live.colors("panel")
    compile_s = time.perf_counter() - t0
    runs, rates = [], []
    for _ in range(options.repeat):
        t1 = time.perf_counter()
        with StepRecorder(live.sim.integrator) as rec:
            for _ in range(VIEWER_FRAMES):
                live.advance()
                live.vertices()
                live.colors("panel")
        rates.append(VIEWER_FRAMES / (time.perf_counter() - t1))
        runs.append(rec.run)
    particles, triangles = _counts(setup)
    sim = live.sim
    extra = {"frames_per_wall_s": sorted(rates)[len(rates) // 2], "frames": VIEWER_FRAMES,
             "stage": sim.stage, "spacing_m": setup.scene.simulation.spacing,
             "quality": options.quality,
             "cg_tolerance": setup.scene.simulation.cg_tolerance}
    return summarize_runs("viewer", runs, particles=particles, triangles=triangles,
                          dt=sim.dt, substeps=sim.steps_per_frame, compile_s=compile_s,
                          extra=extra, simulated_s=VIEWER_FRAMES * sim.frame_dt)
