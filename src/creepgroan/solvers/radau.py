"""Compiled Radau IIA (order 5) with error control, dense output and event location.

A port of the algorithm of Hairer & Wanner (Solving ODEs II, IV.8) in the form
of ``scipy.integrate.Radau``: simplified Newton iterations on the collocation
system, transformed into one real and one complex linear system; the
third-order embedded error estimate filtered through ``(MU_REAL/h I - J)^-1``;
Gustafsson's step-size predictor; the collocation polynomial as dense output.
It is written for the brake models of :mod:`creepgroan.solvers._system`
(analytic Jacobian), and adds what their simulations need: breakpoints where
an input schedule has a kink, sampling on a fixed output grid from the dense
output, and stopping where the sliding velocity crosses zero.

Status codes: 0 finished, 1 step size fell below the resolvable minimum,
2 non-finite state, 3 step budget exhausted, 4 singular iteration matrix.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from creepgroan.solvers._stepping import (
    DENSE_COLLOCATION,
    after_step,
    dense_eval,
    event_start,
    first_knot,
    initial_step,
    lu_factor,
    lu_solve,
    pack_stats,
    rms2,
    sample_start,
)
from creepgroan.solvers._system import jacobian, rhs, rhs_inline

S6 = 6.0**0.5
C = np.array([(4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0])
E = np.array([-13.0 - 7.0 * S6, -13.0 + 7.0 * S6, -1.0]) / 3.0
MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
MU_COMPLEX = (3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))) - 0.5j * (
    3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)
)
T = np.array(
    [
        [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
        [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
        [1.0, 1.0, 0.0],
    ]
)
TI = np.array(
    [
        [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
        [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
        [0.50287263494578682, -2.57192694985560522, 0.59603920482822492],
    ]
)
P = np.array(
    [
        [13.0 / 3.0 + 7.0 * S6 / 3.0, -23.0 / 3.0 - 22.0 * S6 / 3.0, 10.0 / 3.0 + 5.0 * S6],
        [13.0 / 3.0 - 7.0 * S6 / 3.0, -23.0 / 3.0 + 22.0 * S6 / 3.0, 10.0 / 3.0 - 5.0 * S6],
        [1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0],
    ]
)
NEWTON_MAXITER = 6
FIXED_STEP_MAXITER = 50  # fixed steps cannot shrink: iterate the collocation system to convergence
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps

STATUS_MESSAGES = {
    0: "finished",
    1: "step size fell below the resolvable minimum (step-size underflow)",
    2: "the state became non-finite",
    3: "the step budget was exhausted",
    4: "the iteration matrix became singular",
}


@njit(cache=True, error_model="numpy")
def _predict_factor(h_abs, h_abs_old, err, err_old):
    if err == 0.0:
        return MAX_FACTOR
    if err_old < 0.0 or h_abs_old < 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (err_old / err) ** 0.25
    return min(1.0, multiplier) * err**-0.25


@njit(cache=True, error_model="numpy")
def _newton(
    sf, si, t, y, h, z, w, fz, ytmp, scale, tol, lu_r, piv_r, lu_c, piv_c, br, bc, dw,
    t_last, maxiter,
):  # fmt: skip
    """Simplified Newton iterations on the collocation system (z in/out).

    ``t_last`` is the time of the last stage (``c = 1``): the step's end, or
    just left of it where the step ends on a schedule knot, so that the stage
    sees the input slope of the interval it belongs to. ``maxiter`` caps the
    iterations (``NEWTON_MAXITER`` with step-size control).

    Returns (converged, iterations, rate, function evaluations).
    """
    n = y.shape[0]
    m_real = MU_REAL / h
    m_cplx = MU_COMPLEX / h
    for i in range(3):
        for j in range(n):
            w[i, j] = TI[i, 0] * z[0, j] + TI[i, 1] * z[1, j] + TI[i, 2] * z[2, j]
    dw_norm_old = -1.0
    rate = -1.0
    converged = False
    nfev = 0
    k = 0
    for k in range(maxiter):
        finite = True
        for i in range(3):
            for j in range(n):
                ytmp[j] = y[j] + z[i, j]
            rhs_inline(t + h * C[i] if i < 2 else t_last, ytmp, sf, si, fz[i])
            nfev += 1
            for j in range(n):
                if not math.isfinite(fz[i, j]):
                    finite = False
        if not finite:
            break
        for j in range(n):
            fr = TI[0, 0] * fz[0, j] + TI[0, 1] * fz[1, j] + TI[0, 2] * fz[2, j]
            br[j] = fr - m_real * w[0, j]
            re = TI[1, 0] * fz[0, j] + TI[1, 1] * fz[1, j] + TI[1, 2] * fz[2, j]
            im = TI[2, 0] * fz[0, j] + TI[2, 1] * fz[1, j] + TI[2, 2] * fz[2, j]
            bc[j] = complex(re, im) - m_cplx * complex(w[1, j], w[2, j])
        lu_solve(lu_r, piv_r, br)
        lu_solve(lu_c, piv_c, bc)
        acc = 0.0
        for j in range(n):
            dw[0, j] = br[j]
            dw[1, j] = bc[j].real
            dw[2, j] = bc[j].imag
            for i in range(3):
                q = dw[i, j] / scale[j]
                acc += q * q
        dw_norm = math.sqrt(acc / (3 * n))
        if dw_norm_old >= 0.0:
            rate = dw_norm / dw_norm_old
        if rate >= 0.0 and (rate >= 1.0 or rate ** (maxiter - k) / (1.0 - rate) * dw_norm > tol):
            break
        for i in range(3):
            for j in range(n):
                w[i, j] += dw[i, j]
        for i in range(3):
            for j in range(n):
                z[i, j] = T[i, 0] * w[0, j] + T[i, 1] * w[1, j] + T[i, 2] * w[2, j]
        if dw_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dw_norm < tol):
            converged = True
            break
        dw_norm_old = dw_norm
    return converged, k + 1, rate, nfev


@njit(cache=True, error_model="numpy")
def _copy_rows(src, dst):
    """``dst[:, :] = src`` as a loop: a slice assignment compiles Numba's shape-mismatch
    error message (string formatting), a measurable part of the kernel's compile time."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@njit(cache=True, error_model="numpy")
def _factor(jac, h, lu_r, piv_r, lu_c, piv_c):
    n = jac.shape[0]
    mr = MU_REAL / h
    mc = MU_COMPLEX / h
    for i in range(n):
        for j in range(n):
            lu_r[i, j] = -jac[i, j]
            lu_c[i, j] = -jac[i, j]
        lu_r[i, i] += mr
        lu_c[i, i] += mc
    ok_r = lu_factor(lu_r, piv_r)
    ok_c = lu_factor(lu_c, piv_c)
    return ok_r and ok_c


@njit(cache=True, error_model="numpy")
def integrate_kernel(
    sf,
    si,
    y0,
    t0,
    t1,
    breaks,
    sample_t,
    k_sample,
    rtol,
    atol,
    first_step,
    max_steps,
    fixed_step,
    event_direction,
    event_level,
    samples_out,
    y_out,
    err_out,
    stats,
):
    """Integrate from ``t0`` to ``t1`` (or to the first zero of the sliding velocity).

    Parameters
    ----------
    sf, si : ndarray
        The packed system (see :mod:`creepgroan.solvers._system`).
    y0 : ndarray (n,)
    t0, t1 : float
    breaks : ndarray
        Sorted times inside ``(t0, t1)`` where steps must end (input kinks).
    sample_t : ndarray (ns,)
        Output times, increasing; rows ``k_sample..`` of ``samples_out`` are
        filled for those ``<= t_end``.
    rtol : float
    atol : ndarray (n,)
    first_step : float
        Initial step [s]; <= 0 to choose it automatically.
    max_steps : int
    fixed_step : float
        > 0: take steps of exactly this size without error control (order tests).
    event_direction : int
        0: no event; otherwise stop where the sliding velocity crosses
        ``event_level`` (located on the dense output): 2 either way, -1 only
        downwards, +1 only upwards.
    event_level : float
        Sliding velocity [m/s] of the event.
    samples_out : ndarray (ns, n)
    y_out : ndarray (n,)
        Final state.
    err_out : ndarray (n,)
        Error estimate of the last accepted step (unscaled).
    stats : ndarray (8,)
        ``[steps, rejected, nfev, njev, nlu, t_end, last_step, event]``.

    Returns
    -------
    status : int
    k_sample : int
        Index of the first sample row not filled.
    """
    n = y0.shape[0]
    y = y0.copy()
    f = np.empty(n)
    # Only the Newton iterations' stage evaluations are inlined: each inlined copy of
    # the right-hand side costs compile time, and the other calls run once a step.
    rhs(t0, y, sf, si, f)
    nfev = 1
    jac = np.empty((n, n))
    jacobian(t0, y, sf, si, jac)
    njev = 1
    nlu = 0
    nrej = 0
    lu_r = np.empty((n, n))
    lu_c = np.empty((n, n), dtype=np.complex128)
    piv_r = np.empty(n, dtype=np.int64)
    piv_c = np.empty(n, dtype=np.int64)
    z = np.zeros((3, n))
    z0 = np.zeros((3, n))
    w = np.zeros((3, n))
    fz = np.empty((3, n))
    dw = np.empty((3, n))
    ytmp = np.empty(n)
    y_new = np.empty(n)
    f_new = np.empty(n)
    err = np.empty(n)
    scale = np.empty(n)
    br = np.empty(n)
    bc = np.empty(n, dtype=np.complex128)
    q = np.zeros((3, n))
    y_old = y.copy()
    have_dense = False
    t_old = t0
    h_dense = 1.0

    rtol_newton = max(rtol, 1e-13)
    newton_tol = max(10.0 * EPS / rtol_newton, min(0.03, rtol_newton**0.5))
    newton_maxiter = NEWTON_MAXITER
    if fixed_step > 0.0:
        # Converge far below the discretisation error, but no further than
        # double precision can (the scale is atol + rtol |y|).
        newton_tol = max(1e-10, 100.0 * EPS / rtol_newton)
        newton_maxiter = FIXED_STEP_MAXITER

    t = t0
    k_sample = sample_start(t0, y, sample_t, k_sample, samples_out)
    ib, t_bound = first_knot(breaks, t0, t1)

    if fixed_step > 0.0:
        h_abs = fixed_step
    elif first_step > 0.0:
        h_abs = first_step
    else:
        h_abs = initial_step(sf, si, t0, y, f, t_bound, rtol, atol)
        nfev += 1
    h_abs_old = -1.0
    err_old = -1.0
    lu_valid = False
    current_jac = True
    status = 0
    steps = 0
    event = 0.0
    v_old = event_start(t, y, sf, si, event_level)
    rate = -1.0
    n_iter = 0
    err_norm = 0.0
    safety = 0.9

    while t < t1:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
            h_abs_old = -1.0
            err_old = -1.0
        rejected = False
        accepted = False
        h = h_abs
        t_new = t
        while not accepted:
            if h_abs < min_step:
                status = 1
                break
            h = h_abs
            t_new = t + h
            if t_new >= t_bound or (fixed_step > 0.0 and t_new > t_bound - 1e-12 * h):
                t_new = t_bound
            h = t_new - t
            h_abs = h
            # A step ending on a knot (a break or t1) takes its last stage from the left.
            t_last = np.nextafter(t_new, -np.inf) if t_new == t_bound else t_new
            if have_dense:
                for i in range(3):
                    dense_eval(DENSE_COLLOCATION, t + h * C[i], t_old, h_dense, y_old, y, q, ytmp)
                    for j in range(n):
                        z[i, j] = ytmp[j] - y[j]
            else:
                for i in range(3):
                    for j in range(n):
                        z[i, j] = 0.0
            for j in range(n):
                scale[j] = atol[j] + abs(y[j]) * rtol
            _copy_rows(z, z0)
            converged = False
            while not converged:
                if not lu_valid:
                    if not _factor(jac, h, lu_r, piv_r, lu_c, piv_c):
                        status = 4
                        break
                    nlu += 1
                    lu_valid = True
                converged, n_iter, rate, ne = _newton(
                    sf, si, t, y, h, z, w, fz, ytmp, scale, newton_tol,
                    lu_r, piv_r, lu_c, piv_c, br, bc, dw, t_last, newton_maxiter,
                )  # fmt: skip
                nfev += ne
                if not converged:
                    if current_jac:
                        break
                    jacobian(t, y, sf, si, jac)
                    njev += 1
                    current_jac = True
                    lu_valid = False
                    _copy_rows(z0, z)  # retry from the predictor, not the failed iterate
            if status != 0:
                break
            if not converged:
                if fixed_step > 0.0:
                    status = 1
                    break
                h_abs *= 0.5
                lu_valid = False
                continue
            for j in range(n):
                y_new[j] = y[j] + z[2, j]
                ze = (z[0, j] * E[0] + z[1, j] * E[1] + z[2, j] * E[2]) / h
                err[j] = f[j] + ze
                ytmp[j] = ze
            lu_solve(lu_r, piv_r, err)
            for j in range(n):
                scale[j] = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
            err_norm = math.sqrt(rms2(err, scale) / n)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and err_norm > 1.0 and fixed_step <= 0.0:
                for j in range(n):
                    br[j] = y[j] + err[j]
                rhs(t, br, sf, si, err)
                nfev += 1
                for j in range(n):
                    err[j] += ytmp[j]
                lu_solve(lu_r, piv_r, err)
                err_norm = math.sqrt(rms2(err, scale) / n)
            if err_norm > 1.0 and fixed_step <= 0.0:
                factor = _predict_factor(h_abs, h_abs_old, err_norm, err_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                lu_valid = False
                rejected = True
                nrej += 1
            else:
                accepted = True
        if status != 0:
            break

        finite = True
        for j in range(n):
            if not math.isfinite(y_new[j]):
                finite = False
        if not finite:
            status = 2
            break

        if fixed_step > 0.0:
            recompute_jac = True
            factor = 1.0
            lu_valid = False
        else:
            recompute_jac = n_iter > 2 and rate > 1e-3
            factor = _predict_factor(h_abs, h_abs_old, err_norm, err_old)
            factor = min(MAX_FACTOR, safety * factor)
            if not recompute_jac and factor < 1.2:
                factor = 1.0
            else:
                lu_valid = False
        rhs(t_new, y_new, sf, si, f_new)
        nfev += 1
        if recompute_jac:
            jacobian(t_new, y_new, sf, si, jac)
            njev += 1
            current_jac = True
        else:
            current_jac = False
        h_abs_old = h_abs
        err_old = err_norm
        if fixed_step <= 0.0:
            h_abs = h_abs * factor
        for j in range(n):
            err_out[j] = err[j]
            y_old[j] = y[j]
            q[0, j] = z[0, j] * P[0, 0] + z[1, j] * P[1, 0] + z[2, j] * P[2, 0]
            q[1, j] = z[0, j] * P[0, 1] + z[1, j] * P[1, 1] + z[2, j] * P[2, 1]
            q[2, j] = z[0, j] * P[0, 2] + z[1, j] * P[1, 2] + z[2, j] * P[2, 2]
            y[j] = y_new[j]
            f[j] = f_new[j]
        have_dense = True
        steps += 1
        t_old = t
        h_dense = t_new - t
        t, v_old, event, k_sample, ib, t_bound, status = after_step(
            DENSE_COLLOCATION, t_old, t_new, y_old, y, y, q, sf, si, event_direction, event_level,
            v_old, ytmp, sample_t, k_sample, samples_out, breaks, ib, t_bound, t1, steps,
            max_steps,
        )  # fmt: skip
        if event > 0.0 or status != 0:
            break

    pack_stats(stats, y, y_out, steps, nrej, nfev, njev, nlu, t, h_abs, event)
    return status, k_sample
