"""Range-fors compiled serial on one CPU thread (app.serial_loops).

Taichi accepts ``break`` only in a serial loop: a kernel whose top-level range-for breaks
compiles where the loops are serial and is refused where they are parallel, so it tells
which the frontend made.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import taichi as ti

from app import serial_loops

PROBE = textwrap.dedent('''
    import sys
    import numpy as np
    import taichi as ti
    from app.arch import init_taichi
    from app import serial_loops

    init_taichi("cpu", deterministic=sys.argv[1] == "one")
    a = ti.field(ti.f64, 8)
    a.from_numpy(np.array([3.0, 1.0, 4.0, -1.0, 5.0, -9.0, 2.0, 6.0]))

    @ti.kernel
    def first_negative() -> ti.i32:
        found = -1
        for i in range(8):
            if a[i] < 0.0:
                found = i
                break
        return found

    print("installed", serial_loops.installed())
    try:
        print("first", first_negative())
    except Exception as err:  # noqa: BLE001 - the refusal is what is looked for
        print("refused", type(err).__name__)
''')


@pytest.mark.parametrize("threads, installed, outcome", [
    ("one", True, "first 3"),        # serial: breaks at the first negative entry
    ("all", False, "refused"),       # parallel: Taichi refuses a break
])
def test_one_thread_compiles_range_fors_serial(tmp_path, threads, installed, outcome):
    probe = tmp_path / "probe.py"
    probe.write_text(PROBE)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    done = subprocess.run([sys.executable, str(probe), threads], capture_output=True,
                          text=True, check=True, cwd=str(tmp_path), env=env)
    lines = done.stdout.strip().splitlines()
    assert f"installed {installed}" in lines
    assert any(line.startswith(outcome) for line in lines), done.stdout + done.stderr


def test_serial_loops_compute_what_parallel_ones_do():
    """A gather and a scatter-add in range-fors give numpy's numbers (in this process the
    loops are serial where the tests run on one thread)."""
    if ti.lang.impl.current_cfg().cpu_max_num_threads != 1:
        pytest.skip("range-fors are serial on one CPU thread only")
    assert serial_loops.installed()
    rng = np.random.default_rng(1)
    n, m = 200, 50
    idx = rng.integers(0, m, size=n).astype(np.int32)
    val = rng.normal(size=n)
    f_idx = ti.field(ti.i32, n)
    f_val = ti.field(ti.f64, n)
    f_out = ti.field(ti.f64, m)
    f_gather = ti.field(ti.f64, n)
    f_idx.from_numpy(idx)
    f_val.from_numpy(val)

    @ti.kernel
    def scatter_gather():
        for j in range(m):
            f_out[j] = 0.0
        for i in range(n):
            f_out[f_idx[i]] += f_val[i]
        for i in range(n):
            f_gather[i] = f_out[f_idx[i]] * 2.0

    scatter_gather()
    expect = np.zeros(m)
    np.add.at(expect, idx, val)
    np.testing.assert_allclose(f_out.to_numpy(), expect, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f_gather.to_numpy(), 2.0 * expect[idx], rtol=1e-12, atol=1e-12)
