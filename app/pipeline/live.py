"""The viewer's live simulation: :class:`GarmentSimulation` behind app.viewer.LiveSimulation."""

from __future__ import annotations

import numpy as np
import trimesh

from app.pipeline.setup import Setup
from app.pipeline.simulation import GarmentSimulation
from app.render.colors import fabric_colors, panel_colors, strain_colors
from app.scene import Scene
from app.strain import particle_strain

#: Strain shown at the ends of the colour map [-].
STRAIN_LIMIT = 0.05
#: Relative CG residual of the viewer's live quality (the offline default is 1e-3).
LIVE_CG_TOLERANCE = 1e-2
QUALITIES = ("live", "full")


def apply_quality(scene: Scene, quality: str, *, keep_dt: bool = False) -> Scene:
    """The scene as the viewer runs it: ``"full"`` leaves it as ``drapesim simulate`` runs it;
    ``"live"`` takes one solver step per displayed frame (dt = 1/fps, unless ``keep_dt``)
    and stops CG at a relative residual of :data:`LIVE_CG_TOLERANCE` (or the scene's, if
    looser). Measured on the default dress (3 cm): 2.2× the frame rate of ``"full"``; it sews
    every seam and settles 0.4 s later, its final shape within 9 mm (median) of the full
    quality's. Returns the scene, changed in place."""
    if quality not in QUALITIES:
        raise ValueError(f"unknown quality {quality!r}")
    if quality == "live":
        sim = scene.simulation
        if not keep_dt:
            sim.dt = 1.0 / sim.fps
        sim.cg_tolerance = max(sim.cg_tolerance, LIVE_CG_TOLERANCE)
    return scene


class LiveGarment:
    """Sews and drapes a prepared garment one displayed frame per :meth:`advance`.

    The simulation runs freely: once draped it keeps stepping with gravity on, so the user
    can still toggle gravity and watch the cloth respond.
    """

    def __init__(self, setup: Setup):
        self.setup = setup
        self.sim = GarmentSimulation(setup, free_run=True)
        self.triangles = np.asarray(setup.info.triangles)
        self.body = trimesh.Trimesh(setup.body_vertices, setup.body_faces, process=False)
        self._panel = panel_colors(setup.info.panel_of)
        self._fabric = fabric_colors(setup.model.particle_count)
        self._grain = setup.grain[setup.info.panel_of[self.triangles[:, 0]]]
        self._last = None

    def advance(self) -> None:
        self._last = self.sim.advance()

    def reset(self) -> None:
        self.sim.reset()
        self._last = None

    def vertices(self) -> np.ndarray:
        return self.sim.positions().astype(np.float32)

    def colors(self, mode: str) -> np.ndarray:
        if mode == "panel":
            return self._panel
        if mode == "fabric":
            return self._fabric
        warp, weft = particle_strain(self.setup.pattern_mesh.rest, self.sim.positions(),
                                     self.triangles, self._grain)
        worst = np.where(np.abs(warp) >= np.abs(weft), warp, weft)
        return strain_colors(worst, STRAIN_LIMIT)

    def set_gravity(self, on: bool) -> None:
        self.sim.control.set_gravity(on)

    def diagnostics(self) -> dict[str, str | float | int]:
        r = self._last
        out: dict[str, str | float | int] = {"stage": self.sim.stage,
                                             "t [s]": round(self.sim.simulated_time, 3)}
        if r is not None:
            out.update({"open pairs": r.open_pairs, "gap [mm]": round(r.max_gap * 1000, 1),
                        "KE [J]": r.kinetic_energy, "CG/step": r.cg_iterations // r.steps,
                        "contacts": r.contacts})
        return out
