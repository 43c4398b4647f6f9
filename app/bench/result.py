"""What a benchmark run takes and what it reports (plain Python, no Taichi)."""

from __future__ import annotations

import platform
import resource
import statistics
import sys
from dataclasses import asdict, dataclass, field

PHASES = ("forces", "solve", "collision", "other")
PHASE_LABELS = {"forces": "force assembly", "solve": "CG solve", "collision": "collision",
                "other": "other"}


@dataclass
class BenchOptions:
    """Options common to every scene.

    n : particles per side of the cloth grid (scene default when None)
    spacing : particle spacing [m] (scenes built from patterns; None: default)
    substeps : solver steps per output frame (None: scene default)
    repeat : timed runs of the whole scene (the figures are medians over runs)
    tolerance : relative CG residual at which the solve stops (None: as ``drapesim simulate``
        stops, app.scene.SimulationSpec.cg_tolerance)
    force_tolerance : CG stop on the residual force per particle as a fraction of its weight
        (physics ImplicitEuler ``force_tolerance``; 0: the relative tolerance alone; None: as
        ``drapesim simulate``, SimulationSpec.cg_force_tolerance)
    preconditioner : CG preconditioner (physics.linalg.pcg.PRECONDITIONERS; None: default)
    quality : the viewer scene's quality (app.pipeline.live.QUALITIES: "live", the viewer's
        default, or "full", the offline settings)
    seed : drop: timed run r starts from the cloth's positions perturbed by the random offsets
        of seed + r (app.bench.drop.PERTURBATION); seed 0 is the exact start
    """

    n: int | None = None
    spacing: float | None = None
    substeps: int | None = None
    repeat: int = 1
    tolerance: float | None = None
    force_tolerance: float | None = None
    preconditioner: str | None = None
    quality: str = "live"
    seed: int = 0


@dataclass
class BenchResult:
    """Figures of one scene, medians over the timed runs where several were made.

    Per-step figures exclude the compile/warm-up time (``compile_s``).
    """

    scene: str
    particles: int
    triangles: int
    dt: float  # solver step [s]
    substeps: int  # solver steps per output frame
    steps: int  # solver steps per run
    simulated_s: float  # simulated time per run [s]
    wall_s_per_sim_s: float
    ms_per_step: float
    ms_per_step_split: dict[str, float]  # force assembly / CG solve / collision / other
    cg_iterations_median: float
    cg_iterations_max: int
    compile_s: float
    peak_rss_mb: float
    #: linear solves per step (substeps plus rejected attempts) and wall ms per solve: where
    #: the step-size control cuts steps (the drop's impact), the cost of a step is the cost of
    #: a solve times the solves it took, and particle counts compare by ms per solve
    solves_per_step: float = 1.0
    ms_per_solve: float = 0.0
    repeat: int = 1
    runs_wall_s_per_sim_s: list[float] = field(default_factory=list)
    extra: dict = field(default_factory=dict)  # scene-specific figures (drop: penetration...)
    machine: str = ""

    def to_json(self) -> dict:
        """The JSON record: the keys issue 7 names plus the split and scene extras."""
        out = asdict(self)
        extra = out.pop("extra")
        out.update(extra)
        return out


def peak_rss_mb() -> float:
    """Peak resident memory of this process [MiB] (ru_maxrss is KiB on Linux, B on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def machine_name() -> str:
    """A short description of the machine (host, CPU count, Python)."""
    import os

    return (f"{platform.node()} {platform.machine()} {os.cpu_count()} cpu, "
            f"Python {platform.python_version()}")


def median(values) -> float:
    return float(statistics.median(values)) if values else 0.0


def format_result(r: BenchResult) -> str:
    """Human-readable summary, one figure per line."""
    split = " / ".join(f"{PHASE_LABELS[p]} {r.ms_per_step_split.get(p, 0.0):.2f}" for p in PHASES)
    lines = [
        f"drapesim bench {r.scene}: {r.machine}",
        f"  particles            {r.particles}",
        f"  triangles            {r.triangles}",
        f"  time step            {r.dt:.6g} s ({r.substeps} substeps per frame), "
        f"{r.steps} steps, {r.simulated_s:g} s simulated",
        f"  wall s per sim s     {r.wall_s_per_sim_s:.3f}"
        + (f" (median of {r.repeat} runs: "
           + ", ".join(f"{w:.3f}" for w in r.runs_wall_s_per_sim_s) + ")" if r.repeat > 1
           else ""),
        f"  ms per step          {r.ms_per_step:.2f} = {split}",
        f"  CG iterations/step   median {r.cg_iterations_median:g}, max {r.cg_iterations_max}",
        f"  solves per step      {r.solves_per_step:.3f} ({r.ms_per_solve:.2f} ms per solve)",
        f"  compile/warm-up      {r.compile_s:.2f} s (excluded above)",
        f"  peak RSS             {r.peak_rss_mb:.0f} MiB",
    ]
    for key, val in r.extra.items():
        text = f"{val:.3g}" if isinstance(val, float) else str(val)
        lines.append(f"  {key:<20} {text}")
    return "\n".join(lines)
