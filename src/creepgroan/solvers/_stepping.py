"""Compiled pieces shared by the stiff integrators (Radau IIA and the Rodas methods).

Everything around the step itself is the same in every integrator: the LU
factorisation of the iteration matrix, the initial step, the schedule knots a
step must end on, the dense output and what is done with it (sampling on the
output grid, locating the zero of the sliding velocity), and the statistics.
These functions are compiled once (cached) and called by every kernel, rather
than compiled into each: that is most of the compile time a second kernel saves.
Inlining the ones called from one place only (``inline="always"``) saved no compile
time (measured): Numba post-processes the whole caller again after every inlined
call, which costs what the callee's own compilation would.

The dense outputs differ; ``kind`` says whose the polynomial is, both stored as
three vectors ``q`` (3, n) beside the step's start ``y_old`` and end ``y_new``:

* :data:`DENSE_COLLOCATION` (Radau IIA): ``y_old + q0 x + q1 x^2 + q2 x^3``;
* :data:`DENSE_ROSENBROCK` (Rodas): ``(1 - x) y_old + x (y_new + (1 - x) (q0 + x (q1 + x q2)))``,

with ``x = (tau - t_old) / h``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from creepgroan.solvers._system import rhs, sliding_velocity

EPS = np.finfo(float).eps
#: ``kind`` of the collocation polynomial of Radau IIA.
DENSE_COLLOCATION = 0
#: ``kind`` of the continuous extension of the Rosenbrock methods.
DENSE_ROSENBROCK = 1


@njit(cache=True, error_model="numpy")
def lu_factor(a, piv):
    """In-place LU factorisation with partial pivoting; returns False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best = abs(a[i, k])
                p = i
        piv[k] = p
        if best == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            lik = a[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
    return True


@njit(cache=True, inline="always", error_model="numpy")
def lu_solve(lu, piv, b):
    """Solve ``A x = b`` in place of ``b`` from :func:`lu_factor`'s output."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= lu[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= lu[i, j] * b[j]
        b[i] = acc / lu[i, i]


@njit(cache=True, inline="always", error_model="numpy")
def rms2(x, scale):
    """``sum (x_i / scale_i)^2``."""
    acc = 0.0
    for i in range(x.shape[0]):
        q = x[i] / scale[i]
        acc += q * q
    return acc


@njit(cache=True, error_model="numpy")
def initial_step(sf, si, t0, y0, f0, t_bound, rtol, atol):
    """Hairer & Wanner's starting step (as ``scipy.integrate``'s ``select_initial_step``)."""
    n = y0.shape[0]
    scale = np.empty(n)
    for i in range(n):
        scale[i] = atol[i] + abs(y0[i]) * rtol
    d0 = math.sqrt(rms2(y0, scale) / n)
    d1 = math.sqrt(rms2(f0, scale) / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, t_bound - t0)
    y1 = np.empty(n)
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    f1 = np.empty(n)
    rhs(t0 + h0, y1, sf, si, f1)
    for i in range(n):
        f1[i] -= f0[i]
    d2 = math.sqrt(rms2(f1, scale) / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.25
    return min(100.0 * h0, h1, t_bound - t0)


@njit(cache=True, inline="always", error_model="numpy")
def dense_eval(kind, tau, t_old, h, y_old, y_new, q, out):
    """The last step's dense output of ``kind`` at ``tau`` into ``out`` (may extrapolate)."""
    x = (tau - t_old) / h
    if kind == DENSE_COLLOCATION:
        x2 = x * x
        x3 = x2 * x
        for i in range(y_old.shape[0]):
            out[i] = y_old[i] + q[0, i] * x + q[1, i] * x2 + q[2, i] * x3
    else:
        x1 = 1.0 - x
        for i in range(y_old.shape[0]):
            out[i] = x1 * y_old[i] + x * (y_new[i] + x1 * (q[0, i] + x * (q[1, i] + x * q[2, i])))


@njit(cache=True, error_model="numpy")
def sample_start(t0, y, sample_t, k_sample, samples_out):
    """Rows of the output grid at or before ``t0`` take the initial state; the next row."""
    while k_sample < sample_t.shape[0] and sample_t[k_sample] <= t0:
        for i in range(y.shape[0]):
            samples_out[k_sample, i] = y[i]
        k_sample += 1
    return k_sample


@njit(cache=True, error_model="numpy")
def sample_dense(kind, t, t_old, h, y_old, y_new, q, sample_t, k_sample, samples_out):
    """Rows of the output grid up to ``t`` from the dense output; the next row."""
    while k_sample < sample_t.shape[0] and sample_t[k_sample] <= t:
        dense_eval(kind, sample_t[k_sample], t_old, h, y_old, y_new, q, samples_out[k_sample])
        k_sample += 1
    return k_sample


@njit(cache=True, error_model="numpy")
def start_integration(
    sf,
    si,
    t0,
    t1,
    y,
    f,
    breaks,
    sample_t,
    k_sample,
    samples_out,
    fixed_step,
    first_step,
    rtol,
    atol,
):
    """What every kernel does before its first step.

    Fills the output rows at or before ``t0``, finds the first knot a step must end on and
    chooses the first step (the fixed step, the caller's, or :func:`initial_step`).

    Returns
    -------
    tuple
        ``(k_sample, ib, t_bound, h_abs, nfev)``: the next output row, the knot index and
        the time the first step may not pass, the first step size and the right-hand-side
        evaluations spent choosing it.
    """
    k_sample = sample_start(t0, y, sample_t, k_sample, samples_out)
    ib, t_bound = first_knot(breaks, t0, t1)
    nfev = 0
    if fixed_step > 0.0:
        h_abs = fixed_step
    elif first_step > 0.0:
        h_abs = first_step
    else:
        h_abs = initial_step(sf, si, t0, y, f, t_bound, rtol, atol)
        nfev = 1
    return k_sample, ib, t_bound, h_abs, nfev


@njit(cache=True, error_model="numpy")
def first_knot(breaks, t0, t1):
    """``(index, t_bound)``: the first knot after ``t0`` a step must end on (or ``t1``)."""
    ib = 0
    while ib < breaks.shape[0] and breaks[ib] <= t0:
        ib += 1
    t_bound = t1
    if ib < breaks.shape[0] and breaks[ib] < t1:
        t_bound = breaks[ib]
    return ib, t_bound


@njit(cache=True, error_model="numpy")
def next_knot(breaks, ib, t1):
    """``(index, t_bound)`` after a step ended on the knot ``breaks[ib]``."""
    ib += 1
    t_bound = t1
    if ib < breaks.shape[0] and breaks[ib] < t1:
        t_bound = breaks[ib]
    return ib, t_bound


@njit(cache=True, error_model="numpy")
def event_start(t, y, sf, si, event_level):
    """Sliding velocity minus the event level at the start; 0 (not armed) on the surface."""
    v = sliding_velocity(t, y, sf, si) - event_level
    if abs(v) <= 1e-10 * abs(event_level):
        # Starting on the event surface (e.g. restarting at the last event): not armed yet.
        return 0.0
    return v


@njit(cache=True, error_model="numpy")
def crossed(event_direction, v_old, v_new):
    """Whether the step crossed the event surface in ``event_direction`` (2, -1 or +1)."""
    if event_direction == 2:
        return v_old != 0.0 and v_new * v_old <= 0.0
    if event_direction < 0:
        return v_old > 0.0 and v_new <= 0.0
    return v_old < 0.0 and v_new >= 0.0


@njit(cache=True, error_model="numpy")
def locate_event(
    kind, t_old, t, v_old, v_new, h, y_old, y_new, q, sf, si, event_level, ytmp, y_out
):  # fmt: skip
    """Zero of the sliding velocity (minus the level) on the dense output of the last step.

    Illinois regula falsi between ``t_old`` and ``t``; writes the state there
    into ``y_out`` and returns the time.
    """
    ta = t_old
    tb = t
    va = v_old
    vb = v_new
    side = 0
    tc = tb
    for _ in range(100):
        tc = (ta * vb - tb * va) / (vb - va)
        if not (ta < tc < tb):
            tc = 0.5 * (ta + tb)
        dense_eval(kind, tc, t_old, h, y_old, y_new, q, ytmp)
        vc = sliding_velocity(tc, ytmp, sf, si) - event_level
        if vc * vb > 0.0:
            tb = tc
            vb = vc
            if side == -1:
                va *= 0.5
            side = -1
        elif vc * va > 0.0:
            ta = tc
            va = vc
            if side == 1:
                vb *= 0.5
            side = 1
        else:
            break
        if tb - ta <= 4.0 * EPS * max(abs(tb), 1.0):
            break
    # ``ytmp`` holds the dense output at the last ``tc`` (one inlined copy of it fewer).
    for i in range(ytmp.shape[0]):
        y_out[i] = ytmp[i]
    return tc


@njit(cache=True, error_model="numpy")
def after_step(
    kind, t_old, t_new, y_old, y_end, y, q, sf, si, event_direction, event_level, v_old, ytmp,
    sample_t, k_sample, samples_out, breaks, ib, t_bound, t1, steps, max_steps,
):  # fmt: skip
    """What follows an accepted step from ``t_old`` to ``t_new`` (``y`` holds its end state).

    With an event armed (``event_direction != 0``), a crossing of the level in the step is
    located on the dense output: ``y`` and the returned time become the event's. Then the
    output rows up to that time are sampled; without an event, the next schedule knot is
    taken when the step ended on one, and the step budget is checked.

    Returns ``(t, v_old, event, k_sample, ib, t_bound, status)``: the time reached, the
    sliding velocity minus the level there (for the next step), 1.0 if an event ended the
    step, the next output row, the knot index and bound, and 3 if the step budget is spent
    before ``t1`` (else 0).
    """
    t = t_new
    h = t_new - t_old
    event = 0.0
    status = 0
    if event_direction != 0:
        v_new = sliding_velocity(t, y, sf, si) - event_level
        if crossed(event_direction, v_old, v_new):
            t = locate_event(
                kind, t_old, t, v_old, v_new, h, y_old, y_end, q, sf, si, event_level, ytmp, y
            )
            event = 1.0
        v_old = v_new
    k_sample = sample_dense(kind, t, t_old, h, y_old, y_end, q, sample_t, k_sample, samples_out)
    if event == 0.0:
        if t >= t_bound and t < t1:
            ib, t_bound = next_knot(breaks, ib, t1)
        if steps >= max_steps and t < t1:
            status = 3
    return t, v_old, event, k_sample, ib, t_bound, status


@njit(cache=True, error_model="numpy")
def pack_stats(stats, y, y_out, steps, rejected, nfev, njev, nlu, t, last_step, event):
    """``y_out = y`` and ``stats = [steps, rejected, nfev, njev, nlu, t_end, last_step, event]``."""
    for j in range(y.shape[0]):
        y_out[j] = y[j]
    stats[0] = steps
    stats[1] = rejected
    stats[2] = nfev
    stats[3] = njev
    stats[4] = nlu
    stats[5] = t
    stats[6] = last_step
    stats[7] = event
