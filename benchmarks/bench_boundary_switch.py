"""Cost of the I/II boundary curve of a set-valued law against bisected simulations.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_boundary_switch.py``

For each model it prints, in the same process: the I/II curve by continuation over
``K`` speeds (``boundary_curve``, passing each speed exactly), first call and warm, wall
and CPU seconds; the baseline: the stick-start boundary bisected by cycle searches at
the same ``K`` speeds (``cycle_boundary`` to 1e-3, what a map line refines), and the
ratio curve / bisections (CPU). The two boundaries differ for two-dof Coulomb models
(existence vs onset from stick, docs/continuation.md); the cost comparison stands.
"""

from __future__ import annotations

import time

import numpy as np

import creepgroan as cg
from creepgroan.analysis.continuation import boundary_curve
from creepgroan.analysis.limit_cycle import cycle_boundary

CASES = {
    "coulomb two-dof": ("idealized-brake-coulomb", [], (0.1, 0.5), (0.25, 9.0)),
    "stribeck one-dof": (
        "idealized-brake",
        ["model.friction=stribeck", "model.type=one-dof"],
        (0.1, 0.5),
        (0.5, 12.0),
    ),
}
K = 6


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    for name, (preset, sets, (a, b), span) in CASES.items():
        model = cg.load_preset(preset, sets)
        speeds = np.linspace(a, b, K)

        def curve(model=model, speeds=speeds, span=span):
            return boundary_curve(model, "I/II", speeds[0], speeds[-1], points=K,
                                  load_range=span, stations=speeds[1:-1])  # fmt: skip

        c, w_cold, c_cold = _timed(curve)
        _, w_warm, c_warm = _timed(curve)
        loads = np.interp(speeds, c.speed, c.load)

        def bisections(model=model, speeds=speeds, loads=loads, span=span):
            return [
                cycle_boundary(model, (0.9 * p, span[1]), speed=float(w), rel_tol=1e-3)
                for w, p in zip(speeds, loads, strict=True)
            ]

        _, w_bis, c_bis = _timed(bisections)
        print(
            f"{name}: curve over {K} speeds cold {w_cold:.2f} s wall ({c_cold:.2f} s CPU), "
            f"warm {w_warm:.2f} s wall ({c_warm:.2f} s CPU); {K} bisections from stick "
            f"{w_bis:.2f} s wall ({c_bis:.2f} s CPU); curve / bisections = "
            f"{c_warm / max(c_bis, 1e-9):.2f} (CPU)"
        )


if __name__ == "__main__":
    main()
