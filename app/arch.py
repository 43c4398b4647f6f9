"""Choosing and initialising the Taichi backend (``--arch cpu|cuda|vulkan|auto``)."""

from __future__ import annotations

import os
import sys

import taichi as ti

from app.compile_positions import memoise_source_positions
from app.errors import UserError
from app.launch_cache import cache_kernel_launches
from app.serial_loops import serialise_range_fors

ARCH_CHOICES = ("cpu", "cuda", "vulkan", "auto")
_initialised: str | None = None
FAST_COMPILE_ENV = "DRAPESIM_FAST_COMPILE"
"""Environment variable: ``1`` compiles kernels as ``fast_compile=True`` does."""


def init_taichi(arch: str = "cpu", *, precision: str = "f64", verbose: bool = False,
                deterministic: bool = False, fast_compile: bool = False) -> str:
    """Initialise Taichi once for the whole process.

    Parameters
    ----------
    arch : str
        One of ``cpu``, ``cuda``, ``vulkan``, ``auto``. ``auto`` tries CUDA, then Vulkan, and
        falls back to the CPU with one info line on stderr.
    precision : str
        ``f64`` (default, used by the tests) or ``f32`` for the default float type of fields.
    verbose : bool
        Let Taichi print its banner and info lines.
    deterministic : bool
        On the CPU backend, run kernels on one thread, so that every float sum is taken in the
        same order and a rerun gives the same numbers bit for bit (several threads add their
        partial sums in whatever order they finish). Its kernels' range-for loops are
        compiled serial (:mod:`app.serial_loops`): they run in the launching thread instead
        of being handed to a one-thread pool.
    fast_compile : bool
        Skip Taichi's own IR optimisation passes (``advanced_optimization=False``; LLVM still
        optimises): kernels compile in about half the time. For runs that compile more than
        they compute (the unit tests build many small models, each compiled anew). The
        environment variable ``DRAPESIM_FAST_COMPILE=1`` turns it on too (the tests set it
        for the ``drapesim`` commands they start).

    Returns
    -------
    str
        The backend actually in use (``cpu``, ``cuda`` or ``vulkan``).
    """
    global _initialised
    if arch not in ARCH_CHOICES:
        raise UserError(f"unknown --arch {arch!r}; choose one of {', '.join(ARCH_CHOICES)}")
    if precision not in ("f32", "f64"):
        raise UserError(f"unknown precision {precision!r}; choose f32 or f64")
    if _initialised is not None:
        return _initialised
    memoise_source_positions()
    cache_kernel_launches()
    fp = ti.f64 if precision == "f64" else ti.f32
    log_level = ti.INFO if verbose else ti.WARN
    candidates = {"cpu": [ti.cpu], "cuda": [ti.cuda], "vulkan": [ti.vulkan]}
    if arch == "auto":
        order = [("cuda", ti.cuda), ("vulkan", ti.vulkan)]
        for name, a in order:
            try:
                ti.init(arch=a, default_fp=fp, log_level=log_level, offline_cache=True)
            except Exception:  # noqa: BLE001 - any failure means "not available"
                continue
            if ti.lang.impl.current_cfg().arch == a:
                _initialised = name
                return name
            ti.reset()
        print("drapesim: info: no GPU backend available, using the CPU", file=sys.stderr)
        arch = "cpu"
    extra = {"cpu_max_num_threads": 1} if deterministic and arch == "cpu" else {}
    if extra:  # one thread: loops run in the launching thread, not handed to the pool
        serialise_range_fors()
    if fast_compile or os.environ.get(FAST_COMPILE_ENV) == "1":
        extra["advanced_optimization"] = False
    ti.init(arch=candidates[arch][0], default_fp=fp, log_level=log_level, offline_cache=True,
            **extra)
    actual = ti.lang.impl.current_cfg().arch
    if actual != candidates[arch][0]:
        raise UserError(f"the {arch} backend is not available on this machine; try --arch cpu")
    _initialised = arch
    return arch
