"""Switch method for set-valued friction vs the thesis' closed forms and independent references.

Conventions (guide): ``dtheta = Omega0 t - theta``, ``v = (Omega0 - dtheta_dot) r - xdot``,
``I dtheta_dd + d dtheta_d + k dtheta = F_R r``. Errata applied: 2 (the stick bound is a force,
``|k dtheta + d dtheta_dot| <= mu_s N r``), 3 (amplitudes carry ``1/k_theta``), 4 (2-DOF stick
equation ``(m + I/r^2) xdd + d_x xdot + k_x x = (k_theta dtheta + d_theta dtheta_dot)/r``).
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from creepgroan.errors import ParameterError, SolverError
from creepgroan.friction import Bristle, Coulomb, Stribeck
from creepgroan.models import Chain, Modal, Mode, OneDof, Pad, Schedule, Shaft, TwoDof
from creepgroan.solvers.switch import REVERSAL, SLIP, STICK, SwitchResult, solve_switch

# Table 3.1 (friction coefficients with guide errata 1: mu_s = 0.35, mu_d = 0.3)
I_D, K_TH, D_TH, R, N0, MU_S, MU_D, OMEGA = 1.0, 100.0, 1.0, 1.0, 5.0, 0.35, 0.3, 0.01
M_PAD, K_X, D_X = 0.1, 1000.0, 10.0


def one_dof(damping=D_TH, radius=R, inertia=I_D, stiffness=K_TH):
    return OneDof(Shaft(inertia, stiffness, damping, radius)).mechanics()


def two_dof(d_theta=D_TH, d_x=D_X):
    return TwoDof(Shaft(I_D, K_TH, d_theta, R), Pad(M_PAD, K_X, d_x)).mechanics()


def times_of(res: SwitchResult, kind: str) -> np.ndarray:
    return np.array([e.time for e in res.events if e.kind == kind])


# ---------------------------------------------------------------------------------------------
# 1-DOF, undamped: Eq. 3.8-3.12 (errata 3)


@pytest.mark.parametrize("radius", [1.0, 0.4])
def test_one_dof_undamped_matches_stick_slip_closed_forms(radius):
    n_force = N0
    mech = one_dof(damping=0.0, radius=radius)
    w0 = math.sqrt(K_TH / I_D)
    delta = n_force * (MU_S - MU_D) * radius / K_TH  # offset of break-away from equilibrium
    amp = math.sqrt(OMEGA**2 / w0**2 + delta**2)  # Eq. 3.9, errata 3
    rate_amp = math.sqrt(OMEGA**2 + w0**2 * delta**2)  # Eq. 3.9 (rate), errata 3
    t_st = 2 * n_force * (MU_S - MU_D) * radius / (OMEGA * K_TH)  # Eq. 3.11
    t_sl = 2 / w0 * math.asin(OMEGA / rate_amp) + math.pi / w0  # Eq. 3.10
    t_p = t_st + t_sl  # Eq. 3.8, 3.12
    t_first = MU_S * n_force * radius / (K_TH * OMEGA)  # from dtheta = 0: k dtheta = mu_s N r

    t1 = t_first + 4.2 * t_p
    res = solve_switch(
        mech, Coulomb(MU_S, MU_D), OMEGA, n_force, [0.0, OMEGA], True, 0.0, t1, [0.0, t1]
    )
    breaks, sticks = times_of(res, SLIP), times_of(res, STICK)
    assert res.n_stick_slip_transitions == len(breaks) == 5
    assert res.n_slip_stick_transitions == len(sticks) == 4
    assert res.n_reversals == 0
    assert breaks[0] == pytest.approx(t_first, rel=1e-13)
    np.testing.assert_allclose(sticks - breaks[:-1], t_sl, rtol=1e-12)
    np.testing.assert_allclose(breaks[1:] - sticks, t_st, rtol=1e-12)
    np.testing.assert_allclose(np.diff(breaks), t_p, rtol=1e-12)
    # the printed Eq. 3.9 (without 1/k_theta) would be wrong by orders of magnitude
    assert math.sqrt(OMEGA**2 / w0**2 + (n_force * (MU_S - MU_D) * radius) ** 2) > 10 * amp

    # amplitudes: sample a slip phase at the extremes predicted by the closed form
    theta_e = n_force * MU_D * radius / K_TH
    phi = math.atan2(delta * w0, OMEGA)  # dtheta - theta_e = amp sin(w0 (t - t_b) + phi)
    tb = breaks[1]
    t_max = tb + (math.pi / 2 - phi) / w0
    t_rate = tb + (math.pi - phi) / w0
    t_min = tb + (1.5 * math.pi - phi) / w0
    eps = 1e-4 / w0
    probe = np.array([t_max - eps, t_max, t_max + eps, t_rate, t_min - eps, t_min, t_min + eps])
    res2 = solve_switch(
        mech, Coulomb(MU_S, MU_D), OMEGA, n_force, [0.0, OMEGA], True, 0.0, t1, probe
    )
    th, rate = res2.states[:, 0], res2.states[:, 1]
    assert not res2.stick.any()
    assert th[1] - theta_e == pytest.approx(amp, rel=1e-10)
    assert th[5] - theta_e == pytest.approx(-amp, rel=1e-10)
    assert th[1] > max(th[0], th[2]) and th[5] < min(th[4], th[6])
    assert rate[3] == pytest.approx(-rate_amp, rel=1e-10)
    assert abs(rate[1]) < 1e-10 * rate_amp
    # stick phases: Eq. 3.7, dtheta_dot = Omega0 and the bounds of dtheta
    ev = res.events
    for e in ev:
        if e.kind == SLIP:
            assert e.state[0] == pytest.approx(MU_S * n_force * radius / K_TH, rel=1e-12)
        else:
            assert e.state[0] == pytest.approx(theta_e - delta, rel=1e-10)
        assert e.state[1] == pytest.approx(OMEGA, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    inertia=st.floats(0.05, 5.0),
    stiffness=st.floats(10.0, 1e4),
    radius=st.floats(0.05, 1.0),
    n_force=st.floats(1.0, 5e3),
    mu_d=st.floats(0.1, 0.6),
    gap=st.floats(0.005, 0.2),
    omega=st.floats(1e-3, 0.5),
)
def test_one_dof_undamped_period_property(inertia, stiffness, radius, n_force, mu_d, gap, omega):
    """Eq. 3.10-3.12 (errata 3) over random parameters: stick, slip time and period."""
    mu_s = mu_d + gap
    mech = one_dof(damping=0.0, radius=radius, inertia=inertia, stiffness=stiffness)
    w0 = math.sqrt(stiffness / inertia)
    delta = n_force * gap * radius / stiffness
    rate_amp = math.sqrt(omega**2 + w0**2 * delta**2)
    t_st = 2 * delta / omega
    t_sl = 2 / w0 * math.asin(omega / rate_amp) + math.pi / w0
    th_b = mu_s * n_force * radius / stiffness  # start sticking, just before break-away
    t1 = 0.1 * t_st + 2.5 * (t_st + t_sl)
    res = solve_switch(mech, Coulomb(mu_s, mu_d), omega, n_force, [th_b - 0.1 * delta, omega],
                       True, 0.0, t1, [0.0])  # fmt: skip
    breaks, sticks = times_of(res, SLIP), times_of(res, STICK)
    assert breaks.size >= 2 and sticks.size >= 2 and res.n_reversals == 0
    assert breaks[0] == pytest.approx(0.05 * t_st, rel=1e-9)
    # Durations are differences of event times. A slip -> stick crossing meets v = 0 with
    # the slope |dv/dt| = r k delta / I, so a rounding-level error eps r rate_amp of v moves it
    # by eps rate_amp I / (k delta): ill-conditioned (not inaccurate) when Omega0 >> omega0
    # delta (measured up to 11x that bound; the trajectory stays exact, the next break-away
    # is on time to 1e-15 s).
    tol = 1e-12 * (t_st + t_sl) + 100 * np.finfo(float).eps * rate_amp * inertia / (
        stiffness * delta
    )
    np.testing.assert_allclose(sticks - breaks[: sticks.size], t_sl, rtol=1e-9, atol=tol)
    np.testing.assert_allclose(breaks[1:] - sticks[: breaks.size - 1], t_st, rtol=1e-9, atol=tol)


# ---------------------------------------------------------------------------------------------
# 1-DOF, damped: trajectory against Eq. 3.6 / 3.7 written out here


def thesis_one_dof(inertia, k, d, r, n_force, mu_s, mu_d, omega0, theta0, t_end):
    """Piecewise solution from Eq. 3.6 (slip) and 3.7 (stick), started sticking at t = 0.

    Returns a list of pieces ``(t_start, t_stop, kind, data)`` and the event list.
    """
    dd = d / (2 * inertia)
    w_th = math.sqrt(k / inertia - dd**2)
    theta_e = n_force * r * mu_d / k
    pieces, events = [], []
    t_l0, th_l0, rate_l0, stick = 0.0, theta0, omega0, True
    while t_l0 < t_end:
        if stick:
            # break-away where k dtheta + d Omega0 = mu_s N r (errata 2), dtheta = th0 + Omega0 t
            t_b = t_l0 + ((mu_s * n_force * r - d * omega0) / k - th_l0) / omega0
            pieces.append((t_l0, t_b, "stick", th_l0))
            events.append((t_b, SLIP))
            th_l0, rate_l0 = th_l0 + omega0 * (t_b - t_l0), omega0
            t_l0, stick = t_b, False
            continue
        c1 = th_l0 - theta_e
        c2 = (rate_l0 + dd * c1) / w_th

        def rate(t, c1=c1, c2=c2, t_l0=t_l0):
            # d/dt of the angle of Eq. 3.6. The printed rate has -(w C1 - d/(2I) C2) sin(...);
            # differentiating the printed angle gives -(w C1 + d/(2I) C2) sin(...) (a sign slip
            # repeated in Eq. 3.13 and 3.17; see test_printed_rate_of_eq_3_6_is_not_the_derivative)
            s = t - t_l0
            return (
                (w_th * c2 - dd * c1) * math.cos(w_th * s)
                - (w_th * c1 + dd * c2) * math.sin(w_th * s)
            ) * math.exp(-dd * s)

        def angle(t, c1=c1, c2=c2, t_l0=t_l0):
            s = t - t_l0
            return math.exp(-dd * s) * (c1 * math.cos(w_th * s) + c2 * math.sin(w_th * s)) + theta_e

        h = math.pi / w_th / 64
        s = h
        while rate(t_l0 + s) - omega0 < 0.0:
            s += h
        t_s = brentq(lambda t: rate(t) - omega0, t_l0 + s - h, t_l0 + s, xtol=1e-15, rtol=1e-15)
        pieces.append((t_l0, t_s, "slip", (angle, rate)))
        th_s = angle(t_s)
        assert abs(k * th_s + d * omega0) <= mu_s * n_force * r  # sticks again (Eq. 3.3)
        events.append((t_s, STICK))
        t_l0, th_l0, stick = t_s, th_s, True
    return pieces, events


def test_one_dof_damped_trajectory_matches_eq_3_6_and_3_7():
    t1 = 6.0
    pieces, ref_events = thesis_one_dof(I_D, K_TH, D_TH, R, N0, MU_S, MU_D, OMEGA, 0.0, t1)
    ts = np.arange(0, 6000) / 1000.0
    res = solve_switch(one_dof(), Coulomb(MU_S, MU_D), OMEGA, N0, [0.0, OMEGA], True, 0.0, t1, ts)
    ref = np.empty((ts.size, 2))
    ref_stick = np.empty(ts.size, dtype=bool)
    for i, t in enumerate(ts):
        t_a, _, kind, data = next(p for p in pieces if p[0] <= t < p[1])
        if kind == "stick":
            ref[i] = data + OMEGA * (t - t_a), OMEGA
        else:
            ref[i] = data[0](t), data[1](t)
        ref_stick[i] = kind == "stick"
    ours = [(e.time, e.kind) for e in res.events]
    ref_ev = [e for e in ref_events if e[0] < t1]
    assert [k for _, k in ours] == [k for _, k in ref_ev]
    assert len(ours) >= 8  # several cycles
    np.testing.assert_allclose([t for t, _ in ours], [t for t, _ in ref_ev], rtol=1e-12)
    np.testing.assert_array_equal(res.stick, ref_stick)
    scale = np.abs(ref).max(axis=0)
    err = np.abs(res.states - ref).max(axis=0) / scale
    assert err.max() < 1e-9, err
    # friction force: mu_d N in slip, (k dtheta + d Omega0)/r in stick (Eq. 3.3-3.5)
    f_ref = np.where(ref_stick, (K_TH * ref[:, 0] + D_TH * OMEGA) / R, MU_D * N0)
    np.testing.assert_allclose(res.friction_force, f_ref, rtol=1e-9)
    assert np.abs(res.sliding_velocity[res.stick]).max() < 1e-15


def test_printed_rate_of_eq_3_6_is_not_the_derivative():
    """Erratum (not in the guide): the printed rate of Eq. 3.6 is not d/dt of its angle."""
    dd = D_TH / (2 * I_D)
    w_th = math.sqrt(K_TH / I_D - dd**2)
    c1, c2, s, h = 0.002, 0.001, 0.3, 1e-6

    def angle(s):
        return math.exp(-dd * s) * (c1 * math.cos(w_th * s) + c2 * math.sin(w_th * s))

    numeric = (angle(s + h) - angle(s - h)) / (2 * h)
    cs, sn, ex = math.cos(w_th * s), math.sin(w_th * s), math.exp(-dd * s)
    printed = ((w_th * c2 - dd * c1) * cs - (w_th * c1 - dd * c2) * sn) * ex
    corrected = ((w_th * c2 - dd * c1) * cs - (w_th * c1 + dd * c2) * sn) * ex
    assert corrected == pytest.approx(numeric, rel=1e-8)
    assert abs(printed - numeric) > 1e-3 * abs(numeric)


# ---------------------------------------------------------------------------------------------
# independent event-driven references (solve_ivp, DOP853)


def reference_run(model, y0, stick0, t_end, sign0=1):
    """Event-driven reference with scipy's DOP853 (rtol 1e-12) and its own event functions.

    ``model`` supplies ``slip_rhs(t, y, sign)``, ``stick_rhs(t, ys)``, ``velocity(y)``,
    ``stick_force(y)`` (full state at ``v = 0``), ``to_stick``, ``from_stick``,
    ``stick_force_reduced(ys)``, ``bound``.
    """
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-15, dense_output=True)
    t, y, stick, sign = 0.0, np.asarray(y0, float), stick0, sign0
    pieces, events = [], []
    while t < t_end:
        if stick:

            def up(tt, ys):
                return model.stick_force_reduced(ys) - model.bound

            def down(tt, ys):
                return -model.stick_force_reduced(ys) - model.bound

            for ev in (up, down):
                ev.terminal, ev.direction = True, 1
            sol = solve_ivp(
                model.stick_rhs, (t, t_end), model.to_stick(y), events=[up, down], **opts
            )
            pieces.append((t, sol.t[-1], True, lambda tt, s=sol.sol: model.from_stick(s(tt))))
            if sol.status != 1:
                break
            k = 0 if sol.t_events[0].size else 1
            t, y = sol.t_events[k][0], model.from_stick(sol.y_events[k][0])
            sign, stick = (1 if k == 0 else -1), False
            events.append((t, SLIP))
        else:

            def vel(tt, yy, s=sign):
                return s * model.velocity(yy)

            vel.terminal, vel.direction = True, -1
            sol = solve_ivp(lambda tt, yy, s=sign: model.slip_rhs(tt, yy, s), (t, t_end), y,
                            events=[vel], **opts)  # fmt: skip
            pieces.append((t, sol.t[-1], False, sol.sol))
            if sol.status != 1:
                break
            t, y = sol.t_events[0][0], sol.y_events[0][0]
            f = model.stick_force(y)
            if abs(f) <= model.bound:
                stick = True
                events.append((t, STICK))
            else:
                sign = 1 if f > 0 else -1
                events.append((t, REVERSAL))
    return pieces, events


def sample_reference(pieces, ts):
    out = []
    for t in ts:
        piece = next((p for p in pieces if p[0] <= t < p[1]), pieces[-1])
        out.append(piece[3](t))
    return np.array(out)


class TwoDofThesis:
    """Eq. 3.14 (slip) and Eq. 3.15/3.16 with guide errata 4 (stick), Table 3.1 values."""

    def __init__(self, d_theta, d_x, n_force=N0, mu_s=MU_S, mu_d=MU_D):
        self.dt, self.dx, self.mu_d, self.n_force = d_theta, d_x, mu_d, n_force
        self.bound = mu_s * n_force

    def velocity(self, y):
        return (OMEGA - y[2]) * R - y[3]

    def slip_rhs(self, t, y, sign):
        th, x, thd, xd = y
        f = self.n_force * self.mu_d * sign
        return [
            thd,
            xd,
            (f * R - self.dt * thd - K_TH * th) / I_D,
            (f - self.dx * xd - K_X * x) / M_PAD,
        ]

    # stick: reduced state [dtheta, x, xdot]; dtheta_dot = Omega0 - xdot / r
    def stick_acc(self, ys):
        th, x, xd = ys
        thd = OMEGA - xd / R
        return ((K_TH * th + self.dt * thd) / R - self.dx * xd - K_X * x) / (M_PAD + I_D / R**2)

    def stick_rhs(self, t, ys):
        return [OMEGA - ys[2] / R, ys[2], self.stick_acc(ys)]

    def stick_force_reduced(self, ys):
        return M_PAD * self.stick_acc(ys) + self.dx * ys[2] + K_X * ys[1]

    def stick_force(self, y):
        return self.stick_force_reduced(self.to_stick(y))

    @staticmethod
    def to_stick(y):
        return np.array([y[0], y[1], y[3]])

    @staticmethod
    def from_stick(ys):
        ys = np.asarray(ys)
        return np.array([ys[0], ys[1], OMEGA - ys[2] / R, ys[2]])


@pytest.mark.parametrize(("d_theta", "d_x"), [(D_TH, D_X), (0.4, 0.01)])
def test_two_dof_matches_independent_reference(d_theta, d_x):
    model = TwoDofThesis(d_theta, d_x)
    y0 = [0.015, 0.0, OMEGA, 0.0]
    t1 = 3.5
    pieces, ref_events = reference_run(model, y0, True, t1)
    ts = np.arange(0, 3500) / 1000.0
    res = solve_switch(two_dof(d_theta, d_x), Coulomb(MU_S, MU_D), OMEGA, N0, y0, True, 0.0, t1, ts)
    ours = [(e.time, e.kind) for e in res.events]
    assert [k for _, k in ours] == [k for _, k in ref_events]
    assert res.n_stick_slip_transitions >= 2 and res.n_slip_stick_transitions >= 2
    np.testing.assert_allclose([t for t, _ in ours], [t for t, _ in ref_events], rtol=1e-9)
    ref = sample_reference(pieces, ts)
    scale = np.abs(ref).max(axis=0)
    err = np.abs(res.states - ref).max(axis=0) / scale
    assert err.max() < 1e-8, err  # measured 2e-10 (the reference's accuracy)
    # the stick force of the solver equals Eq. 3.15/3.16's m xdd + d_x xdot + k_x x
    for e in res.events:
        assert e.stick_force == pytest.approx(model.stick_force(e.state), rel=1e-10, abs=1e-12)
        if e.kind == SLIP:
            assert abs(e.stick_force) == pytest.approx(MU_S * N0, rel=1e-12)


def test_two_dof_stick_reduces_to_errata_4():
    """In stick the solver obeys (m + I/r^2) xdd + d_x xdot + k_x x = (k dth + d dth_d)/r."""
    model = TwoDofThesis(D_TH, D_X)
    ts = np.linspace(0.0, 0.5, 501)
    y0 = [0.0, 0.0, OMEGA, 0.0]
    res = solve_switch(two_dof(), Coulomb(MU_S, MU_D), OMEGA, N0, y0, True, 0.0, 0.5, ts)
    assert res.stick.all()
    sol = solve_ivp(model.stick_rhs, (0, 0.5), model.to_stick(y0), method="DOP853", rtol=1e-12,
                    atol=1e-16, t_eval=ts)  # fmt: skip
    ref = np.array([model.from_stick(y) for y in sol.y.T])
    np.testing.assert_allclose(res.states, ref, rtol=1e-8, atol=1e-13)
    f_ref = [model.stick_force(y) for y in ref]
    np.testing.assert_allclose(res.friction_force, f_ref, rtol=1e-8, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# energy balance


def test_energy_balance_over_cycles_with_ramps():
    """Friction work = motor work - damper dissipation - change of stored energy (2-DOF).

    Absolute-frame energy E = I (Omega0 - dth_d)^2 / 2 + m xd^2 / 2 + k dth^2 / 2 + k_x x^2 / 2,
    motor power Omega0 (k dth + d dth_d) (torque of the shaft at the motor end), damper power
    d dth_d^2 + d_x xd^2, friction removes F_R v. Holds with a time-varying Omega0 too.
    """
    mech = two_dof()
    speed = Schedule((0.0, 2.0, 5.0), (OMEGA, 1.3 * OMEGA, 1.3 * OMEGA))
    force = Schedule((0.0, 1.5, 5.0), (N0, N0, 1.2 * N0))
    law = Coulomb(MU_S, MU_D)
    y0 = [0.015, 0.0, OMEGA, 0.0]
    t1 = 5.0
    first = solve_switch(mech, law, speed, force, y0, True, 0.0, t1, [0.0])
    breaks = times_of(first, SLIP)
    assert breaks.size >= 4
    ta, tb = breaks[0], breaks[3]
    cuts = [t for t in [e.time for e in first.events] + [1.5, 2.0] if ta < t < tb]
    edges = np.unique(np.concatenate([[ta, tb], cuts]))
    gx, gw = np.polynomial.legendre.leggauss(20)
    nodes, weights = [], []
    for lo, hi in itertools.pairwise(edges):
        m = max(1, math.ceil((hi - lo) / 0.01))
        sub = np.linspace(lo, hi, m + 1)
        for a, b in itertools.pairwise(sub):
            nodes.append(0.5 * (b - a) * gx + 0.5 * (a + b))
            weights.append(0.5 * (b - a) * gw)
    nodes, weights = np.concatenate(nodes), np.concatenate(weights)
    ts = np.concatenate([[ta], nodes, [tb]])
    res = solve_switch(mech, law, speed, force, y0, True, 0.0, t1, ts)
    assert [e.time for e in res.events] == [e.time for e in first.events]
    th, x, thd, xd = res.states.T
    om = speed(ts)
    v = (om - thd) * R - xd
    p_fric = res.friction_force * v
    p_motor = om * (K_TH * th + D_TH * thd)
    p_damp = D_TH * thd**2 + D_X * xd**2
    energy = 0.5 * (I_D * (om - thd) ** 2 + M_PAD * xd**2 + K_TH * th**2 + K_X * x**2)
    w_fric = weights @ p_fric[1:-1]
    w_motor = weights @ p_motor[1:-1]
    w_damp = weights @ p_damp[1:-1]
    d_energy = energy[-1] - energy[0]
    assert w_fric > 0
    rel = abs(w_fric - (w_motor - w_damp - d_energy)) / w_fric
    assert rel < 1e-6, rel
    assert rel < 1e-9  # measured 7e-16: the closed form is exact


# ---------------------------------------------------------------------------------------------
# equilibrium (no stick) and time-varying inputs


@pytest.mark.parametrize("structure", ["one-dof", "two-dof"])
def test_low_normal_force_settles_at_static_deflection(structure):
    n_force = 0.2  # rate amplitude around equilibrium stays below Omega0: never sticks
    mech = one_dof() if structure == "one-dof" else two_dof()
    y0 = np.zeros(mech.n_states)
    res = solve_switch(mech, Coulomb(MU_S, MU_D), OMEGA, n_force, y0, False, 0.0, 60.0,
                       [0.0, 30.0, 60.0])  # fmt: skip
    assert res.events == () and not res.stick.any()
    assert res.sliding_velocity.min() > 0
    theta_s = n_force * MU_D * R / K_TH
    assert res.final_state[0] == pytest.approx(theta_s, rel=1e-10)
    assert abs(res.final_state[mech.n_positions]) < 1e-14
    if structure == "two-dof":
        assert res.final_state[1] == pytest.approx(n_force * MU_D / K_X, rel=1e-10)
    np.testing.assert_allclose(res.friction_force, MU_D * n_force, rtol=1e-15)


@pytest.mark.parametrize("slope", [-2.0, 1.0])
def test_normal_force_ramp_moves_break_away(slope):
    """1-DOF stick: dtheta = th0 + Omega0 t, break-away at k dtheta + d Omega0 = mu_s N(t) r."""
    th0, n0, t_knot = 0.0, 6.0, 2.0
    force = Schedule((0.0, t_knot), (n0, n0 + slope * t_knot))
    radius = 0.5
    mech = one_dof(radius=radius)
    t_star = (MU_S * n0 * radius - K_TH * th0 - D_TH * OMEGA) / (
        K_TH * OMEGA - MU_S * slope * radius
    )
    assert 0 < t_star < t_knot
    ts = np.linspace(0.0, t_star * 0.999, 200)
    res = solve_switch(mech, Coulomb(MU_S, MU_D), OMEGA, force, [th0, OMEGA], True, 0.0,
                       t_star + 0.01, ts)  # fmt: skip
    assert res.stick.all()
    ev = res.events[0]
    assert ev.kind == SLIP and ev.sign == 1
    assert ev.time == pytest.approx(t_star, rel=1e-13)
    assert ev.stick_force == pytest.approx(MU_S * force(t_star), rel=1e-13)
    np.testing.assert_allclose(res.states[:, 0], th0 + OMEGA * ts, rtol=1e-13, atol=1e-16)
    f_ref = (K_TH * res.states[:, 0] + D_TH * OMEGA) / radius
    np.testing.assert_allclose(res.friction_force, f_ref, rtol=1e-12)


def test_speed_ramp_and_knot_break_away():
    """Stick through a speed ramp (quadratic dtheta) and a knot; break-away after the knot."""
    om_a, om_b, t_knot = 0.01, 0.004, 1.0
    speed = Schedule((0.0, t_knot), (om_a, om_a + om_b * t_knot))
    mech = one_dof()
    th_knot = om_a * t_knot + 0.5 * om_b * t_knot**2
    om_end = om_a + om_b * t_knot
    # after the knot: k (th_knot + om_end s) + d om_end = mu_s N r
    t_star = t_knot + ((MU_S * N0 * R - D_TH * om_end) / K_TH - th_knot) / om_end
    res = solve_switch(mech, Coulomb(MU_S, MU_D), speed, N0, [0.0, om_a], True, 0.0, t_star + 0.1,
                       np.linspace(0, t_star, 101))  # fmt: skip
    assert res.events[0].kind == SLIP
    assert res.events[0].time == pytest.approx(t_star, rel=1e-13)
    s = np.linspace(0, t_star, 101)[:-1]
    th_ref = np.where(s < t_knot, om_a * s + 0.5 * om_b * s**2, th_knot + om_end * (s - t_knot))
    np.testing.assert_allclose(res.states[:-1, 0], th_ref, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(res.states[:-1, 1], speed(s), rtol=1e-12)
    # and a break-away during the ramp (quadratic): k (om_a t + om_b t^2/2) + d (om_a + om_b t)
    n_low = 0.5
    a2, a1, a0 = 0.5 * K_TH * om_b, K_TH * om_a + D_TH * om_b, D_TH * om_a - MU_S * n_low * R
    t_q = (-a1 + math.sqrt(a1**2 - 4 * a2 * a0)) / (2 * a2)
    assert 0 < t_q < t_knot
    res = solve_switch(mech, Coulomb(MU_S, MU_D), speed, n_low, [0.0, om_a], True, 0.0, 1.0, [0.0])
    assert res.events[0].time == pytest.approx(t_q, rel=1e-13)


def test_start_exactly_at_rest_chooses_the_mode_by_the_stick_condition():
    law = Coulomb(MU_S, MU_D)
    ts = np.linspace(0.0, 3.0, 301)
    a = solve_switch(one_dof(), law, OMEGA, N0, [0.0, OMEGA], False, 0.0, 3.0, ts)
    b = solve_switch(one_dof(), law, OMEGA, N0, [0.0, OMEGA], True, 0.0, 3.0, ts)
    assert a.stick[0] and [e.time for e in a.events] == [e.time for e in b.events]
    np.testing.assert_array_equal(a.states, b.states)
    # beyond the bound at rest: break-away at t0 in the direction of F_stick
    th_hi = 1.1 * MU_S * N0 * R / K_TH
    c = solve_switch(one_dof(), law, OMEGA, N0, [th_hi, OMEGA], True, 0.0, 0.1, [0.0, 0.05])
    assert c.events[0].time == 0.0 and c.events[0].kind == SLIP and c.events[0].sign == 1
    assert not c.stick.any() and c.sliding_velocity[1] > 0


def test_coulomb_damped_oscillator_reverses_without_sticking():
    """Omega0 = 0: the turning points fall by 2 mu_d N r / k every pi / omega0 (no stick)."""
    mech = one_dof(damping=0.0)
    w0 = math.sqrt(K_TH / I_D)
    e = MU_D * N0 * R / K_TH
    a0 = 0.1
    res = solve_switch(mech, Coulomb(MU_S, MU_D), 0.0, N0, [a0, 0.0], True, 0.0, 1.5, [0.0, 1.5])
    kinds = [ev.kind for ev in res.events]
    turning = [a0]
    while abs(turning[-1]) * K_TH > MU_S * N0 * R:
        turning.append(2 * e * math.copysign(1, turning[-1]) - turning[-1])
    assert kinds == [SLIP] + [REVERSAL] * (len(turning) - 2) + [STICK]
    assert res.n_reversals == len(turning) - 2 >= 2
    for j, ev in enumerate(res.events):
        assert ev.time == pytest.approx(j * math.pi / w0, abs=1e-14)
        assert ev.state[0] == pytest.approx(turning[j], rel=1e-12)
    assert res.final_stick and res.final_state[0] == pytest.approx(turning[-1], rel=1e-12)


# ---------------------------------------------------------------------------------------------
# chain and modal structures


class SecondOrderReference:
    """Generic reference from ``M, D, K, B_F``: stick by the saddle-point (KKT) system.

    ``[[M, -B_F], [w, 0]] [qdd, F] = [-D qd - K q, 0]`` with ``v = r Omega0 + w . qd``.
    """

    def __init__(self, mech, n_force, mu_s, mu_d, omega0):
        m = mech.n_positions
        self.m, self.mech, self.omega0 = m, mech, omega0
        self.w = mech.velocity_output[m:]
        self.kkt = np.block([[mech.mass, -mech.force_vector[:, None]], [self.w[None, :], 0.0]])
        self.minv = np.linalg.inv(mech.mass)
        self.n_force, self.mu_d = n_force, mu_d
        self.bound = mu_s * n_force

    def velocity(self, y):
        return mech_r(self.mech) * self.omega0 + self.w @ y[self.m :]

    def slip_rhs(self, t, y, sign):
        q, qd = y[: self.m], y[self.m :]
        f = sign * self.mu_d * self.n_force
        mech = self.mech
        return np.concatenate([qd, self.minv @ (mech.force_vector * f - mech.damping @ qd -
                                                mech.stiffness @ q)])  # fmt: skip

    def _kkt(self, y):
        q, qd = y[: self.m], y[self.m :]
        rhs = np.concatenate([-self.mech.damping @ qd - self.mech.stiffness @ q, [0.0]])
        return np.linalg.solve(self.kkt, rhs)

    def stick_rhs(self, t, y):
        return np.concatenate([y[self.m :], self._kkt(y)[:-1]])

    def stick_force(self, y):
        return self._kkt(y)[-1]

    stick_force_reduced = stick_force

    @staticmethod
    def to_stick(y):
        return np.asarray(y, float)

    from_stick = to_stick


def mech_r(mech):
    return mech.radius


SHAFT_31 = Shaft(I_D, K_TH, D_TH, R)
SHAFT_REAL = Shaft(0.225, 9380.0, 1.8, 0.15)  # Eq. 5.23
MODES_REAL = tuple(
    Mode(*p)
    for p in [(0.01028, 150, 3.234e5), (0.07617, 359.3, 6.434e6), (0.1334, 144.9, 1.432e7),
              (0.06125, 543.7, 1.475e8)]
)  # fmt: skip

CASES = {
    "chain": dict(
        mech=Chain(SHAFT_31, (0.1, 0.5, 0.3), (1000.0, 5000.0, 2e4), 1e-3).mechanics(),
        law=(MU_S, MU_D), n_force=N0, omega=OMEGA, t1=3.5, th0=0.015,
    ),
    "modal": dict(
        mech=Modal(SHAFT_REAL, MODES_REAL).mechanics(),
        law=(0.365, 0.335), n_force=500.0, omega=0.05, t1=0.16, th0=0.0,
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(CASES))
def test_chain_and_modal_stick_slip_consistent_and_match_reference(case):
    cfg = CASES[case]
    mech, (mu_s, mu_d), n_force, omega = cfg["mech"], cfg["law"], cfg["n_force"], cfg["omega"]
    m = mech.n_positions
    y0 = np.zeros(mech.n_states)
    y0[0], y0[m] = cfg["th0"], omega
    t1 = cfg["t1"]
    ts = np.linspace(0.0, t1, 2001)
    res = solve_switch(mech, Coulomb(mu_s, mu_d), omega, n_force, y0, True, 0.0, t1, ts)
    assert res.n_stick_slip_transitions >= 2 and res.n_slip_stick_transitions >= 2
    v_scale = mech.radius * omega
    assert np.abs(res.sliding_velocity[res.stick]).max() < 1e-12 * max(v_scale, 1.0)
    assert res.stick.any() and not res.stick.all()
    ref_model = SecondOrderReference(mech, n_force, mu_s, mu_d, omega)
    for e in res.events:
        assert abs(ref_model.velocity(e.state)) < 1e-13 * max(v_scale, 1.0)
        f_kkt = ref_model.stick_force(e.state)  # saddle point, not the solver's projection
        assert e.stick_force == pytest.approx(f_kkt, rel=1e-9, abs=1e-9 * n_force)
        if e.kind == SLIP:
            assert abs(f_kkt) == pytest.approx(mu_s * n_force, rel=1e-9)
        elif e.kind == STICK:
            assert abs(f_kkt) <= mu_s * n_force
    # in stick the friction force is the constraint force, within the bound
    assert np.abs(res.friction_force[res.stick]).max() <= mu_s * n_force * (1 + 1e-12)
    np.testing.assert_allclose(np.abs(res.friction_force[~res.stick]), mu_d * n_force, rtol=1e-14)
    # against the independent reference, over the first events
    pieces, ref_events = reference_run(ref_model, y0, True, t1)
    ours = [(e.time, e.kind) for e in res.events]
    assert [k for _, k in ours] == [k for _, k in ref_events]
    np.testing.assert_allclose([t for t, _ in ours], [t for t, _ in ref_events], rtol=1e-8)
    ref = sample_reference(pieces, ts)
    err = np.abs(res.states - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() < 1e-7, err  # measured 7e-11 (chain), 5e-9 (modal)


# ---------------------------------------------------------------------------------------------
# sampling, performance, validation


def test_uniform_and_scattered_sample_times_agree():
    mech = two_dof()
    law = Coulomb(MU_S, MU_D)
    y0 = [0.015, 0.0, OMEGA, 0.0]
    ts = np.arange(0, 30001) / 10000.0
    res = solve_switch(mech, law, OMEGA, N0, y0, True, 0.0, 3.0, ts)
    pick = np.array([0, 17, 5000, 12345, 20001, 29999, 30000])
    res2 = solve_switch(mech, law, OMEGA, N0, y0, True, 0.0, 3.0, ts[pick])
    np.testing.assert_allclose(res2.states, res.states[pick], rtol=1e-11, atol=1e-15)
    np.testing.assert_array_equal(res2.stick, res.stick[pick])
    np.testing.assert_allclose(res2.friction_force, res.friction_force[pick], rtol=1e-11)
    np.testing.assert_array_equal(res.final_state, res.states[-1])


def test_results_do_not_depend_on_the_bracketing_step():
    """No time-step error: event times and samples agree for 6 to 64 steps per period."""
    cfg = CASES["chain"]
    mech = cfg["mech"]
    y0 = np.zeros(mech.n_states)
    y0[0], y0[mech.n_positions] = cfg["th0"], OMEGA
    ts = np.linspace(0.0, 3.5, 701)
    runs = [
        solve_switch(
            mech, Coulomb(MU_S, MU_D), OMEGA, N0, y0, True, 0.0, 3.5, ts, steps_per_period=spp
        )
        for spp in (6, 16, 64)
    ]
    ref = runs[1]
    for res in runs[::2]:
        assert [e.kind for e in res.events] == [e.kind for e in ref.events]
        np.testing.assert_allclose([e.time for e in res.events], [e.time for e in ref.events],
                                   rtol=1e-13)  # fmt: skip
        err = np.abs(res.states - ref.states).max(axis=0) / np.abs(ref.states).max(axis=0)
        assert err.max() < 1e-10, err


def test_compiled_propagators_match_scipy_expm():
    from scipy.linalg import expm, matrix_balance

    from creepgroan.solvers.switch import _expm_table, _expmv

    mech = Modal(SHAFT_REAL, MODES_REAL).mechanics()
    n = mech.n_states
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = mech.state_matrix
    m[:n, n] = 0.335 * 500.0 * mech.force_input
    m[:n, n + 1] = 0.335 * 20.0 * mech.force_input
    m[n + 1, n] = 1.0
    bal, (scale, _) = matrix_balance(m, permute=False, separate=True)
    z = np.concatenate([np.linspace(1e-5, 2e-5, n // 2), np.linspace(1e-3, 2e-3, n // 2), [1, 0.1]])
    for dt in (1e-7, 3e-5, 1e-3, 0.05):
        ref = expm(m * dt)
        table = _expm_table(bal, scale, dt, 1, 3)
        for j in range(3):
            e_ref = expm(m * dt * (j + 1))
            err = np.abs(scale[:, None] ** -1 * (table[j] - e_ref) * scale[None, :]).max()
            assert err < 1e-12 * max(1.0, np.abs(bal).max() * dt * (j + 1)), (dt, j, err)
        zv = scale * _expmv(bal, dt, z / scale)
        np.testing.assert_allclose(zv, ref @ z, rtol=1e-12, atol=1e-14 * np.abs(ref @ z).max())


def test_two_seconds_at_20_khz_is_fast():
    mech = Modal(SHAFT_REAL, MODES_REAL).mechanics()
    y0 = np.zeros(mech.n_states)
    y0[mech.n_positions] = 0.05
    ts = np.arange(40000) / 20000.0
    law = Coulomb(0.365, 0.335)
    solve_switch(mech, law, 0.05, 500.0, y0, True, 0.0, 0.01, ts[:200])  # warm caches
    # CPU seconds of this process (wall time also counts the other processes of a loaded
    # machine); 20 times what one core needs
    start = time.process_time()
    res = solve_switch(mech, law, 0.05, 500.0, y0, True, 0.0, 2.0, ts)
    elapsed = time.process_time() - start
    assert res.n_stick_slip_transitions > 20
    assert elapsed < 3.0


def test_invalid_inputs_raise_parameter_error():
    mech = one_dof()
    law = Coulomb(MU_S, MU_D)
    ok = dict(speed=OMEGA, normal_force=N0, y0=[0.0, OMEGA], stick0=True, t0=0.0, t1=1.0,
              sample_times=[0.0, 0.5])  # fmt: skip
    solve_switch(mech, law, **ok)
    bad = [
        dict(y0=[0.0]),
        dict(y0=[0.0, math.nan]),
        dict(y0=[0.0, 0.0]),  # stick0 but v != 0
        dict(t1=0.0),
        dict(sample_times=[0.5, 0.2]),
        dict(sample_times=[0.0, 2.0]),
        dict(normal_force=Schedule((0.0, 1.0), (1.0, -1.0))),
        dict(speed="fast"),
    ]
    for change in bad:
        with pytest.raises(ParameterError):
            solve_switch(mech, law, **{**ok, **change})
    with pytest.raises(ParameterError, match="set-valued"):
        solve_switch(mech, Bristle(MU_S, MU_D, 0.005, 1.0, 5e4, 100.0), **ok)
    with pytest.raises(ParameterError, match="max_events"):
        solve_switch(mech, law, **ok, max_events=0)


def test_event_budget_raises_solver_error_naming_time_and_state():
    mech = one_dof(damping=0.0)
    with pytest.raises(SolverError, match=r"t = .* s; state: torsion_angle=") as info:
        solve_switch(mech, Coulomb(MU_S, MU_D), OMEGA, N0, [0.0, OMEGA], True, 0.0, 20.0, [0.0],
                     max_events=3)  # fmt: skip
    assert "more than 3" in str(info.value)


# ---------------------------------------------------------------------------------------------
# velocity-dependent kinetic branch (Stribeck, Eq. 3.23): Radau slip phases


class OneDofStribeck:
    """1-DOF reference: slip I dth_dd + d dth_d + k dth = N mu(|v|) r sgn(v) (Eq. 3.2, 3.23)."""

    def __init__(self, law, n_force):
        self.law, self.n_force = law, n_force
        self.bound = law.mu_static * n_force

    def velocity(self, y):
        return (OMEGA - y[1]) * R

    def slip_rhs(self, t, y, sign):
        mu = float(self.law.kinetic_coefficient(abs(self.velocity(y))))
        return [y[1], (sign * self.n_force * mu * R - D_TH * y[1] - K_TH * y[0]) / I_D]

    def stick_rhs(self, t, ys):
        return [OMEGA]

    def stick_force_reduced(self, ys):
        return (K_TH * ys[0] + D_TH * OMEGA) / R

    def stick_force(self, y):
        return self.stick_force_reduced(y[:1])

    @staticmethod
    def to_stick(y):
        return np.array([y[0]])

    @staticmethod
    def from_stick(ys):
        return np.array([np.asarray(ys)[0], OMEGA])


def test_stribeck_slip_phases_by_radau_match_reference():
    pytest.importorskip("creepgroan.solvers.smooth")
    law = Stribeck(MU_S, MU_D, 0.005, 1.0)
    model = OneDofStribeck(law, N0)
    t1 = 4.0
    ts = np.arange(0, 4000) / 1000.0
    y0 = [0.0, OMEGA]
    res = solve_switch(one_dof(), law, OMEGA, N0, y0, True, 0.0, t1, ts, rtol=1e-10)
    pieces, ref_events = reference_run(model, y0, True, t1)
    ours = [(e.time, e.kind) for e in res.events]
    assert [k for _, k in ours] == [k for _, k in ref_events]
    assert res.n_stick_slip_transitions >= 3
    # measured with rtol=1e-10: 8e-13 in the event times, 2e-10 in the states
    np.testing.assert_allclose([t for t, _ in ours], [t for t, _ in ref_events], rtol=1e-9)
    ref = sample_reference(pieces, ts)
    err = np.abs(res.states - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() < 1e-7, err
    assert np.abs(res.sliding_velocity[res.stick]).max() < 1e-15
    slip = ~res.stick
    mu = law.kinetic_coefficient(np.abs(res.sliding_velocity[slip]))
    f_ref = N0 * mu * np.sign(res.sliding_velocity[slip])
    np.testing.assert_allclose(res.friction_force[slip], f_ref, rtol=1e-12)
    for e in res.events:
        if e.kind == SLIP:
            assert abs(e.stick_force) == pytest.approx(MU_S * N0, rel=1e-12)
