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
is changed (xarray then probes as usual).

:func:`install_on_import` (called by ``import creepgroan``) runs :func:`install` right after
whoever first imports xarray has imported it, or at once where xarray is imported already:
a command that never builds a Dataset (``creepgroan simulate --out x.nc``) never imports
xarray, and every module that does gets it installed.
"""

from __future__ import annotations

import importlib.util
import sys

__all__ = ["install", "install_on_import"]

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
        from xarray.backends import locks, writers
        from xarray.namedarray import pycompat, utils
    except ImportError:  # pragma: no cover - xarray internals moved: probe as usual
        return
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


class _InstallAfterImport:
    """A ``sys.meta_path`` finder for ``xarray`` alone: the module's loader, wrapped so that
    :func:`install` runs once the module has been executed. It takes itself off the path at
    its first use."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "xarray":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _InstallingLoader(spec.loader)
        return spec


class _InstallingLoader:
    """xarray's own loader, then :func:`install` (everything else asked of the original)."""

    def __init__(self, loader) -> None:
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        self._loader.exec_module(module)
        install()

    def __getattr__(self, name: str):
        return getattr(self._loader, name)


def install_on_import() -> None:
    """Run :func:`install` when xarray is imported (now, if it is imported already)."""
    if "xarray" in sys.modules:
        install()
    elif not any(isinstance(f, _InstallAfterImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _InstallAfterImport())
