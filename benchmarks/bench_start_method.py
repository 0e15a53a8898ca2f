"""Benchmark: the start method of the map's worker processes (fork, forkserver, spawn).

The worker pools start their processes with ``forkserver`` (``spawn`` where there is
none; :func:`creepgroan.analysis.tasks.pool_context`): ``fork`` copies a process that
may run other threads, which can leave the child waiting on a lock for ever. This prints
what the safe start costs against ``fork`` in one run on this machine: ``creepgroan map``
of the idealized brake, ``--speed 0.05:1.0:N --pressure 0:12:N --workers W`` (warm kernel
cache), each method in a fresh interpreter, best of ``--repeat``; the wall seconds and the
CPU seconds of the whole process tree (the runner is the child subreaper, so the fork
server and its workers are counted too; Linux only), their ratios against ``fork``, and
whether the maps are bitwise identical.

Usage: ``python benchmarks/bench_start_method.py [--n 40] [--workers 2] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import ctypes
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: ``python -c CASE METHOD OUT ARGV...``: the map with the pool started by METHOD.
CASE = """
import multiprocessing as mp, sys
import creepgroan.analysis.tasks as tasks
from creepgroan.cli.main import main

method = sys.argv[1]
if method != "default":
    tasks.pool_context = lambda modules=(): mp.get_context(method)
sys.exit(main(["map", "idealized-brake", *sys.argv[3:], "--out", sys.argv[2]]))
"""

PR_SET_CHILD_SUBREAPER = 36


def _reap_all() -> None:
    """Wait for every descendant handed to this subreaper (the fork server, its workers)."""
    while True:
        try:
            os.waitpid(-1, 0)
        except ChildProcessError:
            return


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run(method: str, out: Path, args: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one map in a fresh interpreter (its whole process tree)."""
    c0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", CASE, method, str(out), *args],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    _reap_all()
    return wall, _children_cpu() - c0


def arrays(path: Path) -> dict:
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return {k: np.asarray(v.values) for k, v in ds.data_vars.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=40)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    if sys.platform != "linux":
        raise SystemExit("Linux only (the process tree's CPU time needs a child subreaper)")
    if ctypes.CDLL(None, use_errno=True).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        raise SystemExit("prctl(PR_SET_CHILD_SUBREAPER) failed")
    args = [f"--speed=0.05:1.0:{a.n}", f"--pressure=0:12:{a.n}", "--workers", str(a.workers)]
    methods = ["fork", "default", "spawn"]
    best: dict[str, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        outs = {m: Path(tmp) / f"{m}.nc" for m in methods}
        run("default", outs["default"], args)  # the kernel cache warm, the files read once
        for _ in range(a.repeat):
            for m in methods:  # interleaved: the machine's load shifts alike for all
                w, c = run(m, outs[m], args)
                bw, bc = best.get(m, (np.inf, np.inf))
                best[m] = (min(bw, w), min(bc, c))
        ref = arrays(outs["fork"])
        same = {
            m: all(ref[k].tobytes() == v.tobytes() for k, v in arrays(outs[m]).items() if k in ref)
            for m in methods
        }
    load = os.getloadavg()[0]
    print(f"map {a.n} x {a.n}, --workers {a.workers}, best of {a.repeat}, load {load:.1f}")
    fw, fc = best["fork"]
    for m in methods:
        w, c = best[m]
        name = "forkserver (default)" if m == "default" else m
        print(
            f"  {name:21s} wall {w:6.2f} s ({w / fw:4.2f} x fork)   "
            f"CPU {c:6.2f} s ({c / fc:4.2f} x fork)   bitwise identical: {same[m]}"
        )


if __name__ == "__main__":
    main()
