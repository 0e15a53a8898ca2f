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

Usage: ``python benchmarks/bench_robustness.py [--maps 256] [--n 40]``
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import creepgroan as cg
from creepgroan.analysis.maps import MapGrid
from creepgroan.analysis.robustness import Distribution, Scatter, groan_robustness
from creepgroan.solvers.kernels import ensure_compiled

SCATTER = (
    Scatter("friction.mu_difference", Distribution("uniform", (0.0063, 0.0117))),
    Scatter("shaft.damping", Distribution("uniform", (2.0, 2.5))),
)


def _run(model, grid, n, **kw):
    t = time.perf_counter()
    ds = groan_robustness(model, SCATTER, grid, n, seed=1, **kw).to_dataset()
    return time.perf_counter() - t, ds


def _same(a, b) -> bool:
    return all(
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
        f"machine: {platform.machine()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.1f}; python {platform.python_version()}"
    )
    print(f"study: {n * (len(SCATTER) + 2)} sample maps of {args.n} x {args.n} cells")
    t1, ds1 = _run(model, grid, n, workers=1)
    print(f"1 local process        : {t1:8.1f} s  ({t1 / ds1.attrs['sample_maps']:.2f} s/map)")
    t2, ds2 = _run(model, grid, n, workers=2)
    print(f"2 local processes      : {t2:8.1f} s  ratio {t1 / t2:.2f}")
    t3, ds3 = _run(model, grid, n, workers=2, scheduler="local")
    print(f"LocalCluster, 2 workers: {t3:8.1f} s  ratio {t1 / t3:.2f}")
    print(f"bitwise identical: {_same(ds1, ds2) and _same(ds1, ds3)}")


if __name__ == "__main__":
    main()
