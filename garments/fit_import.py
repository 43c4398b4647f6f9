"""Placing an imported pattern (GarmentCode) on drapesim's body: landmarks, then clearance.

GarmentCode places flat panels around its own average body (cm, Y up, soles at y = 0). The
placement is fitted to the chosen body in five steps:

1. **Landmarks.** Heights are scaled by the bodies' height ratio (GarmentCode's body is taken
   :data:`GARMENTCODE_BODY_HEIGHT` tall) and the garment's centre axis (the middle of its
   panels' x and z extent) is moved onto the body's torso axis (the middle of the torso
   vertices between 55 % and 70 % of the height).
2. **Rings.** Upright panels joined by vertical seams (side, centre and crotch seams) close
   into rings around the body once sewn. A ring whose top (the :data:`RING_BAND` below its
   top edge that all its panels span; not above the armpit, where armholes open it) has a
   sewn circumference (the panels' widths there, darts left out) less than the body's girth
   there (the convex hull of the torso section, both legs together below the crotch) would
   close inside the body and slide down it; it is moved up to the lowest level where its top
   encloses the body (:func:`ring_shift`). GarmentCode places a skirt below a long bodice,
   not at the waist its top is cut for. Panels of the other rings that then overlap a moved
   ring start :data:`OVERLAP_CLEARANCE` further out there, over it. A ring reaching below
   the floor (trousers longer than the body's legs) is raised to start
   :data:`FLOOR_START` above it.
3. **Wrap.** An upright panel facing front or back (local y up, normal ±z: bodices, skirts,
   trousers) is wrapped around the body's vertical axis, its centre line on the body's
   centre front or back, onto a stack of super-ellipses (exponent :data:`WRAP_EXPONENT`) that
   enclose the body's own torso sections (:func:`garments.drafts.outline.mesh_outline`)
   :data:`CLEARANCE` out, so side seams start near each other; unless that passes within
   half the clearance of a body vertex (an arm or hand beside the hips), when it stays flat.
4. **Sleeves.** Tilted panels facing front or back on one side of the body (GarmentCode's
   front and back sleeve halves, :func:`arm_panels`) are swept along their own arm's centre
   line (:func:`garments.drafts.blocks.arm_path`, as drafted sleeves on a body mesh), each
   turned so that its length runs along the arm and wrapped half round it, on circles whose
   perimeter is the sewn width of that arm's panels, at least :data:`CLEARANCE` off the arm
   and widened where the cap comes nearer the shoulder (:func:`_cleared`), when a flat half
   would start farther than :data:`SWEEP_REACH` from the body (the arm reaches forward or
   bends away from GarmentCode's straight one) and no swept half passes within half the
   clearance of a body vertex; otherwise they stay flat (step 5).
5. **Clearance.** Every other panel (hoods; sleeves left flat) is moved along its own normal so that
   the body part behind it (the body vertices whose projection onto the panel's plane falls
   inside its outline, widened by :data:`FOOTPRINT_MARGIN`) lies :data:`CLEARANCE` behind
   the panel.

Every panel so starts outside the body and close to it; a panel moved by more than
:data:`REPORT_SHIFT` along its normal, moved up with its ring, or wrapped (around the body or
its own arm), is reported. The
fitted pattern's ``style["support"]`` (:func:`support_of`) says where the garment hangs from.

**Fit.** Each closed ring (as many vertical seams as panels) is compared, at every level
it covers once placed, with the body's girth there (:func:`ring_girth_fit`; per leg below
the crotch for trousers): ``style["ring_fit"]`` holds the figures, and a ring shorter than
the body by more than :data:`REPORT_SHORTFALL` is reported with the stretch its fabric must
take round the body to close it (a woven garment smaller than the body by more than its
fabric stretches cannot close: a real result, not a failure of the sewing).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from garments.drafts.outline import mesh_outline
from garments.errors import GarmentError
from garments.landmarks import hull_perimeter
from garments.pattern import Pattern
from garments.placement import Placement, Wrap, frame, quarter_arc

#: Height assumed for the body GarmentCode's example patterns are placed around [m].
GARMENTCODE_BODY_HEIGHT = 1.72
#: Distance from the body to each fitted panel [m].
CLEARANCE = 0.03
#: Outline widening when finding the body part behind a panel [m].
FOOTPRINT_MARGIN = 0.02
#: Exponent of the wrap's cross-sections (2: ellipse; larger: boxier, like a torso).
WRAP_EXPONENT = 2.5
#: Extra distance from the body of a panel part lying over a ring moved up onto it [m].
OVERLAP_CLEARANCE = 0.03
#: Steps and most distance [m] a ring is moved up to enclose the body.
RING_STEP, RING_REACH = 0.005, 0.5
#: Depth below a ring's top edge whose circumference must enclose the body [m].
RING_BAND = 0.05
#: Least height above the floor a panel starts at [m].
FLOOR_START = 0.01
#: Landmark heights of GarmentCode's average body (``mean_all``: height 171.99 cm, head
#: 26.33 cm, waist line 36.89 cm, hips line 23.48 cm, bust line 25.69 cm) [m]: the neck base
#: (height − head), the bust, waist and hip levels. The key is the level a garment whose
#: front and back panels reach up to that height hangs from.
GARMENTCODE_LEVELS = {"shoulder_y": 1.4566, "bust_y": 1.1997, "waist_y": 1.0877,
                      "hip_y": 0.8529}
#: A sleeve's flat halves are swept along the arm when one starts farther than this from
#: the body [m]; nearer, they keep GarmentCode's flat placement (moved clear of the body).
SWEEP_REACH = 0.32
#: Most widenings of a swept sleeve's wrap where it comes too near the body.
CLEAR_STEPS = 6
#: Moves along the normal larger than this are reported [m].
REPORT_SHIFT = 0.01
#: A closed ring shorter than the body's girth by more than this is reported [-] (the
#: girth's own accuracy: sections of vertices 2.4 cm thick, joined with their neighbours).
REPORT_SHORTFALL = 0.005


def _inside_polygon(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(n,) bool, points (n, 2) inside the closed polygon (k, 2) (even-odd rule)."""
    a, b = poly[:-1], poly[1:]
    inside = np.zeros(len(pts), bool)
    x, y = pts[:, 0], pts[:, 1]
    for (x0, y0), (x1, y1) in zip(a, b, strict=True):
        cross = (y0 > y) != (y1 > y)
        if not cross.any():
            continue
        xi = x0 + (y - y0) * (x1 - x0) / np.where(y1 != y0, y1 - y0, 1e-300)
        inside ^= cross & (x < xi)
    return inside


def _widened(outline: np.ndarray, margin: float) -> np.ndarray:
    """The outline pushed out from its centroid by ``margin`` [m] (closed polyline)."""
    c = outline[:-1].mean(axis=0)
    d = outline - c
    r = np.linalg.norm(d, axis=1, keepdims=True)
    return c + d * (1.0 + margin / np.maximum(r, 1e-9))


def torso_axis(vertices: np.ndarray) -> tuple[float, float, float]:
    """Height [m] and torso centre (x, z) [m] of a body's vertices (Y up, soles at 0)."""
    v = np.asarray(vertices, float)
    H = float(v[:, 1].max() - v[:, 1].min())
    band = v[(v[:, 1] > 0.55 * H) & (v[:, 1] < 0.70 * H)]
    band = band[np.abs(band[:, 0] - np.median(band[:, 0])) < 0.2]
    if len(band) < 10:
        raise GarmentError("body mesh has no torso between 55 % and 70 % of its height")
    lo, hi = band.min(axis=0), band.max(axis=0)
    return H, 0.5 * float(lo[0] + hi[0]), 0.5 * float(lo[2] + hi[2])


def _panel_samples(panel, step: float = 0.02) -> np.ndarray:
    """(n, 2) flat points [m]: the outline and a grid inside it."""
    o = panel.outline()
    (x0, y0), (x1, y1) = o.min(axis=0), o.max(axis=0)
    gx, gy = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    g = np.stack([gx.ravel(), gy.ravel()], axis=1)
    return np.vstack([o[:: max(1, len(o) // 200)], g[_inside_polygon(o, g)]])


def _nearest(vertices: np.ndarray, points: np.ndarray) -> float:
    """Smallest distance [m] from any point to any body vertex (inf when none is within
    0.1 m of the points' bounding box)."""
    lo, hi = points.min(axis=0) - 0.1, points.max(axis=0) + 0.1
    vertices = vertices[np.all((vertices >= lo) & (vertices <= hi), axis=1)]
    best = np.inf
    for k in range(0, len(points), 256):
        p = points[k:k + 256]
        d2 = (np.sum(p**2, 1)[:, None] - 2 * p @ vertices.T + np.sum(vertices**2, 1)[None])
        best = min(best, float(np.sqrt(max(d2.min(), 0.0))))
    return best


def body_sections(vertices: np.ndarray) -> tuple[list, list, float]:
    """Horizontal torso sections of a body: heights [m], (x, z) point sets [m] (the torso,
    both legs together below the crotch, every vertex of the slab below the outline's
    lowest section: lower legs and feet; each joined with the sections above and below it,
    so a slab that misses part of the body does not make a notch) and the armpit height [m]
    (the lowest section above 60 % of the height where no gap separates an arm from the
    torso; 75 % of the height when none is found)."""
    from garments.drafts.blocks import body_levels
    from garments.measurements import default_measurements

    outline = mesh_outline(vertices, body_levels(default_measurements()))
    v = np.asarray(vertices, float)
    low = np.arange(0.01, float(outline.heights[0]) - 0.005, 0.02)
    slabs = [v[np.abs(v[:, 1] - y) < 0.012][:, [0, 2]] for y in low]
    H = float(v[:, 1].max() - v[:, 1].min())
    merged = [float(y) for y, r in zip(outline.heights, outline.side_room, strict=True)
              if y > 0.6 * H and not np.isfinite(r)]
    armpit = merged[0] if merged else 0.75 * H
    heights = [*map(float, low), *map(float, outline.heights)]
    loops = [*slabs, *outline.loops]
    # a slab that missed part of the body (too few vertices at a knee) takes its
    # neighbours' points too: each section is the union of itself and the ones beside it
    merged_loops = [np.vstack([lp for lp in loops[max(0, i - 1):i + 2] if len(lp)])
                    for i in range(len(loops))]
    return heights, merged_loops, armpit


def torso_profile(vertices: np.ndarray, cx: float, cz: float, clearance: float,
                  sections: tuple | None = None) -> list:
    """Rows (y, half width, half depth, centre z) [m] of super-ellipses around the body's torso
    sections (:func:`body_sections`, or ``sections`` = its result), each enclosing its
    section's points and ``clearance`` out; centred on x = cx, at the section's own z
    middle."""
    heights, loops, _ = sections if sections is not None else body_sections(vertices)
    rows = []
    for y, loop in zip(heights, loops, strict=True):
        if len(loop) < 8:
            continue
        zc = 0.5 * float(loop[:, 1].min() + loop[:, 1].max())
        x, z = np.abs(loop[:, 0] - cx), np.abs(loop[:, 1] - zc)
        a0, b0 = max(float(x.max()), 0.02), max(float(z.max()), 0.02)
        e = WRAP_EXPONENT
        k = max(1.0, float(np.max((x / a0) ** e + (z / b0) ** e)) ** (1.0 / e))
        rows.append((float(y), k * a0 + clearance, k * b0 + clearance, zc))
    if not rows:
        raise GarmentError("body mesh has no torso sections to wrap panels around")
    return rows


def _upright(R: np.ndarray) -> bool:
    """A panel standing upright, facing front or back (local y up, normal ±z)."""
    return abs(R[1, 1]) > 0.999 and abs(abs(R[2, 2]) - 1.0) < 1e-3


def panel_widths(outline: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """(k,) length [m] of a closed outline's inside along the horizontal lines y = ys [m]
    (darts and other notches left out: the sum of the inside intervals)."""
    a, b = outline[:-1], outline[1:]
    out = np.zeros(len(ys))
    for i, y in enumerate(np.asarray(ys, float)):
        cross = (a[:, 1] > y) != (b[:, 1] > y)
        if not cross.any():
            continue
        t = (y - a[cross, 1]) / (b[cross, 1] - a[cross, 1])
        x = np.sort(a[cross, 0] + t * (b[cross, 0] - a[cross, 0]))
        out[i] = float(np.sum(x[1::2] - x[0::2]))
    return out


def vertical_seams(pattern: Pattern, upright: set) -> list:
    """The seams joining two different upright panels and running more up than across
    (side, centre and crotch seams)."""
    pm = pattern.panel_map
    out = []
    for s in pattern.seams:
        pa, pb = s.a.panel, s.b.panel
        if pa == pb or pa not in upright or pb not in upright:
            continue
        edges = [pm[pa].edge(e) for e in s.a.edges]
        chord = edges[-1].end - edges[0].start
        if abs(chord[1]) > abs(chord[0]):
            out.append(s)
    return out


def panel_rings(pattern: Pattern, upright: set) -> list[list[str]]:
    """Groups of upright panels joined by seams running more up than across
    (:func:`vertical_seams`: the rings a garment closes into around the body), each sorted by
    name."""
    parent = {n: n for n in upright}

    def find(n):
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for s in vertical_seams(pattern, upright):
        parent[find(s.a.panel)] = find(s.b.panel)
    groups: dict[str, list[str]] = {}
    for n in upright:
        groups.setdefault(find(n), []).append(n)
    return sorted(sorted(g) for g in groups.values())


def ring_shift(outlines: list, heights, girths, armpit: float) -> tuple[float, float]:
    """Least upward move [m] (steps of :data:`RING_STEP`, up to :data:`RING_REACH`) after
    which a ring of panels encloses the body near its top: at every level within
    :data:`RING_BAND` below the top edge that all its panels span and that lies 3 cm or more
    below ``armpit``, their summed widths are at least the body's girth there.

    Parameters
    ----------
    outlines : list of (n, 2) float, each panel's outline as (x, world y) [m]
    heights, girths : (k,) float, the body's section heights and girths [m]
    armpit : float, levels above it are not checked (armholes open the ring) [m]

    Returns
    -------
    dy : float, the move [m] (0 when the ring already encloses the body, or when none of
        its levels can be checked); when no move up to RING_REACH makes it enclose the body,
        the move to where it is the least short of the body's girth (the waist, for a
        waistband cut for a slimmer body)
    short : float, how much the girth there exceeds the ring's circumference (0: none)
    """
    lo = max(float(o[:, 1].min()) for o in outlines) + 0.01
    hi = min(float(o[:, 1].max()) for o in outlines) - 0.01
    if hi <= lo:
        return 0.0, 0.0
    ys = np.arange(max(lo, hi - RING_BAND), hi, 0.01)
    w = np.array([panel_widths(o, ys) for o in outlines])
    span = np.all(w > 0, axis=0)
    ys, circ = ys[span], w[:, span].sum(axis=0)
    heights, girths = np.asarray(heights, float), np.asarray(girths, float)
    best, best_dy = np.inf, 0.0
    for dy in np.arange(0.0, RING_REACH + 1e-9, RING_STEP):
        y = ys + dy
        check = (y < armpit - 0.03) & (y >= heights[0]) & (y <= heights[-1])
        if not check.any():
            if dy == 0.0:
                return 0.0, 0.0  # its top lies at the armholes (a bodice): nothing to check
            break
        short = float(np.max(np.interp(y[check], heights, girths) / circ[check])) - 1.0
        if short <= 0.0:
            return float(dy), 0.0
        if short < best - 1e-6:
            best, best_dy = short, float(dy)
    return best_dy, best


def leg_girths(sections: tuple, cx: float, below: float) -> dict:
    """Per leg (side −1: x < cx, +1: x > cx), the body's section heights [m] lower than
    ``below`` [m] and that leg's girth there (the convex hull perimeter of its points) [m]:
    {side: (heights, girths)}."""
    heights, loops, _ = sections
    out = {}
    for side in (-1, 1):
        hs, gs = [], []
        for y, loop in zip(heights, loops, strict=True):
            pts = loop[side * (loop[:, 0] - cx) > 0]
            if y < below and len(pts) >= 3:
                hs.append(float(y))
                gs.append(hull_perimeter(pts))
        out[side] = (np.array(hs), np.array(gs))
    return out


def ring_girth_fit(outlines: list, heights, girths, armpit: float, *, sides=None,
                   crotch: float | None = None, legs: dict | None = None,
                   spans: list | None = None) -> dict | None:
    """How much shorter than the body a closed ring of panels is, at the levels it covers.

    At every level 1 cm apart within the height that all the ring's panels span (as placed),
    where as many of its vertical seams cross as it has panels (``spans``: the (lowest,
    highest) world y of each seam's two sides; the ring is closed only there), 3 cm or more
    below ``armpit`` and within the body's sections, the ring's sewn
    circumference (the summed widths of its panels, :func:`panel_widths`: darts sewn) is
    compared with the body's girth there: shortfall = girth / sewn − 1, the strain the
    fabric must take round the body for the ring to close over it. A trouser ring (``sides``
    not all 0) is compared around the whole body from 2 cm above ``crotch`` up and, from
    5 cm below it down, per leg: the widths of that leg's panels with that leg's girth
    (``legs``, :func:`leg_girths`).

    Parameters
    ----------
    outlines : list of (n, 2) float, each panel's outline as (x, world y) [m]
    heights, girths : (k,) float, the body's section heights and girths [m]
    armpit : float, levels above ``armpit`` − 3 cm are not checked (armholes open the ring) [m]
    sides : list of int, per panel −1 / +1 for a trouser leg's panel, 0 otherwise
    crotch : float, the body's crotch height [m] (needed with leg panels)
    legs : {side: (heights, girths)} per leg below the crotch [m]
    spans : list of ((float, float), (float, float)), the heights [m] each vertical seam of
        the ring covers on its two sides (None: closed at every level)

    Returns
    -------
    None when no level can be checked, else a dict: ``shortfall`` (the largest, [-]; ≤ 0:
    the ring encloses the body everywhere) at ``y`` [m] (``leg``: whether on a leg there),
    ``least`` (the smallest shortfall, [-]), ``y_range`` (the lowest and highest level
    checked) [m] and ``profile`` ([y, shortfall] at every level checked).
    """
    sides = [0] * len(outlines) if sides is None else list(sides)
    lo = max(float(o[:, 1].min()) for o in outlines) + 0.01
    hi = min(float(o[:, 1].max()) for o in outlines) - 0.01
    heights, girths = np.asarray(heights, float), np.asarray(girths, float)
    trousers = any(sides) and crotch is not None and legs is not None
    rows = []  # (y, shortfall, on a leg)
    for y in np.arange(lo, hi, 0.01):
        if y >= armpit - 0.03 or y < heights[0] or y > heights[-1]:
            continue
        if spans is not None and sum(
                1 for (a0, a1), (b0, b1) in spans
                if a0 + 0.005 < y < a1 - 0.005 and b0 + 0.005 < y < b1 - 0.005) < len(outlines):
            continue  # fewer seams than panels across it: open there (a slit, a placket)
        w = np.array([panel_widths(o, np.array([y]))[0] for o in outlines])
        if trousers and y <= crotch - 0.05:
            per_leg = []
            for side in (-1, 1):
                sewn = float(sum(wi for wi, sd in zip(w, sides, strict=True) if sd == side))
                lh, lg = legs.get(side, (np.zeros(0), np.zeros(0)))
                if sewn > 0 and len(lh) and lh[0] <= y <= lh[-1]:
                    per_leg.append(float(np.interp(y, lh, lg)) / sewn - 1.0)
            if per_leg:
                rows.append((float(y), max(per_leg), True))
        elif (not trousers or y >= crotch + 0.02) and np.all(w > 0):
            rows.append((float(y), float(np.interp(y, heights, girths)) / float(w.sum()) - 1.0,
                         False))
    if not rows:
        return None
    worst = max(rows, key=lambda r: r[1])
    return {"shortfall": worst[1], "y": worst[0], "leg": worst[2],
            "least": min(r[1] for r in rows), "y_range": [rows[0][0], rows[-1][0]],
            "profile": [[r[0], r[1]] for r in rows]}


def torso_levels(heights, girths, crotch: float, armpit: float) -> dict:
    """The body's waist (the least girth from 15 cm above ``crotch`` to 5 cm below
    ``armpit``) and hip (the largest girth between the crotch and the waist) heights [m],
    from its section ``heights`` and ``girths`` [m]; {} when no section lies there."""
    h, g = np.asarray(heights, float), np.asarray(girths, float)
    band = (h > crotch + 0.15) & (h < armpit - 0.05)
    if not band.any():
        return {}
    waist = float(h[band][np.argmin(g[band])])
    hips = (h > crotch) & (h < waist)
    return {"waist": waist, **({"hip": float(h[hips][np.argmax(g[hips])])} if hips.any()
                               else {})}


def _level_name(y: float, leg: bool, levels: dict) -> str:
    """Where the level y [m] lies on the body, in words: "the leg", "the waist" or "the hip"
    (within 5 cm of it), else "" (the height alone says it)."""
    if leg:
        return "the leg"
    near = [(abs(y - ly), k) for k, ly in levels.items() if abs(y - ly) < 0.05]
    return f"the {min(near)[1]}" if near else ""


def ring_fit_line(ring: list, fit: dict) -> str:
    """The report line of a ring (``ring``: its panels' names) shorter than the body
    (``fit``: a :func:`ring_girth_fit` result with ``level`` added)."""
    lo, hi = fit["y_range"]
    spread = (f"; {fit['least'] * 100:.1f} % or more at every level from y = {lo:.2f} to "
              f"{hi:.2f} m" if fit["least"] > 0 else "")
    at = f"at {fit['level']} (y = {fit['y']:.2f} m{spread})" if fit["level"] else (
        f"at y = {fit['y']:.2f} m{' (' + spread[2:] + ')' if spread else ''}")
    return (f"ring {'+'.join(ring)} is {fit['shortfall'] * 100:.1f} % shorter than the body "
            f"{at}: the fabric must stretch that much around the body to close it")


def _clearance_rows(rows: list, clearance: float, over: float | None) -> tuple:
    """Profile rows (clearance 0) with ``clearance`` [m] added, and OVERLAP_CLEARANCE more
    below the height ``over`` [m] (in the rows' heights; blended over 3 cm above it)."""
    out = []
    for y, a, b, zc in rows:
        extra = 0.0 if over is None else OVERLAP_CLEARANCE * float(
            np.clip((over + 0.03 - y) / 0.03, 0.0, 1.0))
        c = clearance + extra
        out.append((y, a + c, b + c, zc))
    return tuple(out)


def crotch_height(vertices: np.ndarray, cx: float) -> float:
    """Height [m] of the body's crotch: the lowest vertex within 2 cm of the centre plane
    x = cx [m] between 30 % and 60 % of the height (the legs part below it)."""
    v = np.asarray(vertices, float)
    H = float(v[:, 1].max() - v[:, 1].min())
    near = v[(np.abs(v[:, 0] - cx) < 0.02) & (v[:, 1] > 0.3 * H) & (v[:, 1] < 0.6 * H)]
    return float(near[:, 1].min()) if len(near) else 0.45 * H


def leg_sections(sections: tuple, cx: float, below: float) -> dict:
    """Per leg (side −1: x < cx, +1: x > cx), rows (y, centre x, centre z, half width, half
    depth) [m] of the ellipses enclosing that leg's points of each body section lower than
    ``below`` [m]."""
    heights, loops, _ = sections
    out = {-1: [], 1: []}
    for y, loop in zip(heights, loops, strict=True):
        if y >= below:
            break
        for side in (-1, 1):
            pts = loop[side * (loop[:, 0] - cx) > 0]
            if len(pts) < 4:
                continue
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            c = 0.5 * (lo + hi)
            x, z = np.abs(pts[:, 0] - c[0]), np.abs(pts[:, 1] - c[1])
            a0, b0 = max(float(x.max()), 0.02), max(float(z.max()), 0.02)
            k = max(1.0, float(np.max((x / a0) ** 2 + (z / b0) ** 2)) ** 0.5)
            out[side].append((float(y), float(c[0]), float(c[1]), k * a0, k * b0))
    return out


def _depth_for(a: float, b_min: float, perimeter: float) -> float:
    """Half depth [m] (at least ``b_min``) of the ellipse of half width ``a`` [m] whose
    perimeter is ``perimeter`` [m]."""
    if 4.0 * float(quarter_arc(a, b_min, 2.0)[0]) >= perimeter:
        return b_min
    lo, hi = b_min, max(b_min, perimeter)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if 4.0 * float(quarter_arc(a, mid, 2.0)[0]) < perimeter else (lo, mid)
    return hi


def leg_panels(pattern: Pattern, world3: dict, upright: set, cx: float, crotch: float
               ) -> dict:
    """Upright panels of a trouser leg: reaching 20 cm or more below the body's crotch
    (``crotch`` [m]) with every outline point lower than 5 cm below it on one side of the
    centre plane x = cx [m] (skirts straddle it). ``world3``: each panel's outline placed by
    the landmarks, (n, 3) [m]. Returns {name: side (−1 or +1)}."""
    out = {}
    for n in upright:
        o = world3[n]
        low = o[o[:, 1] < crotch - 0.05]
        if o[:, 1].min() > crotch - 0.2 or len(low) < 2:
            continue
        d = low[:, 0] - cx
        side = -1 if d.mean() < 0 else 1
        if np.all(side * d > -0.01):
            out[n] = side
    return out


def _leg_wrap(name: str, legs: dict, world, world3: dict, leg: list, torso: Wrap,
              t: np.ndarray, R: np.ndarray, ox: float, clearance: float, cx: float,
              cz: float) -> Wrap:
    """The wrap of a trouser leg panel: below its crotch (the outline point nearest the
    centre plane) ellipses around its own leg's sections (``leg``: rows of
    :func:`leg_sections`), ``clearance`` [m] wider, as deep as makes their perimeter the sewn
    width of that leg's panels there, the panel's middle on the leg's front (or back);
    above it ``torso``; positions blended from 2 cm below to 4 cm above the crotch."""
    side = legs[name]
    o = world3[name]
    y_in = float(o[np.argmax(-side * (o[:, 0] - cx)), 1])
    flat = world(name)  # (flat x, world y)
    mine = [n for n, sd in legs.items() if sd == side]
    out = []
    for y, xl, zl, a0, b0 in leg:
        if y > y_in - 0.02:
            break
        ys = np.array([y])
        sewn = sum(float(panel_widths(world(n), ys)[0]) for n in mine)
        a = a0 + clearance
        b = _depth_for(a, b0 + clearance, sewn)
        a_, b_ = flat[:-1], flat[1:]
        cross = (a_[:, 1] > y) != (b_[:, 1] > y)
        if not cross.any():
            continue  # below the hem
        tt = (y - a_[cross, 1]) / (b_[cross, 1] - a_[cross, 1])
        xs = a_[cross, 0] + tt * (b_[cross, 0] - a_[cross, 0])
        mid = 0.5 * float(xs.min() + xs.max())
        out.append((y - t[1], a, b, R[2, 2] * (zl - cz), 2.0, R[0, 0] * (xl - cx), mid - ox))
    if not out:
        return torso
    return replace(torso, lower=Wrap(radius=1.0, profile=tuple(out)),
                   blend=(y_in - 0.02 - t[1], y_in + 0.04 - t[1]))


def arm_panels(pattern: Pattern, world3: dict, cx: float) -> dict:
    """Panels of a sleeve: facing front or back (normal ±z) but tilted (not upright), longer
    than wide, lying wholly on one side of the centre plane x = cx [m] and running more
    across than up (GarmentCode cuts a sleeve in a front and a back half lying in front of
    and behind the arm). ``world3``: each panel's outline placed by the landmarks, (n, 3)
    [m]. Returns {name: side (−1 or +1)}."""
    out = {}
    for p in pattern.panels:
        R = pattern.placement(p.name).rotation
        if p.name not in world3 or _upright(R) or abs(abs(R[2, 2]) - 1.0) > 1e-3:
            continue
        d = world3[p.name][:, 0] - cx
        side = -1 if d.mean() < 0 else 1
        axis = _long_axis(world3[p.name])
        if np.all(side * d > 0) and abs(axis[0]) > abs(axis[1]) * 0.5:
            out[p.name] = side
    return out


def _long_axis(points: np.ndarray) -> np.ndarray:
    """Unit direction (3,) of the largest spread of points (n, 3), its x ≥ 0."""
    c = points - points.mean(axis=0)
    axis = np.linalg.svd(c, full_matrices=False)[2][0]
    return axis if axis[0] >= 0 else -axis


def _turned(outline: np.ndarray, turn: float) -> np.ndarray:
    """Flat points (n, 2) [m] turned counter-clockwise by ``turn`` [deg] (as Wrap.turn)."""
    a = np.radians(turn)
    c, s = np.cos(a), np.sin(a)
    return outline @ np.array([[c, -s], [s, c]]).T


def _sleeve_placements(pattern: Pattern, names: dict, world3: dict,
                       vertices: np.ndarray, cx: float, clearance: float) -> dict:
    """Sleeve panels (``names``: {name: side}, from :func:`arm_panels`) swept along their own
    arm, like a draft's sleeve (:func:`garments.drafts.blocks.arm_path`,
    :func:`~garments.drafts.blocks._wrap_clearing`).

    The panels of one side share GarmentCode's arm axis (the long axis of their placed
    outlines, towards the hand) and so one distance t [m] from the cap top (their outlines'
    point nearest the shoulder). Each panel is turned so that its flat direction towards the
    shoulder becomes its local vertical axis and wrapped around the arm's centre line on
    circles whose perimeter is the sewn width of that side's panels at t (the halves start
    with their seams together), ``clearance`` [m] off the arm at least, its middle on the
    side of the arm it faces (front or back). Returns {name: Placement}.
    """
    from scipy.spatial import cKDTree

    from garments.drafts.blocks import ARM_TRACK_START, _wrap_clearing, arm_path

    pm = pattern.panel_map
    tree = cKDTree(vertices)
    out = {}
    for side in (-1, 1):
        mine = [n for n, sd in names.items() if sd == side]
        if not mine:
            continue
        pts = np.vstack([world3[n] for n in mine])
        ax = sum(_long_axis(world3[n]) for n in mine) * side  # towards the hand
        ax /= np.linalg.norm(ax)
        s0 = float((pts @ ax).min())
        length = float((pts @ ax).max()) - s0
        top = pts.mean(axis=0) + ax * (s0 - float(pts.mean(axis=0) @ ax))
        path = arm_path(vertices, top + ax * ARM_TRACK_START, ax, top, length, side=side,
                        x_min=side * top[0] - 0.01)
        arm = vertices[side * (vertices[:, 0] - cx) > side * (top[0] - cx) - 0.01]
        y_axis = -(path[1] - path[0]) / np.linalg.norm(path[1] - path[0])
        flat = {}
        for n in mine:
            R = pattern.placement(n).rotation
            up = -(R.T @ ax)[:2]
            turn = float(np.degrees(np.arctan2(up[0], up[1])))  # turns `up` onto +y
            o = pm[n].outline()
            origin = o[:-1].mean(axis=0)
            local = _turned(o - origin, turn)
            # t = s − s0 = path_start − local y on every outline point
            start = float(np.mean(world3[n] @ ax + local[:, 1])) - s0
            flat[n] = (R, turn, origin, local, start)
        ts = np.linspace(0.0, length, 41)
        sewn = sum(panel_widths(flat[n][3], flat[n][4] - ts) for n in mine)
        for n in mine:
            R, turn, origin, local, start = flat[n]
            z = R[:, 2] - y_axis * (R[:, 2] @ y_axis)
            rot = frame(np.cross(y_axis, z / np.linalg.norm(z)), y_axis)
            rows = []
            a_, b_ = local[:-1], local[1:]
            for t, c in zip(ts, sewn, strict=True):
                y = start - t
                cross = (a_[:, 1] > y) != (b_[:, 1] > y)
                if not cross.any() or c <= 0:
                    continue
                tt = (y - a_[cross, 1]) / (b_[cross, 1] - a_[cross, 1])
                xs = a_[cross, 0] + tt * (b_[cross, 0] - a_[cross, 0])
                r = max(c / (2.0 * np.pi), clearance)
                rows.append((y, r, r, 0.0, 2.0, 0.0, 0.5 * float(xs.min() + xs.max())))
            if len(rows) < 2:
                continue
            rows = rows[::-1]  # heights increasing
            w = _wrap_clearing(Wrap(rows[0][1], profile=tuple(rows), turn=turn), arm, path,
                               start)
            out[n] = _cleared(Placement(path[0] - y_axis * start, rot, w, origin, path=path,
                                        path_start=start), pm[n], tree, clearance)

    return out


def _cleared(pl: Placement, panel, tree, clearance: float) -> Placement:
    """A swept sleeve placement whose profile rows are widened (up to :data:`CLEAR_STEPS`
    times) where a sample of the panel (:func:`_panel_samples`) within 2 cm of the row's
    height lies closer than ``clearance`` [m] to a body vertex (``tree``: a KD-tree of them):
    the cap by the shoulder and chest, which the arm's own clearing leaves as cut."""
    samples = _panel_samples(panel)
    y = _turned(samples - pl.origin, pl.wrap.turn)[:, 1]
    for _ in range(CLEAR_STEPS):
        d = tree.query(pl.apply(samples))[0]
        if d.min() >= clearance:
            break
        prof = np.array(pl.wrap.profile)
        for k, yk in enumerate(prof[:, 0]):
            band = np.abs(y - yk) < 0.02
            if band.any() and d[band].min() < clearance:
                prof[k, 1:3] += clearance - d[band].min() + 0.005
        pl = replace(pl, wrap=replace(pl.wrap, radius=float(prof[0, 1]), profile=prof))
    return pl


def _sweep_sleeves(pattern: Pattern, arms: dict, sleeves: dict, placements: dict,
                   report: list, vertices: np.ndarray, clearance: float) -> None:
    """Step 4: replace an arm's flat sleeve halves (``placements``, ``arms``: {name: side})
    by their swept placements (``sleeves``) where a flat half starts farther than
    :data:`SWEEP_REACH` from the body (an arm reaching forward or bent away from GarmentCode's
    straight one) and no swept half comes within half the clearance of the body; ``report``
    gets one line per swept panel instead of its flat move."""
    from scipy.spatial import cKDTree

    tree = cKDTree(vertices)
    pm = pattern.panel_map
    for side in (-1, 1):
        mine = [n for n, sd in arms.items() if sd == side and n in sleeves]
        if not mine:
            continue
        samples = {n: _panel_samples(pm[n]) for n in mine}
        far = max(float(tree.query(placements[n].apply(samples[n]))[0].max()) for n in mine)
        if far <= SWEEP_REACH or any(
                tree.query(sleeves[n].apply(samples[n]))[0].min() <= 0.5 * clearance
                for n in mine):
            continue
        for n in mine:
            placements[n] = sleeves[n]
            report[:] = [r for r in report if not r.startswith(f"panel {n}: moved")]
            report.append(f"panel {n}: wrapped around its own arm along the arm's centre line, "
                          f"{clearance * 100:.0f} cm off it at least (flat, its arm's halves "
                          f"started up to {far * 100:.0f} cm from the body)")


def _arms_join(heights: list, loops: list) -> float:
    """The lowest section height [m] above 60 % of the body's top section whose points
    spread more than 25 % wider in x than the section below (the arms joining the torso
    section; a section takes its neighbours' points, so this may lie below the armpit
    :func:`body_sections` finds); inf when none does."""
    top = 0.6 * float(heights[-1])
    for k in range(1, len(heights)):
        if heights[k] > top and len(loops[k]) and len(loops[k - 1]) and (
                np.ptp(loops[k][:, 0]) > 1.25 * np.ptp(loops[k - 1][:, 0])):
            return float(heights[k])
    return np.inf


def _ring_fits(pattern: Pattern, upright: set, world, sections: tuple, girths: list,
               cx: float, crotch: float, leg_side: dict) -> list[dict]:
    """:func:`ring_girth_fit` of every closed ring (:func:`panel_rings` of two or more panels
    joined by as many vertical seams as it has panels) at its fitted height (``world``: a
    panel's outline as (flat x, world y)), with ``panels`` (its names) and ``level`` (where
    its largest shortfall lies, in words) added."""
    heights, loops, armpit = sections
    armpit = min(armpit, _arms_join(heights, loops))
    levels = torso_levels(heights, girths, crotch, armpit)
    legs = leg_girths(sections, cx, crotch)
    pm = pattern.panel_map
    lift = {n: float(world(n)[0, 1] - pm[n].outline()[0, 1]) for n in upright}

    def span(side) -> tuple[float, float]:  # world heights of one side of a seam
        y = np.concatenate([pm[side.panel].edge(e).points_at_fractions(
            np.linspace(0.0, 1.0, 9))[:, 1] for e in side.edges]) + lift[side.panel]
        return float(y.min()), float(y.max())

    seams = vertical_seams(pattern, upright)
    out = []
    for ring in panel_rings(pattern, upright):
        mine = [s for s in seams if s.a.panel in ring]
        if len(ring) < 2 or len(mine) < len(ring):
            continue  # not closed round the body
        spans = [(span(s.a), span(s.b)) for s in mine]
        fit = ring_girth_fit([world(n) for n in ring], heights, girths, armpit,
                             sides=[leg_side.get(n, 0) for n in ring], crotch=crotch,
                             legs=legs, spans=spans)
        if fit is not None:
            out.append({"panels": list(ring), **fit,
                        "level": _level_name(fit["y"], fit["leg"], levels)})
    return out


def fit_imported(pattern: Pattern, vertices, *, clearance: float = CLEARANCE,
                 source_height: float = GARMENTCODE_BODY_HEIGHT, wrap: bool = True
                 ) -> tuple[Pattern, list[str]]:
    """Fit an imported pattern's flat placements to a body (see module docstring).

    Parameters
    ----------
    pattern : Pattern whose placements are flat (no wrap or path)
    vertices : (n, 3) float, body vertices [m], Y up, soles at y = 0, facing +Z
    clearance : float, distance from the body part behind each panel [m]
    source_height : float, height of the body the pattern was placed around [m]
    wrap : bool, wrap upright front and back panels around the body (else all stay flat)

    Returns
    -------
    pattern : Pattern with fitted placements
    report : list of str, one line per ring moved up, per panel wrapped, per panel moved
        more than REPORT_SHIFT by the clearance step (and one per panel with no body behind
        it), per closed ring shorter than the body by more than REPORT_SHORTFALL
        (``style["ring_fit"]``: the figures of every closed ring, see :func:`_ring_fits`;
        ``style["fit_warnings"]``: those lines)
    """
    v = np.asarray(vertices, float)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 100:
        raise GarmentError(f"body vertices must have shape (n >= 100, 3), not {v.shape}")
    H, cx, cz = torso_axis(v)
    scale = H / source_height
    sections = body_sections(v)
    heights, loops, armpit = sections
    girths = [hull_perimeter(lp) if len(lp) >= 3 else 0.0 for lp in loops]
    # the garment's own centre axis (x and z middle of its placed outlines)
    placed = {p.name: pattern.placement(p.name).apply(p.outline()) for p in pattern.panels}
    allp = np.vstack(list(placed.values()))
    gx = 0.5 * float(allp[:, 0].min() + allp[:, 0].max())
    gz = 0.5 * float(allp[:, 2].min() + allp[:, 2].max())
    # 1. landmarks: each panel's centroid mapped; the panel keeps its size and orientation
    moved, report = {}, []
    for p in pattern.panels:
        pl = pattern.placement(p.name)
        if pl.wrap is None and pl.path is None:
            c3 = pl.apply(p.outline()[:-1].mean(axis=0)[None])[0]
            moved[p.name] = pl.translation + np.array([cx - gx, c3[1] * (scale - 1.0),
                                                       cz - gz])
    # 2. rings: moved up until they enclose the body
    pm = pattern.panel_map
    upright = {n for n in moved if _upright(pattern.placement(n).rotation)}

    def world(n):  # outline as (flat x, world y)
        o = pm[n].outline()
        return np.stack([o[:, 0], o[:, 1] - pattern.placement(n).origin[1] + moved[n][1]], 1)

    tops = []  # (new top of a moved ring, its panels)
    reaches_floor = False
    for ring in panel_rings(pattern, upright):
        dy, short = ring_shift([world(n) for n in ring], heights, girths, armpit)
        why = []
        if short > 0:
            why.append(f"{dy * 100:.1f} cm to where its top is the least short of the body's "
                       f"girth ({short * 100:.1f} %; shorter everywhere within "
                       f"{RING_REACH * 100:.0f} cm)")
        elif dy > 0:
            why.append(f"{dy * 100:.1f} cm to where its top's sewn width encloses the body")
        low = min(float(world(n)[:, 1].min()) for n in ring) + dy
        if low < FLOOR_START + 0.02:
            reaches_floor = True  # the hems reach the floor: they may rest on it
        if low < FLOOR_START:
            why.append(f"{(FLOOR_START - low) * 100:.1f} cm to start above the floor "
                       "(longer than the body's legs)")
            dy += FLOOR_START - low
        for n in ring if why else ():
            report.append(f"panel {n}: moved up with its ring ({'+'.join(ring)}) "
                          + ", then ".join(why))
        if dy > 0:
            for n in ring:
                moved[n] = moved[n] + np.array([0.0, dy, 0.0])
            tops.append((max(float(world(n)[:, 1].max()) for n in ring), set(ring)))
    base_rows = torso_profile(v, cx, cz, 0.0, sections)
    crotch = crotch_height(v, cx)
    world3 = {n: pattern.placement(n).apply(pm[n].outline())
              - pattern.placement(n).translation + moved[n] for n in upright}
    leg_side = leg_panels(pattern, world3, upright, cx, crotch)
    legs = leg_side if wrap else {}
    ring_fit = _ring_fits(pattern, upright, world, sections, girths, cx, crotch, leg_side)
    too_small = [ring_fit_line(f["panels"], f) for f in ring_fit
                 if f["shortfall"] > REPORT_SHORTFALL]
    report.extend(too_small)
    tilted = {n: pattern.placement(n).apply(pm[n].outline())
              - pattern.placement(n).translation + moved[n] for n in moved if n not in upright}
    arms = arm_panels(pattern, tilted, cx) if wrap else {}
    sleeves = _sleeve_placements(pattern, arms, tilted, v, cx, clearance) if arms else {}
    leg_rows = leg_sections(sections, cx, crotch)
    placements = {}
    for p in pattern.panels:
        pl = pattern.placement(p.name)
        if p.name not in moved:
            placements[p.name] = pl
            continue
        t, R = moved[p.name], pl.rotation
        y_lo, y_hi = (float(f(world(p.name)[:, 1])) for f in (np.min, np.max))
        over = max((top for top, ring in tops
                    if p.name not in ring and y_lo < top < y_hi + 0.03), default=None)
        if wrap and p.name in upright:
            ox = (cx - t[0]) / R[0, 0]  # the flat x on the body's centre line
            oy = pl.origin[1]
            rows = [(y - t[1], a, b, R[2, 2] * (zc - cz), WRAP_EXPONENT)
                    for y, a, b, zc in _clearance_rows(base_rows, clearance, over)]
            w = Wrap(radius=1.0, profile=tuple(rows))
            if p.name in legs:
                w = _leg_wrap(p.name, legs, world, world3, leg_rows[legs[p.name]], w, t, R,
                              ox, clearance, cx, cz)
            wrapped = Placement(np.array([cx, t[1], cz]), R, w, np.array([ox, oy]))
            if _nearest(v, wrapped.apply(_panel_samples(p))) > 0.5 * clearance:
                placements[p.name] = wrapped
                report.append(f"panel {p.name}: wrapped around the body "
                              f"{clearance * 100:.0f} cm off its torso sections"
                              + (", around its own leg below its crotch"
                                 if p.name in legs else "")
                              + ("" if over is None else
                                 f", {OVERLAP_CLEARANCE * 100:.0f} cm more over a ring below"))
                continue
            # an arm or hand lies in the way: the panel stays flat, moved clear below
        # 5. clearance: along the normal, off the body part behind the panel
        c2 = p.outline()[:-1].mean(axis=0)
        n = R[:, 2]
        rel = v - (R @ np.append(c2 - pl.origin, 0.0) + t)
        uv = np.stack([rel @ R[:, 0], rel @ R[:, 1]], axis=1) + (c2 - pl.origin)
        foot = _inside_polygon(_widened(p.outline(), FOOTPRINT_MARGIN), uv + pl.origin)
        if not foot.any():
            report.append(f"panel {p.name}: no body behind it; placed by landmarks only")
            placements[p.name] = Placement(t, R, None, pl.origin)
            continue
        height = float((rel[foot] @ n).max())  # the body's furthest point along the normal
        shift = height + clearance + (0.0 if over is None else OVERLAP_CLEARANCE)
        t = t + shift * n
        if abs(shift) > REPORT_SHIFT:
            way = "outward" if shift > 0 else "inward"
            report.append(f"panel {p.name}: moved {abs(shift) * 100:.1f} cm {way} to start "
                          f"{clearance * 100:.0f} cm off the body")
        placements[p.name] = Placement(t, R, None, pl.origin)
    _sweep_sleeves(pattern, arms, sleeves, placements, report, v, clearance)
    style = {**(pattern.style or {}), "support": support_of(pattern, reaches_floor),
             "ring_fit": ring_fit, "fit_warnings": too_small}
    return replace(pattern, placements=placements, style=style), report


def support_of(pattern: Pattern, reaches_floor: bool = False) -> dict:
    """Where an imported garment hangs from, decided from its own (unfitted) placement: the
    :data:`GARMENTCODE_LEVELS` key nearest to the top of its upright front and back panels
    (``shoulder_y`` for tops, dresses and jumpsuits, ``waist_y`` for skirts and trousers cut
    to the waist); whether a panel reaches 6 cm above GarmentCode's neck base (a hood: the
    garment's top may lie above the neck); and whether the fitted hems reach the floor.
    ``app.pipeline.run`` reads it to tell whether the garment is held up."""
    tops, above_neck = [], False
    for p in pattern.panels:
        pl = pattern.placement(p.name)
        top = float(pl.apply(p.outline())[:, 1].max())
        if _upright(pl.rotation):
            tops.append(top)
        above_neck |= top > GARMENTCODE_LEVELS["shoulder_y"] + 0.06
    top = max(tops) if tops else GARMENTCODE_LEVELS["shoulder_y"]
    level = min(GARMENTCODE_LEVELS, key=lambda k: abs(GARMENTCODE_LEVELS[k] - top))
    return {"level": level, "above_neck": bool(above_neck), "reaches_floor": bool(reaches_floor)}
