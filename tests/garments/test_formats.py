"""The drapesim pattern file: round trip, schema file, and clear errors for bad files."""

import copy
import json

import numpy as np
import pytest

from garments.drafts import draft, list_garments
from garments.errors import GarmentError
from garments.formats.drapesim_json import (
    SCHEMA_PATH,
    dumps,
    load_pattern,
    pattern_to_dict,
    save_pattern,
)
from garments.pattern import Pattern
from garments.placement import Placement, Wrap

VARIANTS = [(g, v) for g, vs in list_garments().items() for v in vs]


@pytest.mark.parametrize("garment, variant", VARIANTS)
def test_round_trip_is_identity(tmp_path, garment, variant):
    p = draft(garment, variant)
    path = tmp_path / "p.json"
    save_pattern(p, path)
    q = load_pattern(path)
    assert dumps(q) == dumps(p)
    assert [e.points.tolist() for e in q.panels[0].edges] == [
        e.points.tolist() for e in p.panels[0].edges]
    assert q.measurements == p.measurements and q.style == p.style
    assert not list(tmp_path.glob(".*tmp"))  # the temporary file was renamed away


def test_round_trip_keeps_swept_placements(tmp_path):
    p = draft("shirt")
    pl = p.placement("sleeve_left")
    path = np.array([[0.25, 1.35, 0.0], [0.4, 1.2, 0.02], [0.45, 1.0, 0.2]])
    swept = Placement(pl.translation, pl.rotation, pl.wrap, pl.origin, path, 0.6)
    q = Pattern(p.garment, p.variant, p.panels, p.seams, {**p.placements, "sleeve_left": swept},
                p.measurements, p.style)
    save_pattern(q, tmp_path / "q.json")
    r = load_pattern(tmp_path / "q.json")
    assert dumps(r) == dumps(q)
    rest = p.panel("sleeve_left").outline()
    assert np.array_equal(r.placement("sleeve_left").apply(rest), swept.apply(rest))


def _leg_sleeve_wrap() -> Wrap:
    """A wrap using every field: a turned upper wrap with 7-number rows, folds and a lower
    wrap (itself turned) blended in."""
    leg = Wrap(1.0, profile=((0.0, 0.08, 0.1, 0.01, 2.0, -0.1, -0.15),
                             (0.4, 0.07, 0.09, 0.0, 2.0, -0.09, -0.12)), turn=-12.5)
    return Wrap(0.3, depth_ratio=0.8, folds=6, fold_depth=0.01, fold_start=0.1, fold_full=0.3,
                profile=((0.0, 0.2, 0.12, 0.0, 2.5), (0.6, 0.18, 0.11, 0.01, 2.5)),
                exponent=2.5, lower=leg, blend=(0.3, 0.4), turn=85.0)


def test_round_trip_keeps_every_wrap_field(tmp_path):
    """write → read gives an equal placement: the wrap with its lower wrap, blend band and
    turn, the path and its start."""
    p = draft("shirt")
    pl = p.placement("sleeve_left")
    path = np.array([[0.25, 1.35, 0.0], [0.4, 1.2, 0.02], [0.45, 1.0, 0.2]])
    full = Placement(pl.translation, pl.rotation, _leg_sleeve_wrap(), np.array([0.01, 0.2]),
                     path, 0.45)
    q = Pattern(p.garment, p.variant, p.panels, p.seams, {**p.placements, "sleeve_left": full},
                p.measurements, p.style)
    save_pattern(q, tmp_path / "q.json")
    r = load_pattern(tmp_path / "q.json").placement("sleeve_left")
    assert r.wrap == full.wrap and r.wrap.lower.turn == -12.5 and r.wrap.blend == (0.3, 0.4)
    assert r.path_start == full.path_start
    for a, b in ((r.translation, full.translation), (r.rotation, full.rotation),
                 (r.origin, full.origin), (r.path, full.path)):
        assert np.array_equal(a, b)
    rest = p.panel("sleeve_left").outline()
    assert np.array_equal(r.apply(rest), full.apply(rest))


def _wrapped(d: dict) -> dict:
    """The dress's first placement with a full wrap (as written), for breaking."""
    panel = d["panels"][0]
    panel["placement"]["wrap"] = _leg_sleeve_wrap().to_dict()
    return panel["placement"]["wrap"]


@pytest.mark.parametrize("mutate, expected", [
    (lambda w: w.pop("blend"), "needs 'blend'"),
    (lambda w: w.update(blend=[0.4]), "wrap blend must have shape (2,)"),
    (lambda w: w.update(blend=[0.4, 0.3]), "blend band needs its lower height below"),
    (lambda w: w.pop("lower"), "'blend' needs a 'lower' wrap"),
    (lambda w: w.update(turn="left"), "'turn' must be a number"),
    (lambda w: w["lower"].pop("radius"), "lower wrap: wrap: missing 'radius'"),
    (lambda w: w["lower"].update(depth_ratio=-1.0), "lower wrap: wrap radius and depth ratio"),
    (lambda w: w["lower"]["profile"][0].append(1.0), "rows must hold 5 or 7 numbers each (got 8)"),
    (lambda w: w["profile"][1].pop(), "rows must hold 5 or 7 numbers each (got 4)"),
    (lambda w: w.update(lower=[1.0]), "lower wrap: wrap must be an object or null"),
])
def test_malformed_wrap_fields_give_one_clear_error(tmp_path, mutate, expected):
    d = copy.deepcopy(_dress())
    mutate(_wrapped(d))
    path = tmp_path / "w.json"
    path.write_text(json.dumps(d))
    with pytest.raises(GarmentError) as info:
        load_pattern(path)
    msg = str(info.value)
    name = d["panels"][0]["name"]
    assert msg.startswith(f"{path.name}: panel {name!r} placement") and "\n" not in msg
    assert expected in msg


def test_schema_file_documents_every_top_level_key():
    schema = json.loads(SCHEMA_PATH.read_text())
    keys = set(pattern_to_dict(draft("dress")))
    assert keys <= set(schema["properties"])
    assert set(schema["$defs"]["edge"]["properties"]["type"]["enum"]) == {
        "line", "quadratic", "cubic", "arc"}


def _dress():
    return pattern_to_dict(draft("dress", "fitted"))


def _edge(d, panel, edge):
    p = next(p for p in d["panels"] if p["name"] == panel)
    return next(e for e in p["edges"] if e["name"] == edge)


def malformed_missing_seam_edge(d):
    d["seams"][0]["b"]["edges"] = ["pocket"]
    return "no edge 'pocket'"


def malformed_open_outline(d):
    _edge(d, "skirt_front", "waist")["points"][0][1] += 0.02
    return "panel 'skirt_front': outline is open between edge 'side_r' and edge 'waist'"


def malformed_self_intersecting(d):
    e = _edge(d, "skirt_front", "waist")
    (x0, y0), (x1, y1) = e["points"]
    e.update(type="cubic", points=[[x0, y0], [x0, y0 - 0.9], [x1, y1 - 0.9], [x1, y1]])
    return "panel 'skirt_front': outline intersects itself"


def malformed_seam_length(d):
    d["seams"][0]["b"] = {"panel": "skirt_back", "edges": ["hem"]}
    return "seam 'side_left': sides differ in length"


def malformed_unknown_edge_type(d):
    _edge(d, "bodice_back", "neckline_r")["type"] = "spline"
    return "panel 'bodice_back' edge 'neckline_r': unknown edge type 'spline'"


def malformed_nan(d):
    _edge(d, "bodice_front", "waist")["points"][0][0] = float("nan")
    return "NaN"


def malformed_not_four_sides(d):
    p = next(p for p in d["panels"] if p["name"] == "skirt_back")
    p["sides"] = {"bottom": ["hem"], "right": ["side_r", "waist"], "top": [], "left": ["side_l"]}
    return "panel 'skirt_back': outline cannot be split into four boundaries"


def malformed_units(d):
    d["units"] = "cm"
    for p in d["panels"]:
        for e in p["edges"]:
            e["points"] = [[100 * x, 100 * y] for x, y in e["points"]]
    return "wrong units 'cm'"


MALFORMED = [malformed_missing_seam_edge, malformed_open_outline, malformed_self_intersecting,
             malformed_seam_length, malformed_unknown_edge_type, malformed_nan,
             malformed_not_four_sides, malformed_units]


def write_malformed(tmp_path, make):
    d = copy.deepcopy(_dress())
    expected = make(d)
    path = tmp_path / f"{make.__name__}.json"
    path.write_text(json.dumps(d))  # NaN is written as the JSON5-ish literal NaN
    return path, expected


@pytest.mark.parametrize("make", MALFORMED, ids=[m.__name__ for m in MALFORMED])
def test_malformed_files_give_one_clear_error(tmp_path, make):
    path, expected = write_malformed(tmp_path, make)
    with pytest.raises(GarmentError) as info:
        load_pattern(path)
    msg = str(info.value)
    assert expected in msg
    assert msg.startswith(path.name) and "\n" not in msg


def test_centimetre_coordinates_without_units_are_caught(tmp_path):
    d = _dress()
    for p in d["panels"]:
        for e in p["edges"]:
            e["points"] = [[100 * x, 100 * y] for x, y in e["points"]]
    path = tmp_path / "cm.json"
    path.write_text(json.dumps(d))
    with pytest.raises(GarmentError, match="metres"):
        load_pattern(path)


def test_not_json(tmp_path):
    path = tmp_path / "x.json"
    path.write_text("{panels: [")
    with pytest.raises(GarmentError, match="not valid JSON"):
        load_pattern(path)


def test_a_hand_written_minimal_file_loads_and_meshes(tmp_path):
    from garments.meshing import mesh_pattern

    square = {
        "name": "square",
        "edges": [
            {"name": "b", "type": "line", "points": [[0, 0], [0.3, 0]]},
            {"name": "r", "type": "arc", "points": [[0.3, 0], [0.3, 0.3]], "bulge": 0.2},
            {"name": "t", "type": "quadratic", "points": [[0.3, 0.3], [0.15, 0.4], [0, 0.3]]},
            {"name": "l", "type": "line", "points": [[0, 0.3], [0, 0]]},
        ],
        "sides": {"bottom": ["b"], "right": ["r"], "top": ["t"], "left": ["l"]},
    }
    other = copy.deepcopy(square) | {"name": "other"}
    data = {"panels": [square, other],
            "seams": [{"name": "join", "a": {"panel": "square", "edges": ["l"]},
                       "b": {"panel": "other", "edges": ["l"]}}]}
    path = tmp_path / "min.json"
    path.write_text(json.dumps(data))
    p = load_pattern(path)
    m = mesh_pattern(p, 0.03)
    s = m.seams[0]
    assert len(s.a) == len(s.b) and np.allclose(m.rest[s.a], m.rest[s.b][::-1])
