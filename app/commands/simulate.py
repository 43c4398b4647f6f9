"""``drapesim simulate``: sew and drape a garment on the mannequin and write its run folder.

Stages: the panels are placed around the body, sewn with gravity off (seam attraction, the
body frictionless), then draped with gravity on until the cloth is at rest. The output folder
gets garment.obj (groups per panel, UVs = flat pattern [m]), body.obj, scene.toml,
metrics.json, frames.jsonl and trajectory.npz (render it again with `drapesim render FOLDER`).

Examples:
  drapesim simulate dress --variant a-line --fabric cotton --spacing 0.03 -o out/
  drapesim simulate shirt --save-scene shirt.toml
  drapesim simulate out/scene.toml            # rerun a saved scene exactly
"""

import argparse
import sys


def register(sub) -> None:
    from app.pipeline.arguments import add_scene_arguments

    p = sub.add_parser("simulate", help="sew and drape a garment, write its run folder",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def summary(metrics: dict) -> str:
    """A few lines saying how the run went."""
    m = metrics
    seams = (f"all {m['seams_total']} seams sewn" if m["seams_open"] == 0 else
             f"{m['seams_open']} of {m['seams_total']} seams OPEN ({', '.join(m['open_seams'])})")
    rest = (f"settled at t = {m['settle_time_s']:.2f} s" if m["settled"]
            else "not settled within the draping limit")
    return (f"{m['garment']} in {m['fabric']}: {m['particles']} particles; {seams}, largest gap "
            f"{m['max_seam_gap_m'] * 1000:.1f} mm; {rest}; {m['particles_inside_body']} "
            f"particles inside the body; {'held up by the body' if m['held_up'] else 'NOT held up'}"
            f"\n{m['simulated_s']:.2f} s simulated in {m['wall_s']:.1f} s wall "
            f"({m['wall_s'] / max(m['simulated_s'], 1e-9):.1f} s per simulated s), CG median "
            f"{m['cg_iterations']['median']:.0f} per step"
            + _thread_line(m.get("strain") or {})
            + "".join(f"\nfit: {w}" for w in m.get("fit_warnings", ())))


def _thread_line(strain: dict) -> str:
    """The threads' largest strain and the crossings' largest change of angle, a line."""
    if "shear_max_deg" not in strain:
        return ""
    return (f"\nthreads stretched up to {100 * strain['warp_max']:.1f} % (warp), "
            f"{100 * strain['weft_max']:.1f} % (weft); crossings sheared up to "
            f"{strain['shear_max_deg']:.0f}°, {strain['crossings_past_45_deg']} past 45°")


def run(args) -> int:
    from app.pipeline import init_backend, prepare, run_scene, scene_from_args

    scene = scene_from_args(args)
    init_backend(scene)
    if args.save_scene:
        from pathlib import Path

        prepare(scene)  # refuse a bad scene before writing it anywhere
        scene.save(Path(args.save_scene))
    result = run_scene(scene, progress=not args.quiet)
    print(summary(result.metrics))
    print(f"wrote {result.folder}/: garment.obj body.obj scene.toml metrics.json frames.jsonl "
          "trajectory.npz")
    ok = result.metrics["seams_open"] == 0
    if not ok:
        print("drapesim: the garment did not sew completely (see metrics.json)", file=sys.stderr)
    return 0 if ok else 1
