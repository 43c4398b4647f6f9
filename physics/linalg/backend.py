"""Which kind of Taichi backend the solvers run on (they choose serial or parallel loops)."""

import taichi as ti


def on_cpu() -> bool:
    """Whether Taichi runs on a CPU backend (x64 or arm64)."""
    return ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)
