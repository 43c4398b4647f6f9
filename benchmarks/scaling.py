"""Scaling study of the standard ``drop`` scene: ms per step against particle count.

Runs ``drapesim bench drop`` (app.bench) at each N (default 32 48 64 96 128, and 192 when the
machine has the memory for it), prints a table and writes ``scaling.json`` and a log-log plot
``scaling.png`` (drawn with OpenCV) to ``--out`` (default benchmarks/out/, git-ignored). The
plot has a dashed slope-1 guide through the first point: linear cost per particle.

    .venv/bin/python benchmarks/scaling.py [--n 32 64 128] [--repeat 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DEFAULT_N = (32, 48, 64, 96, 128)
LARGE_N = 192
LARGE_N_MIN_MEMORY = 8 * 1024 ** 3  # [B] of physical memory before N = 192 is added


def physical_memory() -> int:
    """Physical memory of the machine [B] (0 when unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


def _log_lines(lo: int, hi: int):
    """(log10 position, is a decade) of the grid lines 1..9 × 10^d from decade lo to hi."""
    for d in range(lo, hi + 1):
        for m in range(1, 10):
            pos = d + math.log10(m)
            if pos > hi:
                break
            yield pos, m == 1


def plot_loglog(particles, ms, path: Path, title: str, size=(800, 560)) -> None:
    """Log-log plot of ms per step against particles, with decade grid lines and a slope-1
    guide through the first point, written as PNG with OpenCV."""
    import cv2

    w, h = size
    left, right, top, bottom = 90, 30, 50, 70
    img = np.full((h, w, 3), 255, np.uint8)
    px = np.log10(np.asarray(particles, float))
    py = np.log10(np.asarray(ms, float))
    x0, x1 = math.floor(px.min() - 0.1), math.ceil(px.max() + 0.1)
    y0, y1 = math.floor(py.min() - 0.3), math.ceil(py.max() + 0.3)

    def to_px(lx, ly):
        u = left + (lx - x0) / (x1 - x0) * (w - left - right)
        v = h - bottom - (ly - y0) / (y1 - y0) * (h - top - bottom)
        return int(round(u)), int(round(v))

    grey, black, font = (210, 210, 210), (0, 0, 0), cv2.FONT_HERSHEY_SIMPLEX
    for lx, major in _log_lines(x0, x1):
        cv2.line(img, to_px(lx, y0), to_px(lx, y1), (160, 160, 160) if major else grey, 1)
        if major:
            cv2.putText(img, f"1e{lx:.0f}", (to_px(lx, y0)[0] - 18, h - bottom + 22), font, 0.5,
                        black, 1)
    for ly, major in _log_lines(y0, y1):
        cv2.line(img, to_px(x0, ly), to_px(x1, ly), (160, 160, 160) if major else grey, 1)
        if major:
            cv2.putText(img, f"1e{ly:.0f}", (left - 50, to_px(x0, ly)[1] + 5), font, 0.5,
                        black, 1)
    cv2.rectangle(img, to_px(x0, y1), to_px(x1, y0), black, 1)
    # Slope-1 guide (cost linear in particles) through the first point, dashed.
    for k in range(40):
        a = x0 + (x1 - x0) * k / 40
        b = x0 + (x1 - x0) * (k + 0.5) / 40
        ya, yb = py[0] + (a - px[0]), py[0] + (b - px[0])
        if y0 <= ya <= y1 and y0 <= yb <= y1:
            cv2.line(img, to_px(a, ya), to_px(b, yb), (120, 120, 255), 1, cv2.LINE_AA)
    pts = [to_px(a, b) for a, b in zip(px, py, strict=True)]
    for p, q in zip(pts, pts[1:], strict=False):
        cv2.line(img, p, q, (200, 80, 0), 2, cv2.LINE_AA)
    for p in pts:
        cv2.circle(img, p, 5, (200, 80, 0), -1, cv2.LINE_AA)
    cv2.putText(img, title, (left, 30), font, 0.6, black, 1, cv2.LINE_AA)
    cv2.putText(img, "particles", (w // 2 - 40, h - 20), font, 0.55, black, 1, cv2.LINE_AA)
    cv2.putText(img, "ms/step", (10, top - 12), font, 0.55, black, 1, cv2.LINE_AA)
    cv2.putText(img, "dashed: slope 1 (linear)", (w - 260, h - 20), font, 0.45,
                (120, 120, 255), 1, cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), img):
        raise OSError(f"could not write {path}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=None,
                        help="particles per side (default 32 48 64 96 128 [+192])")
    parser.add_argument("--repeat", type=int, default=1, help="timed runs per N (medians)")
    parser.add_argument("--substeps", type=int, default=None)
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--threads", default="one", choices=("one", "all"),
                        help="CPU threads: one (default, as drapesim bench) or all cores")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "out"))
    args = parser.parse_args(argv)
    sizes = args.n or list(DEFAULT_N) + ([LARGE_N] if physical_memory() >= LARGE_N_MIN_MEMORY
                                         else [])

    from app.arch import init_taichi
    from app.bench import BenchOptions, run_scene

    init_taichi(args.arch, deterministic=args.threads == "one")
    rows = []
    print(f"{'N':>5} {'particles':>9} {'ms/step':>9} {'forces':>8} {'CG':>8} {'collis.':>8} "
          f"{'other':>7} {'CG its':>7} {'solves':>6} {'ms/solve':>8} {'wall/sim s':>10} "
          f"{'pen. mm':>8} {'on':>5}")
    for n in sizes:
        r = run_scene("drop", BenchOptions(n=n, substeps=args.substeps, repeat=args.repeat))
        s = r.ms_per_step_split
        rows.append(r.to_json())
        print(f"{n:>5} {r.particles:>9} {r.ms_per_step:>9.2f} {s['forces']:>8.2f} "
              f"{s['solve']:>8.2f} {s['collision']:>8.2f} {s['other']:>7.2f} "
              f"{r.cg_iterations_median:>7.0f} {r.solves_per_step:>6.3f} {r.ms_per_solve:>8.2f} "
              f"{r.wall_s_per_sim_s:>10.3f} "
              f"{1e3 * r.extra['max_penetration_m']:>8.3f} {str(r.extra['on_sphere']):>5}",
              flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling.json").write_text(json.dumps({"machine": rows[0]["machine"], "rows": rows},
                                                 indent=2) + "\n")
    if len(rows) >= 2:
        p = [r["particles"] for r in rows]
        ms = [r["ms_per_step"] for r in rows]
        slope = np.polyfit(np.log10(p), np.log10(ms), 1)[0]
        per_solve = [r["ms_per_solve"] for r in rows]
        slope_solve = np.polyfit(np.log10(p), np.log10(per_solve), 1)[0]
        print(f"log-log slope of ms/step against particles: {slope:.2f} "
              f"(ms/solve: {slope_solve:.2f})")
        plot_loglog(p, ms, out / "scaling.png",
                    f"drapesim drop: ms per step vs particles (slope {slope:.2f})")
    print(f"wrote {out / 'scaling.json'}" + (f", {out / 'scaling.png'}" if len(rows) >= 2 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
