"""How LLVM optimises the kernels: scalar loops (no loop vectorisation).

The kernels' loops run over the states of one brake model, a handful (5 for the 2-DOF
rig with the bristle law). LLVM's loop vectoriser turns each such loop into a vector
body, a scalar remainder and run-time checks that the arrays do not overlap: for five
entries that is more work at run time, not less, and it enlarges every function the
later passes and the code generator go through, which lengthens the compile the first
run on a machine waits for. The kernels are therefore optimised without it (every other
optimisation as Numba does it); the compiled Radau IIA and Rodas kernels run as fast or
faster (``benchmarks/bench_simulate.py``).

Only creepgroan's kernels are affected: the setting is switched off while Numba optimises
a module that defines one of them and restored afterwards, so other Numba code in the
process keeps Numba's choice. Setting ``NUMBA_LOOP_VECTORIZE`` in the environment keeps
Numba's own behaviour for the kernels too. Where Numba's internals differ from what this
expects, nothing is changed.
"""

from __future__ import annotations

import contextlib
import os

from numba.core import codegen, config

__all__ = ["install"]

#: Itanium-mangled package prefix of every function Numba compiles from ``creepgroan``.
_MANGLED = "10creepgroan"


def _defines_kernel(module) -> bool:
    return any(_MANGLED in fn.name for fn in module.functions if not fn.is_declaration)


@contextlib.contextmanager
def _scalar_loops(config):
    saved = config.LOOP_VECTORIZE
    config.LOOP_VECTORIZE = 0
    try:
        yield
    finally:
        config.LOOP_VECTORIZE = saved


def install() -> None:
    """Optimise creepgroan's kernels without loop vectorisation (idempotent)."""
    if "NUMBA_LOOP_VECTORIZE" in os.environ:
        return
    library = getattr(codegen, "CPUCodeLibrary", None)
    functions = getattr(library, "_optimize_functions", None)
    final = getattr(library, "_optimize_final_module", None)
    if not callable(functions) or not callable(final) or not hasattr(config, "LOOP_VECTORIZE"):
        return  # pragma: no cover - numba internals moved
    if getattr(functions, "_creepgroan", False):
        return

    def _optimize_functions(self, ll_module):
        if not _defines_kernel(ll_module):
            return functions(self, ll_module)
        with _scalar_loops(config):
            return functions(self, ll_module)

    def _optimize_final_module(self):
        if not _defines_kernel(self._final_module):
            return final(self)
        with _scalar_loops(config):
            return final(self)

    _optimize_functions._creepgroan = True
    library._optimize_functions = _optimize_functions
    library._optimize_final_module = _optimize_final_module
