"""Which kind of Taichi backend the solvers run on (they choose serial or parallel loops)."""

import taichi as ti


def on_cpu() -> bool:
    """Whether Taichi runs on a CPU backend (x64 or arm64)."""
    return ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)


def one_thread() -> bool:
    """Whether kernels run on one CPU thread (``cpu_max_num_threads=1``): a loop then runs
    its iterations in order, so it may add into entries that later iterations read."""
    return on_cpu() and ti.lang.impl.current_cfg().cpu_max_num_threads == 1
