"""Small cloths for the physics tests."""

import numpy as np

from physics.builder import ClothBuilder, rectangle_grid
from physics.material import Material

# A cotton-like material for tests that need generic numbers (not a preset).
TEST_MATERIAL = Material(
    area_density=0.124, thickness=5e-4, tensile_warp=(490.33, 0.05, 1.9, 0.05),
    tensile_weft=(490.33, 0.07, 1.6, 0.05), bending_warp=1.2e-5, bending_weft=0.9e-5,
    shear=40.0, damping_stretch=0.02, damping_shear=0.05, damping_bending=0.05)


def flat_cloth(material: Material, size: float, n: int, *, height: float = 1.0,
               grain=(1.0, 0.0), pins=()):
    """A horizontal square cloth of n×n particles at y = height; returns (builder, offset)."""
    b = ClothBuilder(material)
    rest = rectangle_grid(size, size, n, n)
    pos = np.stack([rest[:, 0], np.full(len(rest), height), rest[:, 1]], axis=1)
    off = b.add_grid(rest, pos, (n, n), grain=grain)
    if pins:
        b.pin([off + p for p in pins])
    return b, off


def stretched_and_sheared(x0: np.ndarray, strain: float, angle: float) -> np.ndarray:
    """A flat cloth's positions x0 (warp along x, weft along z) stretched along the warp by
    ``strain``, then sheared by turning the weft lines through ``angle`` [rad]: every
    crossing's angle changes by ``angle``, the warp threads' lengths by the strain alone, the
    weft threads' not at all."""
    x = x0.copy()
    x[:, 0] *= 1.0 + strain
    x[:, 0] += np.sin(angle) * x0[:, 2]
    x[:, 2] = x0[:, 2] * np.cos(angle)
    return x
