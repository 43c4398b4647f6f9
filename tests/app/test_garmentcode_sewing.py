"""Acceptance of issue 9: the four GarmentCode examples sewn and draped on the built-in
mannequins and on the real body meshes of ../shared/data/bodies (skipped without them).

Physical facts checked per run, from its metrics.json and trajectory: every seam closed (the
largest gap below half the spacing), no particle inside the body at the end, no NaN, the
cloth at rest, and the garment held up by the body: its top where it hangs from (the
shoulders: between 3 cm below the shoulder level and 6 cm above the neck base; no upper bound
for the hoody, whose hood may sit on the head) and its lowest point above the floor (the
jumpsuit's legs, longer than a 168 cm body's, may rest on it, never below it).

By default (CI) each garment runs once, on a body it is cut for (GarmentCode's average body
has a 84 cm waist): the pencil dress on the women-38 mannequin, the shirt on the male mesh,
the hoody on the men-50 mannequin, the jumpsuit, the slowest, on the female mesh, so both
mannequins and both meshes are covered. ``DRAPESIM_FULL=1`` runs all sixteen combinations.
On the male mesh the jumpsuit's sleeves start swept along the forward-reaching arms (flat,
they started 34 cm from them).

The jumpsuit is cut for a slimmer body than men-50: its trouser ring is 3.8 % shorter than
men-50's waist (the fit report says so, checked without simulation below), more than cotton
stretches round the body (weft EMT 2.29 % at 500 gf/cm; imported panels keep the default
grain, warp along their vertical axis, so the weft runs round the body): in cotton two waist
side seams stay open, which is physics, not a failure. It runs on men-50 in silk (weft EMT
7.5 %), in which it closes. That case is marginal: at 6 cm wool, polyester and faille (weft
EMT 7.5 % too) sew every seam but diverge while draping (in a trouser leg or a sleeve, not
at the waist), and at 5 cm silk does.
"""

import os

import numpy as np
import pytest

from app.pipeline import run_scene
from app.pipeline.run import _held_up
from app.run_output import load_run
from app.scene import Scene

#: Particle spacing [m] per garment: coarse, as the issue allows (the jumpsuit has the most
#: cloth and seams).
SPACING = {"dress_pencil": 0.05, "shirt_mean": 0.05, "hoody_mean": 0.05, "js_mean_all": 0.06}
BODIES = {"women-38": None, "men-50": None, "female": "mh_female_size38.obj",
          "male": "mh_male_sizeM.obj"}
DEFAULT = [("dress_pencil", "women-38"), ("shirt_mean", "male"), ("hoody_mean", "men-50"),
           ("js_mean_all", "female")]
#: Fabric of the cases not sewn in the default cotton: the jumpsuit's waist is 3.8 % shorter
#: than men-50's, more than cotton stretches across its grain (2.29 %), less than silk (7.5 %).
FABRIC = {("js_mean_all", "men-50"): "silk"}
FULL = [(g, b) for g in SPACING for b in BODIES]
CASES = FULL if os.environ.get("DRAPESIM_FULL") == "1" else DEFAULT


def _scene(shared_data, garment: str, body: str) -> Scene:
    scene = Scene()
    scene.garment.pattern = str(shared_data / "patterns" / "garmentcode"
                                / f"{garment}_specification.json")
    scene.fabric.preset = FABRIC.get((garment, body), "cotton")
    if BODIES[body] is None:
        scene.garment.measurements = body
    else:
        scene.body.mesh = str(shared_data / "bodies" / BODIES[body])
    scene.simulation.spacing = SPACING[garment]
    return scene


@pytest.mark.parametrize("garment, body", CASES)
def test_example_sews_and_hangs_on_the_body(shared_data, tmp_path, garment, body):
    scene = _scene(shared_data, garment, body)
    m = run_scene(scene, tmp_path, progress=False).metrics
    run = load_run(tmp_path)
    print(f"{garment} on {body}: {m['particles']} particles, {m['seams_total']} seams, "
          f"open {m['seams_open']}, gap {m['max_seam_gap_m'] * 1e3:.1f} mm, inside "
          f"{m['particles_inside_body']}, settled {m['settled']}, top "
          f"{m['highest_point_y_m']:.3f} m, lowest {m['lowest_point_y_m']:.3f} m, "
          f"held up {m['held_up']}, wall {m['wall_s']:.0f} s; threads up to "
          f"{100 * max(m['strain']['warp_max'], m['strain']['weft_max']):.1f} %, crossings "
          f"sheared up to {m['strain']['shear_max_deg']:.0f}°")
    x = run.positions[-1]
    assert not m["nan"] and np.isfinite(run.positions).all()
    assert m["seams_open"] == 0, m["open_seams"]
    assert m["max_seam_gap_m"] < 0.5 * SPACING[garment]
    assert m["particles_inside_body"] == 0
    assert m["settled"]
    levels = m["body_levels"]
    top = x[:, 1].max()
    assert top >= levels["shoulder_y"] - 0.03  # hangs from the shoulders
    if garment != "hoody_mean":
        assert top <= levels["neck_y"] + 0.06
    if garment == "js_mean_all" and body in ("women-38", "female"):
        assert x[:, 1].min() > -1e-3  # on the floor at most, never through it
    else:
        assert x[:, 1].min() > 0.01
    assert m["held_up"]


LEVELS = {"shoulder_y": 1.38, "neck_y": 1.44, "bust_y": 1.24, "waist_y": 1.10, "hip_y": 0.88}


def _column(lo: float, hi: float) -> np.ndarray:
    y = np.linspace(lo, hi, 20)
    return np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=1)


@pytest.mark.parametrize("lo, hi, support, held", [
    (0.8, 1.40, None, True),  # a draft hanging from the shoulders
    (0.8, 1.20, None, False),  # slid down
    (0.8, 1.70, None, False),  # its top far above the neck
    (0.8, 1.70, {"level": "shoulder_y", "above_neck": True}, True),  # a hood on the head
    (0.0, 1.40, {"level": "shoulder_y"}, False),  # lying on the floor
    (0.0, 1.40, {"level": "shoulder_y", "reaches_floor": True}, True),  # long legs
    (0.4, 1.09, {"level": "waist_y"}, True),  # a skirt at the waist
    (0.3, 0.95, {"level": "waist_y"}, False),  # a skirt slid to the hips
    (0.4, 1.30, {"level": "waist_y"}, False),  # above the bust: not hanging from the waist
])
def test_held_up_reads_where_the_garment_hangs_from(lo, hi, support, held):
    assert _held_up(_column(lo, hi), LEVELS, support)["held_up"] is held


@pytest.mark.parametrize("body", ["female", "women-38"])
def test_fitted_skirt_ring_encloses_the_body_at_its_top(shared_data, body):
    """The pencil dress's skirt, placed by GarmentCode below the hips, is moved up to where
    its waistband (84.5 cm sewn) encloses the body: a closed ring shorter than the body's
    girth could only lie inside it."""
    from garments.drafts import fit_to_body
    from garments.fit_import import body_sections, panel_widths
    from garments.formats import load_pattern
    from garments.landmarks import hull_perimeter

    if BODIES[body] is None:
        from garments.mannequin import build_mannequin
        from garments.measurements import WOMEN_38

        v = build_mannequin(WOMEN_38).vertices
    else:
        from garments.body_mesh import load_body

        v = load_body(shared_data / "bodies" / BODIES[body]).vertices
    path = shared_data / "patterns" / "garmentcode" / "dress_pencil_specification.json"
    p = fit_to_body(load_pattern(path), v)
    assert any(r.startswith("panel skirt_front: moved up with its ring")
               for r in p.style["placement_report"])
    heights, loops, _ = body_sections(v)
    girth = [hull_perimeter(lp) for lp in loops]
    ring = [x for x in p.panels if x.name.startswith("skirt")]
    top = min(float(p.placement(x.name).apply(x.outline())[:, 1].max()) for x in ring)
    y = top - 0.005
    sewn = 0.0
    for x in ring:  # the flat width at that level (wrapped panels keep local y = world y)
        pl = p.placement(x.name)
        o = x.outline()
        shift = float(pl.apply(o[:1])[0, 1] - o[0, 1])
        sewn += float(panel_widths(o, np.array([y - shift]))[0])
    assert sewn == pytest.approx(0.845, abs=0.01)  # the file's waistband, darts sewn
    assert sewn >= np.interp(y, heights, girth)
    assert p.style["support"] == {"level": "shoulder_y", "above_neck": False,
                                  "reaches_floor": False}


def _body_vertices(shared_data, body: str) -> np.ndarray:
    if BODIES[body] is None:
        from garments.mannequin import build_mannequin
        from garments.measurements import MEN_50, WOMEN_38

        return build_mannequin({"women-38": WOMEN_38, "men-50": MEN_50}[body]).vertices
    from garments.body_mesh import load_body

    return load_body(shared_data / "bodies" / BODIES[body]).vertices


@pytest.mark.parametrize("body", ["female", "women-38"])
def test_fitted_trouser_legs_start_around_their_own_legs(shared_data, body):
    """Each trouser leg of the jumpsuit starts wrapped around its own leg: below the crotch
    its panels lie on that leg's side of the body's centre plane (as GarmentCode places
    them too), and the inseam's two sides
    (front and back panel) start close together, not 30+ cm apart on either side of the
    other leg's thigh; every leg panel starts outside the body."""
    from garments.fit_import import CLEARANCE, crotch_height, fit_imported, torso_axis
    from garments.formats import load_pattern

    v = _body_vertices(shared_data, body)
    _, cx, _ = torso_axis(v)
    crotch = crotch_height(v, cx)
    path = shared_data / "patterns" / "garmentcode" / "js_mean_all_specification.json"
    flat = load_pattern(path)
    p, report = fit_imported(flat, v)
    pm = p.panel_map
    legs = {"pant_f_r": -1, "pant_b_r": -1, "pant_f_l": 1, "pant_b_l": 1}
    for name, side in legs.items():
        assert any(r.startswith(f"panel {name}: wrapped") and "own leg" in r for r in report)
        o = p.placement(name).apply(pm[name].outline())
        # the panel's own crotch: its outline point nearest GarmentCode's centre plane x = 0
        # as GarmentCode placed it (the top of the inseam)
        o0 = flat.placement(name).apply(pm[name].outline())
        top = o[np.argmin(np.abs(o0[:, 0])), 1]
        low = o[o[:, 1] < min(crotch, top) - 0.05]
        # (the two legs' tubes may touch between the thighs, less than a clearance across)
        assert np.all(side * (low[:, 0] - cx) > -CLEARANCE)
        near = v[np.linalg.norm(v[:, None, [0, 2]] - o[None, ::4, [0, 2]], axis=2).min(1)
                 < 0.2]
        d = np.linalg.norm(o[::4, None] - near[None], axis=2).min()
        assert d > 0.5 * CLEARANCE
    f = np.linspace(0.0, 1.0, 15)
    inseams = 0
    for s in p.seams:
        if {s.a.panel, s.b.panel} in ({"pant_f_r", "pant_b_r"}, {"pant_f_l", "pant_b_l"}):
            a = p.placement(s.a.panel).apply(
                pm[s.a.panel].edge(s.a.edges[0]).points_at_fractions(f))
            b = p.placement(s.b.panel).apply(
                pm[s.b.panel].edge(s.b.edges[0]).points_at_fractions(f[::-1]))
            if np.abs(a[:, 0] - cx).min() < 0.03:  # the inseam (the outseam lies outside)
                inseams += 1
                assert np.linalg.norm(a - b, axis=1).max() < 0.15
    assert inseams == 2


def test_leg_wrap_puts_the_panel_middle_on_the_leg_front_and_blends_into_the_torso():
    """A wrap's 7-column profile rows put the flat x ``front_x`` on the front point of an
    ellipse centred at local x ``centre_x``; with ``lower`` the points below the blend band
    follow the lower wrap, those above it the upper one, and the band joins them without a
    jump (the cloth is not torn open before sewing)."""
    from garments.placement import Wrap

    leg = Wrap(1.0, profile=((0.0, 0.08, 0.1, 0.01, 2.0, -0.1, -0.15),))
    torso = Wrap(1.0, profile=((0.0, 0.2, 0.12, 0.0, 2.5),), lower=leg, blend=(0.3, 0.4))
    front = leg.apply(np.array([[-0.15, 0.1]]))[0]
    assert front == pytest.approx([-0.1, 0.1, 0.11], abs=1e-9)
    q = np.stack([np.full(101, -0.1), np.linspace(0.0, 0.7, 101)], axis=1)
    x = torso.apply(q)
    below, above = q[:, 1] <= 0.3, q[:, 1] >= 0.4
    assert np.allclose(x[below], leg.apply(q[below]))
    assert np.allclose(x[above], Wrap(1.0, profile=torso.profile).apply(q[above]))
    assert np.linalg.norm(np.diff(x, axis=0), axis=1).max() < 0.03  # 7 mm steps in height


@pytest.mark.parametrize("body", ["male"])
def test_fitted_sleeves_start_around_their_own_arm(shared_data, body):
    """The jumpsuit's sleeve halves start swept along the male mesh's forward-reaching arms:
    every sample of each half lies outside the body, at least half the clearance off it and
    within 12 cm of it (flat, they started up to 34 cm in front of the forearm)."""
    from garments.fit_import import CLEARANCE, _panel_samples, fit_imported
    from garments.formats import load_pattern

    v = _body_vertices(shared_data, body)
    path = shared_data / "patterns" / "garmentcode" / "js_mean_all_specification.json"
    p, report = fit_imported(load_pattern(path), v)
    pm = p.panel_map
    sleeves = [n for n in pm if "sleeve" in n]
    assert len(sleeves) == 4
    for n in sleeves:
        assert any(r.startswith(f"panel {n}: wrapped around its own arm") for r in report)
        x = p.placement(n).apply(_panel_samples(pm[n]))
        d = np.sqrt(((x[:, None] - v[None, ::2]) ** 2).sum(-1)).min(axis=1)
        assert d.min() > 0.5 * CLEARANCE and d.max() < 0.12


@pytest.mark.parametrize("body, short", [("men-50", True), ("women-38", False)])
def test_fit_report_says_when_the_jumpsuit_is_smaller_than_the_body(shared_data, body, short):
    """The jumpsuit's trouser ring is shorter than men-50's waist by more than cotton
    stretches round the body (its weft EMT, the strain at 500 gf/cm: imported panels keep
    the default vertical grain) and less than silk's: the fit report and metrics say so,
    with the level; on women-38, where it sews in cotton, the ring encloses the body (no
    line). No simulation."""
    from garments.drafts import fit_to_body
    from garments.formats import load_pattern
    from garments.mannequin import mannequin_levels
    from garments.measurements import MEN_50, WOMEN_38
    from physics.fabric import load_presets

    path = shared_data / "patterns" / "garmentcode" / "js_mean_all_specification.json"
    flat = load_pattern(path)
    assert all(np.allclose(p.grain, [0.0, 1.0]) for p in flat.panels)  # weft round the body
    p = fit_to_body(flat, _body_vertices(shared_data, body))
    trousers = ["pant_b_l", "pant_b_r", "pant_f_l", "pant_f_r"]
    fit = next(f for f in p.style["ring_fit"] if f["panels"] == trousers)
    lines = [w for w in p.style["fit_warnings"] if w.startswith("ring " + "+".join(trousers))]
    assert all(w in p.style["placement_report"] for w in p.style["fit_warnings"])
    presets = load_presets()
    if not short:
        assert fit["shortfall"] <= 0.005 and not lines
        return
    assert presets["cotton"].kes.EMT_weft / 100 < fit["shortfall"]
    assert fit["shortfall"] < presets["silk"].kes.EMT_weft / 100
    waist = float(mannequin_levels({"men-50": MEN_50, "women-38": WOMEN_38}[body])["waist_y"])
    assert abs(fit["y"] - waist) < 0.05 and fit["level"] == "the waist"
    assert len(lines) == 1
    assert f"is {fit['shortfall'] * 100:.1f} % shorter than the body at the waist" in lines[0]
