"""The I/II boundary of the two-dof Coulomb presets three ways (a script, not a unit test).

1. continuation: the end (grazing fold) of the stick-slip branch, continued over the
   speed (``boundary_curve``);
2. existence by plain simulations *started on the cycle*: the switch method from the
   break-away state of the fold orbit, at each load of a bisection; stick-slip that
   persists for ``--periods`` periods counts as existing;
3. the map's definition: the cycle search *from the stick start* bisected
   (``cycle_boundary``, what ``creepgroan map`` refines).

Prints the three at each speed. Usage:
``python benchmarks/check_switch_boundaries.py [--periods 300]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from creepgroan.analysis.continuation import boundary_curve
from creepgroan.analysis.continuation.driver import ContinuationSettings
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.switch_boundary import start_point
from creepgroan.analysis.continuation.switch_family import continue_stick_slip, switch_system
from creepgroan.analysis.limit_cycle import cycle_boundary
from creepgroan.io.presets import resolve_model
from creepgroan.solvers.switch import STICK, solve_switch

CASES = (
    ("idealized-brake-coulomb", "pressure", (0.2, 0.3), (0.5, 9.0)),
    ("table-3.1-coulomb", "normal_force", (0.01, 0.02), (0.5, 50.0)),
)


def persists(model, kind, speed, load, x0, period, periods) -> bool:
    """Stick-slip still present in the last tenth of a run from ``x0`` (in stick)."""
    force = float(model.pressure_to_force(load)) if kind == "pressure" else float(load)
    t_end = periods * period
    res = solve_switch(model.structure.mechanics(), model.friction, speed, force, x0, True,
                       0.0, t_end, [t_end], rtol=1e-9)  # fmt: skip
    late = [e for e in res.events if e.kind == STICK and e.time > 0.9 * t_end]
    return bool(late)


def bisect(persist, lo, hi, rel=1e-3) -> float:
    """The least load at which ``persist`` holds, bisected in ``[lo, hi]`` (NaN if the ends
    do not differ)."""
    if persist(lo) or not persist(hi):
        return float("nan")
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        if persist(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def check_speed(model, kind, w, fold, span, periods) -> tuple[float, float, float]:
    """The existence boundary at speed ``w`` by simulations started on each load's cycle
    and from the fold orbit's state, and the stick-start boundary."""
    plane, _, x, _ = start_point(model, kind, w, span, ContinuationSettings())
    u, _, _ = plane.unpack(x)
    n = plane.n
    x_fold, period = u[:n], float(u[n] + u[n + 1])
    # the branch above the fold, for starts on each load's own cycle
    fam = Family.of(model, kind, speed=w, set_valued=True)
    branch, _, _ = continue_stick_slip(fam, fold, 3.0 * fold)
    lowest = min(q.orbit.parameter for q in branch)
    orbits: dict = {}

    def on_own_cycle(p):
        x0 = x_fold if p < lowest else _orbit_state(fam, p, branch, orbits)
        return persists(model, kind, w, p, x0, period, periods)

    own = bisect(on_own_cycle, 0.98 * fold, 1.05 * fold)
    fixed = bisect(
        lambda p: persists(model, kind, w, p, x_fold, period, periods), 0.98 * fold, 1.3 * fold
    )
    stick = cycle_boundary(model, (0.9 * fold, 0.999 * span[1]), speed=w, rel_tol=1e-3)
    return own, fixed, stick


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--periods", type=int, default=300)
    args = ap.parse_args()
    for name, kind, speeds, span in CASES:
        model = resolve_model(name)
        t0 = time.process_time()
        curve = boundary_curve(model, "I/II", speeds[0], speeds[1], points=2, load_range=span)
        print(f"{name}: continuation {time.process_time() - t0:.2f} s CPU")
        for w in speeds:
            fold = float(np.interp(w, curve.speed, curve.load))
            own, fixed, stick = check_speed(model, kind, w, fold, span, args.periods)
            print(
                f"  speed {w:g} rad/s: continuation {fold:.5g}; simulations started on each "
                f"load's cycle {own:.5g}, from the fold orbit's state {fixed:.5g}, from stick "
                f"{stick:.5g} {curve.unit}",
                flush=True,
            )


def _orbit_state(fam, p, branch, cache):
    """The break-away state of the stick-slip orbit at load ``p`` (shooting from the
    branch's nearest orbit)."""
    if p not in cache:
        sysm = switch_system(fam, p)
        o = min(branch, key=lambda q: abs(q.orbit.parameter - p)).orbit
        u = np.concatenate([o.state, [o.slip_time, o.stick_time]])
        for _ in range(20):
            g, jac, _ = sysm.residual(u)
            du = np.linalg.solve(jac, -g)
            u = u + du
            if np.max(np.abs(du) / (np.abs(u) + 1e-12)) < 1e-12:
                break
        cache[p] = u[: sysm.n]
    return cache[p]


if __name__ == "__main__":
    main()
