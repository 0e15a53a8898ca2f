"""Cost of a branch of periodic orbits, cold and warm, against a simulation baseline.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_continuation.py``
(``--models one-dof,two-dof,real``).

For each model at its thesis operating speed it prints, in the same process:

1. the first call of ``continuation`` along the pressure (cold: includes the kernel's
   compile if the cache is empty) and the second one (warm), wall and CPU seconds, and
   the number of orbits;
2. the baseline measured in the same run: one stick-slip cycle search from stick
   (``find_stick_slip_cycle``, what each cell of the grid map costs) at the same speed,
   and the ratio branch / cycle search: how many grid cells one branch costs.

Target of the issue: a branch at fixed pressure in under 10 s warm.
"""

from __future__ import annotations

import argparse
import time

import creepgroan as cg
from creepgroan.analysis.continuation import continuation
from creepgroan.analysis.limit_cycle import find_stick_slip_cycle

CASES = {
    "one-dof": ("idealized-brake", ["model.type=one-dof"], 0.2, (1.0, 4.0), 3.5),
    "two-dof": ("idealized-brake", [], 0.2, (1.0, 4.0), 3.5),
    "real": ("real-brake", [], 0.31, (0.5, 5.0), 3.0),
}


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", default="one-dof,two-dof")
    args = ap.parse_args()
    for name in args.models.split(","):
        preset, sets, speed, (lo, hi), p_cycle = CASES[name]
        model = cg.load_preset(preset, sets)

        def run(model=model, speed=speed, lo=lo, hi=hi):
            return continuation(model, "pressure", lo, hi, speed=speed)

        branch, w_cold, c_cold = _timed(run)
        _, w_warm, c_warm = _timed(run)
        _timed(lambda m=model, s=speed, p=p_cycle: find_stick_slip_cycle(m, speed=s, pressure=p))
        _, w_cyc, c_cyc = _timed(
            lambda m=model, s=speed, p=p_cycle: find_stick_slip_cycle(m, speed=s, pressure=p)
        )
        verdict = "PASS" if w_warm < 10.0 else "FAIL"
        print(
            f"{name}: {branch.parameter.size} orbits; cold {w_cold:.2f} s wall "
            f"({c_cold:.2f} s CPU), warm {w_warm:.2f} s wall ({c_warm:.2f} s CPU) [{verdict}: "
            f"< 10 s warm]; cycle search {w_cyc:.3f} s wall ({c_cyc:.3f} s CPU): "
            f"branch = {c_warm / max(c_cyc, 1e-9):.0f} cycle searches (CPU)"
        )


if __name__ == "__main__":
    main()
