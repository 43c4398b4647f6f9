"""Virtual KES-FB round trip (issue 8): the simulated tests give back the model's inputs.

References: KES-FB1 tensile — EMT is the strain at F_m = 500 gf/cm, WT = ∫0^EMT F dε and
LT = 2·WT/(F_m·EMT), so the tensile law (physics/tensile.py) must come back with its EMT and
LT, and WT = LT·F_m·EMT/2; KES-FB1 shear — the shear force per width is G·φ; KES-FB2 — the
moment per width is B·K. By default the model's hysteresis is viscous damping only, so the
quasi-static loops must be closed (2HB = 2HG = 0, RT = 100 %), and the lateral force of the
shear test must exceed G·φ by the 10 gf/cm tension's component W·sin φ. With the bending
friction (``hysteresis="friction"``) the bending and shear loops must open to the input's 2HB
and 2HG.

Three presets are simulated (one per distinct tensile law; each simulated scene costs seconds
of kernel compilation); `drapesim lab kes --fabric NAME` gives the table for any preset.
"""

import math

import numpy as np
import pytest

from physics import units
from physics.fabric import get_fabric, load_presets
from physics.lab.kes import QUARTER_STEPS, run_kes, tensile_figures, viscous_loop_widths
from physics.lab.stretch import strain_at_tension, tensile_law
from physics.material import Material

PRESETS = sorted(load_presets())
SIMULATED = ("cotton", "denim", "wool")  # one per distinct tensile law among the presets
SPACING = 0.1  # [m]: 2 cells across the 20 cm width, 2 along the 5 cm gauges (the states
# are uniform but for the free edges of the shear specimen)
STEPS = 4  # load increments per quarter cycle
# With the bending friction the branches have a corner at the yield curvature (0.1 cm⁻¹):
# increments of 2.5/6 cm⁻¹ put the points around K = 0.5 cm⁻¹, where B's fit starts, past it.
FRICTION_STEPS = 6
TOLERANCE = 0.03  # issue 8: B, G, EMT within 3 %
GF_CM = units.GRAM_FORCE / units.CM


@pytest.fixture(scope="module", params=SIMULATED)
def report(request):
    fabric = get_fabric(request.param)
    return fabric, run_kes(fabric, spacing=SPACING, steps=STEPS)


def test_the_simulated_presets_cover_every_preset_law():
    # Each preset's tensile law (EMT, n per direction) is one of the simulated presets'; the
    # rest of the KES round trip is linear in B and G (moment B·K, shear force G·φ at fixed
    # geometry), so a preset differing only there recovers with the same ratios.
    def law(name):
        m = Material.from_fabric(get_fabric(name))
        return (m.tensile_warp, m.tensile_weft)

    simulated = {law(name) for name in SIMULATED}
    for name in PRESETS:
        assert law(name) in simulated, name


def test_round_trip_recovers_the_elastic_inputs(report):
    fabric, rep = report
    assert rep.curves.settled
    kes = fabric.kes
    for key in ("B_warp", "B_weft", "G", "EMT_warp", "EMT_weft", "LT_warp", "LT_weft"):
        assert rep.recovered[key] == pytest.approx(rep.input[key], rel=TOLERANCE), key
    for d in ("warp", "weft"):
        # The law stands for WT = LT·F_m·EMT/2 (a preset that also publishes WT, as denim,
        # may differ from it by the table's rounding).
        wt = 0.5 * getattr(kes, f"LT_{d}") * 500.0 * getattr(kes, f"EMT_{d}") / 100.0
        assert rep.recovered[f"WT_{d}"] == pytest.approx(wt, rel=TOLERANCE)


def test_quasi_static_loops_are_closed(report):
    # Hysteresis enters the model only as viscous damping, which vanishes at rest.
    fabric, rep = report
    r = rep.recovered
    for d in ("warp", "weft"):
        assert r[f"RT_{d}"] == pytest.approx(100.0, abs=0.5)
        assert abs(r[f"2HB_{d}"]) < 1e-3 * r[f"B_{d}"]
    assert abs(r["2HG"]) < 1e-3 * r["G"] and abs(r["2HG5"]) < 1e-3 * r["G"]


def test_shear_lateral_force_carries_the_tension(report):
    # The clamp holds threads of tension W = 10 gf/cm tilted by φ; the shear force per width
    # G·φ/(1+ε_W) acts across them, so the lateral force is G·φ·cos φ/(1+ε_W) + W·sin φ:
    # slope G/(1+ε_W) + W·π/180 gf/(cm·deg) (cos φ ≥ 0.996 over 0.5°–5°).
    fabric, rep = report
    law = tensile_law(Material.from_fabric(fabric), "warp")
    eps_w = strain_at_tension(law, np.array([10.0 * GF_CM]))[0]
    expected = rep.recovered["G"] / (1.0 + eps_w) + 10.0 * math.pi / 180.0
    assert rep.recovered["G_lateral"] == pytest.approx(expected, rel=0.01)


def test_recovered_and_input_use_the_kes_keys(report):
    fabric, rep = report
    assert set(rep.input) <= set(fabric.kes.to_dict())
    assert set(rep.recovered) - {"G_lateral"} == set(rep.input)


def test_tensile_figures_of_a_sampled_law():
    # Independent of the simulator: sample the wool weft law on the same cycle.
    law = tensile_law(Material.from_fabric(get_fabric("wool")), "weft")
    eps_up = np.linspace(0.0, 1.05 * law.emt, 2 * QUARTER_STEPS + 1)
    strain = np.concatenate([eps_up, eps_up[-2::-1]])
    fig = tensile_figures(strain, law.tension(strain), QUARTER_STEPS)
    assert fig["EMT"] == pytest.approx(law.emt, rel=2e-3)
    assert fig["LT"] == pytest.approx(law.linearity, rel=5e-3)
    assert fig["RT"] == pytest.approx(1.0)


def test_viscous_loop_widths_at_the_kes_rates():
    # β = η/ω_ref with η = (2H/2)/(rigidity·reference): 2H_visc = 2H·rate/(reference·ω_ref).
    cotton = get_fabric("cotton")
    v = viscous_loop_widths(cotton)
    w = 2.0 * math.pi
    assert v["2HB_warp"] / units.BENDING_HYSTERESIS_TO_SI == pytest.approx(
        cotton.kes.HB2_warp * 0.5 / (1.0 * w), rel=1e-9)
    phi_rate = 0.417e-3 / 0.05  # [rad/s]
    assert v["2HG"] / GF_CM == pytest.approx(
        cotton.kes.HG2 * phi_rate / (math.radians(0.5) * w), rel=1e-9)



@pytest.fixture(scope="module", params=SIMULATED)
def friction_report(request):
    fabric = get_fabric(request.param)
    return fabric, run_kes(fabric, spacing=SPACING, steps=FRICTION_STEPS, hysteresis="friction")


def test_bending_friction_gives_the_kes_loop(friction_report):
    # A Jenkins element (physics.forces.bending_friction): M = B·K ± HB on the branches past
    # the yield curvature (0.1 cm⁻¹), HB = 2HB/2. So the loop at ±1 cm⁻¹ is 2HB wide, both
    # branches keep the slope B, and back at K = 0 after the cycle the strip holds the
    # moment HB (it does not relax: a crease).
    fabric, rep = friction_report
    assert rep.curves.settled
    r = rep.recovered
    for d in ("warp", "weft"):
        assert r[f"2HB_{d}"] == pytest.approx(rep.input[f"2HB_{d}"], rel=TOLERANCE), d
        assert r[f"B_{d}"] == pytest.approx(rep.input[f"B_{d}"], rel=TOLERANCE), d
        moment = rep.curves.response[f"bending_{d}"] / units.BENDING_HYSTERESIS_TO_SI
        assert abs(moment[-1]) == pytest.approx(0.5 * rep.input[f"2HB_{d}"], rel=TOLERANCE)
    assert r["EMT_warp"] == pytest.approx(rep.input["EMT_warp"], rel=TOLERANCE)


def test_shear_friction_gives_the_kes_loop(friction_report):
    # A slider per thread crossing (physics.forces.shear_friction): F_s = G·γ ± HG past the
    # yield angle (0.05°), HG = 2HG/2: the loop is 2HG wide at 0.5° and, the friction being
    # constant, at 5° too; the slope between them stays G.
    fabric, rep = friction_report
    r = rep.recovered
    assert r["G"] == pytest.approx(rep.input["G"], rel=TOLERANCE)
    assert r["2HG"] == pytest.approx(rep.input["2HG"], rel=TOLERANCE)
    assert r["2HG5"] == pytest.approx(rep.input["2HG"], rel=TOLERANCE)
