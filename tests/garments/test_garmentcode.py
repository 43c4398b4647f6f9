"""GarmentCode specifications: geometry conventions, malformed files, round trip, and the four
shared examples (loading, drawing, meshing into four-sided pieces, fitting onto bodies)."""

import copy
import functools
import json

import numpy as np
import pytest

from app.garment_build import _inward_step
from garments.drafts import fit_to_body
from garments.drawing import render_pattern
from garments.errors import GarmentError
from garments.formats import load_pattern
from garments.formats.drapesim_json import save_pattern
from garments.formats.garmentcode import (
    euler_from_matrix,
    euler_xyz,
    garmentcode_from_dict,
    load_garmentcode,
    save_garmentcode,
)
from garments.meshing import mesh_pattern

EXAMPLES = ["shirt_mean", "hoody_mean", "dress_pencil", "js_mean_all"]
#: Smallest triangle angle every example keeps at 3 cm and 1.5 cm [deg] (measured 5.8-23).
MIN_ANGLE_DEG = 5.0


def _square(curvature=None, clockwise=False):
    """A 20 cm square panel 'p' (cm) and a second square 'q', stitched p.e1 to q.e3."""
    v = [[0, 0], [20, 0], [20, 20], [0, 20]]
    if clockwise:
        v = v[::-1]
    edges = [{"endpoints": [k, (k + 1) % 4]} for k in range(4)]
    if curvature is not None:
        edges[2]["curvature"] = curvature
    panel = {"translation": [1.0, 100.0, 20.0], "rotation": [0.0, 30.0, 0.0], "vertices": v,
             "edges": edges}
    other = copy.deepcopy(panel)
    other["translation"] = [30.0, 100.0, 20.0]
    other["edges"][2].pop("curvature", None)
    return {"pattern": {"panels": {"p": panel, "q": other},
                        "stitches": [[{"panel": "p", "edge": 1}, {"panel": "q", "edge": 3}]]},
            "properties": {"units_in_meter": 100, "curvature_coords": "relative"}}


def test_euler_xyz_is_rz_ry_rx_and_inverts():
    r = euler_xyz([0, 0, 90])
    assert np.allclose(r @ [1, 0, 0], [0, 1, 0])  # about z: x turns to y
    r = euler_xyz([0, 90, 0])
    assert np.allclose(r @ [0, 0, 1], [1, 0, 0])  # about y: z turns to x
    # x applied first: Rz·Ry·Rx sends y (about x by 90 → z) then z (about y by 90 → x)
    assert np.allclose(euler_xyz([90, 90, 0]) @ [0, 1, 0], [1, 0, 0])
    angles = [12.0, -40.0, 73.0]
    assert np.allclose(euler_from_matrix(euler_xyz(angles)), angles)


def test_relative_bezier_control_point_and_units():
    p = garmentcode_from_dict(_square({"type": "quadratic", "params": [[0.25, 0.5]]}))
    e = p.panel("p").edge("e2")  # from (0.2, 0.2) to (0, 0.2) [m]
    a, b = np.array([0.2, 0.2]), np.array([0.0, 0.2])
    d = b - a
    assert np.allclose(e.points[1], a + 0.25 * d + 0.5 * np.array([-d[1], d[0]]))
    assert e.points[1][1] < 0.2  # perp of a leftward edge points down, into the square
    assert p.panel("p").area == pytest.approx(0.04 - 2 / 3 * 0.2 * 0.05, rel=1e-3)


@pytest.mark.parametrize("large, right", [(0, 1), (0, 0), (1, 0)])
def test_circle_arc_radius_and_side(large, right):
    r = 15.0  # cm, chord 20 cm
    p = garmentcode_from_dict(_square({"type": "circle", "params": [r, large, right]}))
    e = p.panel("p").edge("e2")
    mid = e.points_at_fractions([0.5])[0]
    sag_small = (r - np.sqrt(r**2 - 100.0)) / 100
    sag = 2 * r / 100 - sag_small if large else sag_small
    # the edge runs in −x at y = 0.2; its right is +y (out of the square)
    assert mid[1] - 0.2 == pytest.approx(sag if right else -sag, abs=2e-4)
    assert e.length == pytest.approx(
        (r / 100) * (2 * np.pi - 2 * np.arcsin(10 / r) if large else 2 * np.arcsin(10 / r)),
        rel=1e-3)


def test_clockwise_panel_mirrored_to_the_same_3d_shape():
    raw = _square(clockwise=True)
    p = garmentcode_from_dict(raw)
    panel = p.panel("p")
    assert panel.area > 0
    assert p.style["garmentcode"]["mirrored"] == ["p", "q"]
    spec = raw["pattern"]["panels"]["p"]
    R = euler_xyz(spec["rotation"])
    want = (np.column_stack([np.array(spec["vertices"], float), np.zeros(4)]) @ R.T
            + spec["translation"]) / 100
    got = p.placement("p").apply(np.array([e.start for e in panel.edges]))
    assert np.allclose(got, want, atol=1e-9)
    # the outside normal (local +z) is now the reverse of GarmentCode's rotation's z
    assert np.allclose(p.placement("p").rotation[:, 2], -R[:, 2])


def test_stitch_orientation_and_right_wrong():
    raw = _square()
    assert garmentcode_from_dict(raw).seams[0].reverse
    raw["pattern"]["stitches"][0].append("right_wrong")
    assert not garmentcode_from_dict(raw).seams[0].reverse


def _break(raw, how):
    pat = raw["pattern"]
    if how == "endpoint":
        pat["panels"]["p"]["edges"][2]["endpoints"] = [2, 7]
    elif how == "stitch_panel":
        pat["stitches"][0][1]["panel"] = "sleeve"
    elif how == "curvature":
        pat["panels"]["p"]["edges"][2]["curvature"] = {"type": "spline", "params": []}
    elif how == "open":
        pat["panels"]["p"]["edges"][3]["endpoints"] = [2, 0]
    return raw


MALFORMED = {"endpoint": r"panel 'p' edge #2: endpoint 7 is out of range",
             "stitch_panel": r"stitch #0: no panel 'sleeve'",
             "curvature": r"panel 'p' edge #2: unknown curvature type 'spline'",
             "open": r"panel 'p': the edge loop is open: edge #2 ends at vertex 3"}


@pytest.mark.parametrize("how", sorted(MALFORMED))
def test_malformed_specification_one_clear_line(tmp_path, how):
    path = tmp_path / "bad_specification.json"
    path.write_text(json.dumps(_break(_square(), how)))
    with pytest.raises(GarmentError, match=MALFORMED[how]) as info:
        load_pattern(path)
    assert "\n" not in str(info.value) and str(info.value).startswith(path.name)


# --- the four shared examples ---------------------------------------------------------------
def _path(shared_data, name):
    return shared_data / "patterns" / "garmentcode" / f"{name}_specification.json"


@pytest.mark.parametrize("name", EXAMPLES)
def test_example_loads_draws_and_round_trips(shared_data, tmp_path, name):
    src = _path(shared_data, name)
    raw = json.loads(src.read_text())
    p = load_pattern(src)
    assert [x.name for x in p.panels] == list(raw["pattern"]["panels"])
    assert len(p.seams) == len(raw["pattern"]["stitches"])
    img = render_pattern(p, px_per_m=200)
    assert np.any(img < 200, axis=2).mean() > 0.01
    save_pattern(p, tmp_path / "x.json")
    back = tmp_path / "x_specification.json"
    save_garmentcode(load_pattern(tmp_path / "x.json"), back)
    out = json.loads(back.read_text())
    assert out["pattern"]["stitches"] == raw["pattern"]["stitches"]
    a, b = load_garmentcode(src), load_garmentcode(back)
    for name_ in raw["pattern"]["panels"]:
        got = out["pattern"]["panels"][name_]
        want = raw["pattern"]["panels"][name_]
        assert np.abs(np.subtract(got["vertices"], want["vertices"])).max() < 0.01  # 0.1 mm
        assert np.allclose(got["translation"], want["translation"], atol=0.01)
        assert np.allclose(euler_xyz(got["rotation"]), euler_xyz(want["rotation"]), atol=1e-9)
        pa, pb = a.panel(name_).outline(), b.panel(name_).outline()
        assert np.abs(pa - pb).max() < 1e-4  # outlines, curves included, within 0.1 mm
        assert [e.get("label") for e in got["edges"]] == [e.get("label") for e in want["edges"]]


@functools.cache
def _mesh(path: str, spacing: float):
    return mesh_pattern(load_pattern(path), spacing)


def _placed(pattern, mesh):
    """The mesh's particles placed by ``pattern``'s (fitted) placements [m]."""
    return np.vstack([pattern.placement(pm.source).apply(pm.rest) for pm in mesh.panels])


def _fractions(p):
    """Normalised arc length along a polyline (repeated points add nothing)."""
    c = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    return c / c[-1]


@pytest.mark.parametrize("spacing", [0.03, 0.015])
@pytest.mark.parametrize("name", EXAMPLES)
def test_example_meshes_into_four_sided_grids(shared_data, name, spacing):
    p = load_pattern(_path(shared_data, name))
    m = _mesh(str(_path(shared_data, name)), spacing)
    assert m.quality["min_angle_deg"] > MIN_ANGLE_DEG
    # particle spacing near the target: median grid edge within 40 % of it
    tri = m.rest[m.triangles]
    edge = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2)
    assert 0.6 * spacing < np.median(edge.min(axis=1)) < 1.4 * spacing
    assert {pm.source for pm in m.panels} == {x.name for x in p.panels}
    # every seam side runs along one boundary of one grid (what the cloth builder needs)
    for s in m.seams:
        for ids in (s.a, s.b):
            k = int(m.panel_of[ids[0]])
            assert np.all(m.panel_of[ids] == k)
            _inward_step(m.panels[k], ids - m.offsets[k], s.name)
        assert np.all(s.a != s.b)  # no particle sewn to itself
        gap = np.linalg.norm(m.rest[s.a] - m.rest[s.b], axis=1)
        if s.internal:  # the two sides of a cut start sewn (within 1 mm)
            assert gap.max() < 1e-3
            assert np.linalg.norm(m.positions[s.a] - m.positions[s.b], axis=1).max() < 1e-3
    # seams with unequal node counts pair by arc length: partners at matching fractions
    for s in m.seams:
        if len(s.a) < 2:  # a seam on edges too short for a segment: one pair
            continue
        fa, fb = (_fractions(m.rest[ids]) for ids in (s.a, s.b))
        step = 1.0 / max(min(len(np.unique(s.a)), len(np.unique(s.b))) - 1, 1)
        assert np.abs(fa - fb).max() <= step + 1e-9, s.name
    assert set(m.quality["resampled_seams"]) <= {s.name for s in m.seams if not s.internal}
    # every stitch survives: as many seam pairs' ends as the stitches' edges, by length
    ext = [s for s in m.seams if not s.internal]
    length = sum(np.linalg.norm(np.diff(m.rest[s.a], axis=0), axis=1).sum() for s in ext)
    want = sum(r["length_a"] for r in p.seam_report())
    assert length == pytest.approx(want, rel=0.03)
    # the pieces cover the panel: total rest area equals the outlines' area
    tri = m.rest[m.triangles]
    u, w = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]).sum()
    assert area == pytest.approx(sum(x.area for x in p.panels), rel=0.02)


@pytest.mark.parametrize("sex", ["female", "male"])
@pytest.mark.parametrize("name", EXAMPLES)
def test_fitted_outside_and_near_builtin_mannequin(shared_data, name, sex):
    mq = pytest.importorskip("garments.mannequin")
    from garments.measurements import default_measurements

    m = default_measurements(sex)
    body = mq.build_mannequin(m, triangles=10000)
    path = _path(shared_data, name)
    p = fit_to_body(load_pattern(path), body.vertices)
    report = p.style["placement_report"]
    assert all(isinstance(r, str) and r.startswith(("panel ", "ring ")) for r in report)
    mesh = _mesh(str(path), 0.03)
    d = mq.mannequin_sdf(_placed(p, mesh), m)
    assert d.min() > 0.005  # no particle inside (3 cm clearance, less the body's faceting)
    near = {}
    for k, pm in enumerate(mesh.panels):
        here = d[mesh.offsets[k]:mesh.offsets[k + 1]].min()
        near[pm.source] = min(near.get(pm.source, 1.0), here)
    for panel, dist in near.items():  # every panel close to the body at its nearest
        assert dist < 0.05, panel


@pytest.mark.parametrize("body_file", ["mh_female_size38.obj", "mh_male_sizeM.obj"])
def test_fitted_outside_real_bodies(shared_data, body_file):
    from garments.body_mesh import load_body
    from tests.garments.body_check import inside

    body = load_body(shared_data / "bodies" / body_file)
    for name in EXAMPLES:
        path = _path(shared_data, name)
        p = fit_to_body(load_pattern(path), body.vertices)
        pts = _placed(p, _mesh(str(path), 0.03))
        assert not inside(body.vertices, body.faces, pts).any(), name
