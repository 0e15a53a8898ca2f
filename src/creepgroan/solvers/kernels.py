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
that the next estimate is this machine's. The ``radau`` group, the one a first
``simulate`` waits for, compiles on two cores where there are two: a helper
process compiles half of the kernel's callees into the disk cache meanwhile. ``creepgroan warmup``
(:func:`warm_all`) compiles every group on all cores, handing the groups out in an order
that lets each process find the small functions they share in the cache.

Groups:

* ``radau``: the Radau IIA kernel and the simulation outputs (what ``simulate`` needs);
* ``stability``: the Jacobians of the linear stability analysis (a batch, one point) and
  the single-point right-hand side and sliding velocity;
* ``rodas``: the Rosenbrock kernel (Rodas4 and Rodas5P: one kernel, the tableau is data);
* ``cycles``: the stick-slip cycle search of the maps (on top of ``radau`` and
  ``stability``, which the maps use too);
* ``switch``: the switch method of the set-valued laws (Coulomb, Stribeck; on top of
  ``stability``, for their maps);
* ``orbits``: the flow over one period with its sensitivities (continuation).
"""

from __future__ import annotations

import importlib
import io
import json
import multiprocessing as mp
import os
import signal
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
    ),
    "stability": (
        "creepgroan.solvers._system:jacobians_at",
        "creepgroan.solvers._system:jacobian",
        "creepgroan.solvers._system:rhs",
        "creepgroan.solvers._system:sliding_velocity",
    ),
    "rodas": ("creepgroan.solvers.rodas:rodas_kernel",),
    "cycles": ("creepgroan.solvers.cycles:stick_slip_cycle_kernel",),
    "orbits": ("creepgroan.solvers.orbits:flow_kernel",),
    "switch": (
        "creepgroan.solvers._switch_kernels:_scan",
        "creepgroan.solvers._switch_kernels:_sample_chain",
        "creepgroan.solvers._switch_kernels:_expm_table",
    ),
}
#: Groups another one builds on (compiled first, in the same process).
NEEDS: dict[str, tuple[str, ...]] = {"cycles": ("radau", "stability"), "switch": ("stability",)}
#: Compile seconds of each group (CPU seconds measured on the 2-core development machine;
#: wall seconds for ``radau``, compiled by two processes), the estimate until this machine
#: has measured its own.
DEFAULT_SECONDS: dict[str, float] = {
    "radau": 13.0, "stability": 1.0, "rodas": 11.0, "cycles": 3.0, "switch": 5.0, "orbits": 6.0,
}  # fmt: skip
_TIMES_FILE = "creepgroan-compile-seconds.json"

_checked: set[str] = set()


def cache_dir() -> Path:
    """The directory Numba caches the kernels in."""
    import creepgroan.solvers  # noqa: F401 - sets NUMBA_CACHE_DIR before Numba is imported

    return Path(os.environ["NUMBA_CACHE_DIR"])


def _dispatcher(spec: str):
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


def _recorded_cpu_seconds() -> dict[str, float]:
    """CPU seconds of the last compile of each group (the compiling process's own)."""
    try:
        data = json.loads((cache_dir() / _TIMES_FILE).read_text()).get("cpu", {})
        return {k: float(v) for k, v in data.items() if k in GROUPS}
    except (OSError, ValueError, AttributeError):
        return {}


def _record_seconds(measured: dict[str, float], cpu: dict[str, float] | None = None) -> None:
    """Record wall seconds (the estimates) and CPU seconds of the groups compiled."""
    data: dict = {**_recorded_seconds(), **{k: round(v, 1) for k, v in measured.items()}}
    data["cpu"] = {**_recorded_cpu_seconds(), **{k: round(v, 1) for k, v in (cpu or {}).items()}}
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
    return _compile(groups, stream)[0]


def _compile(groups: Iterable[str], stream=None) -> tuple[dict[str, float], dict[str, float]]:
    """:func:`ensure_compiled`, returning the wall and the CPU seconds of each group."""
    todo = [g for g in _closure(groups) if g not in _checked]
    if not todo:
        return {}, {}
    _checked.update(todo)
    cold = [g for g in todo if not is_cached(g)]
    if not cold:
        return {}, {}
    stream = sys.stderr if stream is None else stream
    print(
        f"compiling solver kernels (first run only, about {estimate_seconds(cold):.0f} s)...",
        file=stream,
        flush=True,
    )
    measured = {}
    cpu = {}
    for g in cold:
        t0 = time.perf_counter()
        c0 = time.process_time() + _children_cpu()
        helper = _start_helper(g)
        WARM[g]()
        if helper is not None:
            helper.join()
        measured[g] = time.perf_counter() - t0
        cpu[g] = time.process_time() + _children_cpu() - c0  # with the helper's
        print(f"  {g}: {measured[g]:.0f} s", file=stream, flush=True)
    _record_seconds(measured, cpu)
    return measured, cpu


# ----------------------------------------------------------------------------------------
# Small problems through the public API: the argument types of every later call.
# ----------------------------------------------------------------------------------------


def _children_cpu() -> float:
    """CPU seconds of this process's ended (joined) children; 0 where unknown."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not on Unix
        return 0.0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _system_of(law=None):
    """A small 2-DOF system (the idealized brake rig; bristle law unless ``law``)."""
    from creepgroan.friction import Bristle
    from creepgroan.models import Pad, Schedule, Shaft, TwoDof
    from creepgroan.solvers.smooth import CompiledSystem

    law = law or Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5)
    mech = TwoDof(Shaft(0.2025, 1.036e4, 2.0, 0.15), Pad(0.3, 9.87e6, 3e3)).mechanics()
    return CompiledSystem.from_parts(mech, law, Schedule.constant(0.2), Schedule.constant(2520.0))


def _state(system):
    import numpy as np

    y0 = np.zeros(system.n_states)
    y0[0] = 0.0121  # twisted a little, sliding at the motor speed
    y0[2] = 0.2
    return y0


def _warm_radau() -> None:
    import numpy as np

    from creepgroan.solvers.smooth import integrate

    system = _system_of()
    y0 = _state(system)
    times = np.linspace(0.0, 2e-3, 9)
    seg = integrate(system, y0, 0.0, 2e-3, times, rtol=1e-6)
    integrate(system, y0, 0.0, 2e-3, times, rtol=1e-6, stop_at_zero_velocity=True)
    system.outputs(times[: seg.n_samples], seg.samples[: seg.n_samples])


def _warm_stability() -> None:
    import numpy as np

    system = _system_of()
    system.jacobians_at(np.full(2, 0.2), np.full(2, 2520.0), np.tile(_state(system), (2, 1)))
    # the single-point faces (the stability analysis of one operating point, checks)
    y = _state(system)
    system.jacobian(0.0, y)
    system.rhs(0.0, y)
    system.sliding_velocity(0.0, y)


def _warm_rodas() -> None:
    import numpy as np

    from creepgroan.solvers.smooth import Rodas4, Rodas5P, integrate

    system = _system_of()
    times = np.linspace(0.0, 2e-3, 9)
    for solver in (Rodas4(), Rodas5P()):
        integrate(system, _state(system), 0.0, 2e-3, times, rtol=1e-6, solver=solver)


def _warm_cycles() -> None:
    import numpy as np

    from creepgroan.solvers.cycles import N_FIELDS, stick_slip_cycle

    system = _system_of()
    scales = system.typical_scales()
    out = np.empty(N_FIELDS)
    stick_slip_cycle(
        *system.packed, _state(system), 0.015, 3e-4, 2e-3, 64, 1e-6, 1e-6 * scales, scales,
        1e-4, 1, 1, out,
    )  # fmt: skip


def _warm_switch() -> None:
    import numpy as np

    from creepgroan.friction import Coulomb
    from creepgroan.solvers.switch import solve_switch

    system = _system_of(Coulomb(0.334, 0.325))
    y0 = _state(system)
    solve_switch(
        system.mechanics, system.law, system.speed, system.normal_force, y0, False,
        0.0, 5e-3, np.linspace(0.0, 5e-3, 11),
    )  # fmt: skip


def _warm_orbits() -> None:
    import numpy as np

    from creepgroan.solvers.orbits import flow_kernel

    system = _system_of()
    y0 = _state(system)
    n = y0.size
    tau = np.linspace(0.0, 1.0, 5)
    flow_kernel(
        *system.packed, y0, 1e-3, tau, system.typical_scales(), True, system.packed[0], 1.0,
        np.empty((5, n)), np.empty((4, 3, n)), np.empty((n, n + 2)), np.empty(4),
    )  # fmt: skip


def _radau_signatures(part: str):
    """``(dispatcher, signature)`` of the Radau kernel's callees, in halves of similar
    compile time: ``"main"`` (the right-hand side and the Jacobian with the small functions
    they share, then the start of the integration and what follows a step), ``"helper"``
    (the factorisations, the event location and sampling on the dense output, the Newton
    iterations: the helper starts a little later, and after the factorisations it finds
    the right-hand side's functions in the cache), and ``"outputs"`` (the simulation
    outputs, which the kernel does not call)."""
    from numba import types as nt

    from creepgroan.solvers import _stepping, _system, radau

    f, i = nt.float64, nt.int64
    a1, a2, ia = nt.float64[::1], nt.float64[:, ::1], nt.int64[::1]
    c1, c2 = nt.complex128[::1], nt.complex128[:, ::1]
    kind = nt.literal(_stepping.DENSE_COLLOCATION)
    if part == "helper":
        newton = (a1, ia, f, a1, f, a2, a2, a2, a1, a1, f, a2, ia, c2, ia, a1, c1, a2, f, i)
        return [
            (radau._factor, (a2, f, a2, ia, c2, ia)),
            # what follows a step needs these two (the main process finds them cached)
            (_stepping.locate_event, (kind, f, f, f, f, f, a1, a1, a2, a1, ia, f, a1, a1)),
            (_stepping.sample_dense, (kind, f, f, f, a1, a1, a2, a1, i, a2)),
            (radau._newton, newton),
        ]
    if part == "outputs":
        return [(_system.outputs, (a1, a2, a1, ia, a1, a1, a1, a1, a2))]
    after = (kind, f, f, a1, a1, a1, a2, a1, ia, i, f, f, a1, a1, i, a2, a1, i, f, f, i, i)
    return [
        (_system.rhs, (f, a1, a1, ia, a1)),
        (_system.jacobian, (f, a1, a1, ia, a2)),
        (_stepping.start_integration, (a1, ia, f, f, a1, a1, a1, a1, i, a2, f, f, f, a1)),
        (_stepping.after_step, after),
    ]


def _precompile(part: str) -> None:
    """Compile (and cache) one part of the Radau kernel's callees; a changed signature
    only costs the time spent (the kernel then compiles its callee itself)."""
    for dispatcher, sig in _radau_signatures(part):
        try:
            dispatcher.compile(sig)
        except Exception:  # a stale signature must not stop the real compile
            pass


def _helper(done) -> None:
    """The helper process: its half of the callees, then (``done`` set) the outputs.

    It ignores SIGINT (the parent, interrupted, ends it: it is a daemon) and stops early
    once the parent is gone.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = mp.parent_process()
    _precompile("helper")
    done.set()
    if parent is None or parent.is_alive():
        _precompile("outputs")


def _start_helper(group: str):
    """Compile the ``radau`` group's callees on two cores (when there are two).

    A helper process compiles half of the kernel's callees into the disk cache while this
    process compiles the other half; the kernel, compiled once both are done, loads them
    from the cache instead of compiling them, and the helper compiles the outputs
    meanwhile. Returns the helper process (to join after the group's warm-up) or None.
    """
    # Not from a worker of warm_all, whose processes already keep every core busy.
    if group != "radau" or (os.cpu_count() or 1) < 2 or mp.parent_process() is not None:
        return None
    ctx = mp.get_context("spawn")
    done = ctx.Event()
    try:
        proc = ctx.Process(target=_helper, args=(done,), daemon=True)
        proc.start()
    except (OSError, RuntimeError, AssertionError):  # pragma: no cover - compile alone
        return None
    _precompile("main")
    while not done.wait(0.05) and proc.is_alive():
        pass
    return proc


WARM: dict[str, Callable[[], None]] = {
    "radau": _warm_radau,
    "stability": _warm_stability,
    "rodas": _warm_rodas,
    "cycles": _warm_cycles,
    "switch": _warm_switch,
    "orbits": _warm_orbits,
}


def _compile_in_process(groups: tuple[str, ...]) -> tuple[dict[str, float], dict[str, float]]:
    if groups == (_RADAU_HELPER,):
        c0 = time.process_time()
        _precompile("helper")
        return {}, {_RADAU_HELPER: time.process_time() - c0}
    return _compile(groups, stream=io.StringIO())


#: Task of :func:`warm_all`: the half of the ``radau`` kernel's callees that a first
#: ``simulate`` gives its helper process (:func:`_radau_signatures`), for another process.
_RADAU_HELPER = "radau/helper"
#: The order :func:`warm_all` hands its tasks out in. The groups share the small compiled
#: functions (right-hand side, Jacobian, LU, the step bookkeeping), which each process finds
#: in the disk cache once another has compiled them: ``radau`` (which compiles most of them)
#: first, its helper's half beside it, then ``switch``, which shares least with it, and the
#: rest longest first, so that the processes finish close together; ``cycles`` (short) waits
#: for ``radau`` (it calls the Radau kernel).
_WARM_ORDER = ("radau", _RADAU_HELPER, "switch", "orbits", "rodas", "cycles", "stability")


def _warm_tasks(cold: list[str], jobs: int) -> list[tuple[str, ...]]:
    """The tasks of :func:`warm_all` in the order they are handed out: one group each (with
    the groups it needs that no other task compiles), and the ``radau`` helper's half where
    ``radau`` is cold and there are two processes or more."""
    tasks: list[tuple[str, ...]] = []
    done: set[str] = set()
    for name in _WARM_ORDER:
        if name == _RADAU_HELPER:
            if "radau" in cold and jobs >= 2:
                tasks.append((name,))
            continue
        if name not in cold or name in done:
            continue
        # ``radau`` is its own task (the others wait for it); ``stability`` goes with the
        # first group that needs it.
        chain = tuple(g for g in _closure([name]) if g in cold and g not in done and g != "radau")
        if name == "radau":
            chain = ("radau",)
        if chain:
            tasks.append(chain)
            done.update(chain)
    return tasks


def warm_all(jobs: int | None = None, stream=None) -> dict[str, float]:
    """Compile every cold group, ``jobs`` processes at a time (default: all cores).

    Returns the seconds each compiled group took (empty when all were cached).
    """
    stream = sys.stderr if stream is None else stream
    cold = [g for g in GROUPS if not is_cached(g)]
    if not cold:
        return {}
    jobs = max(1, jobs or os.cpu_count() or 1)
    tasks = _warm_tasks(cold, jobs)
    jobs = min(jobs, len(tasks))
    longest = max(estimate_seconds(_closure([g])) for g in cold)
    total = estimate_seconds(cold)
    print(
        f"compiling solver kernels (first run only, about {max(longest, total / jobs):.0f} s)...",
        file=stream,
        flush=True,
    )
    measured: dict[str, float] = {}
    if jobs == 1:
        for task in tasks:
            measured.update(ensure_compiled(task, stream=stream))
        return measured
    cpu: dict[str, float] = {}
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        waiting = list(tasks)
        running: dict = {}
        finished: set[str] = set()

        def ready(task: tuple[str, ...]) -> bool:
            # A task starts once the cold groups it needs (``radau`` for ``cycles``) are done.
            needs = {n for g in task for n in NEEDS.get(g, ())} - set(task)
            return all(n in finished or n not in cold for n in needs)

        while waiting or running:
            while waiting and len(running) < jobs:
                task = next((t for t in waiting if ready(t)), None if running else waiting[0])
                if task is None:
                    break
                waiting.remove(task)
                running[pool.submit(_compile_in_process, task)] = task
            fut = next(as_completed(running))
            finished.update(running.pop(fut))
            done, done_cpu = fut.result()
            for g, seconds in done.items():
                print(f"  {g}: {seconds:.0f} s", file=stream, flush=True)
                measured[g] = max(seconds, measured.get(g, 0.0))
            for g, seconds in done_cpu.items():
                if g in GROUPS:
                    cpu[g] = max(seconds, cpu.get(g, 0.0))
    _record_seconds(measured, cpu)
    return measured
