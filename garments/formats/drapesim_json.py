"""drapesim's pattern file: JSON, lengths in metres (documented by ``pattern.schema.json``).

Loading checks the file by hand (no jsonschema dependency) and raises
:class:`~garments.errors.GarmentError` with one line naming the file and the panel, edge or
seam at fault.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from garments.edges import EDGE_KINDS, Edge
from garments.errors import GarmentError
from garments.formats import write_atomic
from garments.formats.json_file import read_json
from garments.measurements import Measurements
from garments.panel import Panel
from garments.pattern import Pattern
from garments.placement import Placement, Wrap
from garments.seams import EdgeRun, Seam

FORMAT = "drapesim-pattern"
VERSION = 1
SCHEMA_PATH = Path(__file__).with_name("pattern.schema.json")


def pattern_to_dict(pattern: Pattern) -> dict:
    """The pattern as plain JSON values."""
    panels = []
    for p in pattern.panels:
        d = p.to_dict()
        if p.name in pattern.placements:
            d["placement"] = pattern.placements[p.name].to_dict()
        panels.append(d)
    return {
        "format": FORMAT,
        "version": VERSION,
        "units": "m",
        "garment": pattern.garment,
        "variant": pattern.variant,
        "measurements": pattern.measurements.to_dict(),
        "style": dict(pattern.style),
        "panels": panels,
        "seams": [s.to_dict() for s in pattern.seams],
    }


def dumps(pattern: Pattern) -> str:
    """The pattern file's text."""
    return json.dumps(pattern_to_dict(pattern), indent=1, allow_nan=False) + "\n"


def save_pattern(pattern: Pattern, path: str | Path) -> None:
    """Write a pattern file (to a temporary name, then renamed into place)."""
    write_atomic(path, dumps(pattern).encode("utf-8"))


def load_pattern(path: str | Path) -> Pattern:
    """Read and check a pattern file.

    Raises
    ------
    GarmentError, one line naming the file and the panel, edge or seam at fault.
    """
    path = Path(path)
    data = read_json(path)
    try:
        return pattern_from_dict(data)
    except GarmentError as exc:
        raise GarmentError(f"{path.name}: {exc}") from None


# --- checking helpers -------------------------------------------------------------------------
def _get(d, key: str, kind, where: str):
    if not isinstance(d, dict):
        raise GarmentError(f"{where} must be an object")
    if key not in d:
        raise GarmentError(f"{where}: missing {key!r}")
    v = d[key]
    if kind is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise GarmentError(f"{where}: {key!r} must be a number")
        if not math.isfinite(v):
            raise GarmentError(f"{where}: {key!r} is NaN or infinite")
        return float(v)
    if not isinstance(v, kind):
        raise GarmentError(f"{where}: {key!r} must be {kind.__name__}")
    return v


def _numbers(v, shape: tuple, where: str, what: str) -> np.ndarray:
    try:
        arr = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise GarmentError(f"{where}: {what} must be numbers") from None
    if any(isinstance(x, bool) for x in np.ravel(np.array(v, dtype=object))):
        raise GarmentError(f"{where}: {what} must be numbers")
    if arr.ndim != len(shape) or any(
            s is not None and s != n for s, n in zip(shape, arr.shape, strict=True)):
        raise GarmentError(f"{where}: {what} must have shape {shape} (got {arr.shape})")
    if not np.all(np.isfinite(arr)):
        raise GarmentError(f"{where}: {what} contain NaN or infinite coordinates")
    return arr


def _edge(d, where: str) -> Edge:
    name = _get(d, "name", str, where)
    where = f"{where[: where.rindex(' edge')]} edge {name!r}" if " edge" in where else where
    kind = _get(d, "type", str, where)
    if kind not in EDGE_KINDS:
        raise GarmentError(
            f"{where}: unknown edge type {kind!r} (known: {', '.join(EDGE_KINDS)})")
    pts = _numbers(_get(d, "points", list, where), (EDGE_KINDS[kind], 2), where, "points")
    bulge = _get(d, "bulge", float, where) if kind == "arc" else 0.0
    try:
        return Edge(name, kind, pts, bulge)
    except GarmentError as exc:
        raise GarmentError(f"{where}: {str(exc).split(': ', 1)[-1]}") from None


def _wrap(d, where: str) -> Wrap | None:
    """A placement's wrap (None for null); ``where`` names the panel (and, for a nested
    ``lower`` wrap, says so)."""
    if d is None:
        return None
    numbers = {"radius", "depth_ratio", "fold_depth", "fold_start", "fold_full", "exponent",
               "turn"}
    known = numbers | {"folds", "profile", "lower", "blend"}
    if not isinstance(d, dict):
        raise GarmentError(f"{where}: wrap must be an object or null")
    extra = sorted(set(d) - known)
    if extra:
        raise GarmentError(f"{where}: unknown wrap field {extra[0]!r}")
    kw = {k: _get(d, k, float, where) for k in numbers if k in d}
    if "radius" not in kw:
        raise GarmentError(f"{where}: wrap: missing 'radius'")
    folds = _get(d, "folds", float, where) if "folds" in d else 0
    if folds != int(folds):
        raise GarmentError(f"{where}: wrap 'folds' must be a whole number")
    profile = d.get("profile")
    if profile is not None:
        if not isinstance(profile, list) or not all(isinstance(r, list) for r in profile):
            raise GarmentError(f"{where}: wrap profile must be a list of rows")
        widths = sorted({len(r) for r in profile})
        if not profile or len(widths) != 1 or widths[0] not in (5, 7):
            bad = next((n for n in widths if n not in (5, 7)), None)
            raise GarmentError(f"{where}: wrap profile rows must hold 5 or 7 numbers each"
                               + (f" (got {bad})" if bad is not None else " (mixed)"))
        profile = tuple(map(tuple, _numbers(profile, (None, widths[0]), where,
                                            "wrap profile")))
    lower = d.get("lower")
    if lower is not None:
        lower = _wrap(lower, f"{where} lower wrap")
        if "blend" not in d:
            raise GarmentError(f"{where}: wrap with 'lower' needs 'blend' (two heights)")
    if "blend" in d and d["blend"] is not None:
        if lower is None:
            raise GarmentError(f"{where}: wrap 'blend' needs a 'lower' wrap")
        kw["blend"] = tuple(_numbers(d["blend"], (2,), where, "wrap blend"))
    try:
        return Wrap(folds=int(folds), profile=profile, lower=lower, **kw)
    except GarmentError as exc:
        raise GarmentError(f"{where}: {exc}") from None


def _placement(d, where: str) -> Placement:
    where = f"{where} placement"
    t = _numbers(_get(d, "translation", list, where), (3,), where, "translation")
    r = _numbers(_get(d, "rotation", list, where), (3, 3), where, "rotation")
    o = _numbers(d.get("origin", [0.0, 0.0]), (2,), where, "origin")
    wrap = _wrap(d.get("wrap"), where)
    path = d.get("path")
    if path is not None:
        path = _numbers(path, (None, 3), where, "path")
    start = _get(d, "path_start", float, where) if "path_start" in d else 0.0
    try:
        return Placement(t, r, wrap, o, path, start)
    except GarmentError as exc:
        raise GarmentError(f"{where}: {exc}") from None


def _panel(d, index: int) -> tuple[Panel, Placement | None]:
    where = f"panel #{index + 1}"
    name = _get(d, "name", str, where)
    where = f"panel {name!r}"
    edges_in = _get(d, "edges", list, where)
    edges = [_edge(e, f"{where} edge #{i + 1}") for i, e in enumerate(edges_in)]
    sides = _get(d, "sides", dict, where) if d.get("sides") is not None else None
    for side, names in (sides or {}).items():
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise GarmentError(f"{where}: side {side!r} must be a list of edge names")
    grain = _numbers(d.get("grain", [0.0, 1.0]), (2,), where, "grain")
    panel = Panel(name, edges, sides, grain)
    placement = _placement(d["placement"], where) if d.get("placement") is not None else None
    return panel, placement


def _run(d, where: str) -> EdgeRun:
    panel = _get(d, "panel", str, where)
    edges = d.get("edges") if isinstance(d, dict) else None
    if isinstance(edges, str):
        edges = [edges]
    if not isinstance(edges, list) or not edges or not all(isinstance(e, str) for e in edges):
        raise GarmentError(f"{where}: 'edges' must be a non-empty list of edge names")
    return EdgeRun(panel, tuple(edges))


def _seam(d, index: int) -> Seam:
    where = f"seam #{index + 1}"
    name = _get(d, "name", str, where)
    where = f"seam {name!r}"
    a = _run(_get(d, "a", dict, where), f"{where} side a")
    b = _run(_get(d, "b", dict, where), f"{where} side b")
    reverse = d.get("reverse", True)
    if not isinstance(reverse, bool):
        raise GarmentError(f"{where}: 'reverse' must be true or false")
    allowance = _get(d, "allowance", float, where) if "allowance" in d else 0.005
    return Seam(name, a, b, reverse, allowance)


def pattern_from_dict(data) -> Pattern:
    """Build a Pattern from parsed JSON, checking every field (GarmentError on the first
    problem, naming the panel, edge or seam)."""
    if not isinstance(data, dict):
        raise GarmentError("a pattern file holds one JSON object")
    fmt = data.get("format", FORMAT)
    if fmt != FORMAT:
        raise GarmentError(f"not a drapesim pattern file (format {fmt!r})")
    version = data.get("version", VERSION)
    if version != VERSION:
        raise GarmentError(f"pattern file version {version!r} is not supported (only {VERSION})")
    units = data.get("units", "m")
    if units != "m":
        raise GarmentError(
            f"wrong units {units!r}: pattern files are in metres (\"units\": \"m\"); "
            "convert the coordinates")
    panels_in = _get(data, "panels", list, "pattern")
    if not panels_in:
        raise GarmentError("pattern has no panels")
    panels, placements = [], {}
    for i, d in enumerate(panels_in):
        panel, placement = _panel(d, i)
        panels.append(panel)
        if placement is not None:
            placements[panel.name] = placement
    seams = [_seam(d, i) for i, d in enumerate(_get(data, "seams", list, "pattern"))]
    m = data.get("measurements")
    measurements = Measurements.from_dict(m) if isinstance(m, dict) else Measurements()
    style = data.get("style", {})
    if not isinstance(style, dict):
        raise GarmentError("'style' must be an object")
    return Pattern(
        garment=str(data.get("garment", "custom")), variant=str(data.get("variant", "custom")),
        panels=panels, seams=seams, placements=placements, measurements=measurements,
        style=style)
