"""The tensile law along a thread, built to reproduce the KES-FB1 figures exactly (DESIGN.md §2).

Tension per unit width T(ε) [N/m] as a function of the engineering strain ε = l/l0 − 1 along
the warp or the weft:

    0 ≤ ε ≤ EMT:  T(ε) = F_m · [(1 − α)(ε/EMT)^n + α·ε/EMT]
    ε > EMT:      T(ε) = F_m + K_m·(ε − EMT),  K_m = (F_m/EMT)·[(1 − α)·n + α]
    ε < 0:        T(ε) = α · F_m · ε/EMT       (compression: the cloth buckles, small and linear)

    dT/dε (0 ≤ ε ≤ EMT) = (F_m/EMT) · [(1 − α)·n·(ε/EMT)^(n−1) + α];  K_m beyond EMT
    dT/dε (ε < 0) = α · F_m/EMT

    W(ε) = ∫0^ε T dε' = F_m·EMT·[(1 − α)(ε/EMT)^(n+1)/(n+1) + α(ε/EMT)²/2]   (0 ≤ ε ≤ EMT)
                      = W(EMT) + F_m·(ε − EMT) + K_m·(ε − EMT)²/2             (ε > EMT)
                      = α·F_m·ε²/(2·EMT)                                      (ε < 0)

Beyond EMT the KES-FB1 test measures nothing (it stops at F_m); the law continues with its
tangent at EMT (T and dT/dε continuous) rather than the power law, whose extrapolation grows
as ε^n: a thread caught and stretched to 10 × EMT in a collision (seen: 57 % in silk, n = 2.8)
would pull with 1,100 × F_m, the implicit solve's linearisation overshot and the drape blew up.
A jammed weave then stretches its yarns, which are close to linear.

with F_m the KES-FB1 maximum load (500 gf/cm = 490.33 N/m) and EMT the strain reached at it,
so that T(EMT) = F_m, and the tensile energy W(EMT) = WT = LT·F_m·EMT/2. Solving the last
equation for the exponent:

    LT = 2·[(1 − α)/(n + 1) + α/2]    ⇔    n = 2(1 − α)/(LT − α) − 1.

α (:data:`ALPHA`) is a floor: it keeps a small tangent stiffness α·F_m/EMT at zero strain (and
in compression), which the implicit solver needs to stay well conditioned. LT is clamped to
[α + 0.05, 1] (:data:`LT_MIN`, :data:`LT_MAX`) before solving for n: LT ≤ 1 gives n ≥ 1, so
T is convex and its tangent finite; for n > 1 the tangent is also continuous at ε = 0
(both sides α·F_m/EMT). At the clamp LT = 1 (n = 1) the law is bilinear and its tangent jumps
from α·F_m/EMT to F_m/EMT at ε = 0. LT ≥ α + 0.05 bounds n at 2(1 − α)/0.05 − 1 = 37.

RT (tensile resilience) is reported by the fabric but is not used by this elastic law; it
sets the tensile damping in :mod:`physics.fabric`.

The Taichi kernels reimplement :meth:`TensileLaw.tension` and :meth:`TensileLaw.tangent`
with the same formulas; keep the two in step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.errors import PhysicsInputError
from physics.units import KES_FB1_MAX_LOAD

ALPHA = 0.05
"""Linear share α of the tensile law (dimensionless): tangent floor α·F_m/EMT at ε = 0."""

LT_MIN = ALPHA + 0.05
"""Smallest linearity LT the law accepts before clamping (n = 37 there)."""

LT_MAX = 1.0
"""Largest linearity LT (n = 1, a bilinear law)."""


def clamp_linearity(lt: float, alpha: float = ALPHA) -> float:
    """LT clamped to [α + 0.05, 1], the range in which the exponent n is ≥ 1 and bounded."""
    return float(min(max(lt, alpha + 0.05), LT_MAX))


def exponent_from_linearity(lt: float, alpha: float = ALPHA) -> float:
    """Exponent n of the law from the KES linearity LT (clamped first, see module doc).

    n = 2(1 − α)/(LT − α) − 1.
    """
    lt_c = clamp_linearity(lt, alpha)
    return 2.0 * (1.0 - alpha) / (lt_c - alpha) - 1.0


def linearity_from_work(wt: float, fm: float, emt: float) -> float:
    """LT = 2·WT/(F_m·EMT), the KES definition of linearity.

    Parameters
    ----------
    wt : float, tensile energy WT [J/m²] (or gf·cm/cm² with ``fm`` in gf/cm)
    fm : float, maximum load F_m [N/m] (same force unit as ``wt``)
    emt : float, strain at F_m (fraction, not %)
    """
    return 2.0 * wt / (fm * emt)


@dataclass(frozen=True)
class TensileLaw:
    """Tension per unit width along one thread direction.

    Attributes
    ----------
    fm : float, maximum load F_m [N/m] (the KES-FB1 500 gf/cm = 490.33 N/m)
    emt : float, strain at F_m (fraction: 0.05 for EMT = 5 %)
    exponent : float, n ≥ 1 of the nonlinear part
    alpha : float, linear share α (default :data:`ALPHA`)
    """

    fm: float
    emt: float
    exponent: float
    alpha: float = ALPHA

    def __post_init__(self) -> None:
        if not (np.isfinite(self.fm) and self.fm > 0):
            raise PhysicsInputError(f"tensile law F_m must be > 0 N/m, got {self.fm}")
        if not (np.isfinite(self.emt) and self.emt > 0):
            raise PhysicsInputError(f"tensile law EMT must be > 0 (fraction), got {self.emt}")
        if not (np.isfinite(self.exponent) and self.exponent >= 1.0):
            raise PhysicsInputError(f"tensile law exponent must be >= 1, got {self.exponent}")
        if not (0.0 < self.alpha < 1.0):
            raise PhysicsInputError(f"tensile law alpha must be in (0, 1), got {self.alpha}")

    @classmethod
    def from_kes(
        cls,
        emt: float,
        *,
        lt: float | None = None,
        wt: float | None = None,
        fm: float = KES_FB1_MAX_LOAD,
        alpha: float = ALPHA,
    ) -> TensileLaw:
        """Law from KES-FB1 values in SI: EMT (fraction) and LT, or WT [J/m²] when LT is absent.

        LT wins when both are given (WT is then a consequence, W(EMT) = LT·F_m·EMT/2).
        """
        if lt is None:
            if wt is None:
                raise PhysicsInputError("tensile law needs LT or WT")
            lt = linearity_from_work(wt, fm, emt)
        return cls(fm=fm, emt=emt, exponent=exponent_from_linearity(lt, alpha), alpha=alpha)

    @property
    def linearity(self) -> float:
        """LT the law reproduces: 2[(1 − α)/(n + 1) + α/2] (dimensionless)."""
        return 2.0 * ((1.0 - self.alpha) / (self.exponent + 1.0) + 0.5 * self.alpha)

    @property
    def zero_strain_stiffness(self) -> float:
        """dT/dε at ε = 0⁺ [N/m]: α·F_m/EMT for n > 1, F_m/EMT for n = 1."""
        return float(self.tangent(0.0))

    @property
    def limit_stiffness(self) -> float:
        """K_m = dT/dε at EMT [N/m], the slope the law keeps beyond EMT."""
        return float(self.tangent(self.emt))

    @property
    def secant_stiffness(self) -> float:
        """T(EMT)/EMT = F_m/EMT [N/m]."""
        return self.fm / self.emt

    def tension(self, strain: float | np.ndarray) -> float | np.ndarray:
        """T(ε) [N/m] for strain ε (fraction), elementwise."""
        eps = np.asarray(strain, dtype=float)
        x = eps / self.emt
        xp = np.clip(x, 0.0, 1.0)
        t = self.fm * ((1.0 - self.alpha) * xp**self.exponent + self.alpha * np.minimum(x, 1.0))
        t = t + self.limit_stiffness * np.maximum(eps - self.emt, 0.0)
        return float(t) if t.ndim == 0 else t

    def tangent(self, strain: float | np.ndarray) -> float | np.ndarray:
        """dT/dε [N/m] for strain ε (fraction), elementwise (right-hand value at ε = 0)."""
        eps = np.asarray(strain, dtype=float)
        x = eps / self.emt
        xp = np.clip(x, 0.0, 1.0)
        nonlinear = (1.0 - self.alpha) * self.exponent * xp ** (self.exponent - 1.0)
        if self.exponent == 1.0:
            nonlinear = np.where(x >= 0.0, nonlinear, 0.0)
        k = (self.fm / self.emt) * (nonlinear + self.alpha)
        return float(k) if k.ndim == 0 else k

    def work(self, strain: float | np.ndarray) -> float | np.ndarray:
        """W(ε) = ∫0^ε T dε' [J/m²] for strain ε (fraction), elementwise; ≥ 0 for all ε."""
        eps = np.asarray(strain, dtype=float)
        x = eps / self.emt
        xc = np.minimum(x, 1.0)
        xp = np.clip(x, 0.0, 1.0)
        n = self.exponent
        w = self.fm * self.emt * (
            (1.0 - self.alpha) * xp ** (n + 1.0) / (n + 1.0) + 0.5 * self.alpha * xc**2
        )
        beyond = np.maximum(eps - self.emt, 0.0)
        w = w + self.fm * beyond + 0.5 * self.limit_stiffness * beyond**2
        return float(w) if w.ndim == 0 else w
