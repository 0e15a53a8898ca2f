"""``creepgroan warmup``: compile every solver kernel now, one process per kernel group.

Registered in ``creepgroan.cli.main.COMMANDS`` as ``"warmup": "creepgroan.cli.warmup"``.
"""

from __future__ import annotations

import argparse
import time

from creepgroan.cli._common import number


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "warmup",
        help="compile the solver kernels once (they are cached for every later run)",
        description=(
            "Compile every solver kernel (Radau IIA, Rodas, the cycle search of the maps, "
            "the switch method) into the kernel cache, one process per kernel group on all "
            "cores. Later commands then start at once. Nothing is compiled when the cache "
            "is warm; the cache is NUMBA_CACHE_DIR if set, else the user's cache directory."
        ),
    )
    p.add_argument("--jobs", metavar="K", help="processes at a time (all cores)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.solvers.kernels import cache_dir, warm_all

    jobs = None if args.jobs is None else int(number("--jobs", args.jobs, positive=True))
    t0 = time.perf_counter()
    measured = warm_all(jobs)
    wall = time.perf_counter() - t0
    if measured:
        print(f"compiled {', '.join(measured)} in {wall:.1f} s; cache: {cache_dir()}")
    else:
        print(f"solver kernels already compiled ({wall:.1f} s to check); cache: {cache_dir()}")
    return 0
