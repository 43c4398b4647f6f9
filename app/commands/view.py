"""``drapesim view``: a GGUI window that sews and drapes a garment live.

Mouse drag orbits, right-drag or +/- zooms, 1/2/3 front/side/back, space pauses, n steps one
frame, r resets, c cycles the colours (panel, strain, fabric), b toggles the body, g toggles
gravity, q or Esc quits. Takes the same scene options as `drapesim simulate`.

Quality: ``--quality live`` (default) takes one solver step per displayed frame (dt = 1/fps)
and stops the linear solve at a 1 % residual, about twice the frame rate of ``--quality
full``, which simulates exactly as `drapesim simulate` does (an explicit --dt is kept).
"""

import argparse


def register(sub) -> None:
    from app.pipeline.arguments import add_scene_arguments
    from app.pipeline.live import QUALITIES

    p = sub.add_parser("view", help="sew and drape a garment live in a window",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(p, output=False)
    p.add_argument("--size", default="1280x800", help="window size WxH (default 1280x800)")
    p.add_argument("--quality", choices=QUALITIES, default="live",
                   help="live (default): one step per frame and a 1 %% CG residual, for frame "
                        "rate; full: the offline settings of `drapesim simulate`")
    p.add_argument("--quit-after", "--frames", dest="frames", type=int, default=None,
                   metavar="N", help="close after N frames (scripted runs, tests)")
    p.set_defaults(func=run)


def run(args) -> int:
    from app.pipeline import init_backend, prepare, scene_from_args
    from app.pipeline.live import LiveGarment, apply_quality
    from app.render import require_vulkan
    from app.sizes import parse_size
    from app.viewer import run_viewer

    size = parse_size(args.size)
    scene = apply_quality(scene_from_args(args), args.quality, keep_dt=args.dt is not None)
    require_vulkan()
    init_backend(scene)
    sim = LiveGarment(prepare(scene))
    stats = run_viewer(sim, width=size[0], height=size[1], quit_after=args.frames,
                       title=f"drapesim — {scene.label}")
    print(f"viewer: {stats['frames']} frames, {stats['fps']:.1f} fps after the first frame")
    return 0
