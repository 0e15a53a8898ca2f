"""The explorer's map recomputation: one process against a pool of all cores.

Prints the wall time of the refined map after a parameter change (kernels warm, the pool
already started by a first map) with ``workers=1`` and ``workers=os.cpu_count()``, measured
the same way in the same run, and their ratio. On a machine shared with other work the
ratio tells little; run it on an idle one.
"""

from __future__ import annotations

import os
import time

from creepgroan.explorer import Explorer


def recompute(workers: int, fine: int) -> float:
    ex = Explorer("idealized-brake", coarse=4, fine=fine, workers=workers)
    try:
        ex.start_map()
        ex.wait()  # starts the pool, loads the kernels
        t0 = time.perf_counter()
        ex.apply({"damping": "2.5"})
        state = ex.wait()
        assert state.stage == "done", state.error
        return time.perf_counter() - t0
    finally:
        ex.close()


def main() -> None:
    cores = os.cpu_count() or 1
    serial = recompute(1, 24)
    pooled = recompute(cores, 24)
    print(f"recompute 4x4 + 24x24 map: workers=1 {serial:.2f} s, workers={cores} {pooled:.2f} s")
    print(f"speed-up {serial / pooled:.2f} on {cores} cores (load {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
