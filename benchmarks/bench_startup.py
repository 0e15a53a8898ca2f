"""Benchmark: start-up wall times of the command line and of ``import creepgroan``.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_startup.py``

Each line is the best of ``--runs`` fresh processes (wall clock, warm kernel
cache and warm file cache), beside the bare interpreter (``python -c pass``)
measured the same way in the same run:

* ``import creepgroan`` (target <= 0.5 s);
* ``creepgroan presets``, ``presets show idealized-brake`` and ``--help`` (target
  <= 0.4 s for ``presets``);
* ``creepgroan simulate idealized-brake --speed 0.2 --pressure 9 --duration 2
  --out x.nc`` (target <= 1.2 s), after one untimed run that fills the cache;
* the same simulation with Numba's own loading of cached kernels (the full refresh of its
  compiler before the first load, :mod:`creepgroan._numba` not installed), and with the
  result written by xarray's NetCDF writer (which imports xarray and pandas) instead of
  through h5netcdf directly: the baselines of the two ratios printed last.

The first line also says how many of the package's modules have current bytecode
(``__pycache__``): without it every process compiles the sources it imports (an editable
install where ``PYTHONDONTWRITEBYTECODE`` is set; ``make`` byte-compiles ``src``).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "creepgroan.cli.main"]


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def best_wall(cmd: list[str], runs: int) -> tuple[float, float]:
    """Best wall time and best CPU time (user + system) of ``runs`` fresh processes.

    The CPU time is the figure to compare on a loaded machine: other jobs stretch the wall
    time of a short process far more than the CPU time it needs.
    """
    best = float("inf")
    best_cpu = float("inf")
    for _ in range(runs):
        c0 = _children_cpu()
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, _children_cpu() - c0)
    return best, best_cpu


def bytecode_state() -> tuple[int, int]:
    """(modules with bytecode matching their source, modules) of the creepgroan package,
    found without importing it (the pyc header holds the source's mtime and size)."""
    spec = importlib.util.find_spec("creepgroan")
    root = Path(spec.origin).parent
    sources = sorted(root.rglob("*.py"))
    current = 0
    for source in sources:
        cached = Path(importlib.util.cache_from_source(str(source)))
        try:
            header = cached.read_bytes()[:16]
        except OSError:
            continue
        stat = source.stat()
        stamp = int.from_bytes(header[8:12], "little"), int.from_bytes(header[12:16], "little")
        magic_ok = header[:4] == importlib.util.MAGIC_NUMBER
        if magic_ok and stamp == (int(stat.st_mtime) & 0xFFFFFFFF, stat.st_size & 0xFFFFFFFF):
            current += 1
    return current, len(sources)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    current, modules = bytecode_state()
    print(
        f"creepgroan start-up, best of {args.runs} fresh processes (wall); "
        f"{os.cpu_count()} CPUs, load average at start {load:.1f}; "
        f"bytecode current for {current} of {modules} modules"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "x.nc")
        sim = [*CLI, "simulate", "idealized-brake", "--speed", "0.2", "--pressure", "9"]
        sim += ["--duration", "2", "--out", out]
        subprocess.run(sim, check=True, stdout=subprocess.DEVNULL)  # fill the kernel cache
        rows = [
            ("python -c pass", [sys.executable, "-c", "pass"], None),
            ("import creepgroan", [sys.executable, "-c", "import creepgroan"], 0.5),
            ("creepgroan presets", [*CLI, "presets"], 0.4),
            ("creepgroan presets show", [*CLI, "presets", "show", "idealized-brake"], None),
            ("creepgroan --help", [*CLI, "--help"], None),
            ("simulate --duration 2 --out x.nc", sim, 1.2),
        ]
        run_main = "from creepgroan.cli.main import main; sys.exit(main(sys.argv[1:]))"
        plain = "import creepgroan._numba as n, sys; n.install = lambda: None; " + run_main
        rows.append(
            ("simulate, Numba's own cache load", [sys.executable, "-c", plain, *sim[3:]], None)
        )
        through = (
            "import creepgroan.io.netcdf as nc, sys; nc._h5netcdf_writable = lambda ds: False; "
        )
        rows.append(
            (
                "simulate, xarray's NetCDF writer",
                [sys.executable, "-c", through + run_main, *sim[3:]],
                None,
            )
        )
        times = {}
        for label, cmd, target in rows:
            wall, cpu = best_wall(cmd, args.runs)
            times[label] = wall, cpu
            verdict = "" if target is None else f"  (target <= {target:g} s: "
            if target is not None:
                verdict += "met)" if wall <= target else "NOT met)"
            print(f"  {label:34s} {wall:6.3f} s  (CPU {cpu:6.3f} s){verdict}")
        wall, cpu = times[rows[5][0]]
        for label, *_ in rows[6:]:
            wall0, cpu0 = times[label]
            base = label.removeprefix("simulate, ")
            print(f"  simulate / {base}: wall {wall / wall0:.2f}, CPU {cpu / cpu0:.2f}")


if __name__ == "__main__":
    main()
