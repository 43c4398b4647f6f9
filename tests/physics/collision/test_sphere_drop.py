"""The standard scene, coarse: a 1 m cotton cloth dropped on a 0.25 m sphere (h = 1/60 s).

Full size (64×64, 3 s) is benchmarks/drop_sphere_check.py; here 16×16 for 3 s, dropped 3 cm
off-centre so that only friction keeps it on the sphere: with cotton's friction it settles
draped and at rest on the sphere's top; without friction the same drop slides off.

The cloth has the KES G at every crossing (``shear_model="constant"``). With the default
shear that follows the tension it never comes to rest: its edge particles still move at
5–12 cm/s (the fastest of each half second) from 2.5 s to 15 s, because that shear is not
conservative (the xfail in tests/physics/forces/test_shear_tension.py); this test passed
with it only while the fastest particle happened to be slow at the 180th step, and a change
in the last bits of the arithmetic moved that. With the constant G the fastest particle is
under 1.8 cm/s from 2.5 s on.
"""

import numpy as np

from physics.collision.base import CONTACT
from physics.fabric import get_fabric
from physics.material import Material
from tests.physics.collision.scenes import panel, simulate

CENTER = np.array([0.0, 0.5, 0.0])
RADIUS = 0.25
N = 16
STEPS = 180
OFFSET = 0.03  # the cloth's centre starts this far off the sphere's axis (along x) [m]
COTTON = Material.from_fabric(get_fabric("cotton"), shear_model="constant")
_MODEL = []


def _model():
    if not _MODEL:
        _MODEL.append(panel(N, 1.0, (-0.5 + OFFSET, 0.8, -0.5), (1, 0, 0), (0, 0, 1),
                            material=COTTON).finalize())
    return _MODEL[0]


def _drop(friction):
    model = _model()
    inside = []

    def each(k, state, colliders):
        x = state.x.to_numpy()
        inside.append(int(np.sum(np.linalg.norm(x - CENTER, axis=1) < RADIUS)))

    specs = [{"kind": "sphere", "center": CENTER, "radius": RADIUS, "friction": friction},
             {"kind": "plane", "point": (0, 0, 0), "normal": (0, 1, 0), "friction": friction}]
    state, colliders = simulate(model, specs, steps=STEPS, dt=1 / 60, each=each)
    x, v = state.x.to_numpy(), state.v.to_numpy()
    m = model.mass_np
    com = m @ x / m.sum()
    apex = np.argmin(np.hypot(x[:, 0] - CENTER[0], x[:, 2] - CENTER[2]))
    apex_gap = np.linalg.norm(x[apex] - CENTER) - RADIUS
    return dict(inside=max(inside), x=x, v=v, com=com, apex_gap=apex_gap,
                kinetic=0.5 * float(m @ np.einsum("ij,ij->i", v, v)),
                touching=colliders[0].contacts_np() == CONTACT)


def test_cloth_drapes_on_sphere_and_friction_holds_it():
    thk = COTTON.thickness
    r = _drop((COTTON.friction_static, COTTON.friction_kinetic))
    assert r["inside"] == 0  # no particle inside the sphere at any step
    x, touching = r["x"], r["touching"]
    assert touching.sum() >= 8
    gap = np.linalg.norm(x[touching] - CENTER, axis=1) - RADIUS
    assert np.all(np.abs(gap - thk) <= 1e-3)  # contacts at the thickness offset ± 1 mm
    assert abs(np.median(gap) - thk) < 2e-4  # resting at the offset, not hovering in the margin
    # Still on the sphere: the cloth covers its top, its centre of mass near the axis.
    assert abs(r["apex_gap"] - thk) <= 1e-3
    assert np.hypot(r["com"][0], r["com"][2]) < 0.05
    # Draped (the rim hangs well below the sphere's centre) and at rest.
    corners = x[[0, N - 1, N * (N - 1), N * N - 1], 1]
    assert np.all(corners < CENTER[1])
    assert r["kinetic"] < 1e-5  # [J]: cloth of 0.124 kg, rms speed below 1.3 cm/s
    assert np.linalg.norm(r["v"], axis=1).max() < 0.05


def test_without_friction_the_same_drop_slides_off():
    r = _drop((0.0, 0.0))
    assert r["inside"] == 0
    assert np.hypot(r["com"][0], r["com"][2]) > 0.1  # it slides off to the long side
