"""The staged simulation (§7): sewing with gravity off, then draping until settled.

:class:`GarmentSimulation` steps a prepared run one output frame at a time:

1. **sew** — gravity off, the seam attraction on (targets lifted out of the body,
   physics.seam_lift), the body frictionless (``stages.sewing_friction``) so panels slide
   into place; pairs closer than the sewing tolerance are sewn. Pairs the attraction cannot
   close (their seam has sewn none of them for ``stages.zip_stall_s``) are zipped: pulled
   shut by springs whose rest length shrinks at ``stages.zip_speed``. The stage ends when
   every pair is sewn, or at ``stages.sew_max_s`` (a failure, naming the open seams).
2. **drape** — gravity on, the fabric's own friction on the body, until the cloth is at rest:
   over the last ``settle_hold_s`` every particle but the fastest 0.5 % moved less than
   ``settle_speed`` × that time (:meth:`GarmentSimulation.shape_speed`), the kinetic
   energy per kilogram is below ``settle_energy`` and no zipped seam is still closing (a
   few particles pulled shut are among those 0.5 %); or at ``stages.drape_max_s``.

The body stands on the floor (y = 0), which the cloth collides with too: a garment that slips
off the body ends on the floor, not below it.

Robustness: a frame is accepted only if all its steps are sound (finite positions, no CG
failure with a large residual, no jump of the kinetic energy or of any particle's speed to far
above anything gravity and sewing can supply). Otherwise the state (and the seams' sewn flags)
roll back to the start of the frame and the frame is retried with the step halved, up to
``stages.max_retries`` times; then :class:`SimulationDiverged` is raised with the last good
state kept for saving.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from app.errors import UserError
from app.pipeline.setup import SEAM_LIFT_CLEARANCE, Setup
from physics.errors import BLOWUP_SPEED

SEW, DRAPE, DONE = "sew", "drape", "done"
#: CG residual (relative) above which a not-converged solve counts as a failure.
CG_FAILURE_RESIDUAL = 1e-2
#: Kinetic energy per kilogram [J/kg] a frame may reach before it counts as a blow-up: a
#: cloth falling freely for a couple of seconds has g²t²/2 ≈ 200 J/kg.
KE_BLOWUP = 500.0
#: Settling is judged only after gravity has been on this long [s].
MIN_DRAPE_S = 0.5
#: Fraction of particles the settling test ignores (see shape_speed).
REST_OUTLIERS = 0.005


class SimulationDiverged(UserError):
    """The run blew up and halving the step did not help."""


@dataclass
class FrameReport:
    """What one output frame did (a line of frames.jsonl)."""

    frame: int
    time: float
    stage: str
    steps: int
    dt: float
    retries: int
    cg_iterations: int
    cg_max: int
    open_pairs: int
    open_seams: int
    max_gap: float
    kinetic_energy: float
    max_speed: float
    rest_speed: float | None
    contacts: int
    inside: int
    max_depth: float
    lifted: int
    wall_s: float

    def as_dict(self) -> dict:
        return {k: (round(v, 9) if isinstance(v, float) else v) for k, v in vars(self).items()}


@dataclass
class StageLog:
    """Accumulated figures of one stage."""

    name: str
    start_time: float = 0.0
    end_time: float = 0.0
    frames: int = 0
    steps: int = 0
    retries: int = 0
    wall_s: float = 0.0
    cg: list = field(default_factory=list)
    max_depth: float = 0.0


class GarmentSimulation:
    """A prepared garment run, advanced frame by frame.

    Parameters
    ----------
    setup : Setup (from :func:`app.pipeline.setup.prepare`)
    free_run : bool, never finish: after the draping test is met (``settled`` set) keep
        simulating with the drape settings (the viewer)
    """

    def __init__(self, setup: Setup, *, free_run: bool = False):
        self.free_run = free_run
        from physics.collision import attach_colliders, make_colliders
        from physics.collision.inside_test import InsideTest
        from physics.control import Control
        from physics.integrators import make_integrator
        from physics.seam_lift import SeamLift

        self.setup = setup
        scene = setup.scene
        self.model = setup.model
        self.seams = setup.seams
        sim, st = scene.simulation, scene.stages
        self.steps_per_frame = scene.steps_per_frame
        self.frame_dt = 1.0 / sim.fps
        self.dt = self.frame_dt / self.steps_per_frame
        self.state = self.model.state()
        self.control = Control()
        options = ({"tolerance": sim.cg_tolerance, "max_iterations": sim.cg_max_iterations,
                    "force_tolerance": sim.cg_force_tolerance,
                    "preconditioner": sim.cg_preconditioner}
                   if sim.integrator == "implicit" else {})
        self.integrator = make_integrator(sim.integrator, self.model, **options)
        mat = self.model.material
        self.fabric_friction = (mat.friction_static, mat.friction_kinetic)
        specs = [{"kind": "body", "vertices": setup.body_vertices, "faces": setup.body_faces,
                  "friction": (st.sewing_friction, st.sewing_friction)},
                 {"kind": "plane", "point": (0.0, 0.0, 0.0), "normal": (0.0, 1.0, 0.0)}]
        if sim.self_collision:
            specs.append({"kind": "self"})
        self.colliders = make_colliders(self.model, specs)
        self.body = self.colliders[0]
        self.inside_test = InsideTest(self.body, self.model.particle_count)
        attach_colliders(self.integrator, self.colliders)
        self.lift = (SeamLift(self.seams, self.body, SEAM_LIFT_CLEARANCE)
                     if self.seams is not None else None)
        if self.seams is not None:
            self.seams.set_attraction(st.sewing_gain, st.sewing_ramp)
        self.total_mass = float(self.model.total_mass)
        self.mass = np.asarray(self.model.mass_np, float)
        self.reset()

    # -- control ----------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the placed panels, stage ``sew``."""
        self.state = self.model.state()
        self._x = self.state.x.to_numpy()
        self.frame = 0
        self.stage = SEW
        self.stages = {SEW: StageLog(SEW)}
        self.settled = False
        self.settle_time: float | None = None
        self._history: deque = deque()
        self.open_pairs, self.max_gap = 0, 0.0
        self.lifted = 0
        self.max_depth = 0.0
        self._progress_time: np.ndarray | None = None  # per seam: when it last sewed a pair [s]
        self._progress_open: np.ndarray | None = None  # per seam: its open pairs then
        self._seam_zipped: np.ndarray | None = None  # per seam: zipped
        self.control.set_gravity(False)
        mu = self.setup.scene.stages.sewing_friction
        self.body.set_friction(mu, mu)
        if self.seams is not None:
            self.seams.reset()
            self.seams.enable_attraction(True)
            self.open_pairs, self.max_gap = self.seams.update(self.state)
        if self.open_pairs == 0:
            self._start_drape()

    def _start_drape(self) -> None:
        self.stage = DRAPE
        self.stages[DRAPE] = StageLog(DRAPE, start_time=self.state.time)
        self.control.set_gravity(True)
        self.body.set_friction(*self.fabric_friction)
        if self.seams is not None:
            self.seams.enable_attraction(False)
            self.seams.force.lift.fill(0.0)

    @property
    def done(self) -> bool:
        return self.stage == DONE

    @property
    def simulated_time(self) -> float:
        return float(self.state.time)

    # -- stepping -----------------------------------------------------------------------------
    def _kinetic(self) -> tuple[float, float, np.ndarray]:
        """(kinetic energy [J], largest particle speed [m/s], velocities)."""
        v = self.state.v.to_numpy()
        speed2 = (v * v).sum(axis=1)
        return 0.5 * float((self.mass * speed2).sum()), float(np.sqrt(speed2.max(initial=0.0))), v

    def shape_speed(self, x: np.ndarray, t: float) -> float | None:
        """How fast the garment's shape still changes [m/s]: each particle's displacement over
        the last ``settle_hold_s`` divided by that time, the largest once the fastest
        :data:`REST_OUTLIERS` of the particles are left out; None until gravity has been on
        that long. A displacement over a window, not the instantaneous velocity: a particle
        chattering in place (between the arm and the torso, at a seam junction) moves fast
        for an instant but goes nowhere, and must not keep the run from ending."""
        hold = self.setup.scene.stages.settle_hold_s
        self._history.append((t, x))
        while len(self._history) > 1 and t - self._history[1][0] >= hold - 1e-9:
            self._history.popleft()
        t0, x0 = self._history[0]
        if t - t0 < hold - 1e-9:
            return None
        speed = np.sort(np.linalg.norm(x - x0, axis=1)) / (t - t0)
        drop = max(1, int(REST_OUTLIERS * len(speed)))
        return float(speed[-drop - 1]) if len(speed) > drop else 0.0

    def _try_frame(self, steps: int) -> tuple[bool, list, int, str]:
        """Run ``steps`` steps of frame_dt/steps; (sound?, CG iterations, lifted, reason)."""
        dt = self.frame_dt / steps
        cg = []
        lifted = 0
        for _ in range(steps):
            if self.stage == SEW and self.lift is not None:
                lifted = self.lift.update(self.state)
            rep = self.integrator.step(self.state, self.control, dt)
            cg.append(rep.cg_iterations)
            if rep.status == "nan" or not math.isfinite(rep.cg_residual):
                return False, cg, lifted, "non-finite solve"
            if not rep.converged and rep.cg_residual > CG_FAILURE_RESIDUAL:
                return False, cg, lifted, f"CG residual {rep.cg_residual:.2g}"
            if self.seams is not None:
                self.open_pairs, self.max_gap = self.seams.update(self.state)
        x = self.state.x.to_numpy()
        if not np.isfinite(x).all():
            return False, cg, lifted, "non-finite positions"
        self._x = x
        ke, vmax, _ = self._kinetic()
        if ke > KE_BLOWUP * self.total_mass:
            return False, cg, lifted, f"kinetic energy jumped to {ke:.3g} J"
        # physics.errors.BLOWUP_SPEED (the sewing dashpot caps closing near 1 m/s). Seen: right
        # after the last pairs were sewn a frame flung particles at 70 m/s with the kinetic
        # energy still under KE_BLOWUP, tearing the seams open.
        if vmax > BLOWUP_SPEED:
            return False, cg, lifted, f"a particle reached {vmax:.3g} m/s"
        return True, cg, lifted, ""

    def advance(self) -> FrameReport:
        """Simulate one output frame (with rollback and retries); returns its report."""
        if self.done:
            raise RuntimeError("the simulation is finished")
        t0 = time.perf_counter()
        snap = self.state.snapshot()
        seam_snap = self.seams.snapshot() if self.seams is not None else None
        force_snap = self.model.forces_snapshot()
        steps = self.steps_per_frame
        retries = 0
        gap_before = (self.open_pairs, self.max_gap)
        while True:
            ok, cg, lifted, reason = self._try_frame(steps)
            if ok:
                break
            retries += 1
            self.state.restore(snap)
            if self.seams is not None:
                self.seams.restore(seam_snap)
            self.model.restore_forces(force_snap)
            self.open_pairs, self.max_gap = gap_before
            if retries > self.setup.scene.stages.max_retries:
                raise SimulationDiverged(
                    f"the simulation diverged at t = {snap['time']:.3f} s in the {self.stage} "
                    f"stage ({reason}) after {retries - 1} step halvings")
            steps *= 2
        ke, vmax, _ = self._kinetic()
        rest_speed = (self.shape_speed(self._x, float(self.state.time))
                      if self.stage == DRAPE else None)
        stats = self.body.last_stats
        self.max_depth = max(self.max_depth, float(stats.max_depth))
        log = self.stages[self.stage]
        log.frames += 1
        log.steps += steps
        log.retries += retries
        log.cg += cg
        log.max_depth = max(log.max_depth, float(stats.max_depth))
        log.wall_s += time.perf_counter() - t0
        log.end_time = self.state.time
        self.lifted = lifted
        open_seams = len(self.seams.open_seams()) if self.seams is not None else 0
        report = FrameReport(
            frame=self.frame, time=float(self.state.time), stage=self.stage, steps=steps,
            dt=self.frame_dt / steps, retries=retries, cg_iterations=int(sum(cg)),
            cg_max=int(max(cg)), open_pairs=self.open_pairs, open_seams=open_seams,
            max_gap=float(self.max_gap), kinetic_energy=ke, max_speed=vmax,
            rest_speed=rest_speed,
            contacts=int(stats.contacts), inside=int(stats.inside),
            max_depth=float(stats.max_depth), lifted=int(lifted),
            wall_s=time.perf_counter() - t0)
        self.frame += 1
        # A zipped seam still closing (its gap shrank this frame by more than a tenth of the
        # zip speed): the garment is not at rest yet, however few particles move.
        closing = (self.open_pairs > 0 and gap_before[1] - self.max_gap
                   > 0.1 * self.setup.scene.stages.zip_speed * self.frame_dt)
        self._next_stage(ke, rest_speed, closing)
        return report

    def _next_stage(self, ke: float, speed: float | None, closing: bool) -> None:
        st = self.setup.scene.stages
        t = self.state.time
        if self.stage == SEW:
            if self.open_pairs:
                self._zip_stalled_seams(t)
            if self.open_pairs == 0 or t - self.stages[SEW].start_time >= st.sew_max_s - 1e-9:
                self._start_drape()
            return
        if self.stage != DRAPE:
            return
        drape = self.stages[DRAPE]
        at_rest = (speed is not None and speed < st.settle_speed
                   and ke < st.settle_energy * self.total_mass and not closing)
        if at_rest and t - drape.start_time >= MIN_DRAPE_S + st.settle_hold_s - 1e-9:
            if not self.settled:
                self.settled = True
                self.settle_time = t
            if not self.free_run:
                self.stage = DONE
            return
        if t - drape.start_time >= st.drape_max_s - 1e-9 and not self.free_run:
            self.stage = DONE

    def _zip_stalled_seams(self, t: float) -> None:
        """Zip the open pairs of every seam that has sewn none of them for
        ``stages.zip_stall_s`` (each seam on its own clock: one seam held open by the body
        is zipped while others are still being sewn)."""
        st = self.setup.scene.stages
        open_now = self.seams.open_counts()
        if self._progress_open is None:
            self._progress_open = open_now.copy()
            self._progress_time = np.full(len(open_now), t)
            self._seam_zipped = np.zeros(len(open_now), dtype=bool)
        sewed = open_now < self._progress_open
        self._progress_open[sewed] = open_now[sewed]
        self._progress_time[sewed] = t
        stalled = ((open_now > 0) & ~self._seam_zipped
                   & (t - self._progress_time >= st.zip_stall_s - 1e-9))
        if stalled.any():
            self.seams.start_closing(self.state, st.zip_speed, list(np.flatnonzero(stalled)))
            self._seam_zipped |= stalled

    # -- results ------------------------------------------------------------------------------
    def positions(self) -> np.ndarray:
        """Positions [m] at the end of the last frame (read back once per frame), (n, 3)."""
        return self._x

    def inside_body(self) -> tuple[int, float]:
        """Particles inside the body now (exact test) and their largest depth [m]."""
        inside, depth = self.inside_test.run(self.state.x)
        return int(inside.sum()), float(depth.max(initial=0.0))
