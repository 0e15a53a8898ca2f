"""Benchmark: a 100 x 100 map of creep groan against brute force, two ways.

Prints, from one run on this machine (warm kernel cache):

* **end to end**: the wall time of the idealized-brake map, 100 speeds x 100
  pressures, as a user runs it (default fast mode, all cores), for the 2-DOF
  preset and for the same rig as 1-DOF (``model.type = one-dof``), with the
  number of cells where a cycle search ran (the fast mode searches only near
  the boundaries);
* the brute-force baseline: ``scipy.integrate.solve_ivp(method="Radau")`` on a
  plain-Python right-hand side (Eq. 3.24 / 3.43, with its analytic Jacobian),
  simulating 0.5 s from the stick state at each of a random sample of the
  grid points and deciding stick-slip from the last 0.1 s, as the thesis does
  (3.2.1); timed per point, serially;
* the end-to-end ratio: brute-force time per point over map wall time per cell;
* **like for like**: the map serially (one process), in exhaustive mode (a
  cycle search at every cell), on a coarser grid over the same ranges
  (``--like-n``), and its ratio against the same brute-force time per point:
  one core and one full decision per cell on both sides;
* whether the brute-force verdicts agree with the map on the sample.

Usage: ``python benchmarks/bench_map.py [--n 100] [--sample 4] [--like-n 20]``
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

import creepgroan as cg
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.simulation import compile_model, initial_state


def python_rhs(model):
    """Plain-Python RHS and Jacobian of the 1-DOF or 2-DOF bristle model (Eq. 3.24, 3.43)."""
    s = model.structure.shaft
    f = model.friction
    i_, k, d, r = s.inertia, s.stiffness, s.damping, s.radius
    two = model.structure.kind == "two-dof"
    if two:
        m, kx, dx = (
            model.structure.pad.mass,
            model.structure.pad.stiffness,
            model.structure.pad.damping,
        )
    ms, md, vs, al = f.mu_static, f.mu_dynamic, f.stribeck_velocity, f.stribeck_exponent
    s0, s1 = f.bristle_stiffness, f.bristle_damping
    w = float(model.operating.speed(0.0))
    n = float(model.normal_force_schedule()(0.0))

    def unpack(y):
        """(torsion, torsion rate, pad velocity, bristle deflection)."""
        if two:
            return y[0], y[2], y[3], y[4]
        return y[0], y[1], 0.0, y[2]

    def parts(y):
        _, thd, xd, z = unpack(y)
        v = w * r - thd * r - xd
        e = np.exp(-(abs(v / vs) ** al))
        g = n * (md + (ms - md) * e) / s0
        phi = v - abs(v) * z / g
        return v, g, e, phi, s0 * z + s1 * phi

    def rhs(t, y):
        th, thd, xd, _ = unpack(y)
        phi, fr = parts(y)[3:]
        dthd = (-d * thd - k * th + r * fr) / i_
        if two:
            return [thd, xd, dthd, (-dx * xd - kx * y[1] + fr) / m, phi]
        return [thd, dthd, phi]

    def jac(t, y):
        z = unpack(y)[3]
        v, g, e, _, _ = parts(y)
        sg = np.sign(v)
        dg_dv = n * (ms - md) * e * (-al) * abs(v / vs) ** al / (v if v != 0 else 1.0) / s0
        dphi_dv = 1.0 - z * (sg * g - abs(v) * dg_dv) / g**2
        dphi_dz = -abs(v) / g
        if two:
            jm = np.zeros((5, 5))
            jm[0, 2] = 1.0
            jm[1, 3] = 1.0
            jm[2, 0] = -k / i_
            jm[2, 2] = (-d + r * s1 * dphi_dv * (-r)) / i_
            jm[2, 3] = r * s1 * dphi_dv * (-1.0) / i_
            jm[2, 4] = r * (s0 + s1 * dphi_dz) / i_
            jm[3, 1] = -kx / m
            jm[3, 2] = s1 * dphi_dv * (-r) / m
            jm[3, 3] = (-dx + s1 * dphi_dv * (-1.0)) / m
            jm[3, 4] = (s0 + s1 * dphi_dz) / m
            jm[4, 2] = dphi_dv * (-r)
            jm[4, 3] = -dphi_dv
            jm[4, 4] = dphi_dz
            return jm
        jm = np.zeros((3, 3))
        jm[0, 1] = 1.0
        jm[1, 0] = -k / i_
        jm[1, 1] = (-d - r * r * s1 * dphi_dv) / i_
        jm[1, 2] = r * (s0 + s1 * dphi_dz) / i_
        jm[2, 1] = -r * dphi_dv
        jm[2, 2] = dphi_dz
        return jm

    return rhs, jac


def brute_force(model, speed, pressure, duration=0.5):
    m = model.at(speed=speed, pressure=pressure)
    system = compile_model(m)
    y0 = initial_state(system, "stick").state
    rhs, jac = python_rhs(m)
    rtol = 1e-6
    atol = rtol * system.typical_scales()
    t_eval = np.linspace(duration - 0.1, duration, 2001)
    sol = solve_ivp(rhs, (0, duration), y0, method="Radau", rtol=rtol, atol=atol, jac=jac,
                    t_eval=t_eval)  # fmt: skip
    nm = system.mechanics.n_states
    v = np.array([system.sliding_velocity(t, sol.y[:, i]) for i, t in enumerate(sol.t)])
    stick = np.abs(v) < 0.01 * m.structure.shaft.radius * speed
    unstable = not cg.stability(m).stable
    del nm
    return stick.any(), unstable


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--sample", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--like-n", type=int, default=20)
    args = ap.parse_args()
    workers = os.cpu_count() or 1
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"cores: {workers}; load average at start {load:.1f}; grid {args.n} x {args.n}; "
        "warm kernel cache"
    )
    base = cg.load_preset("idealized-brake")
    grid = MapGrid.linspace((0.05, 1.0, args.n), (0.0, 12.0, args.n), "pressure")
    # Warm the compile cache and the worker start path once.
    creep_groan_map(base, MapGrid.linspace((0.2, 0.3, 2), (2, 9, 2), "pressure"), workers=1)
    maps = {}
    for label, overrides in (("2-DOF", []), ("1-DOF", ["model.type=one-dof"])):
        model = cg.load_preset("idealized-brake", overrides)
        t = time.perf_counter()
        ds = creep_groan_map(model, grid, MapOptions(), workers=workers)
        wall = time.perf_counter() - t
        maps[label] = (model, ds, wall)
        counts = {k: int((ds.region.values == k).sum()) for k in (0, 1, 2, 3, 4)}
        print(
            f"{label}: end-to-end map (fast mode, {workers} processes) wall time {wall:.2f} s "
            f"({wall / ds.region.size * 1e3:.3f} ms/cell; cycle searches at "
            f"{int(ds.cycle_computed.sum())} of {ds.region.size} cells); regions {counts}"
        )
    like = {}
    like_grid = MapGrid.linspace((0.05, 1.0, args.like_n), (0.0, 12.0, args.like_n), "pressure")
    for label, (model, _, _) in maps.items():
        t = time.perf_counter()
        ds = creep_groan_map(model, like_grid, MapOptions(exhaustive=True), workers=1)
        wall = time.perf_counter() - t
        like[label] = wall / ds.region.size
        print(
            f"{label}: like-for-like map ({args.like_n} x {args.like_n}, exhaustive, 1 process) "
            f"wall time {wall:.2f} s ({like[label] * 1e3:.3f} ms/cell; cycle searches at "
            f"{int(ds.cycle_computed.sum())} of {ds.region.size} cells)"
        )
    rng = np.random.default_rng(args.seed)
    for label, (model, ds, wall) in maps.items():
        idx = rng.choice(ds.region.size, size=args.sample, replace=False)
        times = []
        agree = 0
        for flat in idx:
            i, j = np.unravel_index(flat, ds.region.shape)
            w, p = float(ds.speed[i]), float(ds.pressure[j])
            t = time.perf_counter()
            sticks, unstable = brute_force(model, w, p)
            times.append(time.perf_counter() - t)
            region = int(ds.region.values[i, j])
            bf = (3 if sticks else 4) if unstable else (2 if sticks else 1)
            agree += bf == region
        per_point = float(np.mean(times))
        per_cell = wall / ds.region.size
        print(
            f"{label}: solve_ivp Radau brute force {per_point:.2f} s/point over {args.sample} "
            f"random points (1 process); ratio end to end {per_point / per_cell:,.0f}x, "
            f"like for like {per_point / like[label]:,.0f}x; "
            f"brute-force verdict equals the map at {agree}/{args.sample}"
        )


if __name__ == "__main__":
    main()
