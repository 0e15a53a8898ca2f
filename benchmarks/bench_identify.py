"""Acceptance benchmark of the bristle identification (thesis 4.2) and the friction observer (4.3).

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_identify.py``
(options: ``--methods de,cma,ga``, ``--workers 1,2``, ``--noise-seeds 1``).

The synthetic measurement: the ``idealized-brake`` preset (Tables 4.1 + 4.3) at
0.2 rad/s and 9 bar, simulated for 0.5 s at 20 kHz from the stick state
(10 001 samples), with seeded Gaussian noise of 1 % of each channel's
peak-to-peak on the torsion angle and rate. For each method and number of
worker processes, in the same run, it prints

1. the wall time of ``identify_bristle`` (global search + polish +
   uncertainty), and the speed ratio of each worker count against one worker;
2. each identified parameter's relative error against Table 4.3, its 95 %
   half-width and weak flag, and PASS/FAIL against the acceptance: ``mu_d``
   within 1 %, ``mu_s - mu_d`` within 5 %, ``v_s`` within 15 %, ``sigma0`` and
   ``sigma1`` within 30 % or marked weakly determined; the whole run within 120 s;

then the map of creep groan (``--map N``: N x N points over 0.05..1 rad/s and
0..12 bar, regions I/II/III/4) of the identified model file (written and read
back) against the map of the true parameters: the share of equal cells (target
>= 95 %); and, last, the observer on the same record: the RMS error of the
observed friction force over the slip phases after convergence (target < 2 %)
and the agreement of its stick/slip segmentation with the simulated one (same
tolerance, 10 % of ``r Omega0``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import creepgroan as cg
from creepgroan.identify.bristle import identify_bristle
from creepgroan.identify.observer import observe

TRUTH = {
    "mu_dynamic": 0.325,
    "mu_difference": 0.009,
    "stribeck_velocity": 0.025,
    "bristle_stiffness": 3.97e8,
    "bristle_damping": 3.84e5,
}
LIMIT = {
    "mu_dynamic": 0.01,
    "mu_difference": 0.05,
    "stribeck_velocity": 0.15,
    "bristle_stiffness": 0.30,
    "bristle_damping": 0.30,
}
WEAK_ALLOWED = {"bristle_stiffness", "bristle_damping"}
TIME_LIMIT_S = 120.0


def synthetic_record(noise_seed: int):
    model = cg.load_preset("idealized-brake").at(speed=0.2, pressure=9.0)
    clean = cg.simulate(model, 0.5, initial="stick", sample_rate=20_000.0, stick_tolerance=0.1)
    noisy = clean.copy(deep=True)
    rng = np.random.default_rng(noise_seed)
    for name in ("torsion_angle", "torsion_rate"):
        v = noisy[name].values
        noisy[name].values = v + rng.normal(0.0, 0.01 * np.ptp(v), v.size)
    return model, clean, noisy


def check(result, elapsed: float) -> tuple[bool, list[str]]:
    ok = elapsed <= TIME_LIMIT_S
    lines = []
    for e in result.estimates:
        err = abs(e.value - TRUTH[e.name]) / TRUTH[e.name]
        good = err <= LIMIT[e.name] or (e.name in WEAK_ALLOWED and e.weakly_determined)
        ok &= good
        flag = " weak" if e.weakly_determined else ""
        lines.append(
            f"    {e.symbol:<12} {e.value:11.5g}  error {100 * err:6.2f}% (limit "
            f"{100 * LIMIT[e.name]:.0f}%)  95% +-{100 * e.relative_halfwidth:.3g}%{flag}  "
            f"{'ok' if good else 'FAIL'}"
        )
    return bool(ok), lines


def compare_maps(model, result, n: int, workers: int) -> bool:
    from creepgroan.analysis.maps import MapGrid, creep_groan_map

    identified = cg.loads_model(cg.dump_model(result.to_model()), "identified")
    grid = MapGrid.linspace((0.05, 1.0, n), (0.0, 12.0, n), "pressure")
    t0 = time.perf_counter()
    true_map = creep_groan_map(model, grid, workers=workers)["region"].values
    ident_map = creep_groan_map(identified, grid, workers=workers)["region"].values
    share = float(np.mean(true_map == ident_map))
    ok = share >= 0.95
    print(
        f"  map {n}x{n} of the identified model file against the true one: {100 * share:.1f}% "
        f"of cells equal (limit 95%), {time.perf_counter() - t0:.1f} s  {'PASS' if ok else 'FAIL'}"
    )
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="de", help="comma-separated: de, cma, ga")
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--noise-seeds", default="1", help="comma-separated noise seeds")
    parser.add_argument("--seed", type=int, default=0, help="seed of the global method")
    parser.add_argument("--map", type=int, default=24, help="map points per axis (0: no map)")
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    workers = [int(w) for w in args.workers.split(",")]
    seeds = [int(s) for s in args.noise_seeds.split(",")]
    all_ok = True
    for noise_seed in seeds:
        model, clean, noisy = synthetic_record(noise_seed)
        print(
            f"record: idealized-brake, 0.2 rad/s, 9 bar, {noisy.sizes['time']} samples at "
            f"20 kHz, 1% noise (seed {noise_seed})"
        )
        for method in methods:
            times = {}
            for k in workers:
                t0 = time.perf_counter()
                res = identify_bristle(
                    noisy, model, method=method, seed=args.seed, workers=k, progress=True
                )
                elapsed = time.perf_counter() - t0
                times[k] = elapsed
                ok, lines = check(res, elapsed)
                all_ok &= ok
                print(
                    f"  {method} workers={k}: {elapsed:6.1f} s, {res.n_evaluations} simulations, "
                    f"W = {res.objective:.6g} (global {res.objective_global:.6g})  "
                    f"{'PASS' if ok else 'FAIL'}"
                )
                print("\n".join(lines))
            if args.map > 0 and method == methods[0]:
                all_ok &= compare_maps(model, res, args.map, max(workers))
            base = times[workers[0]]
            ratios = ", ".join(f"{k} workers {base / t:.2f}x" for k, t in times.items())
            print(f"  {method} speed against {workers[0]} worker(s): {ratios}")
        out = observe(noisy, model)
        conv = out.converged.values
        stick = clean.stick.values
        slip = conv & ~stick
        f_true = clean.friction_force.values
        err = out.friction_force.values[slip] - f_true[slip]
        rel = float(np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(f_true[slip] ** 2)))
        agree = float(np.mean(out.stick.values[conv] == stick[conv]))
        obs_ok = rel < 0.02
        all_ok &= obs_ok
        print(
            f"  observer (poles {out.attrs['poles_real']} rad/s): RMS error over slip "
            f"{100 * rel:.2f}% (limit 2%), stick/slip agreement {100 * agree:.2f}%  "
            f"{'PASS' if obs_ok else 'FAIL'}"
        )
    print("ALL PASS" if all_ok else "SOME FAIL")
    return 0 if all_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
