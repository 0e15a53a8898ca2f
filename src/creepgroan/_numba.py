"""Numba loading cached kernels without first preparing its whole compiler.

Before it loads a kernel from its disk cache, Numba's ``Cache.load_overload`` refreshes the
CPU target context: it imports every lowering registry of its compiler (``numba.np``,
``numba.cpython``, the typed containers, the random generators, ...; and, for its BLAS
check, the whole of ``scipy.linalg``). On a warm start that refresh costs more CPU time
than everything else a short simulation does, yet a cached kernel is machine code already:
rebuilding it needs the Numba runtime (NRT), whose functions the code calls, and nothing
of the compiler.

:func:`install` makes a cached load initialise the runtime only. Nothing else changes:
a cache miss compiles as before, and Numba's compiler refreshes the context itself before
it compiles (``numba.core.compiler.CompilerBase``), as its lowering does when it meets a
function it has no implementation of yet (``BaseContext.get_function``). Should a load
fail without the refresh, it is retried the usual way (refresh, then load). Where Numba's
internals differ from what this expects, nothing is changed. Installed by
:mod:`creepgroan.simulation` once it has imported the kernels' package (which chooses the
cache directory before Numba is imported), before any kernel is called.
"""

from __future__ import annotations

__all__ = ["install"]


def install() -> None:
    """Let cached kernels load without the full target-context refresh (idempotent)."""
    try:
        from numba.core import caching, cpu
        from numba.core.runtime import rtsys
    except ImportError:  # pragma: no cover - numba internals moved: load as usual
        return
    cache = getattr(caching, "Cache", None)
    original = getattr(cache, "load_overload", None)
    if not callable(original) or getattr(original, "_creepgroan", False):
        return
    if not callable(getattr(cache, "_load_overload", None)) or not hasattr(
        cache, "_guard_against_spurious_io_errors"
    ):  # pragma: no cover - numba internals moved
        return

    def load_overload(self, sig, target_context):
        if not isinstance(target_context, cpu.CPUContext):
            return original(self, sig, target_context)
        try:
            rtsys.initialize(target_context)
            with self._guard_against_spurious_io_errors():
                return self._load_overload(sig, target_context)
        except Exception:  # any failure: the usual, fully refreshed load
            return original(self, sig, target_context)

    load_overload._creepgroan = True
    load_overload.__doc__ = original.__doc__
    cache.load_overload = load_overload
