"""Benchmark: scaling of the robustness study over workers.

The same study three ways, each timed end to end (warm kernel cache; the first, serial
run is the baseline of the ratios):

* one local process (``workers=1``);
* two local worker processes (``workers=2``);
* a Dask LocalCluster of two worker processes (``scheduler="local"``, ``workers=2``:
  the cluster's start and close are included in its time).

The study: the idealized brake, ``--maps`` sample maps (256 by default) of an
``--n`` x ``--n`` grid (40 x 40) over 0.05-1 rad/s and 0.5-12 bar, with the thesis'
ranges of two parameters (mu_static - mu_dynamic +-30 %, shaft damping 2 to 2.5 N m s):
Saltelli's design with d = 2 computes ``n (d + 2)`` maps, so ``n = maps / 4``. The three
results are checked to be bitwise identical (the result does not depend on the scheduling).

Besides the wall time each line gives the CPU seconds of this process and its worker
processes together, per sample map: a number that other work on the machine hardly
changes (the wall time on a busy machine does), and the load average before and after.

Usage: ``python benchmarks/bench_robustness.py [--maps 256] [--n 40]``
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time

import numpy as np

import creepgroan as cg
from creepgroan.analysis.maps import MapGrid
from creepgroan.analysis.robustness import Distribution, Scatter, groan_robustness
from creepgroan.solvers.kernels import ensure_compiled

SCATTER = (
    Scatter("friction.mu_difference", Distribution("uniform", (0.0063, 0.0117)), units="1"),
    Scatter("shaft.damping", Distribution("uniform", (2.0, 2.5)), units="N*m*s"),
)


def _cpu() -> float:
    """CPU seconds of this process and of its finished child processes."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def _run(model, grid, n, **kw):
    load, c, t = _load(), _cpu(), time.perf_counter()
    ds = groan_robustness(model, SCATTER, grid, n, seed=1, **kw).to_dataset()
    return time.perf_counter() - t, _cpu() - c, load, ds


def _same(a, b) -> bool:
    return list(a.data_vars) == list(b.data_vars) and all(
        np.asarray(a[k].values).tobytes() == np.asarray(b[k].values).tobytes() for k in a.data_vars
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", type=int, default=256, help="sample maps (a multiple of 4)")
    ap.add_argument("--n", type=int, default=40, help="grid points per axis")
    args = ap.parse_args()
    n = max(2, args.maps // (len(SCATTER) + 2))
    model = cg.load_preset("idealized-brake")
    grid = MapGrid.linspace((0.05, 1.0, args.n), (0.5, 12.0, args.n), "pressure")
    ensure_compiled(("cycles",))
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, load average (1/5/15 min) "
        f"{_load()}; python {platform.python_version()}"
    )
    maps = n * (len(SCATTER) + 2)
    print(f"study: {maps} sample maps of {args.n} x {args.n} cells")
    start = time.perf_counter()
    results, baseline = [], None
    for label, kw in (
        ("1 local process        ", {"workers": 1}),
        ("2 local processes      ", {"workers": 2}),
        ("LocalCluster, 2 workers", {"workers": 2, "scheduler": "local"}),
    ):
        wall, cpu, load, ds = _run(model, grid, n, **kw)
        results.append(ds)
        baseline = baseline or wall
        ratio = "baseline  " if len(results) == 1 else f"ratio {baseline / wall:4.2f}"
        print(
            f"{label}: {wall:8.1f} s  {ratio}  ({wall / maps:.2f} s/map; CPU {cpu / maps:.2f} "
            f"s/map; load average before {load})",
            flush=True,
        )
    same = _same(results[0], results[1]) and _same(results[0], results[2])
    print(f"bitwise identical: {same}")
    print(f"total {time.perf_counter() - start:.0f} s; load average after {_load()}")


if __name__ == "__main__":
    main()
