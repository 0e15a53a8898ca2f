"""Cost of a branch of periodic orbits, cold and warm, against baselines in the same run.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_continuation.py``
(``--models one-dof,two-dof,real``, the default, since the target below is meant for the real brake;
``--repeat N``).

For each model at its thesis operating speed it prints, in the same process:

1. the first call of ``continuation`` along the pressure (cold: includes the kernel's
   compile if the cache is empty) and the best of ``--repeat`` further calls (warm),
   wall and CPU seconds, the number of orbits, of flows over one period and their mean
   mesh intervals, and the largest ``|mu_trivial - 1|`` (the monodromy's accuracy);
2. the baselines measured in the same run: the same branch with the plain mesh policy
   of before (``rtol = 1e-8``, no grading, no variational error estimate, every orbit
   re-solved until its mesh meets ``rtol``), and one stick-slip cycle search from stick
   (``find_stick_slip_cycle``) at the same speed, twice: with the map's settings (what
   each cell of the grid map costs; its returns converge to ``1e-4`` of the states'
   scales) and with the branch's accuracy (integrator ``rtol = 1e-6``, returns to
   ``1e-6``), with the ratios per orbit of the branch.

Target: a branch at fixed pressure in under 10 s warm.
"""

from __future__ import annotations

import argparse
import math
import time

import creepgroan as cg
import creepgroan.analysis.continuation.driver as driver
import creepgroan.analysis.continuation.orbit as orbit
from creepgroan.analysis.continuation import ContinuationSettings, continuation
from creepgroan.analysis.limit_cycle import CycleSettings, find_stick_slip_cycle

#: The cycle search held to the branch's accuracy: the integrator's local tolerance of
#: the branch's mesh, the returns converged to the same fraction of the states' scales.
_SAME_ACCURACY = CycleSettings(rtol=1e-6, tol=1e-6)

CASES = {
    "one-dof": ("idealized-brake", ["model.type=one-dof"], 0.2, (1.0, 4.0), 3.5),
    "two-dof": ("idealized-brake", [], 0.2, (1.0, 4.0), 3.5),
    "real": ("real-brake", [], 0.31, (0.5, 5.0), 3.0),
}


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _best(fn, repeat: int):
    runs = [_timed(fn) for _ in range(repeat)]
    return min(runs, key=lambda r: r[2])


class _PlainMesh:
    """The mesh policy without grading, variational estimate or slack (the baseline).

    The shooting equations pass their own variational tolerance to the flow (steered by
    the trivial multiplier between ``SENS_TOL_MIN`` and ``SENS_TOL_MAX``): it is held
    at infinity, so that the variational estimate weighs nothing.
    """

    def __enter__(self):
        self.saved = (
            orbit.GRADING, driver.MESH_SLACK, driver.SENS_TOL_MIN, driver.SENS_TOL_MAX,
            driver.Shooter.periodicity,
        )  # fmt: skip
        orbit.GRADING, driver.MESH_SLACK = math.inf, 1.0
        driver.SENS_TOL_MIN = driver.SENS_TOL_MAX = math.inf
        real = self.saved[-1]

        def periodicity(sh, *a, **k):
            sh.sens_tol = math.inf
            return real(sh, *a, **k)

        driver.Shooter.periodicity = periodicity

    def __exit__(self, *exc):
        (orbit.GRADING, driver.MESH_SLACK, driver.SENS_TOL_MIN, driver.SENS_TOL_MAX,
         driver.Shooter.periodicity) = self.saved  # fmt: skip


def _flows(fn):
    """``fn()``, the flows over one period it took and their mean mesh intervals."""
    count = [0, 0]
    real = driver.Shooter.periodicity

    def counting(self, x, tau=None):
        count[0] += 1
        count[1] += (self.tau if tau is None else tau).size - 1
        return real(self, x, tau)

    driver.Shooter.periodicity = counting
    try:
        out = fn()
    finally:
        driver.Shooter.periodicity = real
    return out, (count[0], count[1] / max(count[0], 1))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", default="one-dof,two-dof,real")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    for name in args.models.split(","):
        preset, sets, speed, (lo, hi), p_cycle = CASES[name]
        model = cg.load_preset(preset, sets)

        def run(model=model, speed=speed, lo=lo, hi=hi, settings=None):
            return continuation(model, "pressure", lo, hi, speed=speed, settings=settings)

        def run_plain(run=run):
            return run(settings=ContinuationSettings(rtol=1e-8))

        (branch, _), w_cold, c_cold = _timed(lambda run=run: _flows(run))
        (branch, flows), w_warm, c_warm = _best(lambda run=run: _flows(run), args.repeat)
        with _PlainMesh():
            (plain, flows_p), _, c_plain = _best(lambda: _flows(run_plain), args.repeat)
        orbits = branch.parameter.size - 1
        cycles = []
        for label, st in (("map settings", None), ("branch accuracy", _SAME_ACCURACY)):
            cycle = lambda m=model, s=speed, p=p_cycle, st=st: find_stick_slip_cycle(  # noqa: E731
                m, speed=s, pressure=p, settings=st
            )
            _timed(cycle)
            _, w_cyc, c_cyc = _best(cycle, args.repeat)
            cycles.append(
                f"  cycle search ({label}) {w_cyc * 1e3:.1f} ms wall ({c_cyc * 1e3:.1f} ms "
                f"CPU): one orbit of the branch = {c_warm / orbits / max(c_cyc, 1e-9):.2f} "
                "cycle searches (CPU)"
            )
        verdict = "PASS" if w_warm < 10.0 else "FAIL"
        print(
            f"{name}: {orbits + 1} orbits, {flows[0]} flows of {flows[1]:.0f} intervals, "
            f"max |mu_trivial - 1| {branch.trivial_error.max():.1e}, fold "
            f"{branch.first('fold'):.6g} bar, grazing {branch.first('grazing'):.6g} bar; cold "
            f"{w_cold:.2f} s wall ({c_cold:.2f} s CPU), warm {w_warm:.2f} s wall "
            f"({c_warm:.2f} s CPU) [{verdict}: < 10 s warm]\n"
            f"  plain mesh policy: {flows_p[0]} flows of {flows_p[1]:.0f} intervals, "
            f"{c_plain:.2f} s CPU, max |mu_trivial - 1| {plain.trivial_error.max():.1e}, fold "
            f"{plain.first('fold'):.6g} bar: {c_plain / max(c_warm, 1e-9):.2f}x the CPU of "
            "the branch\n" + "\n".join(cycles),
            flush=True,
        )


if __name__ == "__main__":
    main()
