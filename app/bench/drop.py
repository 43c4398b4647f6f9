"""The standard ``drop`` scene (issue 7), kept exactly so that peers can build it too.

A 1 m × 1 m cloth of N×N particles, held horizontally at y = 0.55 m over a fixed sphere of
radius 0.25 m centred at the origin, cotton preset, gravity 9.81 m/s², 2.0 s simulated at 30
output frames per second, sphere collision with Coulomb friction and self-contact.
"""

from __future__ import annotations

import time

import numpy as np

from app.bench.result import BenchOptions, BenchResult
from app.bench.scenes import register_scene, summarize_runs, timed_steps
from app.errors import UserError
from app.scene import SimulationSpec

CLOTH_SIZE = 1.0  # [m]
CLOTH_HEIGHT = 0.55  # [m]
SPHERE_CENTRE = (0.0, 0.0, 0.0)  # [m]
SPHERE_RADIUS = 0.25  # [m]
GRAVITY = 9.81  # [m/s²]
SIMULATED = 2.0  # [s]
FPS = 30
DEFAULT_N = 64
#: One solver step per output frame (h = 1/30 s): the step-size control below halves the steps
#: where a thread's strain would jump (impacts). At N = 64, against two fixed steps per frame:
#: 3.3 against 5.1 wall s per simulated s side by side, on the sphere either way, the largest
#: strain after the impact 17 %.
DEFAULT_SUBSTEPS = 1
WARMUP_STEPS = 2  # compile every kernel; the cloth is still in free fall far above the sphere
ON_SPHERE_GAP = 5e-3  # the particle over the sphere's top rests within this of it [m]
#: The solve stops as ``drapesim simulate`` stops (app.scene.SimulationSpec: relative residual
#: 10⁻³, or a residual force under 1 % of each particle's weight, at most 300 iterations, the
#: two-level preconditioner), so that the scene times the solver users run. The physics
#: default, 10⁻⁵ and no force criterion, took 105 iterations per step (median) at N = 64
#: against 20–30 (``--tolerance 1e-5 --force-tolerance 0`` gives it back).
#: Step-size control of the solver (physics ImplicitEuler ``max_strain_change``): a step in
#: which a thread's strain changes by more than this is undone and retried in substeps as
#: many halvings finer as bring the change under it (at most three). At impact the cloth
#: falls 4 cm per step past the rim of its contact with the sphere; at N = 128 (threads
#: 0.8 cm long) one linearised step saw those threads as barely stretched and the next found
#: them at 26 % strain, then 210 %. 10 % a step (5 % until 2026-12-24) still catches that;
#: at N = 32 / 64 / 128 it halved 4 / 6 / 10 of the 60 steps where 5 % halved 11 / 17 / 11,
#: each halving then costing three solves, and the cloth stayed on the sphere with no
#: penetration either way; the largest thread strain of the run, 27 / 25 / 15 % against
#: 22 / 24 / 23 %, is set by where the folds fall, not by the limit (15 % gave 13 / 17 /
#: 29 %). Side by side at N = 64: 1.67 against 2.41 wall s per simulated s. Retried as many
#: levels finer as the change asks (one level at a time before; 2026-12-24 afternoon, seeds
#: 0–4): 69–74 solves at N = 64 against 75, 77–81 at N = 128 against 81–89, 72 at N = 32
#: against 71.
MAX_STRAIN_CHANGE = 0.1
#: Runs with a seed other than 0 (``--seed``, or the runs after the first of ``--repeat``)
#: start from the positions moved by normal random offsets of this scale [m] per coordinate:
#: a nanometre, far below any length of the scene (the cloth is 0.5 mm thick) and far above
#: float64 rounding at 1 m. The scene is chaotic after the impact: at N = 128, 1 nm offsets
#: (or a change in the last bits of a force) gave 10 to 18 halved steps (2026-12-24, seeds 0–4:
#: the impact's 7 + 2 + 1 in every run, the rest in folds that snap late in the run), about
#: 30 % of the wall time; a median over seeds is the scene's cost, one trajectory's is luck.
PERTURBATION = 1e-9


def drop_positions(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Rest (n², 2) and initial (n², 3) coordinates of the cloth [m]."""
    from physics.builder import rectangle_grid

    rest = rectangle_grid(CLOTH_SIZE, CLOTH_SIZE, n, n)
    pos = np.stack([rest[:, 0] - CLOTH_SIZE / 2, np.full(len(rest), CLOTH_HEIGHT),
                    rest[:, 1] - CLOTH_SIZE / 2], axis=1)
    return rest, pos


def build_drop(n: int, *, tolerance: float | None = None, force_tolerance: float | None = None,
               preconditioner: str | None = None):
    """(model, integrator, state, control, colliders) of the drop scene; solver settings not
    given are ``drapesim simulate``'s (app.scene.SimulationSpec)."""
    from physics.builder import ClothBuilder
    from physics.collision import attach_colliders, make_colliders
    from physics.control import Control
    from physics.fabric import get_fabric
    from physics.integrators import make_integrator
    from physics.material import Material

    spec = SimulationSpec()
    material = Material.from_fabric(get_fabric("cotton"))
    builder = ClothBuilder(material)
    rest, pos = drop_positions(n)
    builder.add_grid(rest, pos, (n, n))
    model = builder.finalize()
    integ = make_integrator(
        "implicit", model,
        tolerance=spec.cg_tolerance if tolerance is None else tolerance,
        force_tolerance=spec.cg_force_tolerance if force_tolerance is None else force_tolerance,
        max_iterations=spec.cg_max_iterations,
        preconditioner=preconditioner or spec.cg_preconditioner,
        max_strain_change=MAX_STRAIN_CHANGE)
    colliders = make_colliders(model, [
        {"kind": "sphere", "center": SPHERE_CENTRE, "radius": SPHERE_RADIUS},
        {"kind": "self"},
    ])
    attach_colliders(integ, colliders)
    control = Control(gravity=np.array([0.0, -GRAVITY, 0.0]))
    return model, integ, model.state(), control, colliders


def start_positions(model, seed: int = 0) -> np.ndarray:
    """The cloth's initial positions (n, 3) [m], moved by PERTURBATION-scale normal random
    offsets of ``seed`` unless it is 0."""
    x = np.array(model.initial_positions, dtype=np.float64)
    if seed:
        x += np.random.default_rng(seed).normal(scale=PERTURBATION, size=x.shape)
    return x


def reset(model, state, colliders, integ=None, seed: int = 0) -> None:
    """Back to the initial, resting, unconstrained cloth (contact flags and the forces'
    internal state cleared; the integrator's step-size history too when given), its
    positions perturbed by ``seed`` (:func:`start_positions`)."""
    from physics.state import FIXED, FREE

    if integ is not None and hasattr(integ, "reset_control"):
        integ.reset_control()
    x = start_positions(model, seed)
    state.x.from_numpy(x)
    state.x_prev.from_numpy(x)
    model.reset_forces(state.x)
    state.v.fill(0.0)
    state.dv.fill(0.0)
    state.cons_kind.from_numpy(np.where(model.pinned_np, FIXED, FREE).astype(np.int32))
    state.cons_normal.fill(0.0)
    state.time = 0.0
    for c in colliders:
        c.reset()


def on_sphere(x: np.ndarray, thickness: float) -> tuple[bool, float, float]:
    """Does the sphere carry the cloth?

    The cloth stays on the sphere when its centroid is within half a radius of the vertical
    axis through the sphere's centre and the particle nearest that axis (within half a radius
    of it) rests on the surface: its gap to the sphere at the thickness offset is under
    ON_SPHERE_GAP. A cloth that slid off has its centroid far from the axis or nothing on top.

    Parameters
    ----------
    x : (n, 3) float, particle positions [m]
    thickness : float, cloth thickness [m]

    Returns
    -------
    (on_sphere, horizontal distance of the centroid from the axis [m],
     gap of the particle nearest the axis to the surface at the thickness offset [m])
    """
    rel = np.asarray(x, float) - np.asarray(SPHERE_CENTRE)
    radial = np.hypot(rel[:, 0], rel[:, 2])
    centroid = rel.mean(axis=0)
    offset = float(np.hypot(centroid[0], centroid[2]))
    top = int(np.argmin(np.where(rel[:, 1] > 0.0, radial, np.inf)))
    gap = float(np.linalg.norm(rel[top]) - SPHERE_RADIUS - thickness)
    stays = (offset < 0.5 * SPHERE_RADIUS and radial[top] < 0.5 * SPHERE_RADIUS
             and rel[top, 1] > 0.0 and abs(gap) <= ON_SPHERE_GAP)
    return bool(stays), offset, gap


@register_scene("drop")
def drop(options: BenchOptions) -> BenchResult:
    """Run the drop scene ``options.repeat`` times after an untimed warm-up."""
    n = DEFAULT_N if options.n is None else options.n
    if not 4 <= n <= 512:
        raise UserError("--n must be between 4 and 512")
    substeps = DEFAULT_SUBSTEPS if options.substeps is None else options.substeps
    if substeps < 1:
        raise UserError("--substeps must be at least 1")
    dt = 1.0 / (FPS * substeps)
    steps = int(round(SIMULATED * FPS)) * substeps
    t0 = time.perf_counter()
    model, integ, state, control, colliders = build_drop(
        n, tolerance=options.tolerance, force_tolerance=options.force_tolerance,
        preconditioner=options.preconditioner)
    for _ in range(WARMUP_STEPS):
        integ.step(state, control, dt)
    state.x.to_numpy()
    compile_s = time.perf_counter() - t0
    centre = np.asarray(SPHERE_CENTRE)
    depth = [0.0]

    def check(k, st, rep):
        x = st.x.to_numpy()
        if not np.isfinite(x).all():
            raise UserError(f"the drop scene diverged at step {k} (non-finite positions)")
        depth[0] = max(depth[0], float(SPHERE_RADIUS - np.linalg.norm(x - centre, axis=1).min()))

    runs = []
    halved = []  # steps the step-size control took as two half steps, per run
    stayed = []  # on_sphere at the end of each run
    for r in range(options.repeat):
        reset(model, state, colliders, integ, seed=options.seed + r)
        before = integ.halvings
        runs.append(timed_steps(integ, state, control, dt, steps, after=check))
        halved.append(integ.halvings - before)
        stayed.append(on_sphere(state.x.to_numpy(), model.material.thickness)[0])
    x = state.x.to_numpy()
    _, offset, gap = on_sphere(x, model.material.thickness)
    v = state.v.to_numpy()
    # Penetration: the deepest of every run; on the sphere: at the end of every run; the
    # rest describes the last run's end.
    extra = {"max_penetration_m": max(depth[0], 0.0), "on_sphere": all(stayed),
             "on_sphere_per_run": stayed, "centroid_offset_m": offset, "top_gap_m": gap,
             "lowest_point_m": float(x[:, 1].min()),
             "final_max_speed_m_s": float(np.linalg.norm(v, axis=1).max()),
             "halved_steps": int(np.median(halved)),
             "halved_steps_per_run": halved,
             "seeds": [options.seed + r for r in range(options.repeat)],
             "max_strain_change": MAX_STRAIN_CHANGE,
             "cg_tolerance": integ.pcg.tolerance,
             "force_tolerance": integ.force_tolerance,
             "preconditioner": integ.pcg.preconditioner}
    return summarize_runs("drop", runs, particles=model.particle_count,
                          triangles=len(model.triangles_np), dt=dt, substeps=substeps,
                          compile_s=compile_s, extra=extra)
