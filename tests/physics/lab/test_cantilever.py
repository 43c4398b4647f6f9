"""Peirce cantilever (ASTM D1388) on the cloth model: issue 2 acceptance, issue 8 cantilever.

Reference: the clamped heavy inextensible elastica B·θ'' = −w·g·(l − s)·cos θ, whose chord
clamp → tip makes 41.5° with the horizontal at l = 2·c, c = (B/(w·g))^(1/3) (Peirce 1930;
ASTM D1388). The elastica is checked on its own first (the 41.5° and the small-deflection
limit δ = w·g·l⁴/(8B)), then the simulator against it.

Spacings: 10 mm and 5 mm. The presets tested have c = 1.6–2.1 cm, so an overhang 2c has
3–4 cells at 10 mm and 6–8 at 5 mm (the shortest preset, faille with c = 1.2 cm, would get
only 2 cells at 10 mm, so it is not among them).
"""

import pytest

from physics.errors import PhysicsInputError
from physics.fabric import bending_length, get_fabric
from physics.lab.cantilever import (
    TARGET_ANGLE_DEG,
    StripSpec,
    bending_lengths_from_overhang,
    build_cantilevers,
    material_bending_length,
    peirce_overhang_ratio,
    run_cantilevers,
)
from physics.lab.elastica import (
    friction_elastica_chord_angle,
    friction_overhang_ratio,
    solve_elastica,
)
from physics.material import Material
from physics.units import STANDARD_GRAVITY

PRESETS = ("cotton", "denim", "wool")
SPACINGS = (0.01, 0.005)  # [m]
DIRECTIONS = ("warp", "weft")
ANGLE_TOLERANCE = 3.0  # [deg], issue 2
RATIO_TOLERANCE = 0.02  # issue 8: L/(2c) within 2 %


# ------------------------------------------------------------------ the continuum reference


def test_elastica_gives_the_standard_angle_at_twice_the_bending_length():
    assert solve_elastica(2.0).chord_angle_deg == pytest.approx(TARGET_ANGLE_DEG, abs=0.1)


def test_elastica_small_deflection_limit():
    # Linear cantilever under its own weight: tip deflection δ = q l⁴/(8 EI) → δ/c = λ⁴/8.
    lam = 0.3
    e = solve_elastica(lam)
    assert -e.y[-1] == pytest.approx(lam ** 4 / 8.0, rel=1e-2)
    assert e.root_curvature == pytest.approx(lam ** 2 / 2.0, rel=1e-3)  # M(0) = q l²/2


def test_peirce_fit_is_close_to_the_elastica():
    # Peirce's closed-form fit (used only to move the search bracket) is within 4 % of the
    # exact elastica: it gives l/c = 1.963 at 41.5°.
    for lam in (1.5, 2.0, 2.5):
        theta = solve_elastica(lam).chord_angle_deg
        assert peirce_overhang_ratio(theta) == pytest.approx(lam, rel=0.04)


# ------------------------------------------------------------------ the simulator


def _material(name: str) -> Material:
    return Material.from_fabric(get_fabric(name))


@pytest.fixture(scope="module")
def preset_runs():
    """Per preset: warp and weft strips at l = 2·c_input, both spacings, in one model."""
    runs = {}
    for name in PRESETS:
        mat = _material(name)
        specs = [StripSpec(d, 2.0 * material_bending_length(mat, d), s)
                 for d in DIRECTIONS for s in SPACINGS]
        runs[name] = (specs, run_cantilevers(mat, specs))
    return runs


def test_input_bending_length_matches_the_fabric():
    for name in PRESETS:
        fabric = get_fabric(name)
        for d in DIRECTIONS:
            assert material_bending_length(_material(name), d) == pytest.approx(
                bending_length(fabric, d), rel=1e-12)


def test_chord_angle_at_twice_the_bending_length(preset_runs):
    print("\npreset     direction  spacing_mm  cells  angle_deg  CG its (mean/max)")
    for name, (specs, run) in preset_runs.items():
        assert run.settled, name
        for spec, strip, angle in zip(specs, run.scene.strips, run.angles_deg, strict=True):
            print(f"{name:<10} {spec.direction:<10} {1e3 * spec.spacing:>10.1f}  "
                  f"{strip.segments:>5}  {angle:>9.2f}  "
                  f"{run.cg_iterations.mean():.0f}/{run.cg_iterations.max()}")
            assert angle == pytest.approx(TARGET_ANGLE_DEG, abs=ANGLE_TOLERANCE), (name, spec)


def test_angle_converges_with_spacing(preset_runs):
    # The finer grid is closer to the elastica than the coarser one (first cells, then 2×).
    for name, (specs, run) in preset_runs.items():
        for d in DIRECTIONS:
            err = {s.spacing: abs(a - TARGET_ANGLE_DEG)
                   for s, a in zip(specs, run.angles_deg, strict=True) if s.direction == d}
            assert err[0.005] < err[0.01], (name, d, err)
            assert err[0.005] < 0.5, (name, d, err)


def test_weft_strip_bends_with_the_weft_rigidity():
    # An anisotropic fabric (weft B a third of the warp's): each strip at its own 2·c makes
    # 41.5°, while a weft strip as long as the warp's 2·c bends clearly more.
    fabric = get_fabric("cotton").with_kes({"B_weft": get_fabric("cotton").kes.B_warp / 3.0})
    mat = Material.from_fabric(fabric)
    c_warp = material_bending_length(mat, "warp")
    c_weft = material_bending_length(mat, "weft")
    assert c_weft == pytest.approx(c_warp / 3.0 ** (1 / 3))
    specs = [StripSpec("warp", 2 * c_warp, 0.005), StripSpec("weft", 2 * c_weft, 0.005),
             StripSpec("weft", 2 * c_warp, 0.005)]
    run = run_cantilevers(mat, specs)
    assert run.settled
    warp, weft, long_weft = run.angles_deg
    assert warp == pytest.approx(TARGET_ANGLE_DEG, abs=ANGLE_TOLERANCE)
    assert weft == pytest.approx(TARGET_ANGLE_DEG, abs=ANGLE_TOLERANCE)
    exact_long = solve_elastica(2 * c_warp / c_weft).chord_angle_deg  # ≈ 56°
    assert long_weft == pytest.approx(exact_long, abs=ANGLE_TOLERANCE)
    assert long_weft > TARGET_ANGLE_DEG + 10.0


def test_settled_angle_does_not_depend_on_the_start(preset_runs):
    # Released straight (as in the laboratory) the strip reaches the same equilibrium as
    # when started on the elastica: the start only shortens the settling.
    mat = _material("cotton")
    spec = StripSpec("warp", 2.0 * material_bending_length(mat, "warp"), 0.01)
    straight = run_cantilevers(mat, [spec], initial="straight")
    assert straight.settled
    specs, run = preset_runs["cotton"]
    from_elastica = run.angles_deg[specs.index(spec)]
    assert straight.angles_deg[0] == pytest.approx(from_elastica, abs=0.1)
    assert straight.steps > run.steps


def test_overhang_search_recovers_the_bending_length():
    # Issue 8: L/(2c) within 2 % at two spacings; prints the mesh convergence table.
    mat = _material("cotton")
    # One bracketed round (4 overhangs ±10 % around 2·c per spacing, one model) keeps the test
    # short; the last pair brackets L within 6.7 % and (log l, θ) interpolation does the rest.
    report = bending_lengths_from_overhang(mat, [("warp", s) for s in SPACINGS], rounds=1)
    print("\nmesh convergence, cotton warp (overhang search)")
    print("spacing_mm  cells  overhang_m  bending_length_m  expected_m  ratio")
    for r in report.results:
        print(f"{1e3 * r.spacing:>10.1f}  {r.segments:>5}  {r.overhang:.5f}     "
              f"{r.bending_length:.5f}           {r.expected_bending_length:.5f}     "
              f"{r.ratio:.4f}")
    print(f"CG iterations per step: mean {report.cg_iterations.mean():.0f}, "
          f"max {report.cg_iterations.max()}")
    for r in report.results:
        assert r.ratio == pytest.approx(1.0, abs=RATIO_TOLERANCE), r
        angles = dict(r.evaluations)
        lo, hi = r.bracket
        assert angles[lo] <= TARGET_ANGLE_DEG <= angles[hi]  # the answer is bracketed
        assert lo <= r.overhang <= hi
    coarse, fine = report.results
    assert abs(fine.ratio - 1.0) < abs(coarse.ratio - 1.0)


def test_bad_input_is_refused():
    mat = _material("cotton")
    for specs in ([StripSpec("bias", 0.04, 0.01)], [StripSpec("warp", -0.04, 0.01)],
                  [StripSpec("warp", 0.04, float("nan"))], []):
        with pytest.raises(PhysicsInputError):
            build_cantilevers(mat, specs)
    with pytest.raises(PhysicsInputError):
        build_cantilevers(mat, [StripSpec("warp", 0.04, 0.01)], initial="curly")


# ------------------------------------------------------------------ bending friction


def test_friction_elastica_without_friction_is_the_elastica():
    assert friction_overhang_ratio(0.0, 0.2) == pytest.approx(2.0, rel=1e-3)
    assert friction_elastica_chord_angle(2.0, 0.0, 0.2) == pytest.approx(
        solve_elastica(2.0).chord_angle_deg, abs=0.05)


def test_bending_friction_overhang_is_the_friction_elastica():
    # Cotton with its 2HB as a slider per bending node (hysteresis "friction"): bent from flat
    # under its own weight, the strip carries M = B·κ + HB where it slips and stays nearly
    # straight where the weight's moment is below HB (the outer 3 cm: √(2·HB/(w·g))), so
    # the overhang for 41.5° is the friction elastica's (physics.lab.elastica) — 37 % longer
    # than 2c — not Peirce's 2c.
    mat = Material.from_fabric(get_fabric("cotton"), hysteresis="friction")
    wg = mat.area_density * STANDARD_GRAVITY
    c = material_bending_length(mat, "warp")
    ratio = friction_overhang_ratio(mat.bending_friction_warp / (wg * c * c),
                                    mat.friction_yield_curvature * c)
    report = bending_lengths_from_overhang(mat, [("warp", 0.005)], rounds=3)
    r = report.results[0]
    print(f"\nfriction cantilever, cotton warp at 5 mm: overhang {r.overhang:.5f} m, friction "
          f"elastica {ratio * c:.5f} m, Peirce 2c {2 * c:.5f} m")
    assert ratio > 1.3 * 2.0
    assert r.overhang == pytest.approx(ratio * c, rel=RATIO_TOLERANCE)
