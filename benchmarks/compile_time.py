"""Kernel compile time: what a fresh model costs before its first step, per compile setting.

Every model instance compiles its kernels anew (Taichi specialises each kernel on the
instance's fields), so a program that builds many small models — the test suite — spends
most of its time compiling. This builds the drop scene of ``drapesim bench drop``
(:func:`app.bench.drop.build_drop`: implicit integrator, sphere and self contact) at 4×4
particles, ``--models`` times in one process, and times each model from its construction to
the end of its first step (everything compiled), then the step itself once warm. Each
setting runs in its own process; settings take turns, ``--rounds`` times:

* ``full`` / ``fast``: Taichi's IR optimisations on / off (``fast_compile``), and
* ``+memo`` / ``-memo``: with or without :mod:`app.compile_positions` (Taichi's per-node
  source-position texts formatted once), and
* ``+serial``: range-fors compiled serial (:mod:`app.serial_loops`, what one-thread runs do).

Usage::

    .venv/bin/python benchmarks/compile_time.py [--models 3] [--rounds 2] [--settings S ...]
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SETTINGS = ["full-memo", "full+memo", "full+memo+serial", "fast-memo", "fast+memo",
            "fast+memo+serial"]


def child(setting: str, models: int) -> None:
    """Build and step ``models`` small cloths; print one JSON line of timings [s]."""
    sys.path.insert(0, str(REPO))
    import taichi as ti

    from app.compile_positions import memoise_source_positions
    from app.serial_loops import serialise_range_fors

    mode = setting[:4]
    if "+memo" in setting:
        memoise_source_positions()
    if "+serial" in setting:
        serialise_range_fors()
    extra = {"advanced_optimization": False} if mode == "fast" else {}
    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN, offline_cache=False,
            cpu_max_num_threads=1, **extra)
    from app.bench.drop import build_drop

    first = []
    for _ in range(models):
        t = time.perf_counter()
        _, integrator, state, control, _ = build_drop(4)
        integrator.step(state, control, 1e-3)
        first.append(time.perf_counter() - t)
    t = time.perf_counter()
    for _ in range(100):
        integrator.step(state, control, 1e-3)
    print(json.dumps({"first": first, "step": (time.perf_counter() - t) / 100}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--models", type=int, default=3, help="models built per process")
    parser.add_argument("--rounds", type=int, default=2, help="processes per setting")
    parser.add_argument("--settings", nargs="+", choices=SETTINGS, default=SETTINGS,
                        help="settings to compare (default: all)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.models)
        return
    firsts = {s: [] for s in args.settings}
    steps = {s: [] for s in args.settings}
    for r in range(args.rounds):
        for setting in args.settings:
            out = subprocess.run(
                [sys.executable, __file__, "--models", str(args.models), "--child", setting],
                capture_output=True, text=True, check=True)
            row = json.loads(out.stdout.strip().splitlines()[-1])
            firsts[setting] += row["first"]
            steps[setting].append(row["step"])
            print(f"round {r + 1} {setting}: model to first "
                  f"step {' '.join(f'{t:.2f}' for t in row['first'])} s", flush=True)
    print("\nsetting            model to first step [s, median]   warm step [ms, median]")
    for setting in args.settings:
        print(f"{setting:<18} {statistics.median(firsts[setting]):>30.2f}"
              f"   {1e3 * statistics.median(steps[setting]):>22.2f}")


if __name__ == "__main__":
    main()
