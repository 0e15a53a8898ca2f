"""Which global method finds the bristle parameters of a 1-DOF record (docs/identification.md).

Record: ``idealized-brake`` reduced to one degree of freedom (``model.type=one-dof``) at
0.2 rad/s, 9 bar, 0.15 s from the stick state, 1 % noise of each channel's peak-to-peak
(seed 1). Every method runs with every seed, then the least-squares polish; printed per run:
W after the global search and after the polish, the error of each parameter against the
truth (Table 4.3) and which parameters the uncertainty flags as weakly determined.

    python benchmarks/compare_identify_methods.py [--methods ga,ga-100,de,cma] [--seeds 0,1,2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import creepgroan as cg
from creepgroan.identify.bristle import METHODS, identify_bristle

TRUTH = np.array([0.325, 0.009, 0.025, 3.97e8, 3.84e5])
NAMES = ("mu_d", "mu_s-mu_d", "v_s", "sigma0", "sigma1")


def record():
    model = cg.resolve_model("idealized-brake", ["model.type=one-dof"]).at(speed=0.2, pressure=9.0)
    noisy = cg.simulate(model, 0.15).copy(deep=True)
    rng = np.random.default_rng(1)
    for name in ("torsion_angle", "torsion_rate"):
        v = noisy[name].values
        noisy[name].values = v + rng.normal(0.0, 0.01 * np.ptp(v), v.size)
    return model, noisy


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="ga,ga-100,de,cma")
    parser.add_argument("--seeds", default="0,1,2,3,4,5")
    args = parser.parse_args()
    model, noisy = record()
    print(
        f"{'method':<8}{'seed':>5}{'W global':>10}{'W':>8}  errors [%] ({', '.join(NAMES)})  weak"
    )
    for name in args.methods.split(","):
        for seed in (int(s) for s in args.seeds.split(",")):
            t0 = time.perf_counter()
            res = identify_bristle(noisy, model, method=METHODS[name](), seed=seed)
            err = 100 * (res.x - TRUTH) / TRUTH
            weak = [e.symbol for e in res.estimates if e.weakly_determined]
            print(
                f"{name:<8}{seed:>5}{res.objective_global:>10.4f}{res.objective:>8.4f}  "
                + " ".join(f"{e:+7.1f}" for e in err)
                + f"  {', '.join(weak) or '-'}  ({res.n_evaluations} sims, "
                f"{time.perf_counter() - t0:.0f} s)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
