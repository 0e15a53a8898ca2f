"""creepgroan: predict, diagnose and suppress creep groan of disk brakes."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("creepgroan")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = ["__version__"]
