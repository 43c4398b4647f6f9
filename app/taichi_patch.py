"""The guard every patch of Taichi's internals shares: once per process, on Taichi 1.7 only.

:mod:`app.compile_positions`, :mod:`app.launch_cache` and :mod:`app.serial_loops` each replace
a piece of Taichi 1.7's Python frontend or launch path. :func:`taichi_1_7_patch` turns the
function that installs one into an idempotent switch that returns whether the patch is in
place, and leaves Taichi alone (False) on any other version, whose internals it does not
know.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import taichi as ti

PATCHED_VERSION = (1, 7)


def taichi_1_7_patch(install: Callable[[], None]) -> Callable[[], bool]:
    """Decorate ``install`` (no arguments, patches Taichi): the result runs it at most once,
    returns True once it has run and False on a Taichi other than 1.7; its ``installed()``
    tells whether it has run."""
    done = [False]

    @functools.wraps(install)
    def switch() -> bool:
        if not done[0]:
            if tuple(ti.__version__[:2]) != PATCHED_VERSION:
                return False
            install()
            done[0] = True
        return True

    switch.installed = lambda: done[0]
    return switch
