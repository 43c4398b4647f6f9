"""The scene registry and the timed step loop every scene shares."""

from __future__ import annotations

import time
from collections.abc import Callable

from app.bench.result import PHASES, BenchOptions, BenchResult, machine_name, median, peak_rss_mb
from app.errors import UserError

SCENES: dict[str, Callable[[BenchOptions], BenchResult]] = {}


def register_scene(name: str):
    """Decorator: register ``fn(options) -> BenchResult`` as benchmark scene ``name``."""

    def wrap(fn):
        SCENES[name] = fn
        return fn

    return wrap


def scene_names() -> list[str]:
    _load_builtin()
    return sorted(SCENES)


def run_scene(name: str, options: BenchOptions) -> BenchResult:
    """Run a registered scene (Taichi must be initialised)."""
    _load_builtin()
    if name not in SCENES:
        raise UserError(f"unknown bench scene {name!r}; choose one of {', '.join(SCENES)}")
    if options.repeat < 1:
        raise UserError("--repeat must be at least 1")
    result = SCENES[name](options)
    result.machine = machine_name()
    return result


def _load_builtin() -> None:
    import app.bench.drop  # noqa: F401 - registers "drop"
    import app.bench.pipeline_scenes  # noqa: F401 - registers "dress" and "viewer"


class StepRun:
    """Per-step figures of one timed run: wall time, phase split, CG iterations, and the
    linear solves each step took (its substeps plus the attempts the step-size control
    rejected: each costs a force assembly and a solve)."""

    def __init__(self):
        self.step_seconds: list[float] = []
        self.cg: list[int] = []
        self.solves: list[int] = []
        self.phase_seconds: dict[str, float] = {}


class StepRecorder:
    """Times every ``integ.step`` call (backend synchronised) and its phases while active.

    Wraps the integrator's ``step`` on the instance, so loops that own the stepping (the
    garment pipeline) are timed without changing them. Use as a context manager; the
    figures are in :attr:`run`.
    """

    def __init__(self, integ):
        self.integ = integ
        self.run = StepRun()

    def __enter__(self) -> StepRecorder:
        import taichi as ti

        from physics.integrators.base import PhaseTimes

        integ, run = self.integ, self.run
        inner = type(integ).step
        integ.phase_times = PhaseTimes()

        def step(state, control, dt):
            rejected = getattr(integ, "halvings", 0)
            ti.sync()
            t0 = time.perf_counter()
            rep = inner(integ, state, control, dt)
            ti.sync()
            run.step_seconds.append(time.perf_counter() - t0)
            run.cg.append(rep.cg_iterations)
            run.solves.append(rep.substeps + getattr(integ, "halvings", 0) - rejected)
            return rep

        integ.step = step
        return self

    def __exit__(self, *exc) -> None:
        self.run.phase_seconds = dict(self.integ.phase_times.seconds)
        self.integ.phase_times = None
        del self.integ.step  # back to the class's method


def timed_steps(integ, state, control, dt: float, steps: int, after=None) -> StepRun:
    """Run ``steps`` solver steps, timing each and its phases.

    ``after(k, state, report)`` runs after each step, outside the timed region (checks that
    read fields back to numpy belong there).
    """
    with StepRecorder(integ) as rec:
        for k in range(steps):
            rep = integ.step(state, control, dt)
            if rep.status == "nan":
                raise UserError(f"the benchmark diverged at step {k} (non-finite residual)")
            if after is not None:
                after(k, state, rep)
    return rec.run


def summarize_runs(scene: str, runs: list[StepRun], *, particles: int, triangles: int,
                   dt: float, substeps: int, compile_s: float, extra: dict,
                   simulated_s: float | None = None) -> BenchResult:
    """Medians over runs of the per-run means (wall s per sim s, ms per step and its split,
    solves per step, ms per solve).

    ``simulated_s`` defaults to steps × dt (pass it where steps were shortened by retries).
    """
    steps = len(runs[0].step_seconds)
    sim = steps * dt if simulated_s is None else simulated_s
    per_run = [sum(r.step_seconds) / sim for r in runs]
    ms = [1e3 * sum(r.step_seconds) / max(len(r.step_seconds), 1) for r in runs]
    split = {p: median([1e3 * r.phase_seconds.get(p, 0.0) / max(len(r.step_seconds), 1)
                        for r in runs]) for p in PHASES}
    cg = [c for r in runs for c in r.cg]
    solves = [sum(r.solves) / max(len(r.solves), 1) for r in runs]
    per_solve = [1e3 * sum(r.step_seconds) / max(sum(r.solves), 1) for r in runs]
    return BenchResult(
        scene=scene, particles=particles, triangles=triangles, dt=dt, substeps=substeps,
        steps=steps, simulated_s=sim, wall_s_per_sim_s=median(per_run), ms_per_step=median(ms),
        ms_per_step_split=split, cg_iterations_median=median(cg), cg_iterations_max=max(cg),
        solves_per_step=median(solves), ms_per_solve=median(per_solve),
        compile_s=compile_s, peak_rss_mb=peak_rss_mb(), repeat=len(runs),
        runs_wall_s_per_sim_s=per_run, extra=extra)
