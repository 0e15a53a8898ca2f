"""The compiled kernels in groups: whether they are cached, compiling them visibly.

Numba compiles a kernel the first time it is called and caches the machine
code on disk (see :mod:`creepgroan.solvers`), so only the first run on a
machine (or after an upgrade) pays for it, but that first run would otherwise
sit silent for many seconds. Each Python face of a kernel therefore calls
:func:`ensure_compiled` with its group first: on a warm cache that is a few
file look-ups, once per process; on a cold one it prints, on stderr,

    compiling solver kernels (first run only, about N s)...
      radau: 31 s

compiles the group by running a small problem through the public API (the
same argument types as every later call) and records the seconds it took, so
that the next estimate is this machine's. ``creepgroan warmup``
(:func:`warm_all`) compiles every group, one process per group.

Groups:

* ``radau``: the Radau IIA kernel, simulation outputs, Jacobians (stability);
* ``rodas``: the Rodas4 and Rodas5P kernels;
* ``cycles``: the stick-slip cycle search of the maps (on top of ``radau``);
* ``switch``: the switch method of the set-valued laws (Coulomb, Stribeck).
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

#: Group name -> kernels (``module:function``) whose cache entries make the group warm.
GROUPS: dict[str, tuple[str, ...]] = {
    "radau": (
        "creepgroan.solvers.radau:integrate_kernel",
        "creepgroan.solvers._system:outputs",
        "creepgroan.solvers._system:jacobians_at",
    ),
    "rodas": (
        "creepgroan.solvers.rodas:rodas4_kernel",
        "creepgroan.solvers.rodas:rodas5p_kernel",
    ),
    "cycles": ("creepgroan.solvers.cycles:stick_slip_cycle_kernel",),
    "switch": (
        "creepgroan.solvers.switch:_scan",
        "creepgroan.solvers.switch:_sample_chain",
        "creepgroan.solvers.switch:_expm_table",
    ),
}
#: Groups another one builds on (compiled first, in the same process).
NEEDS: dict[str, tuple[str, ...]] = {"cycles": ("radau",)}
#: Compile seconds of each group on a 2-core machine, until this machine has measured its own.
DEFAULT_SECONDS: dict[str, float] = {"radau": 45.0, "rodas": 30.0, "cycles": 25.0, "switch": 10.0}
_TIMES_FILE = "creepgroan-compile-seconds.json"

_checked: set[str] = set()


def cache_dir() -> Path:
    """The directory Numba caches the kernels in."""
    import creepgroan.solvers  # noqa: F401 - sets NUMBA_CACHE_DIR before Numba is imported

    return Path(os.environ["NUMBA_CACHE_DIR"])


def _dispatcher(spec: str):
    import importlib

    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def _has_cached_code(dispatcher) -> bool:
    """Whether Numba's on-disk index holds valid machine code of this kernel."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        return bool(cache._cache_file._load_index())
    except Exception:  # pragma: no cover - Numba internals moved: do not claim a compile
        return True


def is_cached(group: str) -> bool:
    """Whether every kernel of ``group`` (and of the groups it needs) is in the disk cache."""
    for need in NEEDS.get(group, ()):
        if not is_cached(need):
            return False
    return all(_has_cached_code(_dispatcher(spec)) for spec in GROUPS[group])


def _recorded_seconds() -> dict[str, float]:
    try:
        data = json.loads((cache_dir() / _TIMES_FILE).read_text())
        return {k: float(v) for k, v in data.items() if k in GROUPS}
    except (OSError, ValueError, AttributeError):
        return {}


def _record_seconds(measured: dict[str, float]) -> None:
    data = {**_recorded_seconds(), **{k: round(v, 1) for k, v in measured.items()}}
    path = cache_dir() / _TIMES_FILE
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{_TIMES_FILE}.{os.getpid()}")
        tmp.write_text(json.dumps(data, sort_keys=True))
        os.replace(tmp, path)
    except OSError:  # pragma: no cover - read-only cache: estimates stay the defaults
        pass


def estimate_seconds(groups: Iterable[str]) -> float:
    """Expected compile seconds of ``groups`` one after the other, on this machine if measured."""
    known = {**DEFAULT_SECONDS, **_recorded_seconds()}
    return sum(known[g] for g in groups)


def _closure(groups: Iterable[str]) -> list[str]:
    out: list[str] = []
    for g in groups:
        for need in NEEDS.get(g, ()):
            if need not in out:
                out.append(need)
        if g not in out:
            out.append(g)
    return out


def ensure_compiled(groups: Iterable[str], stream=None) -> dict[str, float]:
    """Compile the kernel groups that are not cached yet, saying so on ``stream`` (stderr).

    Returns the compile seconds of each group compiled here (empty when all were warm).
    """
    todo = [g for g in _closure(groups) if g not in _checked]
    if not todo:
        return {}
    _checked.update(todo)
    cold = [g for g in todo if not is_cached(g)]
    if not cold:
        return {}
    stream = sys.stderr if stream is None else stream
    print(
        f"compiling solver kernels (first run only, about {estimate_seconds(cold):.0f} s)...",
        file=stream,
        flush=True,
    )
    measured = {}
    for g in cold:
        t0 = time.perf_counter()
        WARM[g]()
        measured[g] = time.perf_counter() - t0
        print(f"  {g}: {measured[g]:.0f} s", file=stream, flush=True)
    _record_seconds(measured)
    return measured


# ----------------------------------------------------------------------------------------
# Small problems through the public API: the argument types of every later call.
# ----------------------------------------------------------------------------------------


def _bristle_model():
    from creepgroan.friction import Bristle
    from creepgroan.models import BrakeModel, Operating, Pad, Shaft, TwoDof

    return BrakeModel(
        TwoDof(Shaft(0.2025, 1.036e4, 2.0, 0.15), Pad(0.3, 9.87e6, 3e3)),
        Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5),
        Operating(speed=0.2, normal_force=2520.0),
    )


def _warm_radau() -> None:
    from creepgroan.analysis.stability import stability
    from creepgroan.simulation import simulate

    model = _bristle_model()
    simulate(model, 2e-3, rtol=1e-6)
    stability(model)


def _warm_rodas() -> None:
    from creepgroan.simulation import simulate
    from creepgroan.solvers.smooth import Rodas4, Rodas5P

    model = _bristle_model()
    for solver in (Rodas4(), Rodas5P()):
        simulate(model, 2e-3, rtol=1e-6, solver=solver)


def _warm_cycles() -> None:
    from creepgroan.analysis.limit_cycle import CycleSettings, find_stick_slip_cycle

    find_stick_slip_cycle(_bristle_model(), settings=CycleSettings(max_cycles=1, min_cycles=1))


def _warm_switch() -> None:
    from creepgroan.friction import Coulomb
    from creepgroan.models import BrakeModel, Operating, Pad, Shaft, TwoDof
    from creepgroan.simulation import simulate

    model = BrakeModel(
        TwoDof(Shaft(0.2025, 1.036e4, 2.0, 0.15), Pad(0.3, 9.87e6, 3e3)),
        Coulomb(0.334, 0.325),
        Operating(speed=0.2, normal_force=2520.0),
    )
    simulate(model, 5e-3)


WARM: dict[str, Callable[[], None]] = {
    "radau": _warm_radau,
    "rodas": _warm_rodas,
    "cycles": _warm_cycles,
    "switch": _warm_switch,
}


def _compile_in_process(groups: tuple[str, ...]) -> dict[str, float]:
    import io

    return ensure_compiled(groups, stream=io.StringIO())


def warm_all(jobs: int | None = None, stream=None) -> dict[str, float]:
    """Compile every cold group, one process per group (``jobs`` at a time; all cores).

    Returns the seconds each compiled group took (empty when all were cached).
    """
    stream = sys.stderr if stream is None else stream
    cold = [g for g in GROUPS if not is_cached(g)]
    if not cold:
        return {}
    # A group that needs another compiles in the same process, after it.
    chains = [tuple(_closure([g])) for g in cold if not any(g in NEEDS.get(c, ()) for c in cold)]
    chains.sort(key=estimate_seconds, reverse=True)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(chains)))
    longest = max(estimate_seconds(c) for c in chains)
    total = estimate_seconds(cold)
    print(
        f"compiling solver kernels (first run only, about {max(longest, total / jobs):.0f} s)...",
        file=stream,
        flush=True,
    )
    measured: dict[str, float] = {}
    if jobs == 1:
        for chain in chains:
            measured.update(ensure_compiled(chain, stream=stream))
        return measured
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        futures = {pool.submit(_compile_in_process, chain): chain for chain in chains}
        for fut in as_completed(futures):
            done = fut.result()
            for g, seconds in done.items():
                print(f"  {g}: {seconds:.0f} s", file=stream, flush=True)
            measured.update(done)
    _record_seconds(measured)
    return measured
