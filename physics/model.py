"""ClothModel: everything that stays fixed during a run (masses, rest data, interactions)."""

from __future__ import annotations

import numpy as np
import taichi as ti

from physics.forces.bending import BendingForce
from physics.forces.shear import ShearForce
from physics.forces.stretch import StretchForce
from physics.linalg.bsr import BlockSparseMatrix
from physics.material import Material
from physics.state import FIXED, ClothState


@ti.data_oriented
class ClothModel:
    """A finalized cloth (built by :class:`physics.builder.ClothBuilder`).

    Attributes
    ----------
    particle_count : int
    mass : (n,) float field, particle masses [kg]
    inv_mass : (n,) float field, 1/mass, 0 for pinned particles [1/kg]
    area : (n,) float field, each particle's share of the cloth area [m²]
    triangles : (m,) 3-int field, render/normal triangles
    stretch, shear, bending : the interaction sets (physics.forces)
    seams : physics.sewing.SeamSet or None, the seam pairs (their force is in ``forces``)
    system : the block-sparse matrix whose pattern covers every interaction
    grids : list of physics.particle_grid.ParticleGrid, the particle grids (panels) in the flat
        pattern
    """

    def __init__(self, *, material: Material, rest: np.ndarray, positions: np.ndarray,
                 mass: np.ndarray, area: np.ndarray, triangles: np.ndarray, pinned: np.ndarray,
                 stretch: StretchForce, shear: ShearForce, bending: BendingForce,
                 system: BlockSparseMatrix, extra_forces: list | None = None, seams=None,
                 grids: list | None = None):
        n = len(mass)
        self.particle_count = n
        self.material = material
        self.rest = rest
        self.initial_positions = positions.astype(np.float64)
        self.mass_np = mass
        self.area_np = area
        self.triangles_np = triangles.astype(np.int32)
        self.pinned_np = pinned.astype(bool)
        self.mass = ti.field(float, n)
        self.inv_mass = ti.field(float, n)
        self.area = ti.field(float, n)
        self.triangles = ti.Vector.field(3, ti.i32, max(len(triangles), 1))
        self.mass.from_numpy(mass)
        inv = np.where(self.pinned_np, 0.0, 1.0 / mass)
        self.inv_mass.from_numpy(inv)
        self.area.from_numpy(area)
        if len(triangles):
            self.triangles.from_numpy(self.triangles_np)
        self.triangle_count = len(triangles)
        self.stretch = stretch
        self.shear = shear
        self.bending = bending
        self.forces = [stretch, shear, bending] + list(extra_forces or [])
        # Forces with internal state (the friction sliders, physics.forces.slider): reset with
        # every fresh state, updated after every accepted step, rolled back with the state.
        self.stateful_forces = [f for f in self.forces if hasattr(f, "after_step")]
        self.seams = seams
        self.system = system
        self.grids = list(grids or [])

    def state(self) -> ClothState:
        """A fresh state at the initial positions, at rest, with pins as FIXED constraints."""
        s = ClothState(self.particle_count)
        s.x.from_numpy(self.initial_positions)
        s.x_prev.from_numpy(self.initial_positions)
        kinds = np.where(self.pinned_np, FIXED, 0).astype(np.int32)
        s.cons_kind.from_numpy(kinds)
        self.reset_forces(s.x)
        return s

    def reset_forces(self, x) -> None:
        """Put the forces' internal state back to its start at positions ``x`` [m] (a scene
        restarted from its first pose)."""
        for force in self.stateful_forces:
            force.reset(x)

    def after_step(self, x) -> None:
        """Let stateful forces take the accepted step's positions ``x`` [m] into account."""
        for force in self.stateful_forces:
            force.after_step(x)

    def forces_snapshot(self) -> list:
        """Copy of the stateful forces' internal state, to roll back with a
        physics.state.ClothState snapshot."""
        return [force.snapshot() for force in self.stateful_forces]

    def restore_forces(self, snap: list) -> None:
        """Return the stateful forces to a :meth:`forces_snapshot`."""
        for force, s in zip(self.stateful_forces, snap, strict=True):
            force.restore(s)

    def defer_commits(self, deferred: bool) -> None:
        """Quasi-static loading: stateful forces keep their history until :meth:`commit_forces`
        (physics.forces.slider.SliderSet.commit) instead of after each step."""
        for force in self.stateful_forces:
            force.commit_each_step = not deferred

    def commit_forces(self, x) -> None:
        """Make positions ``x`` [m] the stateful forces' history (after a settled increment)."""
        for force in self.stateful_forces:
            force.commit(x)

    @property
    def total_mass(self) -> float:
        """Total cloth mass [kg]."""
        return float(self.mass_np.sum())
