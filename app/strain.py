"""Warp and weft strain of a garment from its flat pattern and its current shape (numpy).

For each triangle the deformation gradient F (3×2) maps flat pattern coordinates [m] to world
positions [m]; the strain along a flat unit direction g is the stretch |F g| − 1 (engineering
strain, positive in tension). Warp is the panel's grain direction g, weft its perpendicular.
Per-particle values are the area-weighted means over the triangles around each particle.
That is a continuum measure for pictures: where a panel's outline cuts the grid the cells are
irregular, their triangles' sides are not along the grain, and their F reads the shear of a
cell as stretch along the grain (a hoody's shoulder cell with unstretched threads read 270 %).
:class:`ThreadLayout` measures what the model's forces act on — each thread segment's strain
and each crossing's change of angle — and gives the run report's figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def triangle_strain(rest: np.ndarray, positions: np.ndarray, triangles: np.ndarray,
                    grain: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Warp and weft strain of every triangle.

    Parameters
    ----------
    rest : (n, 2) float, flat coordinates [m]
    positions : (n, 3) float, world positions [m]
    triangles : (m, 3) int
    grain : (m, 2) float, unit warp direction of each triangle's panel (flat)

    Returns
    -------
    warp, weft : (m,) float, engineering strain [-]
    area : (m,) float, flat triangle areas [m²]
    """
    r = np.asarray(rest, float)[triangles]
    x = np.asarray(positions, float)[triangles]
    dr = np.stack([r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]], axis=2)  # (m, 2, 2) columns
    dx = np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=2)  # (m, 3, 2)
    det = dr[:, 0, 0] * dr[:, 1, 1] - dr[:, 0, 1] * dr[:, 1, 0]
    area = 0.5 * np.abs(det)
    safe = np.where(np.abs(det) > 1e-18, det, 1.0)
    inv = np.empty_like(dr)
    inv[:, 0, 0] = dr[:, 1, 1] / safe
    inv[:, 1, 1] = dr[:, 0, 0] / safe
    inv[:, 0, 1] = -dr[:, 0, 1] / safe
    inv[:, 1, 0] = -dr[:, 1, 0] / safe
    F = dx @ inv  # (m, 3, 2)
    g = np.asarray(grain, float)
    g = g / np.linalg.norm(g, axis=1, keepdims=True)
    w = np.stack([-g[:, 1], g[:, 0]], axis=1)
    warp = np.linalg.norm(np.einsum("mij,mj->mi", F, g), axis=1) - 1.0
    weft = np.linalg.norm(np.einsum("mij,mj->mi", F, w), axis=1) - 1.0
    return warp, weft, area


def particle_strain(rest: np.ndarray, positions: np.ndarray, triangles: np.ndarray,
                    grain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted warp and weft strain at every particle, (n,) each [-]."""
    warp, weft, area = triangle_strain(rest, positions, triangles, grain)
    n = len(rest)
    weight = np.zeros(n)
    sw = np.zeros(n)
    sf = np.zeros(n)
    for c in range(3):
        np.add.at(weight, triangles[:, c], area)
        np.add.at(sw, triangles[:, c], area * warp)
        np.add.at(sf, triangles[:, c], area * weft)
    weight = np.where(weight > 0, weight, 1.0)
    return sw / weight, sf / weight


def strain_summary(rest: np.ndarray, positions: np.ndarray, triangles: np.ndarray,
                   grain: np.ndarray) -> dict[str, float]:
    """Max and area-weighted mean strain along warp and weft (keys ``warp_max``,
    ``warp_mean``, ``weft_max``, ``weft_mean``) [-]."""
    warp, weft, area = triangle_strain(rest, positions, triangles, grain)
    total = max(float(area.sum()), 1e-30)
    return {"warp_max": float(warp.max(initial=0.0)),
            "warp_mean": float((warp * area).sum() / total),
            "weft_max": float(weft.max(initial=0.0)),
            "weft_mean": float((weft * area).sum() / total)}


@dataclass(frozen=True)
class ThreadLayout:
    """The model's threads and crossings, as numpy arrays (what its stretch and shear act on).

    pairs : (k, 2) int, thread segments (particle pairs)
    rest_length : (k,) float, their rest lengths [m]
    warp_share : (k,) float, cos²β of each segment against the warp [-]
    area : (k,) float, the cloth area each segment stands for (rest length × width) [m²]
    triples : (c, 3) int, crossings (crossing, warp neighbour, weft neighbour)
    rest_angle : (c,) float, their angles in the flat pattern [rad]
    """

    pairs: np.ndarray
    rest_length: np.ndarray
    warp_share: np.ndarray
    area: np.ndarray
    triples: np.ndarray
    rest_angle: np.ndarray

    @classmethod
    def from_model(cls, model) -> ThreadLayout:
        """Read once from a physics.model.ClothModel's stretch and shear forces."""
        st, sh = model.stretch, model.shear
        k, c = st.count, sh.count
        width = st.width.to_numpy()[:k].reshape(k, 2)
        total = width.sum(axis=1)
        rest = st.rest_length.to_numpy()[:k]
        return cls(pairs=np.asarray(st.indices).reshape(k, 2), rest_length=rest,
                   warp_share=width[:, 0] / np.where(total > 0, total, 1.0),
                   area=rest * total, triples=np.asarray(sh.indices).reshape(c, 3),
                   rest_angle=sh.rest_angle.to_numpy()[:c])

    @property
    def along_warp(self) -> np.ndarray:
        """(k,) bool, the segments counted as warp threads (mostly along the warp)."""
        return self.warp_share >= 0.5

    def strain(self, positions: np.ndarray) -> np.ndarray:
        """Engineering strain of every thread segment, (k,) [-] (positive in tension)."""
        x = np.asarray(positions, float)
        d = x[self.pairs[:, 1]] - x[self.pairs[:, 0]]
        return np.linalg.norm(d, axis=1) / self.rest_length - 1.0

    def shear(self, positions: np.ndarray) -> np.ndarray:
        """Change of the angle between warp and weft at every crossing, (c,) [rad]."""
        x = np.asarray(positions, float)
        o, a, b = (x[self.triples[:, i]] for i in range(3))
        u, w = a - o, b - o
        c = np.einsum("ij,ij->i", u, w) / np.maximum(
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300)
        return np.arccos(np.clip(c, -1.0, 1.0)) - self.rest_angle

    def summary(self, positions: np.ndarray) -> dict[str, float]:
        """The run report's strain: along warp and weft threads (segments mostly along each)
        the maximum and the area-weighted mean [-], and the largest change of a crossing's
        angle and the crossings changed by more than 45° (``shear_max_deg``,
        ``crossings_past_45_deg``)."""
        eps = self.strain(positions)
        gamma = np.degrees(np.abs(self.shear(positions)))
        out = {}
        warp = self.along_warp
        for name, sel in (("warp", warp), ("weft", ~warp)):
            area = self.area[sel]
            out[f"{name}_max"] = float(eps[sel].max(initial=0.0))
            out[f"{name}_mean"] = float((eps[sel] * area).sum() / max(float(area.sum()), 1e-30))
        out["shear_max_deg"] = float(gamma.max(initial=0.0))
        out["crossings_past_45_deg"] = int((gamma > 45.0).sum())
        return out

    def overloaded(self, positions: np.ndarray, emt: tuple[float, float],
                   panel_of: np.ndarray, panel_names, *, most: int = 6) -> list[str]:
        """One line per panel whose threads are stretched past the fabric's EMT (``emt`` warp,
        weft [-]: the strain at KES-FB1's 500 gf/cm), worst first, at most ``most`` (and one
        line counting the rest): where the pattern is too tight for the body, or the sewing
        pulled it over something. ``panel_of`` (n,) int gives each particle's panel."""
        eps = self.strain(positions)
        warp = self.along_warp
        over = eps > np.where(warp, emt[0], emt[1])
        panel = np.asarray(panel_of)[self.pairs[:, 0]]
        found = []
        for p in np.unique(panel[over]):
            here = over & (panel == p)
            k = int(np.argmax(np.where(here, eps, -np.inf)))
            found.append((float(eps[k]), str(panel_names[p]), int(here.sum()),
                          "warp" if warp[k] else "weft"))
        found.sort(reverse=True)
        lines = [f"panel {name}: {count} thread segment{'s' if count > 1 else ''} past the "
                 f"fabric's EMT (its strain at 500 gf/cm), up to {100 * worst:.1f} % along "
                 f"the {way} (EMT {100 * emt[0 if way == 'warp' else 1]:.1f} %): too tight "
                 "there" for worst, name, count, way in found[:most]]
        if len(found) > most:
            lines.append(f"{len(found) - most} more panels with threads past the EMT")
        return lines
