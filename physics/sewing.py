"""Sewing (§7): seam pairs pulled together with gravity off, then sewn by a stiff spring.

Every seam is a list of particle pairs (a_i, b_i), one particle on each side. While a pair is
*open* a gravity-like attraction pulls both particles toward the midpoint of the segment between
them (constant acceleration g_s, ramped from 0 over a ramp time so panels do not slam, turning
into a soft linear spring within the smoothing length so it vanishes at contact); once the pair
is closer than the sewing tolerance it is *sewn* for good. Where the midpoint lies inside the
body, the target is lifted just outside it (physics.seam_lift). Pairs the attraction cannot
bring together (the body or the fabric holds them) can be *zipped*
(:meth:`SeamSet.start_closing`): a spring whose rest length shrinks from the pair's gap at a
set speed pulls them shut. The forces and their Jacobians are
:class:`physics.forces.seam.SeamForce`, one interaction set in the model's block pattern; a
dashpot on each open pair caps its closing speed near g_s/rate. Bending across a seam (§8) is
:class:`physics.forces.seam.SeamBendingForce`, each triple switched on when its pair is sewn.
Defaults: tolerance = DEFAULT_TOLERANCE_FRACTION × spacing (the builder's), smoothing length
ε = DEFAULT_SMOOTHING_FRACTION × tolerance.

Sewn pairs: a stiff zero-length spring, not merged particles
-----------------------------------------------------------
A sewn pair stays two particles joined by F_a = k_s (x_b − x_a) with k_s = max over warp and
weft of F_m/EMT (the tensile law's secant stiffness at its reference strain EMT, i.e. the
stiffness of one square cell of the fabric), Rayleigh-damped with the fabric's stretch damping
time. Chosen over merging the two particles because (1) the model's particle count, index
arrays and block pattern stay fixed after ``finalize`` (a merge would renumber particles and
rebuild every interaction and the solver's pattern mid-run), (2) the pattern is known before
the run, so the spring's blocks are in the pattern from the start, (3) a rollback to an earlier
state only has to restore the sewn flags. The price: a sewn pair keeps a residual gap of
about |F|/k_s (micrometres for cloth-scale forces), and the spring adds stiffness of the order
of the fabric's own (the dress's CG iteration counts in its first steps were the same with
k_s/10).

The sewn flags live in a Taichi field; :meth:`SeamSet.update` runs one kernel over all pairs
(sew those within tolerance, count open pairs per seam, take the largest gap) and reads the
result back in one transfer. Call it once before the first step and after every step.
"""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from physics.forces.seam import (
    CLOSING,
    GAIN,
    OPEN,
    OPEN_DAMPING_RATE,
    SEAM_DAMPING,
    SEAM_STIFFNESS,
    SEWN,
    SMOOTHING,
    SeamForce,
)
from physics.material import Material

DEFAULT_GAIN = 50.0  # [m/s²] sewing attraction, the acceleration of each open seam particle
DEFAULT_RAMP = 0.1  # [s] time over which the attraction rises from 0 (smoothstep)
DEFAULT_OPEN_DAMPING_RATE = 50.0  # [1/s] pair dashpot rate: closing speed stays ≲ g_s / rate
DEFAULT_TOLERANCE_FRACTION = 0.25  # sewing tolerance as a fraction of the particle spacing
DEFAULT_SMOOTHING_FRACTION = 0.5  # attraction smoothing length ε as a fraction of the tolerance


def seam_stiffness(material: Material) -> float:
    """Stiffness k_s [N/m] of a sewn pair: max over warp/weft of F_m/EMT (secant at EMT)."""
    return float(max(material.tensile_warp[0] / material.tensile_warp[1],
                     material.tensile_weft[0] / material.tensile_weft[1]))


@dataclass
class SewingControl:
    """Run-time sewing inputs (what the pipeline switches by stage).

    Attributes
    ----------
    attraction : bool, attraction on open pairs (off: open pairs feel nothing; sewn pairs
        always keep their spring)
    gain : float, attraction acceleration g_s [m/s²]
    ramp : float, ramp time of the attraction [s] (0: full gain at once)
    damping_rate : float, rate r of the open-pair dashpot c = m̄·r [1/s]
    """

    attraction: bool = True
    gain: float = DEFAULT_GAIN
    ramp: float = DEFAULT_RAMP
    damping_rate: float = DEFAULT_OPEN_DAMPING_RATE


@ti.data_oriented
class SeamSet:
    """All seam pairs of a model, their sewn state and the sewing diagnostics.

    Parameters
    ----------
    force : SeamForce, the pairs' interaction set (in the model's ``forces``)
    seam_of : (k,) int, seam number of every pair
    names : list of str, seam names (``names[seam_of[i]]``)
    tolerance : float, sewing tolerance [m] (see :meth:`set_tolerance` for the smoothing)

    Attributes
    ----------
    control : SewingControl
    pair_count, seam_count : int
    bending : SeamBendingForce or None, bending across the seams (set by the builder)
    """

    def __init__(self, force: SeamForce, seam_of: np.ndarray, names: list[str],
                 tolerance: float):
        self.force = force
        self.names = list(names)
        self.seam_count = len(self.names)
        self.pair_count = force.count
        self.seam_of_np = np.asarray(seam_of, dtype=np.int32).ravel()
        if len(self.seam_of_np) != self.pair_count:
            raise ValueError("seam_of must give one seam number per pair")
        self.control = SewingControl()
        self.bending = None
        self.tolerance = float(tolerance)
        self._seam_of = ti.field(ti.i32, max(self.pair_count, 1))
        self._result = ti.field(float, 2 + max(self.seam_count, 1))
        self._zip = ti.field(ti.i32, max(self.seam_count, 1))  # 1: zip this seam's open pairs
        if self.pair_count:
            self._seam_of.from_numpy(self.seam_of_np)
        self._ramp_start: float | None = None
        self._closing_speed = 0.0
        self._last_time = 0.0
        self._last = np.zeros(2 + max(self.seam_count, 1))
        self.set_tolerance(tolerance)

    # --- settings ---------------------------------------------------------------------------
    def set_attraction(self, gain: float, ramp: float, *,
                       damping_rate: float | None = None) -> None:
        """Set the attraction g_s [m/s²] and its ramp [s]; the ramp restarts at the next update."""
        if gain < 0 or ramp < 0:
            raise ValueError("sewing gain and ramp must be non-negative")
        self.control.gain = float(gain)
        self.control.ramp = float(ramp)
        if damping_rate is not None:
            self.control.damping_rate = float(damping_rate)
        self._ramp_start = None

    def enable_attraction(self, on: bool) -> None:
        """Switch the attraction on open pairs on or off (sewn springs stay)."""
        if on and not self.control.attraction:
            self._ramp_start = None
        self.control.attraction = bool(on)

    def set_tolerance(self, tolerance: float, smoothing: float | None = None) -> None:
        """Sewing tolerance [m] and the attraction's smoothing length ε [m].

        ε defaults to DEFAULT_SMOOTHING_FRACTION × tolerance: a pair at the tolerance still
        feels 0.89 of the full pull (ε = tolerance: 0.71), enough at a 4-seam junction where
        the last pairs close against the fabric's shear.
        """
        if tolerance <= 0:
            raise ValueError("sewing tolerance must be positive")
        self.tolerance = float(tolerance)
        values = self.force.params_np()
        values[SMOOTHING] = float(smoothing if smoothing is not None
                                  else DEFAULT_SMOOTHING_FRACTION * tolerance)
        self.force.set_params(values)

    @property
    def seam_stiffness(self) -> float:
        """k_s of sewn pairs [N/m]."""
        return float(self.force.params_np()[SEAM_STIFFNESS])

    @property
    def seam_damping(self) -> float:
        """c_s of sewn pairs [N·s/m]."""
        return float(self.force.params_np()[SEAM_DAMPING])

    def current_gain(self, time: float) -> float:
        """Attraction acceleration [m/s²] at simulated time [s] (0 when off or not started)."""
        c = self.control
        if not c.attraction or self._ramp_start is None:
            return 0.0
        if c.ramp <= 0:
            return c.gain
        r = min(max((time - self._ramp_start) / c.ramp, 0.0), 1.0)
        return c.gain * r * r * (3.0 - 2.0 * r)

    # --- the per-step update ----------------------------------------------------------------
    @ti.kernel
    def _update(self, x: ti.template(), tol: float, gain: float, rate: float, shrink: float):
        for s in range(self._result.shape[0]):
            self._result[s] = 0.0
        self.force.params[GAIN] = gain
        self.force.params[OPEN_DAMPING_RATE] = rate
        for k in range(self.pair_count):
            gap = (x[self.force.idx[k, 1]] - x[self.force.idx[k, 0]]).norm()
            if self.force.sewn[k] != SEWN and gap < tol:
                self.force.sewn[k] = SEWN
            if self.force.sewn[k] == CLOSING:
                self.force.rest_length[k] = ti.max(self.force.rest_length[k] - shrink, 0.0)
            ti.atomic_max(self._result[1], gap)
            if self.force.sewn[k] != SEWN:
                self._result[0] += 1.0
                self._result[2 + self._seam_of[k]] += 1.0

    @ti.kernel
    def _start_closing(self, x: ti.template()) -> ti.i32:
        count = 0
        for k in range(self.pair_count):
            if self.force.sewn[k] == OPEN and self._zip[self._seam_of[k]] != 0:
                self.force.sewn[k] = CLOSING
                self.force.rest_length[k] = (x[self.force.idx[k, 1]]
                                             - x[self.force.idx[k, 0]]).norm()
                count += 1
        return count

    def start_closing(self, state, speed: float, seams: list[int] | None = None) -> int:
        """Zip the open pairs of ``seams`` (seam numbers; None: every seam): from now on a
        spring whose rest length starts at the pair's gap and shrinks at ``speed`` [m/s] pulls
        it shut (physics.forces.seam, *closing*); returns how many pairs were switched."""
        if speed <= 0:
            raise ValueError("closing speed must be positive")
        self._closing_speed = float(speed)
        if not self.pair_count:
            return 0
        mask = np.zeros(self._zip.shape[0], dtype=np.int32)
        if seams is None:
            mask[:self.seam_count] = 1
        else:
            mask[np.asarray(seams, dtype=np.int64)] = 1
        self._zip.from_numpy(mask)
        return int(self._start_closing(state.x))

    def update(self, state) -> tuple[int, float]:
        """Sew pairs within tolerance and set the attraction for the next step.

        Returns
        -------
        open_pairs : int, pairs not yet sewn
        max_gap : float, largest distance between the two particles of any pair [m]
        """
        c = self.control
        if c.attraction and self._ramp_start is None:
            self._ramp_start = float(state.time)
        gain = self.current_gain(state.time)
        rate = c.damping_rate if c.attraction else 0.0
        if self.pair_count == 0:
            return 0, 0.0
        t = float(state.time)
        shrink = self._closing_speed * max(t - self._last_time, 0.0)
        self._last_time = t
        self._update(state.x, self.tolerance, gain, rate, shrink)
        self._last = self._result.to_numpy()
        return int(round(self._last[0])), float(self._last[1])

    # --- diagnostics ------------------------------------------------------------------------
    def open_counts(self) -> np.ndarray:
        """(seam_count,) int, open pairs of every seam (by seam number) at the last update."""
        return np.rint(self._last[2:2 + self.seam_count]).astype(int)

    def open_per_seam(self) -> dict[str, int]:
        """Open pairs of every seam at the last update."""
        return {name: int(n) for name, n in zip(self.names, self.open_counts(), strict=True)}

    def open_seams(self) -> list[str]:
        """Names of the seams with open pairs at the last update."""
        return [name for name, n in self.open_per_seam().items() if n > 0]

    def sewn_np(self) -> np.ndarray:
        """(k,) bool, sewn flag of every pair."""
        return self.force.sewn.to_numpy()[:self.pair_count] == SEWN

    def pairs_np(self) -> np.ndarray:
        """(k, 2) int, the pairs' particle indices."""
        return self.force.indices.copy()

    def gaps(self, state) -> np.ndarray:
        """(k,) float, distance between the particles of every pair [m] (numpy, diagnostics)."""
        x = state.x.to_numpy()
        p = self.force.indices
        return np.linalg.norm(x[p[:, 1]] - x[p[:, 0]], axis=1)

    # --- rollback ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Every pair open again and the ramp restarted (a fresh run on the same model)."""
        self.force.sewn.fill(0)
        self.force.lift.fill(0.0)
        self.force.rest_length.fill(0.0)
        self._ramp_start = None
        self._closing_speed = 0.0
        self._last_time = 0.0
        self._last = np.zeros_like(self._last)

    def snapshot(self) -> dict:
        """Copy of the sewn flags and the ramp start (to roll back with the state)."""
        return {"sewn": self.force.sewn.to_numpy(), "ramp_start": self._ramp_start,
                "rest_length": self.force.rest_length.to_numpy(),
                "closing_speed": self._closing_speed, "last_time": self._last_time}

    def restore(self, snap: dict) -> None:
        """Return to a :meth:`snapshot`."""
        self.force.sewn.from_numpy(snap["sewn"])
        self.force.rest_length.from_numpy(snap["rest_length"])
        self._ramp_start = snap["ramp_start"]
        self._closing_speed = snap["closing_speed"]
        self._last_time = snap["last_time"]


def make_seam_set(indices: np.ndarray, seam_of: np.ndarray, names: list[str], mass: np.ndarray,
                  material: Material, tolerance: float) -> SeamSet:
    """Build the seam force and its seam set.

    Parameters
    ----------
    indices : (k, 2) int, particle pairs
    seam_of : (k,) int, seam number of each pair
    names : list of str, seam names
    mass : (n,) float, particle masses [kg]
    material : Material (k_s from its tensile laws, c_s from its stretch damping time)
    tolerance : float, sewing tolerance [m]
    """
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 2)
    ks = seam_stiffness(material)
    force = SeamForce(indices, mass[indices], ks, material.damping_stretch * ks, tolerance)
    return SeamSet(force, seam_of, names, tolerance)


__all__ = ["SeamSet", "SewingControl", "make_seam_set", "seam_stiffness"]
