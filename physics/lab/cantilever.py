"""ASTM D1388 / Peirce cantilever on the cloth model (DESIGN.md §2, issue 8).

A strip of width b (2.5 cm) lies on a horizontal ledge along +x; the particles on the ledge
(``clamp_columns`` ≥ 2 columns, so the clamp holds the strip horizontal) are pinned and the
overhang l beyond the ledge edge (x = 0) hangs under gravity. Once the implicit integrator has
settled it, the chord from the clamp edge to the free tip makes an angle θ below the
horizontal. The dimensionless overhang l/c, with the bending length

    c = (B / (w·g))^(1/3)     (B bending rigidity per width [N·m], w mass per area [kg/m²]),

fixes θ; the exact inextensible elastica gives θ = 41.5° at l = 2.000·c, the angle ASTM D1388
uses (c = l/2 when the chord makes 41.5°). Peirce's fit l/c = (8·tan θ/cos(θ/2))^(1/3) is
used only to move the search bracket.

Several strips (directions, overhangs, spacings) are laid side by side in ONE cloth model and
settled together: they do not interact (separate grids), and one model compiles its Taichi
kernels once, which dominates the cost of a small scene.

Discretisation of the clamp. The bending hinges of a thread sit at its nodes and each stands
for a cell of length s around its node (stiffness B·A/s², A = b_node·s). At the clamp edge the
half cell inside the clamp cannot bend, so the edge hinge stands for the free half cell only
and is twice as stiff (B·b_node/(s/2)). The scene adds a second bending triple at every edge
node for that; without it the strip behaves as if it overhung by s/2 more, a first-order
error in s (+9° of chord angle at four cells per overhang, measured).

Orientation: the strip's long axis is the rest coordinate u (3D x), its width the rest v
(3D z), y up. A ``warp`` strip has its long axis along the grain (grain = (1, 0)); a ``weft``
strip has the grain across it (grain = (0, 1)), so its length bends with the weft rigidity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from physics.builder import ClothBuilder
from physics.control import STANDARD_GRAVITY
from physics.errors import PhysicsInputError
from physics.lab.elastica import solve_elastica
from physics.lab.settle import settle
from physics.material import Material

STRIP_WIDTH = 0.025
"""Specimen width b [m] (ASTM D1388: 25 mm)."""

TARGET_ANGLE_DEG = 41.5
"""Chord angle [deg] of the standard: the exact elastica gives it at l = 2.000·c."""

CLAMP_COLUMNS = 2
"""Pinned particle columns on the ledge (≥ 2 so the clamp holds the strip horizontal)."""

LEDGE_HEIGHT = 0.2
"""Height of the ledge top above the floor [m]."""

STRIP_GAP = 0.02
"""Gap between neighbouring strips of one scene [m] (they never touch: no contact needed)."""

INITIAL_SHAPES = ("elastica", "straight")
"""Starting shapes: the input fabric's exact elastica (the default: close to the answer, so
few steps settle it) or straight and horizontal (the laboratory release)."""

INITIAL_ELASTICA_STEPS = 200
"""RK4 steps of the elastica used as a starting shape."""

MIN_SEGMENTS = 2
"""Fewest particle cells along an overhang."""

DEFAULT_DT = 0.01
"""Implicit time step while settling [s]."""

DEFAULT_MAX_STEPS = 400
"""Step cap while settling."""

SETTLE_SPEED = 1e-4
"""Largest particle speed [m/s] at which the strips count as settled. With the bending mode's
relaxation time (~0.1 s) the remaining tip travel is ~1e-5 m, < 0.05° of chord angle."""

SETTLE_CG_TOLERANCE = 1e-3
"""Relative CG residual per settling step. Looser than a dynamic run's 1e-5: an inexact solve
only slows the approach, the fixed point (v = 0 where the forces balance) is unchanged."""

SETTLE_MIN_STEPS = 10
"""Steps taken before the settle test is checked."""

SEARCH_SPAN = 0.1
"""Half-width of the first overhang bracket, relative to l = 2·c_input."""

SEARCH_STRIPS = 4
"""Overhangs per search round (one model per round; the bracket shrinks 3× per round)."""

SEARCH_ROUNDS = 2
"""Bracket refinements after the target is bracketed."""

MAX_SEARCH_ROUNDS = 6
"""Rounds (models) the search may use in all, bracket moves included."""

DIRECTIONS = ("warp", "weft")
_GRAIN = {"warp": (1.0, 0.0), "weft": (0.0, 1.0)}


def strip_grain(direction: str) -> tuple[float, float]:
    """Grain (warp) direction in the strip's rest plane for a ``warp`` or ``weft`` strip."""
    try:
        return _GRAIN[direction]
    except KeyError:
        raise PhysicsInputError(
            f"strip direction must be 'warp' or 'weft', got {direction!r}") from None


def strip_rigidity(material: Material, direction: str) -> float:
    """Bending rigidity B [N·m] that bends a ``direction`` strip along its length."""
    strip_grain(direction)
    return material.bending_warp if direction == "warp" else material.bending_weft


def material_bending_length(material: Material, direction: str,
                            gravity: float = STANDARD_GRAVITY) -> float:
    """Input bending length c = (B/(w·g))^(1/3) [m] of a ``direction`` strip."""
    return (strip_rigidity(material, direction) / (material.area_density * gravity)) ** (1 / 3)


def peirce_overhang_ratio(angle_deg: float) -> float:
    """Peirce's fit l/c = (8·tan θ/cos(θ/2))^(1/3) (dimensionless) for a chord angle θ [deg]."""
    t = math.radians(angle_deg)
    return (8.0 * math.tan(t) / math.cos(0.5 * t)) ** (1.0 / 3.0)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise PhysicsInputError(f"cantilever {name} must be > 0 and finite, got {value}")
    return value


@dataclass(frozen=True)
class StripSpec:
    """One strip of a cantilever scene.

    Attributes
    ----------
    direction : "warp" or "weft", thread direction along the strip
    overhang : float, overhang l beyond the ledge edge [m]
    spacing : float, nominal particle spacing [m]
    segments : int or None, cells along the overhang (default round(l/s), at least 2); the
        cells are l/segments long
    """

    direction: str
    overhang: float
    spacing: float
    segments: int | None = None

    def cell_count(self) -> int:
        """Cells along the overhang."""
        if self.segments is not None:
            return max(int(self.segments), MIN_SEGMENTS)
        return max(int(round(self.overhang / self.spacing)), MIN_SEGMENTS)


@dataclass
class StripLayout:
    """Where one strip's particles are in a built scene.

    Attributes
    ----------
    spec : StripSpec
    grid : (rows, cols) int, particle index of each (across, along) node
    edge_column : int, column at the clamp edge (x = 0); the columns before it are pinned too
    cell_length : float, along-strip spacing l/n [m]
    """

    spec: StripSpec
    grid: np.ndarray
    edge_column: int
    cell_length: float

    @property
    def segments(self) -> int:
        """Cells along the overhang."""
        return self.grid.shape[1] - 1 - self.edge_column


@dataclass
class CantileverScene:
    """Strips clamped side by side on one ledge, in one cloth model."""

    model: object
    strips: list[StripLayout]


def build_cantilevers(material: Material, strips: Sequence[StripSpec], *,
                      width: float = STRIP_WIDTH, clamp_columns: int = CLAMP_COLUMNS,
                      height: float = LEDGE_HEIGHT, gap: float = STRIP_GAP,
                      initial: str = "elastica") -> CantileverScene:
    """Build clamped strips side by side (strip k at z = k·(b + gap)).

    Rest shapes are flat; the starting shape is either the exact heavy elastica of the input
    bending length (:mod:`physics.lab.elastica`, arc length preserved, so the start has no
    stretch and no shear) or straight and horizontal. The settled shape is the model's own
    equilibrium either way; the start only sets how many steps reach it.

    Parameters
    ----------
    material : Material
    strips : sequence of StripSpec
    width : float, strip width b [m], round(b/s) ≥ 1 cells across
    clamp_columns : int, pinned columns (≥ 2), the last one at the ledge edge x = 0
    height : float, ledge height y [m]
    gap : float, gap between strips [m]
    initial : "elastica" or "straight", starting shape
    """
    width = _positive("width", width)
    if clamp_columns < 2:
        raise PhysicsInputError(f"the clamp needs at least 2 pinned columns, got {clamp_columns}")
    if not strips:
        raise PhysicsInputError("a cantilever scene needs at least one strip")
    if initial not in INITIAL_SHAPES:
        raise PhysicsInputError(
            f"initial shape must be one of {', '.join(INITIAL_SHAPES)}, got {initial!r}")
    builder = ClothBuilder(material)
    layouts = []
    for k, spec in enumerate(strips):
        overhang = _positive("overhang", spec.overhang)
        spacing = _positive("spacing", spec.spacing)
        grain = strip_grain(spec.direction)
        n = spec.cell_count()
        ds = overhang / n
        rows = max(int(round(width / spacing)), 1) + 1
        cols = n + clamp_columns
        edge = clamp_columns - 1
        u = (np.arange(cols) - edge) * ds
        v = np.linspace(0.0, width, rows)
        uu, vv = np.meshgrid(u, v)
        rest = np.stack([uu.ravel(), vv.ravel()], axis=1)
        z0 = k * (width + gap)
        xy = np.stack([u, np.zeros(cols)], axis=1)
        if initial == "elastica":
            c = material_bending_length(material, spec.direction)
            shape = solve_elastica(overhang / c, steps=INITIAL_ELASTICA_STEPS)
            free = u >= 0.0
            xy[free] = c * shape.points(u[free] / c)
        xyz = np.stack([np.tile(xy[:, 0], rows), height + np.tile(xy[:, 1], rows),
                        z0 + rest[:, 1]], axis=1)
        offset = builder.add_grid(rest, xyz, (rows, cols), grain=grain)
        grid = offset + np.arange(rows * cols).reshape(rows, cols)
        builder.pin(grid[:, :clamp_columns].ravel())
        # Edge hinge = free half cell only: a second triple of the same stiffness B·A/s²
        # (A = the node's share of the width × s) at every edge node (module docstring).
        row_width = np.full(rows, width / (rows - 1))
        row_width[[0, -1]] *= 0.5
        builder.add_bending_triples(grid[:, edge - 1:edge + 2],
                                    strip_rigidity(material, spec.direction),
                                    row_width * ds, np.full(rows, ds))
        layouts.append(StripLayout(spec=spec, grid=grid, edge_column=edge, cell_length=ds))
    return CantileverScene(model=builder.finalize(), strips=layouts)


def chord_angle(positions: np.ndarray, grid: np.ndarray, edge_column: int) -> float:
    """Angle [deg] below the horizontal of the chord from the clamp edge to the free tip.

    Edge and tip are the mean positions across the width of the edge column and of the last
    column.

    Parameters
    ----------
    positions : (n, 3) float, particle positions [m] (y up)
    grid : (rows, cols) int, particle index per grid node
    edge_column : int, grid column of the clamp edge
    """
    edge = positions[grid[:, edge_column]].mean(axis=0)
    tip = positions[grid[:, -1]].mean(axis=0)
    d = tip - edge
    return math.degrees(math.atan2(-d[1], math.hypot(d[0], d[2])))


@dataclass
class CantileverRun:
    """A settled cantilever scene.

    Attributes
    ----------
    angles_deg : (k,) float, chord angle below the horizontal of each strip [deg]
    steps : int, implicit steps taken
    settled : bool, the largest particle speed fell below the settle speed within the cap
    max_speed : float, largest particle speed at the end [m/s]
    cg_iterations : (steps,) int, CG iterations of every step
    positions : (n, 3) float, final positions [m]
    scene : CantileverScene
    """

    angles_deg: np.ndarray
    steps: int
    settled: bool
    max_speed: float
    cg_iterations: np.ndarray
    positions: np.ndarray
    scene: CantileverScene

    def strip_positions(self, k: int) -> np.ndarray:
        """(rows, cols, 3) float, settled positions of strip ``k`` on its grid [m]."""
        return self.positions[self.scene.strips[k].grid]


def settle_cantilevers(scene: CantileverScene, *, dt: float = DEFAULT_DT,
                       max_steps: int = DEFAULT_MAX_STEPS, settle_speed: float = SETTLE_SPEED,
                       tolerance: float = SETTLE_CG_TOLERANCE,
                       max_iterations: int = 500) -> CantileverRun:
    """Release the strips under gravity and step the implicit integrator until at rest.

    Parameters
    ----------
    scene : CantileverScene
    dt : float, time step [s]
    max_steps : int, step cap
    settle_speed : float, settled when every particle is slower than this [m/s]
    tolerance, max_iterations : CG relative residual and iteration cap per step

    A bending friction (Material.bending_friction_*) is held to the flat strip's history for
    the whole settle (its commits deferred, physics.forces.slider): the strip of
    ASTM D1388 is pushed out slowly, so it bends monotonically from flat, and the rest
    state of that loading does not depend on the settle's path (the elastica start, the
    swings on the way down).
    """
    scene.model.defer_commits(True)
    try:
        run = settle(scene.model, dt=dt, max_steps=max_steps, settle_speed=settle_speed,
                     min_steps=SETTLE_MIN_STEPS, tolerance=tolerance,
                     max_iterations=max_iterations, label="cantilever")
    finally:
        scene.model.defer_commits(False)
    x = run.positions
    angles = np.array([chord_angle(x, s.grid, s.edge_column) for s in scene.strips])
    return CantileverRun(angles_deg=angles, steps=run.steps, settled=run.settled,
                         max_speed=run.max_speed, cg_iterations=run.cg_iterations, positions=x,
                         scene=scene)


def run_cantilevers(material: Material, strips: Sequence[StripSpec], *,
                    initial: str = "elastica", **settle_options) -> CantileverRun:
    """Build and settle strips together (see :func:`build_cantilevers`,
    :func:`settle_cantilevers`)."""
    return settle_cantilevers(build_cantilevers(material, strips, initial=initial),
                              **settle_options)


def cantilever_angle(material: Material, direction: str, overhang: float, spacing: float,
                     **settle_options) -> float:
    """Settled chord angle [deg] of one strip with overhang l [m] at particle spacing s [m]."""
    run = run_cantilevers(material, [StripSpec(direction, overhang, spacing)],
                          **settle_options)
    return float(run.angles_deg[0])


@dataclass
class BendingLengthResult:
    """Outcome of the overhang search for one (direction, spacing).

    Attributes
    ----------
    direction : "warp" or "weft"
    spacing : float, nominal particle spacing [m]
    overhang : float, overhang L [m] at which the chord makes the target angle
    bending_length : float, c = L/2 [m]
    expected_bending_length : float, input c = (B/(w·g))^(1/3) [m]
    ratio : float, c / input c (dimensionless; 1 for an exact model)
    segments : int, cells along the overhang in the last round
    evaluations : list of (overhang [m], angle [deg]) of every strip run
    bracket : (2,) float, last overhangs bracketing the target [m]
    """

    direction: str
    spacing: float
    overhang: float
    bending_length: float
    expected_bending_length: float
    ratio: float
    segments: int
    evaluations: list = field(default_factory=list)
    bracket: tuple[float, float] = (math.nan, math.nan)


@dataclass
class SearchReport:
    """All results of :func:`bending_lengths_from_overhang` and what the runs cost.

    Attributes
    ----------
    results : list of BendingLengthResult, one per requested (direction, spacing)
    runs : list of CantileverRun, one per round (the last has the strips nearest L)
    """

    results: list[BendingLengthResult]
    runs: list[CantileverRun]

    @property
    def cg_iterations(self) -> np.ndarray:
        """CG iterations of every step of every round."""
        return np.concatenate([r.cg_iterations for r in self.runs])


def bending_lengths_from_overhang(material: Material, cases: Sequence[tuple[str, float]], *,
                                  target_deg: float = TARGET_ANGLE_DEG,
                                  span: float = SEARCH_SPAN, strips: int = SEARCH_STRIPS,
                                  rounds: int = SEARCH_ROUNDS,
                                  **settle_options) -> SearchReport:
    """Find, per (direction, spacing), the overhang L whose chord makes ``target_deg``.

    The search is a bracketing bisection run in parallel: each round settles ``strips``
    overhangs per case, geometrically spaced over the case's bracket, all in one model (with
    one cell count per case and round, so the discretisation does not jump inside a round).
    If the target angle is outside the bracket, the bracket is moved (grown or shrunk by the
    ratio Peirce's fit predicts, with margin); once bracketed, the pair of neighbouring
    overhangs around the target becomes the next bracket ((strips − 1)× narrower). After
    ``rounds`` bracketed rounds L is interpolated linearly in (log l, θ) within the last pair.
    The first bracket is 2·c_input·(1 ± span).

    Parameters
    ----------
    material : Material
    cases : sequence of (direction, spacing [m])
    target_deg : float, target chord angle [deg]
    span : float, relative half-width of the first bracket
    strips : int, overhangs per case and round (≥ 3)
    rounds : int, bracketed rounds (≥ 1)
    settle_options : passed to :func:`settle_cantilevers`

    Raises
    ------
    PhysicsInputError
        a round does not settle, or the target is not bracketed within MAX_SEARCH_ROUNDS.
    """
    if strips < 3 or rounds < 1:
        raise PhysicsInputError("the overhang search needs >= 3 strips and >= 1 round")
    cases = [(d, _positive("spacing", s)) for d, s in cases]
    expected = [material_bending_length(material, d) for d, _ in cases]
    brackets = [(2.0 * c * (1.0 - span), 2.0 * c * (1.0 + span)) for c in expected]
    bracketed = [0] * len(cases)
    answers: list[float | None] = [None] * len(cases)
    seg_counts = [0] * len(cases)
    history: list[list[tuple[float, float]]] = [[] for _ in cases]
    runs: list[CantileverRun] = []
    while any(b < rounds for b in bracketed):
        if len(runs) >= MAX_SEARCH_ROUNDS:
            raise PhysicsInputError(
                f"cantilever overhang search did not converge in {MAX_SEARCH_ROUNDS} rounds")
        active = [i for i, b in enumerate(bracketed) if b < rounds]
        specs, owners = [], []
        for i in active:
            (direction, spacing), (lo, hi) = cases[i], brackets[i]
            n = max(int(round(math.sqrt(lo * hi) / spacing)), MIN_SEGMENTS)
            seg_counts[i] = n
            for length in np.geomspace(lo, hi, strips):
                specs.append(StripSpec(direction, float(length), spacing, segments=n))
                owners.append(i)
        run = run_cantilevers(material, specs, **settle_options)
        if not run.settled:
            raise PhysicsInputError(
                f"cantilever strips did not settle in {run.steps} steps "
                f"(max speed {run.max_speed:.3g} m/s)")
        runs.append(run)
        owners_arr = np.asarray(owners)
        for i in active:
            sel = np.flatnonzero(owners_arr == i)
            lengths = np.array([specs[k].overhang for k in sel])
            angles = run.angles_deg[sel]
            history[i] += list(zip(lengths.tolist(), angles.tolist(), strict=True))
            lo, hi = brackets[i]
            if angles[0] > target_deg:  # even the shortest bends too much: shrink
                ratio = peirce_overhang_ratio(target_deg) / peirce_overhang_ratio(
                    min(angles[0], 85.0))
                new_hi = lo * (1.0 + 0.5 * span)
                brackets[i] = (min(lo * ratio, lo) * (1.0 - span), new_hi)
                continue
            if angles[-1] < target_deg:  # even the longest bends too little: grow
                ratio = peirce_overhang_ratio(target_deg) / peirce_overhang_ratio(
                    max(angles[-1], 1.0))
                brackets[i] = (hi * (1.0 - 0.5 * span), max(hi * ratio, hi) * (1.0 + span))
                continue
            j = int(np.clip(np.searchsorted(angles, target_deg), 1, len(angles) - 1))
            za, zb = math.log(lengths[j - 1]), math.log(lengths[j])
            ga, gb = angles[j - 1] - target_deg, angles[j] - target_deg
            z = za if gb == ga else za - ga * (zb - za) / (gb - ga)
            answers[i] = math.exp(z)
            brackets[i] = (float(lengths[j - 1]), float(lengths[j]))
            bracketed[i] += 1
    results = []
    for i, (direction, spacing) in enumerate(cases):
        overhang = float(answers[i])
        results.append(BendingLengthResult(
            direction=direction, spacing=spacing, overhang=overhang,
            bending_length=0.5 * overhang, expected_bending_length=expected[i],
            ratio=0.5 * overhang / expected[i], segments=seg_counts[i],
            evaluations=history[i], bracket=brackets[i]))
    return SearchReport(results=results, runs=runs)


def bending_length_from_overhang(material: Material, direction: str, spacing: float,
                                 **options) -> BendingLengthResult:
    """Bending length c = L/2 [m] of one direction at one spacing by the overhang search.

    See :func:`bending_lengths_from_overhang` for the method and the options.
    """
    return bending_lengths_from_overhang(material, [(direction, spacing)], **options).results[0]
