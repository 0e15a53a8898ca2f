"""Size guards of a map: how many cells and how much memory a grid asks for.

A map beyond :data:`MAX_CELLS` (fast mode) or :data:`MAX_CELLS_EXHAUSTIVE` (a cycle
search at every cell) is refused unless forced; results that would not fit into half of
the machine's memory are refused always. Used by :mod:`creepgroan.analysis.maps` and by
the studies that run many maps (:mod:`creepgroan.analysis.robustness`).
"""

from __future__ import annotations

import os

from creepgroan.errors import ParameterError

#: Largest map computed without ``force=True`` (``--force``), in cells: fast mode ...
MAX_CELLS = 250_000
#: ... and exhaustive mode (a cycle search at every cell).
MAX_CELLS_EXHAUSTIVE = 20_000
#: Bytes of results per cell (eight numbers and a short failure text).
BYTES_PER_CELL = 200


def map_size(n_speeds: int, n_loads: int) -> tuple[int, int]:
    """Cells and an estimate of the result's memory [bytes] of an ``n_speeds x n_loads`` map."""
    cells = int(n_speeds) * int(n_loads)
    return cells, cells * BYTES_PER_CELL


def check_map_size(
    n_speeds: int, n_loads: int, *, exhaustive: bool = False, force: bool = False
) -> int:
    """Refuse a map beyond :data:`MAX_CELLS` (:data:`MAX_CELLS_EXHAUSTIVE`) unless ``force``.

    Also refused with ``force``: results that would not fit into the machine's memory.
    Returns the number of cells.
    """
    cells, nbytes = map_size(n_speeds, n_loads)
    limit = MAX_CELLS_EXHAUSTIVE if exhaustive else MAX_CELLS
    mode = "an exhaustive" if exhaustive else "a fast"
    estimate = f"{n_speeds} x {n_loads} = {cells:.4g} cells, about {_bytes_text(nbytes)} of results"
    total = _physical_memory()
    if total and nbytes > 0.5 * total:
        raise ParameterError(
            "grid",
            f"{estimate}: more than half of this machine's memory ({_bytes_text(total)}); "
            "use a coarser grid",
        )
    if cells > limit and not force:
        raise ParameterError(
            "grid",
            f"{estimate}: more than the {limit:,} cells of {mode} map computed without "
            "--force (force=True); use a coarser grid or add --force",
        )
    return cells


def _bytes_text(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _physical_memory() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 0
