"""Taichi's source-position texts, memoised (app.compile_positions): the same texts as
Taichi's own, and compile errors that still point at the offending line."""

import re

import pytest
import taichi as ti
from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext

from app.compile_positions import memoise_source_positions


@ti.func
def _weight(a, b):
    return (a * a
            + b) * 0.5


@ti.kernel
def _probe(x: ti.types.ndarray(dtype=ti.f64, ndim=1)) -> ti.f64:
    total = 0.0
    for i in range(x.shape[0]):
        if x[i] > 0:
            total += _weight(x[i], 1.0)
        else:
            total -= _weight(1.0, x[i])
    return total


@ti.kernel
def _broken(x: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    for i in range(x.shape[0]):
        x[i] = no_such_name * 2.0  # noqa: F821 - the error under test


def test_memoised_texts_are_the_texts_taichi_makes(monkeypatch):
    import numpy as np

    assert memoise_source_positions()  # init_taichi installed it; installing again is a no-op
    memo = ASTTransformerContext.get_pos_info
    compared = []

    def both(self, node):
        text = memo(self, node)
        assert text == memo.original(self, node)
        compared.append(node)
        return text

    monkeypatch.setattr(ASTTransformerContext, "get_pos_info", both)
    x = np.array([1.0, -2.0, 3.0])
    assert _probe(x) == pytest.approx((1 + 1) * 0.5 - (1 - 2) * 0.5 + (9 + 1) * 0.5)
    assert len(compared) > 20  # every node of the kernel and both inlined calls


def test_a_compile_error_still_names_the_line_and_marks_the_name():
    import numpy as np

    with pytest.raises(ti.TaichiNameError) as err:
        _broken(np.zeros(3))
    text = str(err.value)
    line = next(i for i, s in enumerate(open(__file__).read().splitlines(), 1)
                if "no_such_name * 2.0" in s)
    assert f"line {line}, in _broken" in text
    source, marker = re.search(r"\n(.*no_such_name.*)\n(.*\^+.*)\n", text).groups()
    assert source[marker.index("^"):].startswith("no_such_name")


@pytest.mark.parametrize("value, advanced", [("1", False), ("0", True)])
def test_fast_compile_environment_variable_turns_ir_optimisation_off(value, advanced):
    """DRAPESIM_FAST_COMPILE=1 (set by the tests for the commands they start) compiles as
    fast_compile=True does; anything else leaves Taichi's IR optimisations on."""
    import os
    import subprocess
    import sys

    from app.arch import FAST_COMPILE_ENV

    code = ("import taichi as ti; from app.arch import init_taichi; init_taichi('cpu'); "
            "print(ti.lang.impl.current_cfg().advanced_optimization)")
    env = {**os.environ, FAST_COMPILE_ENV: value}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == str(advanced)
