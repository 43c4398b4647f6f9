"""Placement of a flat panel in 3D around the body before sewing (§7).

A flat point q = (x, y) [m] of a panel, taken relative to the placement's ``origin``, is first
*wrapped* (optional) around the panel's local vertical axis: x becomes arc length, measured
from the front point, along an ellipse of half width ``radius`` and half depth
``radius · depth_ratio`` around that axis, so the panel lies on an elliptic cylinder and its
outside (local +z of the flat panel) faces away from the axis. Optional
radial folds (pleats) of depth ``fold_depth`` [m] take up extra width of flared panels; their
depth grows from 0 at local height ``fold_start`` to full at ``fold_full``. The local point is
then rotated and translated: p = R · local + t. Without a wrap the panel stays flat (z = 0).

Wrapped coordinates put the axis at the local origin: local = (X, y, Z) with the front of the
cylinder at Z = depth; the translation therefore places the axis (front panels: the body's
vertical axis; sleeves: the arm's axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from garments.errors import GarmentError

_PHI_SAMPLES = 2049
_LEVELS = 65


@dataclass(frozen=True)
class Wrap:
    """Bend a panel around its local vertical axis.

    Parameters
    ----------
    radius : float
        Half width of the elliptic cross-section [m] (a circle when depth_ratio = 1).
    depth_ratio : float
        Half depth / half width of the cross-section.
    folds : int
        Number of radial folds around the full circumference (0: none).
    fold_depth : float
        Outward depth of a fold where folds are full [m].
    fold_start, fold_full : float
        Local heights [m] where folds begin (depth 0) and reach ``fold_depth``.
    profile : tuple of (y, half_width, half_depth, centre_z, exponent[, centre_x, front_x])
        rows, optional
        Cross-section varying with the local height y [m] (linear between rows, constant
        beyond): the ellipse's half width and half depth [m], the local z of its centre [m]
        and its exponent; optionally the local x of its centre [m] and the flat x (relative
        to the origin) that goes to its front point [m] (both 0 when left out: a trouser leg
        wrapped around its own leg below the crotch sets them). Replaces ``radius``,
        ``depth_ratio`` and ``exponent`` when given; lets a panel follow the body.
    exponent : float
        Cross-section |x/a|^e + |z/b|^e = 1: 2 is an ellipse, larger is boxier.
    lower : Wrap, optional
        Wrap of the panel's lower part (a trouser leg around its own leg): below local height
        ``blend[0]`` [m] the points are wrapped by ``lower``, above ``blend[1]`` by this wrap,
        their positions blended linearly in between.
    blend : (float, float), local heights [m] of the blend band (with ``lower``)
    turn : float
        Angle [deg] the flat points are first turned by, counter-clockwise about the origin:
        the flat direction that becomes the local vertical axis is (−sin, cos) of it (a
        sleeve cut along its flat x wraps with 90° or −90°). Heights, profile rows and the
        blend band are in the turned coordinates; ``lower`` turns them again by its own.
    """

    radius: float
    depth_ratio: float = 1.0
    folds: int = 0
    fold_depth: float = 0.0
    fold_start: float = 0.0
    fold_full: float = 0.0
    profile: tuple | None = None
    exponent: float = 2.0
    lower: Wrap | None = None
    blend: tuple = (0.0, 0.0)
    turn: float = 0.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.turn):
            raise GarmentError("wrap turn must be a finite angle")
        object.__setattr__(self, "turn", float(self.turn))
        object.__setattr__(self, "blend", tuple(map(float, self.blend)))
        if not (self.radius > 0 and self.depth_ratio > 0 and self.fold_depth >= 0
                and self.exponent >= 1):
            raise GarmentError("wrap radius and depth ratio must be > 0, fold depth >= 0")
        if self.lower is not None and not float(self.blend[0]) < float(self.blend[1]):
            raise GarmentError("wrap blend band needs its lower height below its upper one")
        if self.profile is not None:
            rows = np.asarray(self.profile, float)
            if rows.ndim != 2 or rows.shape[1] not in (5, 7) or len(rows) < 1:
                raise GarmentError(
                    "wrap profile rows must be (y, half_width, half_depth, centre_z, exponent"
                    "[, centre_x, front_x])")
            if not np.all(np.isfinite(rows)) or np.any(rows[:, 1:3] <= 0) or np.any(
                    rows[:, 4] < 1):
                raise GarmentError("wrap profile needs finite rows with positive half sizes")
            if np.any(np.diff(rows[:, 0]) <= 0):
                raise GarmentError("wrap profile heights must increase")
            object.__setattr__(self, "profile", tuple(tuple(map(float, r)) for r in rows))

    def section(self, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """Half width, half depth, centre z [m], exponent and fold depth [m] at local heights
        y [m]."""
        y = np.asarray(y, float)
        if self.profile is None:
            a = np.full_like(y, self.radius)
            b, zc, e = a * self.depth_ratio, np.zeros_like(y), np.full_like(y, self.exponent)
        else:
            rows = np.asarray(self.profile)
            a, b, zc, e = (np.interp(y, rows[:, 0], rows[:, k]) for k in (1, 2, 3, 4))
        return a, b, zc, e, self._fold_amplitude(y)

    def offsets(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local x of the cross-section's centre [m] and flat x that goes to its front point
        [m] at local heights y [m] (zeros unless the profile rows give them)."""
        y = np.asarray(y, float)
        if self.profile is None or len(self.profile[0]) < 7:
            return np.zeros_like(y), np.zeros_like(y)
        rows = np.asarray(self.profile)
        return tuple(np.interp(y, rows[:, 0], rows[:, k]) for k in (5, 6))

    def _fold_amplitude(self, y: np.ndarray) -> np.ndarray:
        if self.folds <= 0 or self.fold_depth <= 0:
            return np.zeros_like(y)
        span = self.fold_full - self.fold_start
        if abs(span) < 1e-9:
            return np.full_like(y, self.fold_depth)
        return self.fold_depth * np.clip((y - self.fold_start) / span, 0.0, 1.0)

    def _curve(self, phi, a, b, e, amp) -> np.ndarray:
        return section_curve(phi, a, b, e, amp, self.folds)

    def perimeter(self, fold_amplitude: float, y: float = 0.0) -> float:
        """Length [m] of the full cross-section at local height y with folds of the given
        depth [m]."""
        a, b, _, e, _ = self.section(np.array([y]))
        phi = np.linspace(-np.pi, np.pi, _PHI_SAMPLES)
        c = self._curve(phi, a[0], b[0], e[0], np.full_like(phi, fold_amplitude))
        return float(np.sum(np.linalg.norm(np.diff(c, axis=0), axis=1)))

    def apply(self, q: np.ndarray) -> np.ndarray:
        """Wrap flat points.

        Parameters
        ----------
        q : (n, 2) float, flat points relative to the origin [m]

        Returns
        -------
        (n, 3) float, local 3D points, axis along local y through the origin [m]
        """
        q = np.asarray(q, dtype=float)
        if self.turn:
            a = np.radians(self.turn)
            c, s = np.cos(a), np.sin(a)
            return replace(self, turn=0.0).apply(q @ np.array([[c, -s], [s, c]]).T)
        if self.lower is not None:
            upper = replace(self, lower=None, blend=(0.0, 0.0))._apply(q)
            w = np.clip((q[:, 1] - self.blend[0]) / (self.blend[1] - self.blend[0]), 0.0, 1.0)
            return upper * w[:, None] + self.lower.apply(q) * (1.0 - w[:, None])
        return self._apply(q)

    def _apply(self, q: np.ndarray) -> np.ndarray:
        phi = np.linspace(-np.pi, np.pi, _PHI_SAMPLES)
        y_lo, y_hi = float(q[:, 1].min()), float(q[:, 1].max())
        levels = np.linspace(y_lo, y_hi, _LEVELS if y_hi > y_lo else 1)
        la, lb, _, le, lamp = self.section(levels)
        _, lx0 = self.offsets(levels)
        phis = np.empty((len(levels), len(q)))
        for k in range(len(levels)):
            c = self._curve(phi, la[k], lb[k], le[k], np.full_like(phi, lamp[k]))
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
            s -= s[_PHI_SAMPLES // 2]
            phis[k] = np.interp(q[:, 0] - lx0[k], s, phi)
        if len(levels) == 1:
            phi_q = phis[0]
        else:
            pos = (q[:, 1] - y_lo) / (y_hi - y_lo) * (len(levels) - 1)
            lo = np.clip(np.floor(pos).astype(int), 0, len(levels) - 2)
            w = pos - lo
            cols = np.arange(len(q))
            phi_q = (1 - w) * phis[lo, cols] + w * phis[lo + 1, cols]
        a, b, zc, e, amp = self.section(q[:, 1])
        xz = self._curve(phi_q, a, b, e, amp)
        xc, _ = self.offsets(q[:, 1])
        return np.stack([xz[:, 0] + xc, q[:, 1], xz[:, 1] + zc], axis=1)

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["profile"] = None if self.profile is None else [list(r) for r in self.profile]
        if self.lower is None:
            del d["lower"], d["blend"]
        else:
            d["lower"], d["blend"] = self.lower.to_dict(), list(self.blend)
        if not self.turn:
            del d["turn"]
        return d


def section_curve(phi, a, b, e, amplitude, folds: int) -> np.ndarray:
    """Points (..., 2) (x, z) [m] of a wrap's cross-section at angles ``phi`` [rad] (0: the
    front point, ±π/2 the sides): the super-ellipse |x/a|^e + |z/b|^e = 1 (half width a,
    half depth b [m]) pushed out along its normal by folds of depth ``amplitude`` [m],
    ``folds`` of them around the full section. All arguments broadcast."""
    s, c = np.sin(phi), np.cos(phi)
    ps, pc = np.abs(s) ** (2.0 / e), np.abs(c) ** (2.0 / e)
    base = np.stack([a * np.sign(s) * ps, b * np.sign(c) * pc], axis=-1)
    # outward normal: gradient of |x/a|^e + |z/b|^e
    n = np.stack([np.sign(s) * ps ** (e - 1) / a, np.sign(c) * pc ** (e - 1) / b], axis=-1)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
    offset = 0.5 * amplitude * (1.0 - np.cos(folds * phi)) if folds > 0 else 0.0 * phi
    return base + offset[..., None] * n


def quarter_arc(a, b, e, amplitude=0.0, folds: int = 0, samples: int = 129) -> np.ndarray:
    """Arc length [m] from the front point of a cross-section to its side (a quarter of the
    perimeter); arguments as :func:`section_curve`, broadcast to shape (k,)."""
    a, b, e, amp = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float))
                                         for v in (a, b, e, amplitude)))
    phi = np.linspace(0.0, 0.5 * np.pi, samples)[:, None]
    c = section_curve(phi, a[None], b[None], e[None], amp[None], folds)
    return np.sum(np.linalg.norm(np.diff(c, axis=0), axis=-1), axis=0)


def fold_depth_for(wrap: Wrap, y: float, length: float) -> float:
    """Fold depth [m] that makes ``wrap``'s cross-section at local height y [m] ``length`` [m]
    long (0 when the plain ellipse is long enough), by bisection."""
    if wrap.perimeter(0.0, y) >= length:
        return 0.0
    lo, hi = 0.0, float(wrap.section(np.array([y]))[0][0])
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if wrap.perimeter(mid, y) < length else (lo, mid)
    return hi


def rotation_y(degrees: float) -> np.ndarray:
    """(3, 3) float, rotation about the world Y axis by ``degrees``."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def frame(x_axis, y_axis) -> np.ndarray:
    """(3, 3) rotation whose columns are orthonormalised x, y and z = x × y."""
    y = np.asarray(y_axis, float)
    y = y / np.linalg.norm(y)
    x = np.asarray(x_axis, float)
    x = x - y * (x @ y)
    x /= np.linalg.norm(x)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def _transport_frames(path: np.ndarray, x0: np.ndarray):
    """Arc lengths at the vertices of a polyline and, per segment, the normal frame (x, z)
    carried from x0 by parallel transport (each segment's frame is square to it; z = x × y
    with y = −tangent, right-handed like the placement's rotation)."""
    seg = np.diff(path, axis=0)
    length = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(length)])
    tan = seg / length[:, None]
    x = x0 - tan[0] * (x0 @ tan[0])
    x /= np.linalg.norm(x)
    xs = [x]
    for a, b in zip(tan[:-1], tan[1:], strict=True):
        axis = np.cross(a, b)
        sin, cos = float(np.linalg.norm(axis)), float(a @ b)
        x = xs[-1]
        if sin > 1e-12:
            k, ang = axis / sin, np.arctan2(sin, cos)
            x = x * np.cos(ang) + np.cross(k, x) * np.sin(ang) + k * (k @ x) * (1 - np.cos(ang))
        xs.append(x)
    xs = np.array(xs)
    return s, xs, np.cross(xs, -tan)


@dataclass(frozen=True, eq=False)
class Placement:
    """Where a panel starts in 3D.

    Parameters
    ----------
    translation : (3,) float [m]
    rotation : (3, 3) float, proper rotation matrix (local → world)
    wrap : Wrap or None
    origin : (2,) float, flat point that goes to the local origin [m]
    path : (k, 3) float or None
        Optional axis to sweep a wrapped panel along (a bent arm) [m]: the local height
        ``path_start`` sits at the path's first point, lower local heights follow the path by
        arc length, and the local x/z directions (the rotation's first and third columns)
        are carried along it by parallel transport. The translation is then unused.
    path_start : float, local height at the path's first point [m]
    """

    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    wrap: Wrap | None = None
    origin: np.ndarray = field(default_factory=lambda: np.zeros(2))
    path: np.ndarray | None = None
    path_start: float = 0.0

    def __post_init__(self) -> None:
        t = np.asarray(self.translation, float)
        r = np.asarray(self.rotation, float)
        o = np.asarray(self.origin, float)
        if t.shape != (3,) or r.shape != (3, 3) or o.shape != (2,):
            raise GarmentError("placement needs translation (3,), rotation (3, 3), origin (2,)")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r)) and np.all(np.isfinite(o))):
            raise GarmentError("placement has NaN or infinite numbers")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise GarmentError("placement rotation must be a proper rotation matrix")
        object.__setattr__(self, "translation", t)
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "origin", o)
        if self.path is not None:
            path = np.asarray(self.path, float)
            if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2:
                raise GarmentError("placement path must be (k >= 2, 3) points")
            if not np.all(np.isfinite(path)) or np.any(
                    np.linalg.norm(np.diff(path, axis=0), axis=1) < 1e-9):
                raise GarmentError("placement path needs finite, distinct points")
            object.__setattr__(self, "path", path)

    def apply(self, rest: np.ndarray) -> np.ndarray:
        """Place flat points.

        Parameters
        ----------
        rest : (n, 2) float, flat pattern coordinates [m]

        Returns
        -------
        (n, 3) float, world positions [m]
        """
        q = np.asarray(rest, float) - self.origin
        if self.wrap is None:
            local = np.column_stack([q, np.zeros(len(q))])
        else:
            local = self.wrap.apply(q)
        if self.path is None:
            return local @ self.rotation.T + self.translation
        return self._sweep(local)

    def _sweep(self, local: np.ndarray) -> np.ndarray:
        s, xs, zs = _transport_frames(self.path, self.rotation[:, 0])
        t = self.path_start - local[:, 1]  # arc length down the path
        i = np.clip(np.searchsorted(s, t) - 1, 0, len(s) - 2)
        w = ((t - s[i]) / (s[i + 1] - s[i]))[:, None]
        axis_pt = self.path[i] + w * (self.path[i + 1] - self.path[i])  # extrapolates at ends
        return axis_pt + local[:, :1] * xs[i] + local[:, 2:] * zs[i]

    def to_dict(self) -> dict:
        d = {
            "translation": self.translation.tolist(),
            "rotation": self.rotation.tolist(),
            "origin": self.origin.tolist(),
            "wrap": None if self.wrap is None else self.wrap.to_dict(),
        }
        if self.path is not None:
            d["path"] = self.path.tolist()
            d["path_start"] = self.path_start
        return d
