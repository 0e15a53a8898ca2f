"""The compiled Radau IIA integrator against closed forms and independent references.

Every reference here comes from the physics, never from the integrator: the
matrix exponential of the linear structure, the damped-oscillator closed form
of the frictionless shaft (with the ``I dOmega0/dt`` forcing of a speed ramp),
and, for the nonlinear contact laws, ``scipy.integrate.solve_ivp(DOP853)`` on
a right-hand side written out below from the thesis equations (Eq. 3.39-3.43,
Dahl from Table 1.2), not taken from the package.

Conventions (guide): ``dtheta = Omega0 t - theta``, state of the 2-DOF model
``[dtheta, x, dtheta_dot, x_dot, z]``, sliding velocity
``v = (Omega0 - dtheta_dot) r - x_dot``, shaft
``I dtheta'' + d dtheta' + k dtheta = r F_R + I dOmega0/dt``, pad
``m x'' + d_x x' + k_x x = F_R``.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from creepgroan.errors import SolverError
from creepgroan.friction import Bristle, Dahl, Frictionless
from creepgroan.models import OneDof, Pad, Schedule, Shaft, TwoDof
from creepgroan.solvers.smooth import CompiledSystem, integrate

# Table 3.1 (illustrative 2-DOF): I, k_theta, d_theta, r; m, k_x, d_x.
T31_SHAFT = (1.0, 100.0, 1.0, 1.0)
T31_PAD = (0.1, 1000.0, 10.0)
# Idealized brake rig (Tables 4.1 + 4.3), pad mass 0.3 kg: a stiff structure.
IDEAL_SHAFT = (0.2025, 1.036e4, 2.0, 0.15)
IDEAL_PAD = (0.3, 9.87e6, 3e3)


def two_dof(shaft=T31_SHAFT, pad=T31_PAD) -> TwoDof:
    return TwoDof(Shaft(*shaft), Pad(*pad))


def system(structure, law, speed=0.01, force=5.0) -> CompiledSystem:
    return CompiledSystem.from_parts(
        structure.mechanics(), law, Schedule.coerce(speed), Schedule.coerce(force)
    )


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def orders(errors) -> np.ndarray:
    """Observed orders ``log2(e_h / e_{h/2})`` of a step-halving sequence."""
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def oscillator(t, x0, v0, inertia, damping, stiffness, x_particular=0.0):
    """Closed form of ``I x'' + d x' + k x = k x_p`` (underdamped), ``x`` and ``x'``.

    ``x = x_p + exp(-s t) (C1 cos wd t + C2 sin wd t)`` with ``s = d / 2I``,
    ``wd = sqrt(k/I - s^2)``, ``C1 = x0 - x_p``, ``C2 = (v0 + s C1) / wd``.
    """
    s = damping / (2.0 * inertia)
    wd = np.sqrt(stiffness / inertia - s * s)
    c1 = x0 - x_particular
    c2 = (v0 + s * c1) / wd
    e = np.exp(-s * t)
    cs, sn = np.cos(wd * t), np.sin(wd * t)
    x = x_particular + e * (c1 * cs + c2 * sn)
    xd = e * ((c2 * wd - s * c1) * cs - (c1 * wd + s * c2) * sn)
    return x, xd


def shaft_response(t, y0, shaft, knots, speeds):
    """Frictionless shaft under a piecewise-linear motor speed, piece by piece.

    On a piece with slope ``a`` the forcing ``I a`` is constant, so the
    particular solution is ``dtheta_p = I a / k``; the state is carried across
    each knot continuously (the speed is continuous, its slope jumps).
    """
    inertia, stiffness, damping, _ = shaft
    knots = np.asarray(knots, float)
    slopes = np.diff(speeds) / np.diff(knots)
    pieces = [(-np.inf, knots[0], 0.0)]
    pieces += [(a, b, s) for a, b, s in zip(knots[:-1], knots[1:], slopes, strict=True)]
    pieces += [(knots[-1], np.inf, 0.0)]
    out = np.empty((np.size(t), 2))
    for n, tt in enumerate(np.atleast_1d(t)):
        x, v, t_start = y0[0], y0[1], 0.0
        for _a, b, slope in pieces:
            if b <= t_start:
                continue
            xp = inertia * slope / stiffness
            if tt <= b:
                out[n] = oscillator(tt - t_start, x, v, inertia, damping, stiffness, xp)
                break
            x, v = oscillator(b - t_start, x, v, inertia, damping, stiffness, xp)
            t_start = b
    return out


# ----------------------------------------------------------------------------
# Independent nonlinear right-hand sides (thesis Eq. 3.39-3.43 and Table 1.2)
# ----------------------------------------------------------------------------

N_T31 = 5.0
SPEED_T31 = 0.05  # rad/s: fast enough that v stays > 0 (smooth problem)


def dahl_rhs(mu_d, sigma0):
    inertia, k, d, r = T31_SHAFT
    m, kx, dx = T31_PAD

    def f(t, y):
        dth, x, dthd, xd, z = y
        v = (SPEED_T31 - dthd) * r - xd
        zd = v - sigma0 * abs(v) * z / (mu_d * N_T31)
        fr = sigma0 * z
        return [
            dthd,
            xd,
            (-d * dthd - k * dth + r * fr) / inertia,
            (-dx * xd - kx * x + fr) / m,
            zd,
        ]

    return f


def bristle_rhs(mu_s, mu_d, v_s, alpha, sigma0, sigma1):
    inertia, k, d, r = T31_SHAFT
    m, kx, dx = T31_PAD

    def f(t, y):
        dth, x, dthd, xd, z = y
        v = (SPEED_T31 - dthd) * r - xd
        g0 = N_T31 * (mu_d + (mu_s - mu_d) * np.exp(-(abs(v / v_s) ** alpha))) / sigma0
        zd = v - z / g0 * abs(v)  # Eq. 3.41
        fr = sigma0 * z + sigma1 * zd  # Eq. 3.40
        return [
            dthd,
            xd,
            (-d * dthd - k * dth + r * fr) / inertia,
            (-dx * xd - kx * x + fr) / m,
            zd,
        ]

    return f


NONLINEAR_CASES = {
    # Soft contacts (sigma0 = 2000 N/m) keep the problem non-stiff so that the
    # asymptotic range of the fixed-step sequence lies above the reference's accuracy.
    "dahl": (Dahl(0.3, 2000.0), dahl_rhs(0.3, 2000.0), 2000.0),
    "bristle-alpha2": (
        Bristle(0.35, 0.3, 0.02, 2.0, 2000.0, 5.0),
        bristle_rhs(0.35, 0.3, 0.02, 2.0, 2000.0, 5.0),
        2000.0,
    ),
}


# ----------------------------------------------------------------------------
# Convergence order
# ----------------------------------------------------------------------------


def test_order_linear_two_dof_is_five():
    """Frictionless 2-DOF from a nonzero state: exact ``expm(A T) y0``; order 5 +- 0.3."""
    st = two_dof()
    cs = system(st, Frictionless())
    a = st.mechanics().state_matrix
    y0 = np.array([0.02, 0.003, -0.1, 0.05])
    t_end = 1.0
    exact = scipy.linalg.expm(a * t_end) @ y0
    errors = []
    for n in (20, 40, 80, 160, 320):
        seg = integrate(cs, y0, 0.0, t_end, rtol=1e-3, atol=1e-3 * np.abs(y0), fixed_step=t_end / n)
        assert seg.status == 0, seg.message
        assert seg.stats["steps"] == n
        errors.append(np.max(np.abs(seg.y_end - exact)) / np.max(np.abs(exact)))
    p = orders(errors)
    # measured: errors 4.9e-5 .. 4.7e-11, orders 4.995 5.002 5.002 5.001
    assert np.all(np.abs(p - 5.0) < 0.3), (errors, p)


@pytest.mark.parametrize("case", sorted(NONLINEAR_CASES))
def test_order_nonlinear_contact(case):
    """Dahl / bristle contact on the Table 3.1 2-DOF, sliding (v > 0), vs DOP853 rtol 1e-13."""
    law, f, sigma0 = NONLINEAR_CASES[case]
    cs = system(two_dof(), law, speed=SPEED_T31, force=N_T31)
    r = T31_SHAFT[3]
    fc = 0.3 * N_T31
    y0 = np.array(
        [r * fc / T31_SHAFT[1] * 1.2, fc / T31_PAD[1] * 0.8, 0.01, -0.01, 0.5 * fc / sigma0]
    )
    # The package's RHS is the thesis' one (a consistency check, not the reference).
    np.testing.assert_allclose(cs.rhs(0.0, y0), f(0.0, y0), rtol=1e-13, atol=1e-15)
    t_end = 1.0
    checks = np.linspace(0.0, t_end, 11)[1:]
    ref = solve_ivp(
        f, (0.0, t_end), y0, method="DOP853", rtol=1e-13, atol=1e-15 * np.abs(y0), dense_output=True
    )
    ref2 = solve_ivp(
        f, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-14 * np.abs(y0), t_eval=checks
    )
    grid = ref.sol(np.linspace(0.0, t_end, 2001))
    assert np.min((SPEED_T31 - grid[2]) * r - grid[3]) > 0.01  # sliding throughout: smooth
    scale = np.max(np.abs(grid), axis=1)
    exact = ref.sol(checks).T
    ref_err = np.max(np.abs(ref2.y.T - exact) / scale)
    errors = []
    for n in (80, 160, 320, 640, 1280):
        seg = integrate(
            cs, y0, 0.0, t_end, checks, rtol=1e-3, atol=1e-3 * scale, fixed_step=t_end / n
        )
        assert seg.status == 0, seg.message
        errors.append(np.max(np.abs(seg.samples - exact) / scale))
    # ref2 (10x looser) bounds the reference error from above: ~1.5e-12 measured
    assert errors[-1] > 20 * ref_err
    p = orders(errors)
    # measured (dahl): errors 7.9e-5 .. 9.5e-11, orders 4.68 4.97 5.00 5.01
    # measured (bristle): errors 7.3e-5 .. 8.8e-11, orders 4.72 4.95 4.99 5.00
    assert np.all(p[-2:] >= 4.5), (errors, p)
    assert np.all(p[-2:] <= 5.5), (errors, p)


# ----------------------------------------------------------------------------
# Error estimate and adaptive accuracy
# ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("shaft", "pad", "steps"),
    [
        (T31_SHAFT, T31_PAD, np.logspace(-3.5, -1.0, 11)),
        (IDEAL_SHAFT, IDEAL_PAD, np.logspace(-5.5, -1.0, 10)),
    ],
    ids=["table-3.1", "idealized-brake"],
)
def test_error_estimate_bounds_true_local_error(shaft, pad, steps):
    """One step from an exact state: true local error <= the filtered embedded estimate.

    Compared in the controller's norm (RMS of the error scaled by the state),
    over step sizes from the asymptotic range (``h omega << 1``) to well past
    the stiff pad mode (``h omega_pad ~ 500``); steps whose true error is at
    round-off level are left out.
    """
    st = two_dof(shaft, pad)
    mech = st.mechanics()
    cs = system(st, Frictionless())
    w = np.sqrt(np.diag(mech.stiffness) / np.diag(mech.mass))
    y0 = np.array([1e-3, 1e-5, 1e-3 * w[0], -1e-5 * w[1]])
    scale = np.abs(y0)
    checked = 0
    for h in steps:
        exact = scipy.linalg.expm(mech.state_matrix * h) @ y0
        seg = integrate(cs, y0, 0.0, h, rtol=1e-3, atol=1e-3 * scale, fixed_step=h)
        assert seg.status == 0
        true = rms((seg.y_end - exact) / scale)
        est = rms(seg.error_estimate / scale)
        if true < 1e-13:
            continue
        checked += 1
        assert true <= est, (h, true, est)
    assert checked >= 7


def _adaptive_problem(shaft, pad):
    st = two_dof(shaft, pad)
    mech = st.mechanics()
    cs = system(st, Frictionless(), speed=0.2)
    w = np.sqrt(np.diag(mech.stiffness) / np.diag(mech.mass))
    y0 = np.array([1e-3, 1e-5, 1e-3 * w[0], -1e-5 * w[1]])
    t_end = 20 * 2 * np.pi / w[0]
    times = np.linspace(0.0, t_end, 501)
    exact = np.array([scipy.linalg.expm(mech.state_matrix * t) @ y0 for t in times])
    return cs, y0, t_end, times, exact


# nfev measured with this kernel (== scipy's Radau on the same problem, to +-1), x 1.25.
NFEV_BUDGET = {
    ("table-3.1", 1e-6): 5_700,
    ("table-3.1", 1e-7): 10_000,
    ("table-3.1", 1e-8): 17_800,
    ("table-3.1", 1e-9): 31_600,
    ("table-3.1", 1e-10): 56_400,
    ("idealized-brake", 1e-6): 7_500,
    ("idealized-brake", 1e-7): 13_300,
    ("idealized-brake", 1e-8): 23_700,
    ("idealized-brake", 1e-9): 42_100,
    ("idealized-brake", 1e-10): 74_100,
}


@pytest.mark.parametrize("rtol", [1e-6, 1e-7, 1e-8, 1e-9, 1e-10])
@pytest.mark.parametrize(
    ("name", "shaft", "pad"),
    [("table-3.1", T31_SHAFT, T31_PAD), ("idealized-brake", IDEAL_SHAFT, IDEAL_PAD)],
)
def test_adaptive_run_meets_tolerance(name, shaft, pad, rtol):
    """20 shaft periods: the global error vs ``expm`` stays within 10 (rtol |y| + atol)."""
    cs, y0, t_end, times, exact = _adaptive_problem(shaft, pad)
    atol = rtol * np.abs(y0)
    seg = integrate(cs, y0, 0.0, t_end, times, rtol=rtol, atol=atol)
    assert seg.status == 0 and seg.n_samples == times.size
    ratio = np.max(np.abs(seg.samples - exact) / (rtol * np.abs(exact) + atol))
    # measured: 0.20 .. 0.31
    assert ratio < 10.0, ratio
    assert seg.stats["nfev"] < NFEV_BUDGET[name, rtol], seg.stats


# ----------------------------------------------------------------------------
# Linear limit, breakpoints
# ----------------------------------------------------------------------------

SHAFT_1DOF = (1.0, 100.0, 1.0, 0.5)  # I, k, d, r (Table 3.1 shaft, r = 0.5 m)


@pytest.mark.parametrize(
    "speed",
    [Schedule.constant(0.01), Schedule.ramp(0.0, 1.5, 0.01, 0.61)],
    ids=["constant", "ramp"],
)
def test_frictionless_shaft_is_damped_oscillator(speed):
    """``I dth'' + d dth' + k dth = I dOmega0/dt``: the ramp shifts the centre to ``I a / k``."""
    cs = CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(), Frictionless(), speed, Schedule.constant(5.0)
    )
    y0 = np.array([0.003, -0.05])
    times = np.linspace(0.0, 1.5, 751)
    exact = shaft_response(times, y0, SHAFT_1DOF, speed.times, speed.values)
    seg = integrate(cs, y0, 0.0, 1.5, times, rtol=1e-11, atol=1e-11 * np.array([0.005, 0.05]))
    assert seg.status == 0
    rel = np.max(np.abs(seg.samples - exact), axis=0) / np.max(np.abs(exact), axis=0)
    # measured: ~1e-11
    assert np.all(rel < 1e-9), rel


def test_frictionless_pad_is_damped_oscillator():
    """The 2-DOF pad without friction: ``m x'' + d_x x' + k_x x = 0``, untouched by the shaft."""
    st = two_dof()
    cs = system(st, Frictionless(), speed=Schedule.ramp(0.0, 1.0, 0.01, 0.2))
    y0 = np.array([0.01, 2e-4, 0.1, -0.03])
    times = np.linspace(0.0, 1.0, 501)
    scale = np.array([0.01, 2e-4, 0.1, 0.03])
    seg = integrate(cs, y0, 0.0, 1.0, times, rtol=1e-11, atol=1e-11 * scale)
    m, kx, dx = T31_PAD
    x, xd = oscillator(times, y0[1], y0[3], m, dx, kx)
    assert np.max(np.abs(seg.samples[:, 1] - x)) < 1e-9 * np.max(np.abs(x))
    assert np.max(np.abs(seg.samples[:, 3] - xd)) < 1e-9 * np.max(np.abs(xd))


KINKED = Schedule((0.0, 0.3, 0.7), (0.1, 0.1, 0.9))  # hold, ramp at 2 rad/s^2, hold


def _kinked_system():
    return CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(), Frictionless(), KINKED, Schedule.constant(5.0)
    )


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_breakpoints_keep_accuracy_across_kinks(rtol):
    """Speed kinks at 0.3 s and 0.7 s (jumps of dOmega0/dt): accurate and without rejections."""
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    times = np.linspace(0.0, 1.2, 1201)
    exact = shaft_response(times, y0, SHAFT_1DOF, KINKED.times, KINKED.values)
    atol = rtol * np.array([0.01, 0.1])
    seg = integrate(cs, y0, 0.0, 1.2, times, rtol=rtol, atol=atol)
    assert seg.status == 0
    err = np.max(np.abs(seg.samples - exact) / (rtol * np.abs(exact) + atol))
    assert err < 10.0, err
    # The steps end on the knots; each stage sees the slope of its own piece.
    assert seg.stats["rejected"] <= 2, seg.stats


def test_segment_ending_on_a_knot_needs_no_rejections():
    """``t1`` on a knot (how ``simulate`` chunks): the step into it must not see the next slope.

    Regression: the last Radau stage (``c = 1``) was evaluated at the knot with
    the right-hand slope, an O(h) error the controller then removed by
    shrinking the step to ~1e-6 s with ~20 rejections.
    """
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    atol = 1e-8 * np.array([0.01, 0.1])
    for t0, t1 in ((0.0, 0.3), (0.3, 0.7)):
        seg = integrate(cs, y0, t0, t1, rtol=1e-8, atol=atol)
        exact = shaft_response([t1], [0.001, 0.1], SHAFT_1DOF, KINKED.times, KINKED.values)[0]
        assert seg.stats["rejected"] == 0, seg.stats
        assert seg.stats["last_step"] > 1e-4, seg.stats
        np.testing.assert_allclose(seg.y_end, exact, rtol=0, atol=10 * 1e-8 * np.abs(exact).max())
        y0 = seg.y_end


def test_fixed_step_order_across_kinks():
    """A fixed grid through the knots keeps order 5 (an O(h) stage error would give 1)."""
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    exact = shaft_response([1.2], y0, SHAFT_1DOF, KINKED.times, KINKED.values)[0]
    errors = []
    for n in (24, 48, 96, 192):
        seg = integrate(
            cs, y0, 0.0, 1.2, rtol=1e-3, atol=1e-3 * np.array([0.01, 0.1]), fixed_step=1.2 / n
        )
        assert seg.status == 0
        errors.append(np.max(np.abs(seg.y_end - exact)) / np.max(np.abs(exact)))
    p = orders(errors)
    # measured: orders ~5.0
    assert np.all(np.abs(p - 5.0) < 0.3), (errors, p)


# ----------------------------------------------------------------------------
# Zero sliding velocity event
# ----------------------------------------------------------------------------


def test_stop_at_zero_velocity_matches_closed_form():
    """1-DOF, no friction: ``v = r (Omega0 - dth')`` with ``dth'`` of the damped oscillator."""
    inertia, k, d, r = SHAFT_1DOF
    speed = 0.01
    cs = CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(),
        Frictionless(),
        Schedule.constant(speed),
        Schedule.constant(5.0),
    )
    y0 = np.array([0.01, 0.0])

    def v_exact(t):
        return r * (speed - oscillator(t, y0[0], y0[1], inertia, d, k)[1])

    grid = np.linspace(0.0, 1.0, 10001)
    vg = v_exact(grid)
    i = np.flatnonzero(vg[1:] * vg[:-1] <= 0)[0]
    t_star = brentq(v_exact, grid[i], grid[i + 1], xtol=1e-300, rtol=8.9e-16, maxiter=500)
    seg = integrate(
        cs, y0, 0.0, 1.0, rtol=1e-12, atol=1e-12 * np.array([0.01, 0.1]), stop_at_zero_velocity=True
    )
    assert seg.status == 0 and seg.event
    # measured: 3e-15 relative
    assert abs(seg.t_end - t_star) <= 1e-12 * t_star, (seg.t_end, t_star)
    assert abs(cs.sliding_velocity(seg.t_end, seg.y_end)) < 1e-12 * r * speed * 100
    x, xd = oscillator(t_star, y0[0], y0[1], inertia, d, k)
    np.testing.assert_allclose(seg.y_end, [x, xd], rtol=1e-10)


def test_no_event_without_zero_crossing():
    """A small oscillation never reverses the sliding: the run reaches t1 without an event."""
    cs = CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(),
        Frictionless(),
        Schedule.constant(0.01),
        Schedule.constant(5.0),
    )
    seg = integrate(cs, [1e-4, 0.0], 0.0, 1.0, rtol=1e-8, stop_at_zero_velocity=True)
    assert seg.status == 0 and not seg.event and seg.t_end == 1.0


# ----------------------------------------------------------------------------
# Failure modes
# ----------------------------------------------------------------------------


def _stiff_stick_slip():
    st = two_dof(IDEAL_SHAFT, IDEAL_PAD)
    law = Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5)
    cs = system(st, law, speed=0.2, force=2520.0)
    f0 = 0.999 * 0.334 * 2520.0
    y0 = np.array([(0.15 * f0 - 2.0 * 0.2) / 1.036e4, f0 / 9.87e6, 0.2, 0.0, f0 / 3.97e8])
    return cs, y0


def test_step_budget_gives_status_3_quickly():
    cs, y0 = _stiff_stick_slip()
    integrate(cs, y0, 0.0, 1e-4)  # load (or compile) the kernel outside the timing
    # CPU seconds of this process: wall time also counts the other processes of a loaded
    # machine.
    start = time.process_time()
    seg = integrate(cs, y0, 0.0, 2.0, rtol=1e-8, max_steps=10)
    assert time.process_time() - start < 5.0
    assert seg.status == 3
    assert "step budget" in seg.message
    assert seg.stats["steps"] == 10
    assert 0.0 < seg.t_end < 2.0
    assert np.all(np.isfinite(seg.y_end))
    with pytest.raises(SolverError, match="step budget"):
        integrate(cs, y0, 0.0, 2.0, rtol=1e-8, max_steps=10, raise_on_failure=True)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_initial_state_raises(bad):
    cs, y0 = _stiff_stick_slip()
    y0 = y0.copy()
    y0[2] = bad
    with pytest.raises(SolverError, match="not finite"):
        integrate(cs, y0, 0.0, 0.1)


def test_bad_arguments_raise():
    cs, y0 = _stiff_stick_slip()
    with pytest.raises(SolverError, match="entries"):
        integrate(cs, y0[:3], 0.0, 0.1)
    with pytest.raises(SolverError, match="t1 > t0"):
        integrate(cs, y0, 0.1, 0.1)
    with pytest.raises(SolverError, match="rtol"):
        integrate(cs, y0, 0.0, 0.1, rtol=0.0)
