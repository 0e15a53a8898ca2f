"""Compiled stick-slip limit-cycle detection by Poincare returns.

Starting from a state, the trajectory is cut at the Poincare section where the
sliding velocity falls through ``section_level`` (slip turning towards stick).
Each return is one cycle; a cycle *has stick* if ``|v| < stick_level`` for part
of it. The stick-slip cycle exists when cycles with stick repeat and the
return states converge: successive returns closer than ``tol`` (in units of
the per-state ``scales``) and the geometric extrapolation of the remaining
drift, ``d_k * rho / (1 - rho)`` with ``rho = d_k / d_(k-1)``, below ``tol``
too — so a slowly decaying transient is not taken for a cycle. Stick-slip has
ended when a cycle without stick occurs or no return comes within
``max_cycle_time``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from creepgroan.solvers._system import rhs, sliding_velocity
from creepgroan.solvers.kernels import ensure_compiled
from creepgroan.solvers.radau import integrate_kernel

#: Fields of the result vector of :func:`stick_slip_cycle_kernel`.
CYCLE_FIELDS = (
    "has_cycle",  # 1 if a stick-slip cycle persists (converged or at max_cycles)
    "converged",  # 1 if the Poincare returns converged
    "n_cycles",  # returns seen
    "amplitude",  # peak-to-peak torsion angle over the last cycle [rad]
    "period",  # last return time difference [s]
    "stick_fraction",  # stick time / period, last cycle
    "friction_min",  # [N] over the last cycle
    "friction_max",  # [N]
    "t_end",  # simulated time [s]
    "status",  # integrator status (0 ok)
    "drift",  # last normalised return distance
    "rate_amplitude",  # peak-to-peak torsion rate over the last cycle [rad/s]
)
N_FIELDS = len(CYCLE_FIELDS)


def stick_slip_cycle(*args) -> None:
    """:func:`stick_slip_cycle_kernel`, compiled first (visibly) if the cache is cold."""
    ensure_compiled(("cycles",))
    stick_slip_cycle_kernel(*args)


@njit(cache=True, error_model="numpy")
def stick_slip_cycle_kernel(
    sf,
    si,
    y0,
    section_level,
    stick_level,
    max_cycle_time,
    samples_per_cycle_time,
    rtol,
    atol,
    scales,
    tol,
    min_cycles,
    max_cycles,
    out,
):
    """Follow Poincare returns from ``y0``; write :data:`CYCLE_FIELDS` into ``out``."""
    n = y0.shape[0]
    y = y0.copy()
    y_prev = np.empty(n)
    y_end = np.empty(n)
    err = np.empty(n)
    stats = np.zeros(8)
    dy = np.empty(n)
    ns = samples_per_cycle_time
    samples = np.empty((ns, n))
    sample_t = np.empty(ns)
    breaks = np.empty(0)
    t = 0.0
    t_prev = 0.0
    have_prev = False
    d_prev = -1.0
    n_ret = 0
    has_cycle = 0.0
    converged = 0.0
    amplitude = math.nan
    rate_amp = math.nan
    period = math.nan
    stick_frac = math.nan
    fmin = math.nan
    fmax = math.nan
    drift = math.nan
    status = 0
    first_step = 0.0
    stick_cycles = 0
    dt = max_cycle_time / ns
    # The integer arguments as int64, not literals: a literal (``0``, ``-1``) would be part
    # of the callee's signature and compile a second Radau kernel instead of linking the one
    # the simulations use (of the ``radau`` group, already cached).
    no_rows = np.int64(0)
    max_steps = np.int64(1_000_000)
    downwards = np.int64(-1)
    for _ in range(max_cycles + 1):
        for k in range(ns):
            sample_t[k] = t + (k + 1) * dt
        status, k_filled = integrate_kernel(
            sf, si, y, t, t + max_cycle_time, breaks, sample_t, no_rows, rtol, atol, first_step,
            max_steps, 0.0, downwards, section_level, samples, y_end, err, stats,
        )  # fmt: skip
        if status != 0:
            break
        t_new = stats[5]
        first_step = stats[6]
        event = stats[7] > 0.0
        # Statistics of this stretch from the samples (and the end state).
        lo = math.inf
        hi = -math.inf
        rlo = math.inf
        rhi = -math.inf
        flo = math.inf
        fhi = -math.inf
        stick_n = 0
        m = si[0] // 2
        for k in range(k_filled + 1):
            yk = samples[k] if k < k_filled else y_end
            tk = sample_t[k] if k < k_filled else t_new
            f = rhs(tk, yk, sf, si, dy)
            v = sliding_velocity(tk, yk, sf, si)
            if abs(v) < stick_level:
                stick_n += 1
            lo = min(lo, yk[0])
            hi = max(hi, yk[0])
            rlo = min(rlo, yk[m])
            rhi = max(rhi, yk[m])
            flo = min(flo, f)
            fhi = max(fhi, f)
        for j in range(n):
            y[j] = y_end[j]
        if not event:
            # No return within max_cycle_time: the stick-slip (if any) has ended.
            has_cycle = 0.0
            t = t_new
            break
        if stick_n == 0:
            # A return without stick: slip only; stick-slip has ended (or never began).
            if n_ret > 0:
                has_cycle = 0.0
                t = t_new
                break
        else:
            stick_cycles += 1
        if have_prev:
            dmax = 0.0
            for j in range(n):
                dmax = max(dmax, abs(y[j] - y_prev[j]) / scales[j])
            drift = dmax
            period = t_new - t_prev
            amplitude = hi - lo
            rate_amp = rhi - rlo
            stick_frac = min(1.0, stick_n * dt / period)
            fmin = flo
            fmax = fhi
            if d_prev > 0.0 and stick_n > 0 and n_ret >= min_cycles:
                rho = dmax / d_prev
                remaining = dmax * rho / (1.0 - rho) if rho < 1.0 else math.inf
                if dmax < tol and remaining < tol:
                    converged = 1.0
                    has_cycle = 1.0
                    t = t_new
                    n_ret += 1
                    break
            d_prev = dmax
        if stick_n > 0:
            have_prev = True
            for j in range(n):
                y_prev[j] = y[j]
            t_prev = t_new
        n_ret += 1
        t = t_new
        if n_ret > max_cycles:
            # Stick-slip persisted for every return without settling (e.g. period doubling).
            has_cycle = 1.0 if stick_cycles >= min_cycles else 0.0
            break
    out[0] = has_cycle
    out[1] = converged
    out[2] = n_ret
    out[3] = amplitude
    out[4] = period
    out[5] = stick_frac
    out[6] = fmin
    out[7] = fmax
    out[8] = t
    out[9] = status
    out[10] = drift
    out[11] = rate_amp
