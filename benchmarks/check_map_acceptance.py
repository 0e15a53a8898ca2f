"""Acceptance checks of the map at full size (a script: minutes, not a unit test).

1. Fast equals exhaustive on a 60 x 60 idealized-brake map: the exhaustive run uses tight
   tolerances (rtol 1e-8, Poincare tol 1e-5) and the cycle search at every cell; prints the
   share of agreeing cells and whether every disagreeing cell touches a boundary.
2. Resume: a 60 x 60 map is killed (SIGKILL) about halfway through its tiles, resumed, and
   compared with an uninterrupted run, array by array.
3. Dask: the same map on a LocalCluster (loopback) equals the local one.

Usage: ``python benchmarks/check_map_acceptance.py [--n 60] [--skip-dask]``
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import creepgroan as cg
from creepgroan.analysis.limit_cycle import CycleSettings
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map


def touches_boundary(region: np.ndarray, i: int, j: int) -> bool:
    r = region[i, j]
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        a, b = i + di, j + dj
        if 0 <= a < region.shape[0] and 0 <= b < region.shape[1] and region[a, b] != r:
            return True
    return False


def check_fast_vs_exhaustive(model, n: int) -> None:
    grid = MapGrid.linspace((0.05, 1.0, n), (0.0, 12.0, n), "pressure")
    t = time.perf_counter()
    fast = creep_groan_map(model, grid, MapOptions())
    t_fast = time.perf_counter() - t
    tight = MapOptions(exhaustive=True, cycle=CycleSettings(rtol=1e-8, tol=1e-5))
    t = time.perf_counter()
    full = creep_groan_map(model, grid, tight)
    t_full = time.perf_counter() - t
    agree = fast.region.values == full.region.values
    bad = list(zip(*np.nonzero(~agree), strict=True))
    on_boundary = all(touches_boundary(full.region.values, i, j) for i, j in bad)
    print(
        f"fast vs exhaustive ({n}x{n}): {agree.mean():.2%} of cells agree "
        f"({len(bad)} differ, all on a boundary: {on_boundary}); "
        f"fast {t_fast:.1f} s ({int(fast.cycle_computed.sum())} cycle searches), "
        f"exhaustive {t_full:.1f} s ({int(full.cycle_computed.sum())})"
    )


def check_resume(n: int) -> None:
    grid = ["--speed", f"0.05:1.0:{n}", "--pressure", f"0:12:{n}"]
    with tempfile.TemporaryDirectory() as tmp:
        ref = Path(tmp) / "ref.nc"
        out = Path(tmp) / "map.nc"
        cmd = [sys.executable, "-m", "creepgroan.cli.main", "map", "idealized-brake", *grid]
        subprocess.run([*cmd, "--out", str(ref)], check=True, capture_output=True)
        tiles = Path(f"{out}.tiles")
        total = -(-n // 4)
        with subprocess.Popen(
            [*cmd, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        ) as proc:
            while proc.poll() is None:
                if tiles.is_dir() and len(list(tiles.glob("tile-*.npz"))) >= total // 2:
                    break
                time.sleep(0.01)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        done = len(list(tiles.glob("tile-*.npz")))
        half_written = out.exists()
        subprocess.run([*cmd, "--out", str(out), "--resume"], check=True, capture_output=True)
        a, b = cg.read_netcdf(ref), cg.read_netcdf(out)
        same = all(
            np.array_equal(a[k].values, b[k].values, equal_nan=a[k].dtype.kind == "f")
            for k in a.data_vars
        )
        print(
            f"resume ({n}x{n}): killed with {done}/{total} tiles done "
            f"(output present after kill: {half_written}); resumed map identical: {same}"
        )


def check_dask(model, n: int) -> None:
    from distributed import LocalCluster

    grid = MapGrid.linspace((0.05, 1.0, n), (0.0, 12.0, n), "pressure")
    local = creep_groan_map(model, grid)
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1") as cluster:
        remote = creep_groan_map(model, grid, scheduler=cluster.scheduler_address)
    same = all(
        np.array_equal(local[k].values, remote[k].values, equal_nan=local[k].dtype.kind == "f")
        for k in local.data_vars
    )
    print(f"dask ({n}x{n}) equals local: {same}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=60)
    ap.add_argument("--skip-dask", action="store_true")
    args = ap.parse_args()
    model = cg.load_preset("idealized-brake")
    check_fast_vs_exhaustive(model, args.n)
    check_resume(args.n)
    if not args.skip_dask:
        check_dask(model, args.n)


if __name__ == "__main__":
    main()
