"""``drapesim bench SCENE``: the standard benchmark scenes of issue 7, with their figures.

Scenes: ``drop`` (a 1 m cloth of N×N particles dropped on a 0.25 m sphere, 2 s at 30 fps),
``dress`` and ``viewer`` (need the garment pipeline). Prints particles, triangles, time step and
substeps, wall seconds per simulated second, ms per step split into force assembly / CG solve /
collision / other, CG iterations per step, peak memory, the compile/warm-up time (excluded
from the per-step figures), and for ``drop`` the deepest penetration into the sphere and whether
the cloth stays on it. ``--json FILE`` writes the same figures as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from app.arch import ARCH_CHOICES, init_taichi
from app.errors import UserError
from app.scene import SimulationSpec
from physics.linalg.pcg import PRECONDITIONERS

SCENE_CHOICES = ("drop", "dress", "viewer")


def register(sub) -> None:
    from app.pipeline.live import QUALITIES

    p = sub.add_parser("bench", help="run a standard benchmark scene and print its figures",
                       description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", choices=SCENE_CHOICES)
    p.add_argument("--n", type=int, default=None, help="particles per side (drop: default 64)")
    p.add_argument("--spacing", type=float, default=None,
                   help="particle spacing [m] (dress, viewer)")
    p.add_argument("--substeps", type=int, default=None,
                   help="solver steps per output frame (drop: default 1, halved where the "
                        "step-size control needs it)")
    p.add_argument("--repeat", type=int, default=1, help="timed runs; figures are medians")
    p.add_argument("--tolerance", type=float, default=None, metavar="REL",
                   help="stop CG at this relative residual (default: as drapesim simulate, "
                        f"{SimulationSpec.cg_tolerance:g}; the physics default is 1e-5)")
    p.add_argument("--force-tolerance", type=float, default=None, metavar="EPS",
                   help="also stop CG when the residual force per particle is below EPS "
                        "times its weight (default: as drapesim simulate, "
                        f"{SimulationSpec.cg_force_tolerance:g}; 0: the relative residual "
                        "alone)")
    p.add_argument("--arch", default="cpu", choices=ARCH_CHOICES)
    p.add_argument("--precision", default="f64", choices=("f64", "f32"),
                   help="float type of the fields (default f64)")
    p.add_argument("--preconditioner", default=None, choices=PRECONDITIONERS,
                   help="CG preconditioner (default two-level, as the garment pipeline)")
    p.add_argument("--threads", default="one", choices=("one", "all"),
                   help="CPU threads: one (default, as drapesim simulate runs: deterministic) "
                        "or all cores")
    p.add_argument("--quality", default="live", choices=QUALITIES,
                   help="viewer: the viewer's quality (default live: one step per frame, "
                        "1 %% CG residual; full: as drapesim simulate)")
    p.add_argument("--seed", type=int, default=0,
                   help="drop: start run r from positions perturbed by 1 nm random offsets of "
                        "seed SEED + r (default 0: the first run starts exactly as the scene "
                        "is defined); the drop at N = 128 is chaotic, so a median over seeds "
                        "represents it better than repeats of one trajectory")
    p.add_argument("--json", default=None, help="write the figures to this JSON file")
    p.set_defaults(func=run)


def run(args) -> int:
    from app.bench import BenchOptions, format_result, run_scene

    if args.spacing is not None and not args.spacing > 0:
        raise UserError("--spacing must be positive")
    if args.tolerance is not None and not 0.0 < args.tolerance <= 0.1:
        raise UserError("--tolerance must be within (0, 0.1]")
    if args.force_tolerance is not None and not 0.0 <= args.force_tolerance < 1.0:
        raise UserError("--force-tolerance must be within [0, 1)")
    if args.seed < 0:
        raise UserError("--seed must be at least 0")
    init_taichi(args.arch, precision=args.precision, deterministic=args.threads == "one")
    options = BenchOptions(n=args.n, spacing=args.spacing, substeps=args.substeps,
                           repeat=args.repeat, tolerance=args.tolerance,
                           force_tolerance=args.force_tolerance,
                           preconditioner=args.preconditioner, quality=args.quality,
                           seed=args.seed)
    result = run_scene(args.scene, options)
    result.extra["arch"] = args.arch
    result.extra["precision"] = args.precision
    result.extra["threads"] = args.threads
    print(format_result(result))
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(result.to_json(), indent=2) + "\n")
        os.replace(tmp, path)
    return 0
