"""creepgroan: predict, diagnose and suppress creep groan of disk brakes.

The public API of every layer is re-exported here: friction laws, structures
and the brake model, solvers, simulation, signal processing, analysis
(stability, cycles, maps, ramps), identification, countermeasures and files.
The names are loaded lazily (scientific Python's SPEC 1): ``import creepgroan``
imports none of the numerical stack; ``creepgroan.simulate`` imports what
simulating needs when it is first used. ``__init__.pyi`` lists the names for
editors and type checkers.
"""

from creepgroan import _xarray
from creepgroan._lazy import attach

_getattr, __dir__, __all__ = attach(__name__, __file__, eager=("__version__",))
_xarray.install_on_import()  # xarray, once imported, without probes for unloaded libraries


def __getattr__(name: str):
    if name == "__version__":
        # importlib.metadata alone takes about 0.1 s to import: only when asked.
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("creepgroan")
        except PackageNotFoundError:  # pragma: no cover - running from a source tree
            value = "0+unknown"
        globals()["__version__"] = value
        return value
    return _getattr(name)
