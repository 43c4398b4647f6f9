"""Cost of the drop scene's linear solve, split into set-up and iterations, per preconditioner.

Runs the standard ``drop`` scene (app.bench.drop) for ``--frames`` frames (default 25: the
cloth lies on the sphere, folds forming), assembles the next step's system, and solves it
with every CG preconditioner on the same system, the solvers taking turns (the development
VM's speed drifts within minutes; turns within one process compare the code, not the
minutes). For each it prints:

* set-up [ms]: everything before the first iteration (the preconditioner's factorisation or
  coarse level, the residual), from the medians of solves capped at 3 and at 13 iterations;
* per iteration [ms]: the difference of those medians over 10 iterations, measured inside
  the solver's own one-launch loop (timing a piece of the loop in a kernel of its own gives
  other figures: LLVM compiles it differently there);
* the solve at the pipeline's tolerances: iterations and median ms.

    .venv/bin/python benchmarks/cg_breakdown.py [--n 64 128] [--frames 25] [--repeat 15]
        [--precision f64|f32]

Each N runs in its own process, on one CPU thread (as ``drapesim bench``).
"""

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PRECONDITIONERS = ("two-level", "lines", "block-jacobi", "none")
CAPS = (3, 13)  # iteration caps of the timed solves


def _measure(n: int, frames: int, repeat: int, precision: str) -> dict:
    """Figures of one N in this process."""
    from app.arch import init_taichi

    init_taichi("cpu", precision=precision, deterministic=True)
    import taichi as ti

    from app.bench.drop import build_drop
    from physics.linalg.pcg import PCGSolver
    from physics.units import STANDARD_GRAVITY

    model, integ, state, control, _ = build_drop(n)
    dt = 1.0 / 30.0
    for _ in range(frames):
        integ.step(state, control, dt)
    integ._before(state, dt)  # the colliders' contact flags for this step, as _step does
    integ.assemble(state, control, dt)
    system = model.system
    own = integ.pcg
    solvers = {name: own if name == own.preconditioner else
               PCGSolver(model.particle_count, tolerance=own.tolerance,
                         max_iterations=own.max_iterations, preconditioner=name,
                         lines=own.lines, coarse=own.coarse)
               for name in PRECONDITIONERS}
    for solver in solvers.values():
        solver.extra_terms = integ.implicit_terms
    start = state.dv.to_numpy()
    atol = integ.force_tolerance * STANDARD_GRAVITY * dt * integ._mass_norm
    tolerance = own.tolerance

    def timed(solver, cap, tol, absolute):
        solver.max_iterations, solver.tolerance = cap, tol
        state.dv.from_numpy(start)
        t = time.perf_counter()
        report = solver.solve(system, state.dv, state.cons_kind, state.cons_normal,
                              absolute_tolerance=absolute, positions=state.x)
        ti.sync()
        return time.perf_counter() - t, report.iterations

    runs = [(cap, 1e-30, 0.0) for cap in CAPS] + [(own.max_iterations, tolerance, atol)]
    times = {(name, k): [] for name in solvers for k in range(len(runs))}
    iterations = {}
    for turn in range(repeat + 1):  # turn 0 compiles
        for name, solver in solvers.items():
            for k, (cap, tol, absolute) in enumerate(runs):
                seconds, its = timed(solver, cap, tol, absolute)
                if turn:
                    times[name, k].append(seconds)
                iterations[name, k] = its
    out = {}
    for name in solvers:
        m = [1e3 * statistics.median(times[name, k]) for k in range(len(runs))]
        per = (m[1] - m[0]) / (CAPS[1] - CAPS[0])
        out[name] = {"setup_ms": m[0] - CAPS[0] * per, "ms_per_iteration": per,
                     "solve_iterations": iterations[name, 2], "solve_ms": m[2]}
    out["particles"] = model.particle_count
    out["blocks"] = int(system.nnz)
    out["stored_blocks"] = int(system.stored)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[64, 128])
    parser.add_argument("--frames", type=int, default=25, help="frames simulated first")
    parser.add_argument("--repeat", type=int, default=15, help="timed turns of the solvers")
    parser.add_argument("--precision", choices=("f64", "f32"), default="f64",
                        help="float type of the fields (as drapesim bench)")
    parser.add_argument("--probe", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.repeat < 1 or args.frames < 0 or min(args.n) < 2:
        parser.error("--repeat must be at least 1, --frames at least 0, --n at least 2")
    if args.probe:
        print(json.dumps(_measure(args.probe, args.frames, args.repeat, args.precision)))
        return
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, CPU, one "
          f"thread, {args.precision}; drop scene after {args.frames} frames, medians of "
          f"{args.repeat} turns")
    for n in args.n:
        cmd = [sys.executable, __file__, "--probe", str(n), "--frames", str(args.frames),
               "--repeat", str(args.repeat), "--precision", args.precision]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise SystemExit(f"cg_breakdown.py: N = {n} failed: {tail}")
        fig = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"N = {n}: {fig['particles']} particles, {fig['blocks']} blocks "
              f"({fig['stored_blocks']} stored)")
        print(f"  {'preconditioner':14s} {'set-up ms':>10s} {'ms/iteration':>13s} "
              f"{'solve its':>10s} {'solve ms':>9s}")
        for name in PRECONDITIONERS:
            f = fig[name]
            print(f"  {name:14s} {f['setup_ms']:10.2f} {f['ms_per_iteration']:13.3f} "
                  f"{f['solve_iterations']:10d} {f['solve_ms']:9.2f}")


if __name__ == "__main__":
    main()
