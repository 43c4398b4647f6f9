"""Side-by-side benchmark of this tree against another revision: alternating runs.

The development VM's speed drifts by up to 2× within an hour, so figures taken one after the
other compare the hours, not the code. This script checks the other revision out into a
temporary git worktree and runs ``drapesim bench SCENE`` alternately in the two trees, each
run its own process (``python -m app bench ... --repeat 1 --json F``, the tree first on
``PYTHONPATH``), and prints every run's figure, the medians and their ratio. The worktree is
removed at the end. The figure: wall s per simulated s (``drop``), start-to-settled wall s
(``dress``), frames per wall s (``viewer``).

    .venv/bin/python benchmarks/ab.py --base 73b75d5 [--scene drop] [--n 32 64 128]
        [--runs 3] [--seeds] [-- extra bench arguments]

The drop scene is chaotic at N = 128 (its halved steps vary from 10 to 18 with 1 nm
perturbations of the start, app.bench.drop.PERTURBATION): ``--seeds`` runs seed k in run k of
both trees, where both have ``bench --seed``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The figure compared for each scene, and whether larger is better.
FIGURES = {"drop": ("wall_s_per_sim_s", False), "dress": ("start_to_settled_wall_s", False),
           "viewer": ("frames_per_wall_s", True)}


def bench_once(tree: Path, scene: str, args: list[str], out: Path) -> dict:
    """One ``drapesim bench`` run in ``tree``; its JSON figures."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, "-m", "app", "bench", scene, "--repeat", "1", "--json", str(out),
           *args]
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise SystemExit(f"ab: bench failed in {tree}: {tail}")
    return json.loads(out.read_text())


def figure(result: dict, scene: str) -> float:
    key, _ = FIGURES[scene]
    if key not in result:  # bench --json writes the scene's figures at the top level
        raise SystemExit(f"ab: the {scene} result has no {key!r}")
    return float(result[key])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="the revision to compare against")
    parser.add_argument("--scene", default="drop", choices=sorted(FIGURES))
    parser.add_argument("--n", type=int, nargs="*", default=[64],
                        help="drop: particles per side, one comparison each (default 64)")
    parser.add_argument("--runs", type=int, default=3, help="runs per tree and size")
    parser.add_argument("--seeds", action="store_true",
                        help="drop: run k of either tree starts perturbed by seed k (bench "
                             "--seed k; both revisions need it), so that the medians are over "
                             "trajectories of the chaotic scene as well as the machine's noise")
    parser.add_argument("extra", nargs="*", help="more bench arguments (after --)")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    sizes = args.n if args.scene == "drop" else [None]
    key, larger_better = FIGURES[args.scene]
    tmp = Path(tempfile.mkdtemp(prefix="drapesim-ab-"))
    base = tmp / "base"
    made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base),
                           args.base], capture_output=True, text=True)
    if made.returncode != 0:
        shutil.rmtree(tmp, ignore_errors=True)
        tail = (made.stderr.strip().splitlines() or ["git worktree add failed"])[-1]
        raise SystemExit(f"ab: {tail}")
    try:
        print(f"ab: {args.scene}, {key}, this tree against {args.base}, {args.runs} "
              "alternating runs each", flush=True)
        rows = []
        for n in sizes:
            extra = (["--n", str(n)] if n is not None else []) + args.extra
            figs: dict[str, list[float]] = {"this": [], "base": []}
            for k in range(args.runs):
                seed = ["--seed", str(k)] if args.seeds else []
                for name, tree in (("this", ROOT), ("base", base)):
                    r = bench_once(tree, args.scene, extra + seed, tmp / f"{name}.json")
                    figs[name].append(figure(r, args.scene))
                    size = f" N={n}" if n is not None else ""
                    print(f"  run {k + 1}{size} {name}: {figs[name][-1]:.3f}", flush=True)
            rows.append((n, statistics.median(figs["this"]), statistics.median(figs["base"])))
        print(f"{'N':>5} {'this':>10} {args.base[:10]:>10} {'this/base':>10}")
        for n, this, other in rows:
            label = "-" if n is None else str(n)
            print(f"{label:>5} {this:10.3f} {other:10.3f} {this / other:10.3f}")
        print("(larger is better)" if larger_better else "(smaller is better)")
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)],
                       capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
