"""Pattern blocks shared by the drafts: bodice, skirt and sleeve outlines, and the placements
that put them around the body.

Flat coordinates [m]: x across the panel with x = 0 on its centre line, y up from the panel's
bottom edge; each panel is drawn as seen from the garment's outside. The body's levels and
torso sections are the mannequin's (:mod:`garments.drafts.outline`), so a draft fits the
mannequin built from the same measurements; :func:`garments.drafts.fit_to_body` re-places a
pattern around the sections of any other body mesh.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from garments.drafts.outline import (
    BodyLevels,
    BodyOutline,
    levels_from,
    mannequin_outline,
    placement_body,
)
from garments.edges import Edge
from garments.errors import GarmentError
from garments.mannequin import mannequin_levels
from garments.measurements import Measurements
from garments.panel import Panel
from garments.placement import Placement, Wrap, frame, quarter_arc, section_curve

#: Smallest room [m] a wrapped panel keeps beside the torso, and in front of or behind it,
#: when it is pulled in towards its seam partner.
MIN_SIDE_MARGIN = 0.005
MIN_DEPTH_MARGIN = 0.012
#: Largest extra room [m] a wrapped panel takes so that its sides meet its partner's.
MAX_EXTRA = 0.035
#: ... and how far [m] the side point may move forward or back from mid-depth for that.
MAX_CENTRE_SHIFT = 0.02
#: Clearance [m] of a sleeve's wrap around the arm (girth / 2π).
SLEEVE_CLEARANCE = 0.025
#: A loaded body's arm can widen a sleeve from this far [m] below the cap top.
SLEEVE_FIT_START = 0.06
#: Distance [m] along the arm axis from the arm root where a loaded body's arm centre line
#: is first taken (nearer the root the shoulder's vertices pull it towards the torso).
ARM_TRACK_START = 0.10


def body_levels(m: Measurements) -> BodyLevels:
    """Levels and left arm axis of the mannequin drafted from ``m``
    (:func:`~garments.drafts.outline.placement_body`)."""
    return levels_from(mannequin_levels(placement_body(m)))


def shoulder_reach(m: Measurements, lv: BodyLevels) -> float:
    """How much higher [m] than the body's shoulder and neck levels a bodice panel reaches.

    A bodice runs up the body's surface and over the top of the shoulder to a seam on the
    shoulder line, so its flat height is the back length measured along the body (nape to
    waist, ``m.back_length``), not the vertical distance between the levels; the difference
    is the length that goes over the shoulder. Placed upright, that extra length stands above
    the shoulder, where the seam attraction can fold it over onto the shoulder.
    """
    return max(m.back_length - (lv.neck_y - lv.waist_y), 0.0)


def front_allowance(m: Measurements) -> float:
    """Extra height [m] of a front bodice over the back: the bust's projection in front of
    the waist, (bust − waist)/(2π) (the difference of the radii of circles of those girths).
    A dart-less front runs over the bust, so it needs that much more length to reach the
    shoulder than the back does."""
    return max(m.bust - m.waist, 0.0) / (2.0 * np.pi)


def body_outline(m: Measurements) -> BodyOutline:
    """Levels and torso sections of the mannequin drafted from ``m``
    (:func:`~garments.drafts.outline.placement_body`)."""
    return mannequin_outline(placement_body(m))


def _mirror(edge: Edge, name: str) -> Edge:
    """Mirror image (x → −x) of an edge, traversed the other way (keeps CCW outlines)."""
    pts = edge.points * np.array([-1.0, 1.0])
    return Edge(name, edge.kind, pts[::-1].copy(), edge.bulge)


def symmetric_panel(name: str, bottom: Edge, right: list[Edge], top_right: list[Edge],
                    top_middle: Edge | None, grain=(0.0, 1.0)) -> Panel:
    """A panel symmetric about x = 0 from its right half.

    ``bottom`` spans the full width (left to right); ``right`` runs from the bottom-right
    corner up; ``top_right`` continues from the top-right corner towards the centre line, and
    ``top_middle`` (optional) crosses the centre line. Right-half edge names end in ``_r``; the
    mirrored left half gets ``_l``.
    """
    left_top = [_mirror(e, e.name[:-2] + "_l") for e in reversed(top_right)]
    left = [_mirror(e, e.name[:-2] + "_l") for e in reversed(right)]
    top = list(top_right) + ([top_middle] if top_middle else []) + left_top
    edges = [bottom] + list(right) + top + left
    sides = {
        "bottom": [bottom.name],
        "right": [e.name for e in right],
        "top": [e.name for e in top],
        "left": [e.name for e in left],
    }
    return Panel(name, edges, sides, np.asarray(grain, float))


def neckline(name: str, neck_x: float, neck_y: float, depth: float,
             start_angle_deg: float = 45.0) -> Edge:
    """Right half of a neckline: cubic from the side neck point (x, y) [m] down to the centre
    line ``depth`` [m] lower, leaving the neck point ``start_angle_deg`` below horizontal and
    meeting the centre line square."""
    b = np.radians(start_angle_deg)
    reach = min(0.6 * neck_x, 0.6 * depth / np.sin(b))
    c0 = (neck_x - reach * np.cos(b), neck_y - reach * np.sin(b))
    return Edge.cubic(name, (neck_x, neck_y), c0, (0.45 * neck_x, neck_y - depth),
                      (0.0, neck_y - depth))


def armhole(name: str, underarm, shoulder, across_x: float) -> Edge:
    """Cubic armhole from the underarm point up to the shoulder point, passing inside
    ``across_x`` (half the across-front/back width) [m]."""
    (x0, y0), (x1, y1) = underarm, shoulder
    h = y1 - y0
    return Edge.cubic(name, (x0, y0), (x0 - 0.4 * (x0 - across_x), y0 + 0.28 * h),
                      (across_x, y0 + 0.62 * h), (x1, y1))


def bodice_panel(name: str, *, bottom_name: str, bottom_half: float, chest_half: float,
                 side_height: float, shoulder, neck, neck_depth: float, across_half: float,
                 waist_half: float | None = None, waist_height: float | None = None) -> Panel:
    """Bodice (or shirt body) panel: bottom = waist or hem, sides = side seam + armhole,
    top = shoulders + neckline.

    Parameters (all [m]): half widths at the bottom and at the underarm, side seam height,
    shoulder point (x, y), side neck point (x, y), neckline depth below the neck point, half
    across-front/back width; optional waist half width and height for a shaped side seam.
    """
    p0, p1 = (bottom_half, 0.0), (chest_half, side_height)
    if waist_half is None:
        side = Edge.line("side_r", p0, p1)
    else:
        d = 0.35 * min(waist_height, side_height - waist_height)
        side = Edge.cubic("side_r", p0, (waist_half, waist_height - d),
                          (waist_half, waist_height + d), p1)
    arm = armhole("armhole_r", p1, shoulder, across_half)
    shoulder_edge = Edge.line("shoulder_r", shoulder, neck)
    neck_edge = neckline("neckline_r", neck[0], neck[1], neck_depth)
    bottom = Edge.line(bottom_name, (-bottom_half, 0.0), (bottom_half, 0.0))
    return symmetric_panel(name, bottom, [side, arm], [shoulder_edge, neck_edge], None)


def skirt_panel(name: str, *, waist_half: float, hip_half: float, hip_drop: float,
                length: float, flare_deg: float) -> Panel:
    """Skirt panel: top = waist, sides = side seams (hip curve, then straight at
    ``flare_deg`` from vertical), bottom = hem (an arc square to the side seams).

    Parameters (all [m] unless stated): half widths at the waist and the hip, hip depth below
    the waist, length at the centre line, flare angle of each side seam [deg].
    """
    a = np.radians(flare_deg)
    lower = length - hip_drop
    if a > np.radians(0.5):
        hem_half = hip_half + lower * np.tan(a)
        rho = hem_half / np.sin(a)
        y_corner = rho * (1.0 - np.cos(a))
        hem = Edge.arc("hem", (-hem_half, y_corner), (hem_half, y_corner), np.tan(a / 2))
    else:
        hem_half, y_corner = hip_half, 0.0
        hem = Edge.line("hem", (-hem_half, 0.0), (hem_half, 0.0))
    hip_y = length - hip_drop
    if y_corner >= hip_y - 0.05:
        raise GarmentError(f"panel {name!r}: flare {flare_deg}° is too wide for this length")
    # side seam: flare line up to the hip, then a curve in to the waist
    side = Edge.cubic(
        "side_r", (hem_half, y_corner),
        (hip_half + (hem_half - hip_half) * 0.35, y_corner + 0.65 * (hip_y - y_corner)),
        (hip_half + 0.25 * (hip_half - waist_half), hip_y + 0.5 * hip_drop),
        (waist_half, length),
    )
    waist = Edge.line("waist", (waist_half, length), (-waist_half, length))
    return Panel(name, [hem, side, waist, _mirror(side, "side_l")],
                 {"bottom": ["hem"], "right": ["side_r"], "top": ["waist"], "left": ["side_l"]},
                 np.array([0.0, 1.0]))


def _cap_half(wb: float, yb: float, cap_h: float) -> Edge:
    return Edge.cubic("cap", (wb, yb), (0.55 * wb, yb + 0.12 * cap_h), (0.38 * wb, yb + cap_h),
                      (0.0, yb + cap_h))


def cap_half_width(target_length: float, yb: float, cap_h: float) -> float:
    """Half width [m] of a sleeve at the biceps line so that one half of a cap of height
    ``cap_h`` has arc length ``target_length`` (bisection)."""
    lo, hi = 0.02, 0.6
    if _cap_half(hi, yb, cap_h).length < target_length:
        raise GarmentError("sleeve cap cannot reach the armhole length; raise the cap height")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _cap_half(mid, yb, cap_h).length < target_length:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sleeve_panel(name: str, *, front_cap_length: float, back_cap_length: float, cap_height: float,
                 underarm_length: float, hem_half: float, back_on_right: bool) -> Panel:
    """Set-in sleeve: bottom = hem/cuff line, sides = underarm seams, top = cap (two halves).

    Each cap half's half width is found so its arc length is the given cap length [m]
    (armhole length plus that half's share of the ease). ``back_on_right``: the back half of
    the cap is on the x > 0 side (the body's left sleeve seen from outside); else mirrored.
    """
    lengths = (back_cap_length, front_cap_length)
    names = ("cap_back", "cap_front")
    if not back_on_right:
        lengths, names = lengths[::-1], names[::-1]
    wr = cap_half_width(lengths[0], underarm_length, cap_height)
    wl = cap_half_width(lengths[1], underarm_length, cap_height)
    cap_r = _cap_half(wr, underarm_length, cap_height).renamed(names[0])
    cap_l = _mirror(_cap_half(wl, underarm_length, cap_height), names[1])
    # shift the hem by half the difference so both underarm seams have the same length
    shift = 0.5 * (wr - wl)
    hr, hl = hem_half + shift, hem_half - shift
    hem = Edge.line("hem", (-hl, 0.0), (hr, 0.0))
    right = Edge.line("underarm_r", (hr, 0.0), (wr, underarm_length))
    left = Edge.line("underarm_l", (-wl, underarm_length), (-hl, 0.0))
    return Panel(name, [hem, right, cap_r, cap_l, left],
                 {"bottom": ["hem"], "right": ["underarm_r"], "top": [cap_r.name, cap_l.name],
                  "left": ["underarm_l"]}, np.array([0.0, 1.0]))


def _crossing_x(poly: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """(k,) float, largest |x| [m] where the polyline (n, 2) crosses heights ``ys`` (k,) [m]
    (NaN where it does not)."""
    (x0, y0), (x1, y1) = poly[:-1].T, poly[1:].T
    ys = np.asarray(ys, float)[:, None]
    hit = ((y0 - ys) * (y1 - ys) <= 0) & (y0 != y1)
    x = x0 + (ys - y0) / np.where(y0 == y1, 1.0, y1 - y0) * (x1 - x0)
    return np.where(hit.any(axis=1), np.max(np.where(hit, np.abs(x), -np.inf), axis=1), np.nan)


def half_width_at(panel: Panel, ys: np.ndarray) -> np.ndarray:
    """(k,) float, largest |x| [m] of a panel's outline at flat heights ``ys`` [m] (NaN where
    the panel has no points)."""
    return _crossing_x(panel.outline(), ys)


def seam_half_width(panel: Panel, ys: np.ndarray) -> np.ndarray:
    """(k,) float, |x| [m] of the panel's right side at flat heights ``ys`` [m]: the side's
    lowest point below it, the top edges (shoulders) above it."""
    side = np.vstack([e.polyline for e in panel.side_edges("right")])
    ys = np.asarray(ys, float)
    (_, lo), (_, hi) = panel.bounds()
    y_lo, y_hi = side[:, 1].min(), side[:, 1].max()
    low = abs(float(side[np.argmin(side[:, 1]), 0]))
    on_side = _crossing_x(side, np.clip(ys, y_lo, y_hi))
    above = half_width_at(panel, np.clip(ys, lo + 1e-6, hi - 1e-6))
    return np.where(ys < y_lo, low, np.where(ys > y_hi, above, on_side))


def _enclosing_sections(outline: BodyOutline, rows: np.ndarray, exponent: float) -> np.ndarray:
    """(k, 5) half width, front half depth, back half depth, centre z and side room [m] of the
    super-ellipses (exponent ``exponent``) around the outline's loops ``rows``, each the
    largest of itself and its neighbours (so the linear interpolation between rows stays
    outside the body)."""
    out = []
    for k in rows:
        p = outline.loops[k]
        zc = 0.5 * (p[:, 1].max() + p[:, 1].min())
        w = max(float(np.abs(p[:, 0]).max()), 1e-3)
        df, db = max(p[:, 1].max() - zc, 1e-3), max(zc - p[:, 1].min(), 1e-3)
        z = p[:, 1] - zc
        d = np.where(z >= 0, df, db)
        s = max(1.0, float(np.max((np.abs(p[:, 0]) / w) ** exponent
                                  + (np.abs(z) / d) ** exponent)) ** (1.0 / exponent))
        out.append((s * w, s * df, s * db, zc, outline.side_room[k]))
    sec = np.array(out)
    grown = sec.copy()
    for shift in (-1, 1):
        nb = np.roll(sec, shift, axis=0)
        nb[0 if shift == 1 else -1] = sec[0 if shift == 1 else -1]
        grown[:, 1:3] = np.maximum(grown[:, 1:3], nb[:, 1:3])
        # a row with the arm apart keeps its width where the neighbour has the arm joined
        same = (np.isinf(sec[:, 4]) | np.isfinite(nb[:, 4])
                | (outline.heights[rows] < outline.levels.waist_y))
        grown[:, 0] = np.where(same, np.maximum(grown[:, 0], nb[:, 0]), grown[:, 0])
        grown[:, 4] = np.minimum(grown[:, 4], nb[:, 4])
    return grown


def _bisect(f, lo: np.ndarray, hi: np.ndarray, iterations: int = 22) -> np.ndarray:
    """Per row, the x in [lo, hi] where the increasing f(x) crosses 0 (lo or hi beyond)."""
    lo, hi = np.array(lo, float), np.array(hi, float)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        below = f(mid) < 0
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def _point_at_arc(a, b, e, amp, folds: int, s) -> np.ndarray:
    """(k, 2) float, the point [m] at arc length ``s`` (k,) [m] from the front point of each
    row's cross-section (the side point beyond the quarter)."""
    phi = np.linspace(0.0, 0.5 * np.pi, 129)[:, None]
    c = section_curve(phi, a[None], b[None], e[None], amp[None], folds)  # (129, k, 2)
    arc = np.concatenate([np.zeros((1, c.shape[1])),
                          np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=-1), axis=0)])
    out = np.empty((c.shape[1], 2))
    for k in range(c.shape[1]):
        out[k] = [np.interp(s[k], arc[:, k], c[:, k, j]) for j in (0, 1)]
    return out


def _fit_rows(sec: np.ndarray, tf: np.ndarray, tb: np.ndarray, *, exponent: float,
              side_margin: float, depth_margin: float, max_extra: float, amp: np.ndarray,
              folds: int):
    """Cross-sections around the enclosing sections ``sec`` (:func:`_enclosing_sections`)
    whose quarter arcs reach the front and back targets ``tf``, ``tb`` [m] (NaN: none) as far
    as the room allows.

    A common room t (−(depth_margin − MIN_DEPTH_MARGIN) .. max_extra) is added to the half
    width and both half depths so that the two quarter arcs add up to the two targets; then
    the half depths are set to the targets one by one and the centre moves front or back (by
    up to :data:`MAX_CENTRE_SHIFT`) where one half would otherwise cut into the body.

    Returns
    -------
    a, bf, bb, zc : (k,) float, half width, front and back half depth, centre z [m]
    gap : (k,) float, distance [m] left between the two panels' points at their targets
    """
    w, df, db, zc0, room = sec.T
    side = np.clip(0.5 * room, MIN_SIDE_MARGIN, side_margin)
    a_hi = w + np.clip(room - MIN_SIDE_MARGIN, side, side + max_extra)
    e = np.full_like(w, exponent)

    def sections(t):
        a = np.clip(w + side + t, w + MIN_SIDE_MARGIN, a_hi)
        return a, df + depth_margin + t, db + depth_margin + t

    def total(t):
        a, bf, bb = sections(t)
        return (quarter_arc(a, bf, e, amp, folds) + quarter_arc(a, bb, e, amp, folds)
                - np.nan_to_num(tf) - np.nan_to_num(tb))

    both = ~np.isnan(tf) & ~np.isnan(tb)
    t = _bisect(total, np.full_like(w, MIN_DEPTH_MARGIN - depth_margin),
                np.full_like(w, max_extra))
    a, bf, bb = sections(np.where(both, t, 0.0))
    wanted = []
    for target, b, d in ((tf, bf, df), (tb, bb, db)):
        fit = _bisect(lambda x, target=target: quarter_arc(a, x, e, amp, folds)
                      - np.nan_to_num(target), np.full_like(a, 1e-3),
                      d + depth_margin + max_extra)
        wanted.append(np.where(np.isnan(target), b, fit))
    front_z, back_z = zc0 + df, zc0 - db  # the body's extremes
    lo = front_z + MIN_DEPTH_MARGIN - wanted[0]  # lowest centre the front allows
    hi = back_z - MIN_DEPTH_MARGIN + wanted[1]  # highest centre the back allows
    zc = np.where(lo <= hi, np.clip(zc0, lo, hi), 0.5 * (lo + hi))
    zc = np.clip(zc, zc0 - MAX_CENTRE_SHIFT, zc0 + MAX_CENTRE_SHIFT)
    bf = np.maximum(wanted[0], front_z - zc + MIN_DEPTH_MARGIN)
    bb = np.maximum(wanted[1], zc - back_z + MIN_DEPTH_MARGIN)
    pf = _point_at_arc(a, bf, e, amp, folds, np.nan_to_num(tf))
    pb = _point_at_arc(a, bb, e, amp, folds, np.nan_to_num(tb))
    gap = np.where(both, np.hypot(pf[:, 0] - pb[:, 0], pf[:, 1] + pb[:, 1]), 0.0)
    return a, bf, bb, zc, gap


def torso_placements(outline: BodyOutline, front: Panel, back: Panel, *, bottom_y: float,
                     side_margin: float = 0.02, depth_margin: float = 0.02,
                     exponents: tuple = (2.0, 2.5, 1.6, 1.3), max_extra: float = MAX_EXTRA,
                     folds: int = 0, fold_start: float = 0.0,
                     fold_full: float = 0.0) -> tuple[Placement, Placement]:
    """Wrap a front and a back panel, sewn at their sides, around the body's vertical axis.

    The panels' flat y = 0 goes to height ``bottom_y`` [m]. At each section height of the
    outline the cross-section is a super-ellipse around the torso loop, with ``side_margin``
    and ``depth_margin`` [m] of room (less beside the torso where the arm hangs close: half
    the side room). Where the panels are wider or narrower than that, the room grows (by up
    to ``max_extra``) or shrinks (down to :data:`MIN_SIDE_MARGIN` / :data:`MIN_DEPTH_MARGIN`)
    so that each panel's half width reaches the section's side, where its partner's does:
    side and shoulder seams start close together. The first of ``exponents`` is used unless
    another (a flatter, more lens-like section over the shoulders) leaves the panels' edges
    at least 1 cm closer. With ``folds``, radial folds take up what the room cannot, their
    depth growing from 0 at local height ``fold_start`` to full at ``fold_full`` [m].

    Returns
    -------
    (front placement, back placement)
    """
    lo = min(front.bounds()[0, 1], back.bounds()[0, 1])
    hi = max(front.bounds()[1, 1], back.bounds()[1, 1])
    step = float(np.mean(np.diff(outline.heights)))
    rows = np.flatnonzero((outline.heights > lo + bottom_y - 1.5 * step)
                          & (outline.heights < hi + bottom_y + 1.5 * step))
    if len(rows) < 2:
        raise GarmentError(f"panels {front.name!r}, {back.name!r} lie outside the body outline")
    y = outline.heights[rows] - bottom_y
    tf, tb = seam_half_width(front, y), seam_half_width(back, y)
    span = fold_full - fold_start
    frac = np.zeros_like(y)
    if folds:
        frac = np.clip((y - fold_start) / span, 0.0, 1.0) if abs(span) > 1e-9 else frac + 1
    kw = {"side_margin": side_margin, "depth_margin": depth_margin, "folds": folds}
    best = None
    for exponent in exponents if not folds else exponents[:1]:
        sec = _enclosing_sections(outline, rows, exponent)
        fold_depth = 0.0
        if folds:  # deep enough that each row reaches its targets with max_extra of room
            w, df, db, _, room = sec.T
            side = np.clip(0.5 * room, MIN_SIDE_MARGIN, side_margin)
            a = w + np.clip(room - MIN_SIDE_MARGIN, side, side + max_extra)
            e = np.full_like(a, exponent)

            def short(amp, a=a, df=df, db=db, e=e):
                return (quarter_arc(a, df + depth_margin + max_extra, e, amp, folds)
                        + quarter_arc(a, db + depth_margin + max_extra, e, amp, folds)
                        - tf - tb)

            need = _bisect(short, np.zeros_like(y), np.full_like(y, 0.3), iterations=20)
            sel = frac > 0.8
            fold_depth = float(np.max(need[sel] / frac[sel])) if sel.any() else 0.0
        amp = fold_depth * frac
        a, bf, bb, zc, gap = _fit_rows(sec, tf, tb, exponent=exponent, max_extra=max_extra,
                                       amp=amp, **kw)
        e = np.full_like(a, exponent)
        rows_k = np.column_stack([a, bf, bb, zc, e, gap])
        if best is None:
            best = rows_k
        else:
            better = gap < best[:, 5] - 0.01
            best[better] = rows_k[better]
    a, bf, bb, zc, e, _ = best.T
    out = []
    for b, sign, rot in ((bf, 1.0, np.eye(3)), (bb, -1.0, np.diag([-1.0, 1.0, -1.0]))):
        profile = np.column_stack([y, a, b, sign * zc, e])
        wrap = Wrap(float(a[0]), 1.0, folds if fold_depth else 0, fold_depth, fold_start,
                    fold_full, profile=profile, exponent=float(e[0]))
        out.append(Placement(np.array([0.0, bottom_y, 0.0]), rot, wrap, np.zeros(2)))
    return out[0], out[1]


def sleeve_placement(panel: Panel, *, left: bool, levels: BodyLevels, m: Measurements,
                     shoulder_offset: float, cap_height: float = 0.0,
                     cap_room: float = 0.0) -> Placement:
    """Wrap a sleeve around the axis of the body's upper arm.

    The sleeve's centre line (x = 0) lies on top of the arm, the underarm seams below it; the
    cap top (the panel's highest point) sits ``shoulder_offset`` [m] along the axis outside
    the arm root (the shoulder point projected onto the axis). At each flat height the wrap's
    radius makes the sleeve's width go once round (so the underarm seams start together),
    but never less than the arm's radius (its girth tapering from the upper arm at 60 % of
    the arm's length to the wrist at its end) plus :data:`SLEEVE_CLEARANCE`; over the cap
    (the top ``cap_height`` [m]) the radius grows by up to ``cap_room`` [m], clearing the
    shoulder's deltoid.
    """
    ax = np.array(levels.arm_direction)
    p = np.array(levels.arm_point)
    if not left:
        ax, p = ax * np.array([-1.0, 1.0, 1.0]), p * np.array([-1.0, 1.0, 1.0])
    top_y = float(panel.bounds()[1, 1])
    y_axis = -ax  # flat y runs from the hem towards the shoulder
    up = np.array([0.0, 1.0, 0.0])
    z_axis = up - y_axis * (up @ y_axis)  # outward: the top of the arm
    z_axis /= np.linalg.norm(z_axis)
    rot = frame(np.cross(y_axis, z_axis), y_axis)
    top = p + ax * shoulder_offset
    translation = top - y_axis * top_y
    ys = np.linspace(float(panel.bounds()[0, 1]), top_y, 24)
    along = top_y - ys + shoulder_offset  # distance from the arm root [m]
    girth = np.interp(along, [0.6 * m.arm_length, m.arm_length], [m.upper_arm, m.wrist])
    width = 2 * np.nan_to_num(half_width_at(panel, ys))
    r = np.maximum(width / (2 * np.pi), girth / (2 * np.pi) + SLEEVE_CLEARANCE)
    r += cap_room * np.clip((ys - (top_y - cap_height)) / max(cap_height, 1e-9), 0.0, 1.0)
    profile = np.column_stack([ys, r, r, np.zeros_like(r), np.full_like(r, 2.0)])
    return Placement(translation, rot, Wrap(float(r[0]), profile=profile), np.zeros(2))


def arm_centreline(vertices: np.ndarray, start, direction, length: float, *, side: float,
                   x_min: float, step: float = 0.03, slab: float = 0.012,
                   reach: float = 0.09) -> np.ndarray:
    """Centre line of a body mesh's arm, marched from ``start`` along ``direction``.

    Each step takes the centroid of the mesh vertices in a thin slab across the current
    direction (within ``reach`` of the axis and beyond ``x_min`` from the body's centre on
    ``side`` = +1 left or −1 right), so the line follows a bent elbow. Where no vertices are
    found the line carries on straight.

    Parameters
    ----------
    vertices : (n, 3) float, body mesh vertices [m]
    start, direction : (3,) float, first guess of a point on the upper-arm axis [m] and the
        direction towards the hand
    length : float, how far to march [m]

    Returns
    -------
    (k, 3) float, points along the arm [m], the first one the refined start
    """
    v = np.asarray(vertices, float)
    v = v[side * v[:, 0] > x_min]
    d = np.asarray(direction, float) / np.linalg.norm(direction)

    def centroid(p, d):
        rel = v - p
        along = rel @ d
        radial = np.linalg.norm(rel - along[:, None] * d, axis=1)
        sel = (np.abs(along) < slab) & (radial < reach)
        if sel.sum() < 6:
            return None
        c = v[sel].mean(axis=0)
        return c - ((c - p) @ d) * d

    c = centroid(np.asarray(start, float), d)
    pts = [np.asarray(start, float) if c is None else c]
    travelled = 0.0
    while travelled < length:
        guess = pts[-1] + step * d
        c = centroid(guess, d)
        nxt = guess if c is None else c
        d = (nxt - pts[-1]) / np.linalg.norm(nxt - pts[-1])
        pts.append(nxt)
        travelled += float(np.linalg.norm(pts[-1] - pts[-2]))
    return np.array(pts)


def arm_path(vertices: np.ndarray, start, direction, top, length: float, *, side: float,
             x_min: float) -> np.ndarray:
    """Axis (k, 3) [m] to sweep a sleeve ``length`` [m] long along: the arm's centre line
    (:func:`arm_centreline`, tracked from ``start`` along ``direction``, both as there),
    beginning across from the sleeve's cap top ``top`` (3,) [m]: carried on straight back
    from the line's start when the cap top lies before it, else cut there."""
    ax = np.asarray(direction, float) / np.linalg.norm(direction)
    offset = float((np.asarray(top, float) - start) @ ax)
    line = arm_centreline(vertices, start, ax, length + max(0.0, -offset) + 0.05, side=side,
                          x_min=x_min)
    d0 = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
    if offset < 0:  # the cap top lies before the line's start
        return np.vstack([line[0] + d0 * offset, line])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    k = int(np.searchsorted(s, offset, side="right"))
    cut = np.array([np.interp(offset, s, line[:, j]) for j in range(3)])
    return np.vstack([cut, line[k:]])


def _wrap_clearing(wrap: Wrap, arm: np.ndarray, path: np.ndarray, path_start: float,
                   slab: float = 0.015, reach: float = 0.12) -> Wrap:
    """A sleeve's wrap with each profile row's radius grown, where needed, to clear the arm
    vertices ``arm`` (n, 3) [m] around the swept ``path`` by :data:`SLEEVE_CLEARANCE` (a body
    whose arm is thicker or shorter than the measurements say: the sleeve then covers part of
    the hand). The radius is the 90th percentile of the vertices' distance from the axis in a
    slab across it at that row; rows within :data:`SLEEVE_FIT_START` of the cap top (the
    armpit and the deltoid, where torso vertices are near) keep the draft's radius."""
    if wrap.profile is None:
        return wrap
    rows = np.array(wrap.profile)
    seg = np.diff(path, axis=0)
    length = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(length)])
    for k, y in enumerate(rows[:, 0]):
        t = path_start - y
        if t < SLEEVE_FIT_START:
            continue
        i = int(np.clip(np.searchsorted(s, t) - 1, 0, len(seg) - 1))
        d = seg[i] / length[i]
        p = path[i] + (t - s[i]) * d
        rel = arm - p
        along = rel @ d
        radial = np.linalg.norm(rel - along[:, None] * d, axis=1)
        sel = (np.abs(along) < slab) & (radial < reach)
        if sel.sum() >= 6:
            need = float(np.percentile(radial[sel], 90)) + SLEEVE_CLEARANCE
            rows[k, 1:3] = np.maximum(rows[k, 1:3], need)
    return replace(wrap, radius=float(rows[0, 1]), profile=rows)


def fit_sleeves(pattern, vertices: np.ndarray, placements: dict | None = None):
    """The pattern with its sleeves re-placed along the arms of a body mesh.

    Drafts place sleeves along the mannequin's straight A-pose arm; a real body's arms may
    reach forward and bend at the elbow. This follows the mesh's arm centre lines
    (:func:`arm_centreline`), keeping the cap top where the draft put it relative to the
    upper-arm axis. Panels named ``sleeve_left`` / ``sleeve_right`` are re-placed; the rest
    keep ``placements`` (default: the pattern's).

    Parameters
    ----------
    pattern : Pattern
    vertices : (n, 3) float, body mesh vertices [m], Y up, facing +Z, +X the body's left
    placements : dict panel name -> Placement, optional, replacing the pattern's

    Returns
    -------
    Pattern
    """
    from garments.pattern import Pattern

    m = pattern.measurements
    lv = body_levels(m)
    vertices = np.asarray(vertices, float)
    placements = dict(pattern.placements if placements is None else placements)
    for name, side in (("sleeve_left", 1.0), ("sleeve_right", -1.0)):
        if name not in pattern.panel_map:
            continue
        old = placements.get(name) or pattern.placement(name)
        flip = np.array([side, 1.0, 1.0])
        ax = np.array(lv.arm_direction) * flip
        top_y = float(pattern.panel(name).bounds()[1, 1])
        # where the draft put the cap top along its straight axis
        top = old.translation + old.rotation[:, 1] * top_y
        # track the arm from where it is clear of the shoulder
        start = np.array(lv.arm_point) * flip + ax * ARM_TRACK_START
        path = arm_path(vertices, start, ax, top, top_y, side=side,
                        x_min=0.5 * m.shoulder_width - 0.01)
        d0 = (path[1] - path[0]) / np.linalg.norm(path[1] - path[0])
        y_axis = -d0
        up = np.array([0.0, 1.0, 0.0])
        z_axis = up - y_axis * (up @ y_axis)
        z_axis /= np.linalg.norm(z_axis)
        rot = frame(np.cross(y_axis, z_axis), y_axis)
        wrap = _wrap_clearing(old.wrap, vertices[side * vertices[:, 0] > 0.5 * m.shoulder_width
                                                 - 0.01], path, top_y)
        placements[name] = Placement(path[0] - y_axis * top_y, rot, wrap, old.origin,
                                     path=path, path_start=top_y)
    return Pattern(pattern.garment, pattern.variant, pattern.panels, pattern.seams, placements,
                   pattern.measurements, dict(pattern.style))
