"""The kernels' loops stay scalar (``creepgroan.solvers._codegen``); other Numba code keeps
Numba's loop vectoriser."""

from __future__ import annotations

import os
import re

import numpy as np
import pytest
from numba import njit

import creepgroan.solvers  # noqa: F401 - installs the kernels' compile options

SOURCE = """
def axpy(a, x, y, out):
    for i in range(x.shape[0]):
        out[i] = a * x[i] + y[i]
"""
VECTOR = re.compile(r"<\d+ x double>")


def _compiled_ir(module: str) -> str:
    """The optimised LLVM IR of the same element-wise loop compiled as a function of ``module``."""
    namespace = {"__name__": module}
    exec(compile(SOURCE, f"<{module}>", "exec"), namespace)
    fn = njit(namespace["axpy"])
    x = np.arange(64.0)
    out = np.empty_like(x)
    fn(2.0, x, x, out)
    assert np.array_equal(out, 3.0 * x)
    return "\n".join(fn.inspect_llvm().values())


@pytest.mark.skipif("NUMBA_LOOP_VECTORIZE" in os.environ, reason="the user's setting rules")
def test_kernel_loops_are_scalar_and_other_code_keeps_the_vectoriser():
    assert not VECTOR.search(_compiled_ir("creepgroan.solvers._probe"))
    assert VECTOR.search(_compiled_ir("someone_elses_module"))
