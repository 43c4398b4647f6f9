"""Virtual KES-FB: the Kawabata tensile, shear and pure-bending tests run on the cloth model.

Each test clamps a simulated 20 cm wide specimen, moves its clamps through the standard's
loading cycle as a sequence of settled equilibria (quasi-static: gravity off, the implicit
integrator stepped until every particle is at rest after each increment), and reads the
reaction on the moving clamp: the sum of the internal forces (stretch, shear, bending) on its
particles, evaluated at zero velocity.

- **Tensile (KES-FB1)**, warp and weft: gauge 5 cm; strain ε = clamp travel / gauge from 0
  past the strain at F_m = 500 gf/cm and back to 0. EMT = ε at F_m (interpolated on the
  loading branch), WT = ∫0^EMT F dε, LT = 2·WT/(F_m·EMT), RT = (work returned on unloading)
  / (work stored on loading) over the cycle.
- **Shear (KES-FB1)**: gauge 5 cm, warp across it, pre-tensioned to W = 10 gf/cm (the clamp
  holds the threads at the length where T(ε_W) = W); the moving clamp travels on the circle
  that keeps the threads at that length, so the shear angle φ goes 0 → 8° → −8° → 0 at
  constant thread tension. The model's shear force per width is the reaction perpendicular
  to the threads times (1 + ε_W) (virtual work: the specimen's energy per width is
  gauge·½Gφ²); G = its mean slope over 0.5°–5° (both branches), 2HG and 2HG5 the loop widths
  at ±0.5° and ±5°. The lateral force a KES-FB1 records, which also carries the tension's
  component W·sin φ, is reported as ``G_lateral``.
- **Pure bending (KES-FB2)**, warp and weft: gauge 1 cm (16 cells), curvature K 0 → 2.5 →
  −2.5 → 0 cm⁻¹. Both clamps (two particle columns each) are put on the regular polygon of
  side s and turning angle K·s per node (the discrete curvature of a circle of curvature K,
  with every thread segment at its rest length), so the free part settles to pure bending
  and the reaction on a clamp is a pure couple M. B = mean slope of M/width over
  0.5–1.5 cm⁻¹ (both branches), 2HB = loop width at K = ±1 cm⁻¹.

Slopes and loop widths are read on the falling branch (max → −max) on both sides of zero:
the cycle is point-symmetric, so its negative half stands for the rising branch, and it is
the one branch that has left the rest state behind on both sides.

What the model can give back. Its elastic laws (tensile law, shear and bending rigidity) are
recovered. By default its hysteresis is a viscous (rate-dependent) damping that vanishes at
rest, so a quasi-static loop gives 2HB = 2HG = 2HG5 = 0 and RT = 100 %
(:func:`viscous_loop_widths` gives what the damping adds at the standard's loading rates
instead); with ``hysteresis="friction"`` the bending hysteresis is a slider per bending node
(physics.forces.bending_friction) and one per thread crossing for 2HG (shear_friction), and
the quasi-static loops have their widths 2HB and 2HG.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from physics import units
from physics.builder import ClothBuilder
from physics.control import Control
from physics.errors import PhysicsInputError
from physics.fabric import Fabric
from physics.lab.settle import make_settle_integrator, settle
from physics.lab.stretch import strain_at_tension, tensile_law
from physics.material import DEFAULT_SHEAR_MODEL, KES_SHEAR_TENSION, Material

SPECIMEN_WIDTH = 0.20
"""Width of every specimen (along the clamps) [m] (KES: 20 cm)."""

TENSILE_GAUGE = 0.05
"""Clamp distance of the tensile and shear tests [m] (KES-FB1: 5 cm)."""

BENDING_GAUGE = 0.01
"""Clamp distance of the pure-bending test [m] (KES-FB2: 1 cm)."""

BENDING_CELLS = 16
"""Cells along the bending gauge: the turning angle per node is K·s ≤ 0.094 rad at
1.5 cm⁻¹, where the discrete bending moment (from E = 2k·tan²(θ/2)) is ≈ kθ(1 + θ²/3),
< 0.3 % above the linear kθ that B stands for."""

MAX_LOAD = units.KES_FB1_MAX_LOAD
"""F_m = 500 gf/cm [N/m]."""

SHEAR_MAX_ANGLE = math.radians(8.0)
"""Largest shear angle [rad] (KES-FB1: ±8°)."""

BENDING_MAX_CURVATURE = 2.5 / units.CM
"""Largest curvature [1/m] (KES-FB2: ±2.5 cm⁻¹)."""

TENSILE_OVERSHOOT = 1.05
"""The tensile loading runs to this multiple of the input EMT (the machine stops at F_m)."""

QUARTER_STEPS = 12
"""Load increments per quarter of the cycle (0 → max); 4·QUARTER_STEPS in all."""

KES_RATES = {"tensile": 4e-3, "shear": 0.417e-3 / TENSILE_GAUGE, "bending": 0.5 / units.CM}
"""Loading rates of the standard instruments (Kawabata 1980, as commonly quoted): tensile
strain rate [1/s], shear angle rate [rad/s] (0.417 mm/s over 5 cm), curvature rate
[1/(m·s)] (0.5 cm⁻¹/s); used only by :func:`viscous_loop_widths`."""

SETTLE_DT = 1.0
"""Implicit step while settling an increment [s]: ≫ every free mode's period and ≫ the
Rayleigh damping times β (≤ 0.4 s), so each step is close to a Newton step on the static
problem (with a small step the damping term h·β·k, not h²·k, would set the pace)."""

SETTLE_SPEED = 1e-9
"""Every particle slower than this [m/s] counts as settled (< 1e-9 m a step)."""

SETTLE_CG_TOLERANCE = 1e-9
"""Relative CG residual per step: the reactions are read to well under 0.1 %."""

SETTLE_MAX_STEPS = 200
"""Step cap per increment."""

SPECIMEN_GAP = 0.05
"""Gap between specimens of one scene [m]."""


@dataclass
class KesSpecimen:
    """One specimen of the virtual KES scene.

    Attributes
    ----------
    test : "tensile", "shear" or "bending"
    direction : "warp" or "weft": threads across the gauge (shear: warp)
    grid : (rows, cols) int, particle index per node; columns run along the gauge (rest u),
        rows across the width (rest v)
    rest_u : (cols,) float, rest coordinate of each column along the gauge [m] (gauge from 0)
    rest_v : (rows,) float, rest coordinate of each row across the width [m]
    clamp_a, clamp_b : (k,) int column indices of the fixed-side and moving-side clamps
    offset_z : float, where the specimen lies across [m]
    pre_strain : float, thread pre-strain of the shear test (T(ε_W) = W)
    """

    test: str
    direction: str
    grid: np.ndarray
    rest_u: np.ndarray
    rest_v: np.ndarray
    clamp_a: np.ndarray
    clamp_b: np.ndarray
    offset_z: float
    pre_strain: float = 0.0

    @property
    def gauge(self) -> float:
        """Clamp distance [m]."""
        return BENDING_GAUGE if self.test == "bending" else TENSILE_GAUGE

    def configuration(self, value: float) -> np.ndarray:
        """(rows, cols, 3) positions [m] of the specimen's ideal state at load ``value``
        (strain, shear angle [rad] or curvature [1/m]); the clamps are held there."""
        u, v = np.meshgrid(self.rest_u, self.rest_v)
        z0 = self.offset_z
        if self.test == "tensile":
            x, y, z = u * (1.0 + value), np.zeros_like(u), z0 + v
        elif self.test == "shear":
            stretched = u * (1.0 + self.pre_strain)
            x = stretched * math.cos(value)
            y = np.zeros_like(u)
            z = z0 + v + stretched * math.sin(value)
        else:
            s = self.rest_u[1] - self.rest_u[0]
            centre = 0.5 * self.gauge
            turn = value * s
            if abs(turn) < 1e-12:
                x, y = u, np.zeros_like(u)
            else:
                radius = s / (2.0 * math.sin(0.5 * turn))
                angle = (u - centre) / s * turn
                x = centre + radius * np.sin(angle)
                y = radius * (1.0 - np.cos(angle))
            z = z0 + v
        return np.stack([x, y, z], axis=-1)


def _strain_at(material: Material, direction: str, tension: float) -> float:
    """Strain [-] at which the ``direction`` tensile law carries ``tension`` [N/m]."""
    return float(strain_at_tension(tensile_law(material, direction), np.array([tension]))[0])


@dataclass
class KesScene:
    """All five specimens (tensile warp/weft, shear, bending warp/weft) in one cloth model."""

    model: object
    specimens: list[KesSpecimen]


def build_kes(material: Material, *, spacing: float) -> KesScene:
    """Build the five specimens side by side (no interactions between them).

    Parameters
    ----------
    material : Material
    spacing : float, particle spacing [m] across the width and along the 5 cm gauges
        (the bending gauge always has :data:`BENDING_CELLS` cells)
    """
    spacing = float(spacing)
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise PhysicsInputError(f"KES spacing must be > 0 m, got {spacing}")
    rows = max(int(round(SPECIMEN_WIDTH / spacing)), 2) + 1
    gauge_cells = max(int(round(TENSILE_GAUGE / spacing)), 2)
    rest_v = np.linspace(0.0, SPECIMEN_WIDTH, rows)
    layout = [("tensile", "warp"), ("tensile", "weft"), ("shear", "warp"),
              ("bending", "warp"), ("bending", "weft")]
    builder = ClothBuilder(material)
    specimens = []
    for k, (test, direction) in enumerate(layout):
        if test == "bending":
            s = BENDING_GAUGE / BENDING_CELLS
            rest_u = np.arange(-1, BENDING_CELLS + 2) * s
            cols = len(rest_u)
            clamp_a, clamp_b = np.array([0, 1]), np.array([cols - 2, cols - 1])
        else:
            rest_u = np.linspace(0.0, TENSILE_GAUGE, gauge_cells + 1)
            cols = len(rest_u)
            clamp_a, clamp_b = np.array([0]), np.array([cols - 1])
        grain = (1.0, 0.0) if direction == "warp" else (0.0, 1.0)
        pre = _strain_at(material, direction, KES_SHEAR_TENSION) if test == "shear" else 0.0
        spec = KesSpecimen(test=test, direction=direction, grid=np.zeros((rows, cols), int),
                           rest_u=rest_u, rest_v=rest_v, clamp_a=clamp_a, clamp_b=clamp_b,
                           offset_z=k * (SPECIMEN_WIDTH + SPECIMEN_GAP), pre_strain=pre)
        uu, vv = np.meshgrid(rest_u, rest_v)
        rest = np.stack([uu.ravel(), vv.ravel()], axis=1)
        start = spec.configuration(0.0).reshape(-1, 3)
        offset = builder.add_grid(rest, start, (rows, cols), grain=grain)
        spec.grid = offset + np.arange(rows * cols).reshape(rows, cols)
        builder.pin(spec.grid[:, np.concatenate([clamp_a, clamp_b])].ravel())
        specimens.append(spec)
    return KesScene(model=builder.finalize(), specimens=specimens)


def load_schedule(test: str, material: Material, direction: str,
                  steps: int = QUARTER_STEPS) -> np.ndarray:
    """Load values of the 4·steps + 1 increments: strain 0 → 1.05·EMT → 0 (tensile), angle
    0 → 8° → −8° → 0 (shear), curvature 0 → 2.5 → −2.5 → 0 cm⁻¹ (bending)."""
    t = np.arange(4 * steps + 1) / steps  # 0 … 4
    if test == "tensile":
        emt = tensile_law(material, direction).emt
        return TENSILE_OVERSHOOT * emt * np.where(t <= 2.0, t / 2.0, (4.0 - t) / 2.0)
    cycle = np.where(t <= 1.0, t, np.where(t <= 3.0, 2.0 - t, t - 4.0))
    return cycle * (SHEAR_MAX_ANGLE if test == "shear" else BENDING_MAX_CURVATURE)


@dataclass
class KesCurves:
    """Simulated loading curves (SI), one entry per specimen key ("tensile_warp", ...).

    Attributes
    ----------
    load : dict of (m,) float, strain [-], shear angle [rad] or curvature [1/m]
    response : dict of (m,) float, tension [N/m], shear force [N/m] or moment [N·m/m] per
        width
    lateral : (m,) float, lateral clamp force per width of the shear test [N/m]
    steps : int, implicit steps in all; settled : bool, every increment settled
    cg_iterations : (steps,) int
    """

    load: dict[str, np.ndarray] = field(default_factory=dict)
    response: dict[str, np.ndarray] = field(default_factory=dict)
    lateral: np.ndarray | None = None
    steps: int = 0
    settled: bool = True
    cg_iterations: np.ndarray | None = None


def _key(spec: KesSpecimen) -> str:
    return "shear" if spec.test == "shear" else f"{spec.test}_{spec.direction}"


def run_kes_curves(material: Material, *, spacing: float,
                   steps: int = QUARTER_STEPS) -> KesCurves:
    """Drive every specimen through its cycle (module docstring) and record the reactions."""
    import taichi as ti

    scene = build_kes(material, spacing=spacing)
    model = scene.model
    integrator = make_settle_integrator(model, tolerance=SETTLE_CG_TOLERANCE,
                                        max_iterations=2000)
    state = model.state()
    model.defer_commits(True)  # each increment settles from its last committed history
    force = ti.Vector.field(3, float, model.particle_count)
    rest_velocity = ti.Vector.field(3, float, model.particle_count)
    control = Control()
    control.set_gravity(False)
    schedules = {_key(s): load_schedule(s.test, material, s.direction, steps)
                 for s in scene.specimens}
    curves = KesCurves(load=schedules)
    out = {k: [] for k in schedules}
    lateral = []
    iterations = []
    for i in range(4 * steps + 1):
        x = state.x.to_numpy()
        for spec in scene.specimens:
            target = spec.configuration(schedules[_key(spec)][i])
            cols = np.concatenate([spec.clamp_a, spec.clamp_b])
            x[spec.grid[:, cols].ravel()] = target[:, cols].reshape(-1, 3)
        state.x.from_numpy(x)
        run = settle(model, dt=SETTLE_DT, max_steps=SETTLE_MAX_STEPS,
                     settle_speed=SETTLE_SPEED, min_steps=1, tolerance=SETTLE_CG_TOLERANCE,
                     max_iterations=2000, label="KES specimen",
                     integrator=integrator, state=state, control=control)
        model.commit_forces(state.x)
        iterations.append(run.cg_iterations)
        curves.steps += run.steps
        curves.settled &= run.settled
        force.fill(0.0)
        for f in model.forces:
            f.accumulate_forces(state.x, rest_velocity, force)
        f_int = force.to_numpy()
        x = run.positions
        for spec in scene.specimens:
            ids = spec.grid[:, spec.clamp_b].ravel()
            reaction = -f_int[ids]
            value = schedules[_key(spec)][i]
            if spec.test == "tensile":
                out[_key(spec)].append(reaction[:, 0].sum() / SPECIMEN_WIDTH)
            elif spec.test == "shear":
                total = reaction.sum(axis=0) / SPECIMEN_WIDTH
                normal = np.array([-math.sin(value), 0.0, math.cos(value)])
                out["shear"].append(float(total @ normal) * (1.0 + spec.pre_strain))
                lateral.append(float(total[2]))
            else:
                # The net clamp force is ~0 (pure bending), so the couple about the
                # clamp's centre is the moment; the sign makes M follow K.
                arm = x[ids] - x[ids].mean(axis=0)
                moment = np.sum(arm[:, 0] * reaction[:, 1] - arm[:, 1] * reaction[:, 0])
                out[_key(spec)].append(float(moment) / SPECIMEN_WIDTH)
    curves.response = {k: np.asarray(v) for k, v in out.items()}
    curves.lateral = np.asarray(lateral)
    curves.cg_iterations = np.concatenate(iterations)
    return curves


# ------------------------------------------------------------------ the KES figures


def _falling(steps: int) -> slice:
    """Index range of the cycle's falling branch, max → −max (cyclic tests: 0 → max → −max
    → 0 in 4·steps increments)."""
    return slice(steps, 3 * steps + 1)


def _at(load, response, value):
    order = np.argsort(load)
    return float(np.interp(value, load[order], response[order]))


def _mean_slope(load, response, steps, lo, hi):
    """Mean slope over [lo, hi] and over [−hi, −lo] of the falling branch.

    The cycle is point-symmetric (the laws are odd), so the falling branch over [−hi, −lo]
    stands for the rising one over [lo, hi]; it is the branch that has left the start behind
    on both sides (the first, virgin branch starts from rest: a friction's corner at the yield
    point would sit between its first two increments).
    """
    down = _falling(steps)
    ld, rd = load[down], response[down]
    s_pos = (_at(ld, rd, hi) - _at(ld, rd, lo)) / (hi - lo)
    s_neg = (_at(ld, rd, -lo) - _at(ld, rd, -hi)) / (hi - lo)
    return 0.5 * (s_pos + s_neg)


def _loop_width(load, response, steps, at):
    """Loop width at ±``at`` from the falling branch f: the rising branch at +at is −f(−at)
    by the cycle's point symmetry, so the width is |f(at) + f(−at)|."""
    down = _falling(steps)
    return abs(_at(load[down], response[down], at) + _at(load[down], response[down], -at))


def tensile_figures(strain: np.ndarray, tension: np.ndarray, steps: int) -> dict[str, float]:
    """EMT (fraction), WT [J/m²], LT, RT (fraction) from a loading–unloading cycle."""
    half = 2 * steps
    eps, t = strain[:half + 1], tension[:half + 1]
    above = np.flatnonzero(t >= MAX_LOAD)
    if len(above) == 0:
        raise PhysicsInputError("virtual tensile test did not reach 500 gf/cm")
    j = int(above[0])
    emt = float(np.interp(MAX_LOAD, t[j - 1:j + 1], eps[j - 1:j + 1]))
    e_part = np.concatenate([eps[:j], [emt]])
    t_part = np.concatenate([t[:j], [MAX_LOAD]])
    wt = float(np.trapezoid(t_part, e_part))
    stored = float(np.trapezoid(t, eps))
    returned = float(-np.trapezoid(tension[half:], strain[half:]))
    return {"EMT": emt, "WT": wt, "LT": 2.0 * wt / (MAX_LOAD * emt), "RT": returned / stored}


def viscous_loop_widths(fabric: Fabric) -> dict[str, float]:
    """Loop widths the model's viscous damping adds at the standard's rates, in SI.

    A Rayleigh force β·k·q̇ at a constant rate q̇ shifts the loading branch up and the
    unloading branch down by β·k·q̇, so the loop is 2·β·k·q̇ wide at every amplitude:
    2HB_visc = 2·β_B·B·K̇ [N], 2HG_visc = 2HG5_visc = 2·β_G·G·φ̇ [N/m] (β = η/ω_ref,
    physics.fabric). The tensile loss acts at the thread springs' own (kHz) frequencies, so at
    the KES strain rate it returns all but ~η_T·ε̇/ω_e of the work: RT_visc ≈ 1.
    """
    d = fabric.damping
    out = {}
    for direction in ("warp", "weft"):
        out[f"2HB_{direction}"] = (2.0 * d.bending * fabric.bending_rigidity(direction)
                                   * KES_RATES["bending"])
    out["2HG"] = 2.0 * d.shear * fabric.shear_rigidity * KES_RATES["shear"]
    out["2HG5"] = out["2HG"]
    return out


@dataclass
class KesReport:
    """Recovered and input values in KES units, and the simulated curves.

    Attributes
    ----------
    recovered, input : dict of str to float, KES units (keys as ``drapesim fabrics``)
    viscous : dict of str to float, loop widths the damping adds at the KES rates (KES units)
    curves : KesCurves
    hysteresis : the hysteresis model (physics.material.HYSTERESIS_MODELS): with "friction"
        the quasi-static 2HB and 2HG are the model's own and compare with the input
    """

    recovered: dict[str, float]
    input: dict[str, float]
    viscous: dict[str, float]
    curves: KesCurves
    hysteresis: str = "viscous"


ELASTIC_KEYS = ("EMT_warp", "EMT_weft", "LT_warp", "LT_weft", "WT_warp", "WT_weft", "G",
                "B_warp", "B_weft")
"""Recovered values that come from the model's elastic laws (compared with the input)."""

DAMPING_KEYS = ("RT_warp", "RT_weft", "2HG", "2HG5", "2HB_warp", "2HB_weft")
"""Values the model represents only as (rate-dependent) damping: quasi-static, it gives
RT = 100 % and zero loop widths."""


def run_kes(fabric: Fabric, *, spacing: float, steps: int = QUARTER_STEPS,
            hysteresis: str = "viscous", shear_model: str = DEFAULT_SHEAR_MODEL) -> KesReport:
    """The virtual KES-FB of ``fabric``: recovered vs input values in KES units; the
    material as :meth:`physics.material.Material.from_fabric` makes it with ``hysteresis``
    and ``shear_model``."""
    material = Material.from_fabric(fabric, hysteresis=hysteresis, shear_model=shear_model)
    curves = run_kes_curves(material, spacing=spacing, steps=steps)
    rec: dict[str, float] = {}
    gf_cm = units.GRAM_FORCE / units.CM
    for d in ("warp", "weft"):
        key = f"tensile_{d}"
        fig = tensile_figures(curves.load[key], curves.response[key], steps)
        rec[f"EMT_{d}"] = 100.0 * fig["EMT"]
        rec[f"LT_{d}"] = fig["LT"]
        rec[f"WT_{d}"] = fig["WT"] / units.TENSILE_ENERGY_TO_SI
        rec[f"RT_{d}"] = 100.0 * fig["RT"]
    phi, fs = curves.load["shear"], curves.response["shear"]
    lo, hi = math.radians(0.5), math.radians(5.0)
    rec["G"] = _mean_slope(phi, fs, steps, lo, hi) / units.SHEAR_RIGIDITY_TO_SI
    rec["G_lateral"] = _mean_slope(phi, curves.lateral, steps, lo, hi) \
        / units.SHEAR_RIGIDITY_TO_SI
    rec["2HG"] = _loop_width(phi, fs, steps, math.radians(0.5)) / gf_cm
    rec["2HG5"] = _loop_width(phi, fs, steps, math.radians(5.0)) / gf_cm
    for d in ("warp", "weft"):
        key = f"bending_{d}"
        k, m = curves.load[key], curves.response[key]
        rec[f"B_{d}"] = _mean_slope(k, m, steps, 0.5 / units.CM, 1.5 / units.CM) \
            / units.BENDING_RIGIDITY_TO_SI
        rec[f"2HB_{d}"] = _loop_width(k, m, steps, 1.0 / units.CM) \
            / units.BENDING_HYSTERESIS_TO_SI
    kes = fabric.kes.to_dict()
    inp = {key: kes.get(key) for key in (*ELASTIC_KEYS, *DAMPING_KEYS)}
    visc = viscous_loop_widths(fabric)
    viscous = {f"2HB_{d}": visc[f"2HB_{d}"] / units.BENDING_HYSTERESIS_TO_SI
               for d in ("warp", "weft")}
    viscous["2HG"] = visc["2HG"] / gf_cm
    viscous["2HG5"] = visc["2HG5"] / gf_cm
    return KesReport(recovered=rec, input=inp, viscous=viscous, curves=curves,
                     hysteresis=hysteresis)
