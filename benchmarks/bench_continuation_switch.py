"""Cost of a branch of stick-slip orbits of a Coulomb preset, cold and warm, against simulation.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_continuation_switch.py``
(``--models one-dof,two-dof``).

For each model at 0.2 rad/s it prints, in the same process:

1. the first call of ``continuation`` along the pressure (cold: includes loading the switch
   method's kernels, compiled if the cache is empty) and the second one (warm), wall and
   CPU seconds, and the number of orbits;
2. the baseline measured in the same run: one stick-slip cycle search from stick
   (``find_stick_slip_cycle``, the switch method's simulation, what each cell of the grid
   map costs) at 3 bar, and the ratio branch / cycle search.
"""

from __future__ import annotations

import argparse
import time

import creepgroan as cg
from creepgroan.analysis.continuation import continuation
from creepgroan.analysis.limit_cycle import find_stick_slip_cycle

CASES = {
    "one-dof": ("idealized-brake-coulomb", ["model.type=one-dof"], 0.2, (0.5, 9.0), 3.0),
    "two-dof": ("idealized-brake-coulomb", [], 0.2, (0.5, 9.0), 3.0),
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

        def cycle(m=model, s=speed, p=p_cycle):
            return find_stick_slip_cycle(m, speed=s, pressure=p)

        branch, w_cold, c_cold = _timed(run)
        _, w_warm, c_warm = _timed(run)
        _timed(cycle)
        _, w_cyc, c_cyc = _timed(cycle)
        print(
            f"{name}: {branch.parameter.size} orbits, fold {branch.first('fold'):.5g} bar; "
            f"cold {w_cold:.2f} s wall ({c_cold:.2f} s CPU), warm {w_warm:.2f} s wall "
            f"({c_warm:.2f} s CPU); one cycle search {w_cyc:.3f} s wall ({c_cyc:.3f} s CPU); "
            f"branch / cycle search = {c_warm / max(c_cyc, 1e-9):.1f} (CPU)"
        )


if __name__ == "__main__":
    main()
