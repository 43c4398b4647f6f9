"""app.launch_cache: a kernel called again with the same template arguments launches the same
compiled code with its new scalar arguments (and returns its value), and every other call
behaves as Taichi's own.

Each check compares against what the kernel must compute (plain arithmetic on the fields'
contents), so a launch that used a stale kernel, stale scalars or the wrong field fails.
"""

import gc

import numpy as np
import pytest
import taichi as ti

from app.launch_cache import cache_kernel_launches


@ti.data_oriented
class Axpy:
    """y[i] = s·x[i] + offset[i] (+ k) over n elements, with its own offset field."""

    def __init__(self, n: int, offset: float):
        self.n = n
        self.offset = ti.field(ti.f64, n)
        self.offset.fill(offset)

    @ti.kernel
    def run(self, x: ti.template(), y: ti.template(), s: ti.f64, k: ti.i32):
        for i in range(self.n):
            y[i] = s * x[i] + self.offset[i] + k

    @ti.kernel
    def signed(self, y: ti.template(), negate: ti.template()):
        for i in range(self.n):
            if ti.static(negate):
                y[i] = -y[i]

    @ti.kernel
    def total(self, y: ti.template()) -> ti.f64:
        t = 0.0
        for i in range(self.n):
            t += y[i]
        return t


def _fields(n: int):
    x = ti.field(ti.f64, n)
    y = ti.field(ti.f64, n)
    x.from_numpy(np.arange(n, dtype=np.float64))
    return x, y


def test_installed_by_init_taichi():
    assert cache_kernel_launches()
    assert hasattr(ti.lang.kernel_impl.Kernel.__call__, "original")


def test_repeated_calls_use_their_new_scalars():
    n = 8
    a = Axpy(n, 0.5)
    x, y = _fields(n)
    for s, k in [(2.0, 0), (3.0, 1), (-1.5, 4), (7, 2), (np.float64(0.25), np.int32(3))]:
        a.run(x, y, s, k)
        np.testing.assert_array_equal(y.to_numpy(), float(s) * np.arange(n) + 0.5 + int(k))
    assert len(Axpy.run._primal._drapesim_launches) >= 1


def test_each_field_and_owner_gets_its_own_launch():
    n = 6
    a, b = Axpy(n, 1.0), Axpy(n, -2.0)
    x1, y1 = _fields(n)
    x2, y2 = _fields(n)
    x2.from_numpy(np.full(n, 10.0))
    for _ in range(2):  # the second round runs from the cache
        a.run(x1, y1, 1.0, 0)
        b.run(x2, y2, 1.0, 0)
        a.run(x2, y1, 2.0, 0)
        np.testing.assert_array_equal(y1.to_numpy(), np.full(n, 21.0))
        np.testing.assert_array_equal(y2.to_numpy(), np.full(n, 8.0))


def test_a_new_owner_in_place_of_a_dead_one_runs_its_own_fields():
    n = 4
    x, y = _fields(n)
    # Each owner dies before the next is made, so CPython often gives a later one the id of
    # an earlier one (2 of 10 in a trial run): the cache must not take it for the dead one.
    for offset in np.linspace(-3.0, 5.0, 20):
        a = Axpy(n, offset)
        a.run(x, y, 0.0, 0)
        a.run(x, y, 0.0, 0)
        np.testing.assert_array_equal(y.to_numpy(), np.full(n, offset))
        del a
        gc.collect()


def test_primitive_template_arguments_pick_their_instance():
    n = 5
    a = Axpy(n, 0.0)
    x, y = _fields(n)
    a.run(x, y, 1.0, 0)
    for negate, sign in [(True, -1), (False, -1), (True, 1), (True, -1), (False, -1)]:
        a.signed(y, negate)
        np.testing.assert_array_equal(y.to_numpy(), sign * np.arange(n))


def test_a_cached_launch_returns_the_kernels_value():
    n = 7
    a = Axpy(n, 0.0)
    x, y = _fields(n)
    for s, k in [(1.0, 0), (2.0, 1), (-0.5, 3), (4.0, -2)]:  # from the second call: cached
        a.run(x, y, s, k)
        assert a.total(y) == pytest.approx(s * 21.0 + n * k, abs=1e-12)
    assert len(Axpy.total._primal._drapesim_launches) >= 1


def test_keywords_and_new_fields_take_taichis_path():
    n = 7
    a = Axpy(n, 0.0)
    x, y = _fields(n)
    a.run(x, y, 1.0, 0)
    assert a.total(y) == pytest.approx(21.0)
    a.run(x, y, s=2.0, k=1)
    assert a.total(y) == pytest.approx(49.0)
    z = ti.field(ti.f64, n)  # a field made after the launches were cached
    a.run(x, z, 1.0, 2)
    np.testing.assert_array_equal(z.to_numpy(), np.arange(n) + 2.0)


def test_a_wrong_scalar_is_refused_as_taichi_refuses_it():
    n = 3
    a = Axpy(n, 0.0)
    x, y = _fields(n)
    a.run(x, y, 1.0, 0)
    a.run(x, y, 1.0, 0)
    with pytest.raises(ti.TaichiRuntimeTypeError):
        a.run(x, y, "one", 0)
    with pytest.raises(ti.TaichiRuntimeTypeError):
        a.run(x, y, 1.0, 0.5)
