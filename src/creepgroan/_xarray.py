"""xarray without its probes for array libraries that are not loaded.

When xarray builds a variable it asks whether the data is a dask, pint, sparse or cupy
array, and answers by importing those libraries if they are installed: ``dask`` (its
``array`` package loads ``scipy.sparse``) and ``pint`` cost more CPU time than xarray itself,
on every command that builds a Dataset. While such a library is not imported, no array of
its type can exist, so the answer is known without the import. :func:`install` gives
xarray's cache of those modules entries that answer "no such type" until the library is
imported by someone, and asks xarray's own probe from then on. Likewise its test for a dask
collection answers "no", and its question for the active dask scheduler (asked by
``Dataset.to_netcdf``, which imports dask and ``dask.distributed`` for it) answers "none",
while dask is not imported. Where xarray's internals differ from what this expects nothing
is changed (xarray then probes as usual). Imported by the modules that build or write
Datasets (:mod:`creepgroan.simulation`, :mod:`creepgroan.io.netcdf`).
"""

from __future__ import annotations

import sys

import xarray as xr

try:
    from xarray.backends import locks, writers
    from xarray.namedarray import pycompat, utils
except ImportError:  # pragma: no cover - xarray internals moved: probe as usual
    locks = writers = pycompat = utils = None

__all__ = ["install", "xr"]

_LIBRARIES = ("dask", "pint", "sparse", "cupy", "cubed")


class _UntilImported:
    """A stand-in for xarray's ``DuckArrayModule`` of a library nobody has imported yet."""

    def __init__(self, name: str, probe) -> None:
        self._name = name
        self._probe = probe
        self._real = None

    def _resolved(self):
        if self._real is None:
            self._real = self._probe(self._name)
        return self._real

    @property
    def type(self) -> tuple:
        if self._real is None and self._name not in sys.modules:
            return ()
        return self._resolved().type

    def __getattr__(self, name: str):  # version, module, available: ask the real probe
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._resolved(), name)


def install() -> None:
    """Defer xarray's duck-array probes of the libraries not imported yet (idempotent)."""
    try:
        cache = pycompat._cached_duck_array_modules
        probe = pycompat.DuckArrayModule
    except AttributeError:  # pragma: no cover - xarray internals moved
        return
    if not isinstance(cache, dict):  # pragma: no cover
        return
    for name in _LIBRARIES:
        if name not in cache and name not in sys.modules:
            cache[name] = _UntilImported(name, probe)
    _unless_dask(utils, "is_dask_collection", False)
    _unless_dask(locks, "get_dask_scheduler", None)
    _unless_dask(writers, "get_dask_scheduler", None)


def _unless_dask(module, name: str, answer) -> None:
    """``module.name`` returns ``answer`` while dask is not imported, else asks the original."""
    original = getattr(module, name, None)
    if not callable(original) or getattr(original, "_creepgroan", False):
        return

    def wrapper(*args, **kwargs):
        if "dask" not in sys.modules:
            return answer
        return original(*args, **kwargs)

    wrapper._creepgroan = True
    wrapper.__doc__ = original.__doc__
    setattr(module, name, wrapper)


install()
