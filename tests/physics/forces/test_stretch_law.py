"""The stretch springs pull with the tensile law (physics.tensile), beyond EMT too.

Past EMT the KES test measures nothing; the law continues with its tangent at EMT (a power
law extrapolated to 10 × EMT pulls with n-th power growth and blew up a drape). The Taichi
springs must follow the numpy law on both sides of EMT.
"""

import numpy as np
import pytest

from physics.tensile import TensileLaw
from tests.physics.cloth_fixtures import TEST_MATERIAL, flat_cloth
from tests.physics.finite_differences import forces


def _expected(x, idx, l0, width, laws):
    f = np.zeros_like(x)
    d = x[idx[:, 1]] - x[idx[:, 0]]
    length = np.linalg.norm(d, axis=1)
    strain = length / l0 - 1.0
    mag = width[:, 0] * laws[0].tension(strain) + width[:, 1] * laws[1].tension(strain)
    pull = (mag / length)[:, None] * d
    np.add.at(f, idx[:, 0], pull)
    np.add.at(f, idx[:, 1], -pull)
    return f.ravel()


@pytest.mark.parametrize("emts", [0.5, 1.0, 3.0, 10.0])
def test_spring_forces_follow_the_tensile_law_below_and_beyond_emt(emts):
    b, _ = flat_cloth(TEST_MATERIAL, 0.04, 4, grain=(0.8, 0.6))
    model = b.finalize()
    sf = model.stretch
    laws = [TensileLaw(*row) for row in sf.laws.to_numpy()]
    emt = min(law.emt for law in laws)
    x0 = model.initial_positions
    x = x0.mean(0) + (1.0 + emts * emt) * (x0 - x0.mean(0))  # every spring at that strain
    got = forces(sf, x, np.zeros_like(x))
    want = _expected(x, sf.idx.to_numpy(), sf.rest_length.to_numpy(), sf.width.to_numpy(),
                     laws)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_law_beyond_emt_is_the_tangent_at_emt():
    law = TensileLaw.from_kes(0.047, lt=0.6)
    emt, h = law.emt, 1e-9
    assert law.tension(emt + h) == pytest.approx(law.tension(emt - h), rel=1e-6)
    assert law.tangent(emt + h) == pytest.approx(law.tangent(emt - h), rel=1e-6)
    eps = np.array([1.5, 3.0, 10.0]) * emt
    k = law.limit_stiffness
    np.testing.assert_allclose(law.tension(eps), law.fm + k * (eps - emt), rtol=1e-12)
    np.testing.assert_allclose(law.tangent(eps), k, rtol=1e-12)
    # at 10 × EMT the pull stays within (1 + 9 n) F_m, not F_m · 10^n
    assert law.tension(10 * emt) < (1 + 9 * law.exponent) * law.fm
