"""Test configuration: Taichi is initialised once, on the arch named by DRAPESIM_TEST_ARCH.

The default is the CPU backend in float64 on one thread, which is what CI runs: one thread
makes every float sum come out in the same order, so a test gives the same numbers on every
run (several threads add partial sums in whatever order they finish, and a garment run is
chaotic enough for that to change its outcome). ``DRAPESIM_TEST_THREADS=all`` uses every core.
Kernels are compiled without Taichi's own IR optimisations (``fast_compile``): the tests build
many small models and compile each anew, and this halves the compile time (a unit test of the
integrators took 42 s cold, 18 s so) while the kernels ran as fast in a profile of the
viewer's loop; the ``drapesim`` commands the tests start compile so too (the environment
variable ``DRAPESIM_FAST_COMPILE=1``). ``DRAPESIM_TEST_COMPILE=full`` compiles as ``drapesim``
does by default, in the tests and in the commands they start.
"""

import os
from pathlib import Path

import pytest

from app.arch import FAST_COMPILE_ENV, init_taichi

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def pytest_configure(config):
    fast = os.environ.get("DRAPESIM_TEST_COMPILE", "fast") == "fast"
    if fast:  # the drapesim commands the tests start compile fast too
        os.environ[FAST_COMPILE_ENV] = "1"
    else:
        os.environ.pop(FAST_COMPILE_ENV, None)
    init_taichi(os.environ.get("DRAPESIM_TEST_ARCH", "cpu"),
                precision=os.environ.get("DRAPESIM_TEST_PRECISION", "f64"),
                deterministic=os.environ.get("DRAPESIM_TEST_THREADS", "1") != "all",
                fast_compile=fast)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The reference data folder ../shared/data; tests using it skip cleanly without it."""
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip("../shared/data is not present")
    return data
