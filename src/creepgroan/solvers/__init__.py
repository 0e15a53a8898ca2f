"""Compiled numerical kernels (Numba, cached on disk) and their Python faces.

Where the cache lives: ``NUMBA_CACHE_DIR`` if the user set it, otherwise
``numba/`` under the user's cache directory (``platformdirs``; on Linux
``~/.cache/creepgroan/numba``), never beside the sources, which may be
read-only (site-packages) or a source tree. Numba reads the variable when it
is imported, so it is set here, before this package imports Numba.

Numba keys each cached function on its own source file only: a cached caller
in ``cycles.py`` would keep calling an old ``radau.py`` after an upgrade. So
before any kernel module is imported, :func:`_refresh_kernel_cache` compares a
fingerprint of all kernel sources with the one stamped beside the cache and
drops the cached kernels when they differ.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_KERNEL_MODULES = ("_system", "_stepping", "radau", "rodas", "cycles", "orbits")
_STAMP = "creepgroan-kernels.sha256"


def default_cache_dir() -> str:
    """The kernel cache used unless ``NUMBA_CACHE_DIR`` is set: the user's cache directory."""
    import platformdirs

    return os.path.join(platformdirs.user_cache_dir("creepgroan", appauthor=False), "numba")


def _set_cache_dir() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    os.environ["NUMBA_CACHE_DIR"] = default_cache_dir()
    config = sys.modules.get("numba.core.config")
    if config is not None and not config.CACHE_DIR:
        # Numba was imported first (by the user): its configuration is already read.
        config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


_set_cache_dir()


def _cache_dir(source: Path) -> Path:
    from numba.core import config

    if config.CACHE_DIR:
        try:
            from numba.core.caching import _CacheLocator

            sub = _CacheLocator.get_suitable_cache_subpath(str(source))
        except (ImportError, AttributeError):  # pragma: no cover - numba internals moved
            parent = source.parent
            sub = f"{parent.name}_{hashlib.sha1(str(parent).encode()).hexdigest()}"
        return Path(config.CACHE_DIR) / sub
    return source.parent / "__pycache__"


def _refresh_kernel_cache() -> None:
    here = Path(__file__).resolve().parent
    sources = [here / f"{m}.py" for m in _KERNEL_MODULES]
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.read_bytes())
    fingerprint = digest.hexdigest()
    cache = _cache_dir(sources[0])
    stamp = cache / _STAMP
    try:
        if stamp.is_file() and stamp.read_text().strip() == fingerprint:
            return
        cache.mkdir(parents=True, exist_ok=True)
        for module in _KERNEL_MODULES:
            for old in cache.glob(f"{module}.*.nb[ic]"):
                old.unlink(missing_ok=True)
        tmp = cache / f".{_STAMP}.{os.getpid()}"
        tmp.write_text(fingerprint)
        os.replace(tmp, stamp)
    except OSError:  # pragma: no cover - read-only install: numba then compiles in memory
        pass


_refresh_kernel_cache()

from creepgroan.solvers import _codegen  # noqa: E402 - after the cache directory is set

_codegen.install()  # the kernels' loops stay scalar (see the module)
