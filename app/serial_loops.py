"""One-thread CPU runs: every range-for of a kernel compiled as a serial loop.

Taichi runs each top-level ``for i in range(...)`` of a kernel as a parallel task: on the CPU
backend the launching thread hands it to its thread pool and waits on a condition variable
until a worker has run it, even when the pool has one thread (``cpu_max_num_threads=1``,
``init_taichi(deterministic=True)``, what ``drapesim simulate`` and ``drapesim bench`` run
on). ``benchmarks/machine.py`` measured a 16-element parallel loop at 36–59 µs a launch on
this VM against 13–18 µs for a serial one, and a solve of the drop scene launches about 50
such tasks. A loop marked serial (``ti.loop_config(serialize=True)``) runs in the launching
thread, and Taichi joins a kernel's consecutive serial loops into one task.

:func:`serialise_range_fors` makes Taichi's frontend mark every range-for (and ``ti.ndrange``
for) it compiles from then on as serial. On one thread the loops run in the same order as
before, so they compute the same things, but a serial loop is one loop in the compiled code
where a parallel one calls its body once per element, and LLVM vectorises it: where that is
the arithmetic of a loop's own elements (the force terms of ``InteractionSet._assemble``'s
interactions, the PCG's residual kernel) the last bits change. That is also where the time is
gained (2026-12-25, the drop at N = 64: serialising every loop but those two gave the same
positions bit for bit and no speed-up; every loop, 20–25 % faster than parallel loops, both
with ``app.launch_cache``). Loops over a field (``for i in x``, struct-fors) stay parallel:
Taichi ignores the mark on them, so the step's kernels loop over ranges. Installed by
:func:`app.arch.init_taichi` for one-thread CPU runs only; with several threads the loops
stay parallel.
"""

from __future__ import annotations

from app.taichi_patch import taichi_1_7_patch


@taichi_1_7_patch
def serialise_range_fors() -> None:
    """Mark every range-for compiled from now on as serial; returns whether it is installed.

    Idempotent; a no-op (False) on a Taichi other than 1.7, whose frontend this wraps. Call
    it before the first kernel compiles (kernels compiled earlier keep their parallel loops).
    """
    from taichi.lang.ast.ast_transformer import ASTTransformer

    def serial(build):
        def build_serial(ctx, node):
            ctx.ast_builder.strictly_serialize()  # applies to the next loop begun: this one
            return build(ctx, node)

        build_serial.original = build  # for the tests
        return staticmethod(build_serial)

    for name in ("build_range_for", "build_ndrange_for", "build_grouped_ndrange_for"):
        setattr(ASTTransformer, name, serial(getattr(ASTTransformer, name)))


def installed() -> bool:
    """Whether range-fors are being compiled serial in this process."""
    return serialise_range_fors.installed()
