"""Faster kernel launches: Taichi's per-call argument handling, done once per argument set.

Every call of a Taichi 1.7 kernel runs a long Python path before the compiled code starts:
it rebuilds the argument list with defaults, extracts a template key from every argument
(for a ``@ti.data_oriented`` owner, attribute look-ups that each go through the class's
Python ``__getattribute__``), validates every field of the program, sets each scalar argument
through a chain of type tests, and asks the compilation manager for the compiled code again.
On the development VM (2026-12-25, ``benchmarks/machine.py``, its ``call`` line) a 16-element
loop as a method of a data-oriented class taking two fields and a scalar, as the step's
kernels are, took 65–90 µs a call, and 31–58 µs with this cache, about what a kernel with no
arguments at all costs (38–43 µs, most of it Taichi's thread-pool hand-over); the drop scene
launches 32 kernels a solver step from Python.

:func:`cache_kernel_launches` wraps ``Kernel.__call__``. The first call of a kernel with a
given set of template arguments takes Taichi's own path (compiling it if needed); the wrapper
then keeps what that call found — the compiled kernel, its compiled data, which arguments are
scalars and of what kind — under the identities of the template arguments. A later call with
the same template arguments (the same objects, checked through weak references, or the same
primitive values) makes a launch context, sets its scalars and launches: the same compiled
code with the same arguments, so results are bit for bit those of Taichi's path. Anything
else takes Taichi's path unchanged: keyword arguments, autodiff, kernels that print,
external-array or other non-scalar arguments, a program reset (``ti.reset``/``ti.init``
give a new runtime), or new fields since the last launch (Taichi then materialises and checks
them as usual).

It applies to the Taichi versions this project pins (1.7) and leaves others alone.
"""

from __future__ import annotations

import weakref

import numpy as np

from app.taichi_patch import taichi_1_7_patch

_PRIMITIVE = (int, float, bool, str, type(None))
_FLOAT, _INT = 0, 1


class _Launch:
    """What a cached call needs: compiled kernel and data, scalar slots, template checks."""

    __slots__ = ("runtime", "t_kernel", "data", "scalars", "refs", "fields", "returns")

    def __init__(self, runtime, t_kernel, data, scalars, refs, fields, returns):
        self.runtime = runtime
        self.t_kernel = t_kernel
        self.data = data
        self.scalars = scalars  # ((argument index, launch index, _FLOAT | _INT), ...)
        self.returns = returns  # the kernel's return types, or None
        self.refs = refs  # ((argument index, weak reference), ...) of the template objects
        # fields declared since the runtime last materialised (Taichi clears its list then):
        # a launch with more pending takes Taichi's path, which materialises them
        self.fields = fields


def _template_key(args, slots) -> tuple:
    """Key of the template arguments: (type, value) of primitives, ``id`` of objects."""
    key = []
    for i in slots:
        a = args[i]
        if type(a) in _PRIMITIVE:
            key.append((type(a), a))
        else:
            key.append(id(a))
    return tuple(key)


def _scalar_plan(kernel) -> tuple | None:
    """((argument index, launch index, kind), ...) of the non-template arguments, or None if
    one is not a real or signed integer scalar (then Taichi's launch sets it)."""
    from taichi.lang.util import cook_dtype
    from taichi.types import primitive_types, template
    from taichi.types.utils import is_signed

    plan = []
    j = 0
    for i, argument in enumerate(kernel.arguments):
        anno = argument.annotation
        if isinstance(anno, template):
            continue
        if id(anno) in primitive_types.real_type_ids:
            plan.append((i, j, _FLOAT))
        elif id(anno) in primitive_types.integer_type_ids and is_signed(cook_dtype(anno)):
            plan.append((i, j, _INT))
        else:
            return None
        j += 1
    return tuple(plan)


@taichi_1_7_patch
def cache_kernel_launches() -> None:
    """Make Taichi kernels reuse their argument handling between calls; returns whether it
    was installed. Idempotent; a no-op (False) on a Taichi other than 1.7."""
    from taichi.lang import impl, runtime_ops
    from taichi.lang.enums import AutodiffMode
    from taichi.lang.exception import handle_exception_from_cpp
    from taichi.lang.kernel_impl import Kernel

    original = Kernel.__call__
    real_types = (float, int, np.floating, np.integer)
    int_types = (int, np.integer)

    def call(self, *args, **kwargs):
        runtime = impl.get_runtime()
        if (kwargs or self.autodiff_mode != AutodiffMode.NONE or runtime.fwd_mode_manager
                or runtime.target_tape or len(args) != len(self.arguments)):
            return original(self, *args, **kwargs)
        cache = self.__dict__.get("_drapesim_launches")
        if cache is None:
            cache = self._drapesim_launches = {}
        key = _template_key(args, self.template_slot_locations)
        launch = cache.get(key)
        if launch is not None and launch.runtime is runtime \
                and launch.fields == len(runtime.global_vars):
            for i, ref in launch.refs:
                if ref() is not args[i]:
                    break
            else:
                ctx = launch.t_kernel.make_launch_context()
                for i, j, kind in launch.scalars:
                    v = args[i]
                    if kind == _FLOAT:
                        if not isinstance(v, real_types):
                            return original(self, *args)
                        ctx.set_arg_float((j,), float(v))
                    else:
                        if not isinstance(v, int_types):
                            return original(self, *args)
                        ctx.set_arg_int((j,), int(v))
                try:
                    runtime.prog.launch_kernel(launch.data, ctx)
                except Exception as e:  # as Taichi's own launch reports it
                    raise handle_exception_from_cpp(e) from None
                if launch.returns is None:
                    return None
                runtime_ops.sync()  # then the values, as Taichi's own launch reads them
                values = [self.construct_kernel_ret(ctx, t, (i,))
                          for i, t in enumerate(launch.returns)]
                return values[0] if len(values) == 1 else values
        result = original(self, *args)
        if self.has_print:
            return result
        plan = _scalar_plan(self)
        if plan is None:
            return result
        refs = []
        for i in self.template_slot_locations:
            a = args[i]
            if type(a) in _PRIMITIVE:
                continue
            try:
                refs.append((i, weakref.ref(a)))
            except TypeError:  # not weakly referenceable: keep Taichi's path for it
                return result
        instance_key = (self.func, self.mapper.lookup(args)[0], self.autodiff_mode)
        t_kernel = self.compiled_kernels[instance_key]
        prog = runtime.prog
        data = prog.compile_kernel(prog.config(), prog.get_device_caps(), t_kernel)
        returns = tuple(self.return_type) if self.return_type is not None else None
        cache[key] = _Launch(runtime, t_kernel, data, plan, tuple(refs),
                             len(runtime.global_vars), returns)
        return result

    call.original = original
    Kernel.__call__ = call
