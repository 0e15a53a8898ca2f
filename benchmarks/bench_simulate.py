"""Benchmark of the compiled stiff integrators against scipy's Radau on plain Python.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/bench_simulate.py``

Prints, from one run:

1. **cold** (first run on a machine, wall clock, each in fresh processes with a
   new, empty ``NUMBA_CACHE_DIR``): ``creepgroan warmup`` (every kernel group,
   one process each, all cores) and the compile seconds of each group (wall, and
   the CPU seconds of the process that compiled it, with its helper for ``radau``); then,
   with another empty cache and no warm-up, the first ``creepgroan simulate
   idealized-brake --duration 2``, the first 60 x 60 ``creepgroan map`` after
   it, and the same simulation again (now warm). ``--no-cold`` skips this part;
2. **warm**: the time of a 2 s idealized-brake simulation (Tables 4.1 + 4.3,
   pad mass 0.3 kg, bristle law, 9 bar <-> N = 2520 N, Omega0 = 0.2 rad/s,
   initial stick) with the compiled integrators (compile excluded), and with
   ``scipy.integrate.solve_ivp(method="Radau")`` on a plain-Python right-hand
   side written here from Eq. 3.43, with its analytic Jacobian also in plain
   Python, at the same rtol (1e-6) and atol vector
   (``rtol * CompiledSystem.typical_scales()``), both sampled on the same
   20 kHz grid; both sides are the best of the same number of runs
   (``--runs``), interleaved;
3. the speed ratios (targets: >= 80x for the default Radau IIA, >= 200x for Rodas4);
4. the largest difference of the two torsion-angle trajectories on that grid,
   relative to its peak-to-peak.

``--cold-only`` prints part (1) alone.

Each section adds the same lines for the compiled Rosenbrock kernels
(:class:`~creepgroan.solvers.smooth.Rodas4`, :class:`~creepgroan.solvers.smooth.Rodas5P`)
beside the default Radau IIA, from the same run; and (5) compares all three
with a tight reference (Radau IIA at rtol 1e-11, which Rodas5P at 1e-11
reproduces to ~1e-10 of the peak-to-peak), so that the speed ratios can be
read against the accuracy each kernel delivers at rtol 1e-6.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from creepgroan.friction import Bristle
from creepgroan.models import BrakeModel, Operating, Pad, Shaft, TwoDof
from creepgroan.simulation import compile_model, initial_state, simulate
from creepgroan.solvers.smooth import Rodas4, Rodas5P, integrate

# Idealized brake rig, Tables 4.1 + 4.3 (pad mass 0.3 kg).
I_D, K_THETA, D_THETA, R = 0.2025, 1.036e4, 2.0, 0.15
M, K_X, D_X = 0.3, 9.87e6, 3e3
MU_S, MU_D, V_S, ALPHA, SIGMA0, SIGMA1 = 0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5
N_FORCE = 2520.0  # N, 9 bar
OMEGA0 = 0.2  # rad/s
DURATION = 2.0  # s
RTOL = 1e-6
FS = 20_000.0  # Hz
SCIPY_BUDGET_S = 90.0  # run solve_ivp on the full span only if its estimate fits

ROSENBROCK = (Rodas4(), Rodas5P())
CLI = [sys.executable, "-m", "creepgroan.cli.main"]


_CPU: dict[str, float] = {}  # CPU seconds (user + system) of the timed processes, by name


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _timed(cmd: list[str], cache: str, name: str = "") -> tuple[float, str]:
    """Wall time of one fresh process with ``NUMBA_CACHE_DIR=cache``, and its stderr.

    Its CPU seconds (with its own children, e.g. the warm-up's processes) go to ``_CPU[name]``:
    a loaded machine stretches the wall time much more than the CPU time.
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    c0 = _children_cpu()
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    _CPU[name] = _children_cpu() - c0
    return wall, res.stderr


def cold_times() -> dict:
    """First-run wall times, each from an empty kernel cache (see the module docstring)."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
        cache = os.path.join(tmp, "warmup")
        out["warmup"], _ = _timed([*CLI, "warmup"], cache, "warmup")
        with open(os.path.join(cache, "creepgroan-compile-seconds.json")) as fh:
            out["groups"] = json.load(fh)
        cache = os.path.join(tmp, "first-use")
        nc = os.path.join(tmp, "x.nc")
        sim = [*CLI, "simulate", "idealized-brake", "--speed", "0.2", "--pressure", "9"]
        sim += ["--duration", "2"]
        out["simulate"], err = _timed(sim, cache, "simulate")
        out["notice"] = "compiling solver kernels" in err
        cmd = [*CLI, "map", "idealized-brake", "--speed", "0.05:1:60", "--pressure", "0:12:60"]
        out["map"], _ = _timed(cmd, cache, "map")
        out["simulate_warm"], err = _timed([*sim, "--out", nc], cache, "simulate_warm")
        out["notice_warm"] = "compiling solver kernels" in err
    return out


# ---------------------------------------------------------------------------
# Plain-Python model, thesis Eq. 3.43: Y = [dtheta, x, dtheta_dot, x_dot, z]
# ---------------------------------------------------------------------------


def rhs_343(t, y):
    dth, x, dthd, xd, z = y
    v = (OMEGA0 - dthd) * R - xd
    av = abs(v)
    g0 = (N_FORCE * MU_D + N_FORCE * (MU_S - MU_D) * math.exp(-((av / V_S) ** ALPHA))) / SIGMA0
    phi = v - z / g0 * av
    fr = SIGMA0 * z + SIGMA1 * phi
    return np.array(
        [
            dthd,
            xd,
            (-D_THETA * dthd - K_THETA * dth + R * fr) / I_D,
            (-D_X * xd - K_X * x + fr) / M,
            phi,
        ]
    )


def jac_343(t, y):
    _dth, _x, dthd, xd, z = y
    v = (OMEGA0 - dthd) * R - xd
    av = abs(v)
    sgn = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
    u = av / V_S
    e = math.exp(-(u**ALPHA))
    g0 = (N_FORCE * MU_D + N_FORCE * (MU_S - MU_D) * e) / SIGMA0
    # d g0 / d|v|
    dg0 = -N_FORCE * (MU_S - MU_D) * e * ALPHA * u ** (ALPHA - 1.0) / V_S / SIGMA0 if av else 0.0
    dphi_dv = 1.0 - z * sgn / g0 + z * av * dg0 * sgn / (g0 * g0)
    dphi_dz = -av / g0
    df_dv = SIGMA1 * dphi_dv
    df_dz = SIGMA0 + SIGMA1 * dphi_dz
    # v depends on dtheta_dot (-R) and x_dot (-1)
    return np.array(
        [
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [
                -K_THETA / I_D,
                0.0,
                (-D_THETA - R * R * df_dv) / I_D,
                -R * df_dv / I_D,
                R * df_dz / I_D,
            ],
            [0.0, -K_X / M, -R * df_dv / M, (-D_X - df_dv) / M, df_dz / M],
            [0.0, 0.0, -R * dphi_dv, -dphi_dv, dphi_dz],
        ]
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3, help="best of this many runs, each side")
    ap.add_argument("--no-cold", action="store_true", help="skip the first-run measurements")
    ap.add_argument("--cold-only", action="store_true", help="only the first-run measurements")
    args = ap.parse_args()
    print("creepgroan benchmark: compiled Radau IIA vs scipy solve_ivp(Radau)")
    print("(and, in the same run, the compiled Rosenbrock kernels Rodas4 and Rodas5P)")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, "
        f"load average at start {load:.1f}\n"
    )

    # (1) first run on a machine
    if not args.no_cold:
        cold = cold_times()
        cpu = cold["groups"].pop("cpu", {})
        groups = ", ".join(f"{g} {t:.0f} s" for g, t in cold["groups"].items())
        groups_cpu = ", ".join(f"{g} {t:.1f} s" for g, t in sorted(cpu.items()))
        print("(1) cold: fresh processes, empty NUMBA_CACHE_DIR, wall clock")
        print(
            f"    creepgroan warmup (every kernel, {os.cpu_count()} processes): "
            f"{cold['warmup']:.1f} s (target <= 25 s: "
            f"{'met' if cold['warmup'] <= 25 else 'NOT met'}); per group: {groups}"
        )
        print(
            f"    without warmup: first `simulate idealized-brake --duration 2` "
            f"{cold['simulate']:.1f} s (target <= 15 s: "
            f"{'met' if cold['simulate'] <= 15 else 'NOT met'}; compile notice "
            f"{'shown' if cold['notice'] else 'MISSING'}), first 60 x 60 `map` after it "
            f"{cold['map']:.1f} s (target <= 20 s: {'met' if cold['map'] <= 20 else 'NOT met'})"
        )
        print(
            f"    then warm: the same simulate with --out {cold['simulate_warm']:.2f} s "
            f"(target <= 1.2 s: {'met' if cold['simulate_warm'] <= 1.2 else 'NOT met'}; "
            f"compile notice {'SHOWN' if cold['notice_warm'] else 'not shown'})"
        )
        print(
            "    CPU seconds (user + system, all processes): "
            + ", ".join(f"{k} {v:.1f} s" for k, v in _CPU.items())
        )
        print(f"    warmup CPU seconds per group (its processes' own): {groups_cpu}\n")
    if args.cold_only:
        return

    # (2) the 2 s simulation
    model = BrakeModel(
        TwoDof(Shaft(I_D, K_THETA, D_THETA, R), Pad(M, K_X, D_X)),
        Bristle(MU_S, MU_D, V_S, ALPHA, SIGMA0, SIGMA1),
        Operating(speed=OMEGA0, normal_force=N_FORCE),
    )
    cs = compile_model(model)
    y0 = initial_state(cs, "stick").state
    atol = RTOL * cs.typical_scales()
    grid = np.arange(round(DURATION * FS) + 1) / FS
    # The plain-Python model is the package's model (sticking and sliding both ways).
    for kick in (0.0, 0.3, -0.05):
        y = y0 + np.array([0.0, 0.0, kick, 0.01 * kick, 0.0])
        assert np.allclose(rhs_343(0.0, y), cs.rhs(0.0, y), rtol=1e-12, atol=1e-12)
        assert np.allclose(jac_343(0.0, y), cs.jacobian(0.0, y), rtol=1e-12, atol=1e-9)

    integrate(cs, y0, 0.0, 1e-3, rtol=RTOL, atol=atol)  # compile (or load) outside the timing
    for solver in ROSENBROCK:
        integrate(cs, y0, 0.0, 1e-3, rtol=RTOL, atol=atol, solver=solver)
    simulate(model, 1e-3, rtol=RTOL)
    best = math.inf
    seg = None
    rosen_best = {solver.name: math.inf for solver in ROSENBROCK}
    rosen_seg = {}
    runs = args.runs
    for _ in range(runs):  # interleaved, so that a busy machine slows all kernels alike
        t0 = time.perf_counter()
        seg = integrate(cs, y0, 0.0, DURATION, grid, rtol=RTOL, atol=atol)
        best = min(best, time.perf_counter() - t0)
        for solver in ROSENBROCK:
            t0 = time.perf_counter()
            rosen_seg[solver.name] = integrate(
                cs, y0, 0.0, DURATION, grid, rtol=RTOL, atol=atol, solver=solver
            )
            rosen_best[solver.name] = min(rosen_best[solver.name], time.perf_counter() - t0)
    assert seg is not None and seg.status == 0, seg
    assert all(s.status == 0 for s in rosen_seg.values()), rosen_seg
    best_sim = math.inf
    for _ in range(runs):
        t0 = time.perf_counter()
        simulate(model, DURATION, rtol=RTOL)
        best_sim = min(best_sim, time.perf_counter() - t0)
    print(
        f"(2) {DURATION:g} s idealized-brake simulation, N = {N_FORCE:g} N (9 bar), "
        f"Omega0 = {OMEGA0} rad/s, rtol = {RTOL:g}, atol = rtol * typical_scales()"
    )
    print(
        f"    compiled integrate():   {best * 1e3:8.1f} ms (best of {runs}; "
        f"{seg.stats['steps']} steps, "
        f"{seg.stats['rejected']} rejected, nfev {seg.stats['nfev']}, njev {seg.stats['njev']})"
    )
    print(f"    simulate() incl. dataset: {best_sim * 1e3:6.1f} ms (best of {runs})")
    for solver in ROSENBROCK:
        st = rosen_seg[solver.name].stats
        print(
            f"    compiled {solver.label + ':':9s}     {rosen_best[solver.name] * 1e3:8.1f} ms "
            f"(best of {runs}; {st['steps']} steps, {st['rejected']} rejected, nfev {st['nfev']}, "
            f"njev {st['njev']}, nlu {st['nlu']}; integrate(..., solver={solver.label}()))"
        )

    # scipy: probe a short span, then the full span if it fits the budget; timed as the
    # compiled kernels are: the best of the same number of runs.
    probe = 0.25
    t0 = time.perf_counter()
    solve_ivp(rhs_343, (0.0, probe), y0, method="Radau", rtol=RTOL, atol=atol, jac=jac_343)
    est = (time.perf_counter() - t0) * DURATION / probe
    span = DURATION if est * runs <= SCIPY_BUDGET_S else probe
    compared = grid[grid <= span]
    t_scipy = math.inf
    for _ in range(runs):
        t0 = time.perf_counter()
        sol = solve_ivp(
            rhs_343,
            (0.0, span),
            y0,
            method="Radau",
            rtol=RTOL,
            atol=atol,
            jac=jac_343,
            t_eval=compared,
        )
        t_scipy = min(t_scipy, (time.perf_counter() - t0) * DURATION / span)
    if span == DURATION:
        span_note = f"full {DURATION:g} s span, best of {runs}"
    else:
        span_note = f"best of {runs} on {span:g} s, scaled x{DURATION / span:g}"
    assert sol.status == 0, sol.message
    print(
        f"    scipy solve_ivp(Radau): {t_scipy * 1e3:8.1f} ms ({span_note}; "
        f"{sol.t.size and len(sol.t)} samples, nfev {sol.nfev}, njev {sol.njev}, nlu {sol.nlu})"
    )

    # (3) ratio
    ratio = t_scipy / best
    print(
        f"(3) speed ratio scipy / compiled Radau IIA (default): {ratio:.0f}x (target >= 80x: "
        f"{'met' if ratio >= 80 else 'NOT met'})"
    )
    targets = {"rodas4": 200}
    for solver in ROSENBROCK:
        r = t_scipy / rosen_best[solver.name]
        goal = targets.get(solver.name)
        verdict = (
            "" if goal is None else f" (target >= {goal}x: {'met' if r >= goal else 'NOT met'})"
        )
        print(
            f"    speed ratio scipy / {solver.label}: {r:.0f}x{verdict}; "
            f"{best / rosen_best[solver.name]:.2f}x the compiled Radau IIA"
        )

    # (4) trajectories
    ours = seg.samples[: compared.size, 0]
    theirs = sol.y[0]
    p2p = float(np.ptp(ours))
    diff = float(np.max(np.abs(ours - theirs)))
    k = int(np.argmax(np.abs(ours - theirs)))
    print(
        f"(4) torsion angle on the {FS / 1e3:g} kHz grid: max |difference| = {diff:.3e} rad "
        f"= {diff / p2p:.2e} of its peak-to-peak {p2p:.4e} rad (at t = {compared[k]:.5f} s)"
    )
    first = compared <= 0.25
    d1 = float(np.max(np.abs(ours[first] - theirs[first])))
    print(f"    over the first 0.25 s alone: {d1 / p2p:.2e} of peak-to-peak")
    for solver in ROSENBROCK:
        mine = rosen_seg[solver.name].samples[: compared.size, 0]
        dr = float(np.max(np.abs(mine - theirs)))
        dc = float(np.max(np.abs(mine - ours)))
        print(
            f"    {solver.label + ':':8s} vs scipy {dr:.3e} rad = {dr / p2p:.2e} of peak-to-peak; "
            f"vs the compiled Radau IIA {dc / p2p:.2e}"
        )

    # (5) accuracy at rtol 1e-6 against a tight reference
    ref = integrate(cs, y0, 0.0, DURATION, grid, rtol=1e-11)
    assert ref.status == 0, ref
    p2p_ref = float(np.ptp(ref.samples[:, 0]))
    print(
        f"(5) torsion-angle error at rtol {RTOL:g} against Radau IIA at rtol 1e-11 "
        f"({ref.stats['steps']} steps), relative to the peak-to-peak"
    )
    runs = [("Radau IIA", seg)] + [(s.label, rosen_seg[s.name]) for s in ROSENBROCK]
    if compared.size == grid.size:
        runs.append(("scipy Radau", None))
    for label, run in runs:
        traj = sol.y[0] if run is None else run.samples[:, 0]
        e = float(np.max(np.abs(traj - ref.samples[:, 0]))) / p2p_ref
        print(f"    {label + ':':12s} {e:.2e}")


if __name__ == "__main__":
    main()
