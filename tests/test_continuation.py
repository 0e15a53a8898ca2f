"""Continuation of periodic orbits checked against independent truth.

The one-dof idealized brake (thesis 3.2.1 structure, Table 4.1/4.3 values) at 0.2 rad/s:
the branch born at the subcritical Hopf point of steady sliding, through the fold
(the I/II boundary) onto the stable stick-slip branch. Truths: the eigenvalue root of
the Jacobian (Hopf point), bisected simulations from stick (I/II boundary), the
simulated limit cycle, first-order averaging (Eq. 3.34-3.35), the matrix exponential
of a linear system (monodromy), the group property of the Floquet multipliers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from creepgroan.analysis.averaging import SlipOscillator, hopf_normal_force, slip_cycle_amplitude
from creepgroan.analysis.continuation import (
    ContinuationSettings,
    Family,
    boundary_curve,
    continuation,
)
from creepgroan.analysis.continuation.orbit import flow
from creepgroan.analysis.limit_cycle import CycleSettings, cycle_boundary, find_stick_slip_cycle
from creepgroan.analysis.stability import critical_normal_force, stability
from creepgroan.errors import ParameterError
from creepgroan.friction import Frictionless
from creepgroan.io.presets import resolve_model
from creepgroan.models import BAR

SPEED = 0.2


@pytest.fixture(scope="module")
def one_dof():
    return resolve_model("idealized-brake", ["model.type=one-dof"])


@pytest.fixture(scope="module")
def branch(one_dof):
    return continuation(one_dof, "pressure", 1.0, 4.0, speed=SPEED)


def test_monodromy_of_a_linear_system_is_the_matrix_exponential(one_dof):
    # no friction: y' = A y, so y(T) = expm(A T) y0 and dy(T)/dT = A y(T)
    model = one_dof.replace(friction=Frictionless())
    fam = Family.of(model, "pressure", speed=SPEED)
    sysc = fam.system(3.0)
    a = sysc.jacobian(0.0, np.zeros(2))
    y0 = np.array([1e-3, 0.05])
    period = 0.03
    phi = scipy.linalg.expm(a * period)
    scale = np.array([1e-3, 0.2])
    errors = []
    for m in (10, 20, 200):
        fl = flow(sysc, y0, period, np.linspace(0, 1, m + 1), scale)
        errors.append(np.abs(fl.sensitivity[:, :2] - phi).max() / np.abs(phi).max())
    assert errors[-1] < 1e-10
    assert 20 < errors[0] / errors[1] < 45  # fifth order at the mesh points (2^5 = 32)
    assert np.allclose(fl.end, phi @ y0, rtol=1e-10, atol=1e-16)
    assert np.allclose(fl.sensitivity[:, 2], a @ fl.end, rtol=1e-9)


def test_hopf_point_from_the_vanishing_orbits_is_the_eigenvalue_root(one_dof, branch):
    # the orbits' parameter against amplitude^2 extrapolated to zero amplitude
    n_c = critical_normal_force(one_dof, SPEED)
    p_c = n_c / (BAR * one_dof.pressure_area)
    a2 = branch.amplitude[1:4] ** 2
    p = branch.parameter[1:4]
    coef = np.polyfit(a2, p, 2)
    assert abs(coef[-1] - p_c) / p_c < 1e-6
    assert abs(branch.hopf - p_c) / p_c < 1e-9
    omega = stability(one_dof, speed=SPEED, normal_force=n_c).eigenvalues[0].imag
    t_coef = np.polyfit(a2, branch.period[1:4], 2)
    assert abs(t_coef[-1] * omega / (2 * math.pi) - 1) < 1e-6


def test_fold_is_the_bisected_i_ii_boundary_of_simulations_from_stick(one_dof, branch):
    fold = branch.first("fold")
    bisected = cycle_boundary(one_dof, (2.3, 2.6), speed=SPEED, rel_tol=1e-3)
    assert abs(fold - bisected) / bisected < 5e-3
    # the subcritical picture: the fold lies below the Hopf point, the orbits between
    # the Hopf point and the fold are unstable, those above the fold stable
    assert fold < branch.hopf
    k = branch.events["fold"][0]["index"]
    assert not branch.stable[1 : k + 1].any()
    assert branch.stable[k + 2 :].all()


def test_stable_branch_is_the_simulated_limit_cycle(one_dof, branch):
    p = 3.5
    cycle = find_stick_slip_cycle(
        one_dof, speed=SPEED, pressure=p, settings=CycleSettings(rtol=1e-8, tol=1e-7)
    )
    st = branch.stable
    amp = np.interp(p, branch.parameter[st], branch.amplitude[st])
    period = np.interp(p, branch.parameter[st], branch.period[st])
    assert abs(amp / cycle.amplitude - 1) < 5e-3
    assert abs(period / cycle.period - 1) < 5e-3


def test_floquet_multipliers_of_the_stable_branch(branch):
    assert np.all(branch.trivial_error < 1e-6)
    st = branch.stable
    assert st.sum() >= 5
    for mu, err in zip(branch.multipliers[st], branch.trivial_error[st], strict=True):
        k = int(np.argmin(np.abs(mu - 1)))
        assert err < 1e-6
        assert np.all(np.abs(np.delete(mu, k)) < 1.0)
    # the unstable branch has exactly one multiplier outside the unit circle
    unstable = ~st
    unstable[0] = False
    for mu in branch.multipliers[unstable]:
        k = int(np.argmin(np.abs(mu - 1)))
        assert np.count_nonzero(np.abs(np.delete(mu, k)) > 1) == 1


@pytest.mark.parametrize("damping", [2.0, 0.5])
def test_orbits_near_the_hopf_point_follow_the_averaging(one_dof, damping):
    # First-order averaging (Eq. 3.34, full exponential) is exact to leading order in the
    # damping ratio D: the error near the Hopf point falls as the amplitude falls and its
    # limit scales with D (compare at the same load ratio N / N_hopf).
    model = resolve_model("idealized-brake", ["model.type=one-dof", f"shaft.damping={damping}"])
    n_c = critical_normal_force(model, SPEED)
    settings = ContinuationSettings(max_points=7, start_amplitude=0.02, max_step=0.05)
    b = continuation(model, "normal_force", 0.9 * n_c, 1.1 * n_c, speed=SPEED, settings=settings)
    osc = SlipOscillator.from_model(model)
    kappa = b.parameter[1:6] / n_c
    a_avg = slip_cycle_amplitude(osc, SPEED, kappa * hopf_normal_force(osc, SPEED))
    err = np.abs(b.amplitude[1:6] / 2 / a_avg - 1)
    assert np.all(np.diff(err) > 0), err  # amplitude grows along the branch
    assert err[0] < 0.75 * osc.damping_ratio, (err, osc.damping_ratio)


def test_no_hopf_point_in_the_range_is_an_error(one_dof):
    with pytest.raises(ParameterError, match="no Hopf point"):
        continuation(one_dof, "pressure", 3.5, 4.0, speed=SPEED)


def test_dataset_and_summary(branch):
    ds = branch.to_dataset()
    assert ds.attrs["fold"] == branch.first("fold")
    assert math.isfinite(ds.attrs["grazing"])
    assert ds.attrs["hopf"] == branch.hopf
    assert ds["pressure"].attrs["units"] == "bar"
    assert ds.multiplier_real.shape == (ds.sizes["point"], 3)
    text = branch.summary()
    for head in ("hopf: ", "grazing: ", "fold: "):
        assert any(line.startswith(head) for line in text.splitlines())


def test_boundary_curves_are_the_hopf_roots_and_the_bisected_cycle_boundary(one_dof):
    # both curves by pseudo-arclength continuation of their extended systems over
    # (speed, pressure); each ends exactly on the upper speed
    speeds = (0.15, 0.3)
    i_ii = boundary_curve(one_dof, "I/II", *speeds, points=3)
    ii_iii = boundary_curve(one_dof, "II/III", *speeds, points=3)
    area = BAR * one_dof.pressure_area
    assert ii_iii.speed.size >= 3 and i_ii.speed.size >= 3
    for curve in (i_ii, ii_iii):
        assert curve.speed[0] == pytest.approx(0.15, rel=1e-12)
        assert curve.speed[-1] == pytest.approx(0.3, rel=1e-9)
        assert np.all(np.diff(curve.speed) <= 1.1 * 0.075)
    for w, p23 in zip(ii_iii.speed, ii_iii.load, strict=True):
        assert abs(p23 * area / critical_normal_force(one_dof, w) - 1) < 1e-9
    p12 = i_ii.load[-1]
    bisected = cycle_boundary(one_dof, (0.97 * p12, 1.03 * p12), speed=0.3, rel_tol=1e-3)
    assert abs(p12 / bisected - 1) < 5e-3
    # an interior point of the I/II curve is the fold of the one-parameter branch there
    k = i_ii.speed.size // 2
    w = float(i_ii.speed[k])
    settings = ContinuationSettings(stop_at_fold=True)
    b = continuation(one_dof, "pressure", 0.7 * i_ii.load[k], 1.3 * i_ii.hopf[k], speed=w,
                     settings=settings)  # fmt: skip
    assert abs(b.first("fold") / i_ii.load[k] - 1) < 1e-4
    assert np.all(i_ii.load < i_ii.hopf)  # region II lies between them
    ds = i_ii.to_dataset()
    assert ds.boundary_12.attrs["units"] == "bar" and ds.attrs["method"] == "continuation"


def test_sensitivities_are_the_derivatives_of_the_discrete_flow(one_dof):
    # internal numerical differentiation: the kernel's columns against central differences
    # of the same discrete map (mesh fixed) on the nonlinear bristle system
    fam = Family.of(one_dof, "pressure", speed=SPEED)
    p, dp = 2.7, 1e-5
    sysc = fam.system(p)
    y_eq = fam.equilibrium(p)
    y0 = y_eq + np.array([4e-4, 0.0, 0.0])
    scale = sysc.typical_scales()
    tau = np.linspace(0, 1, 161)
    fl = flow(sysc, y0, 0.0276, tau, scale, shifted=fam.system(p + 1e-7), dp=1e-7)
    n = y0.size
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-6 * scale[j]
        fd = (flow(sysc, y0 + e, 0.0276, tau, scale, False).end
              - flow(sysc, y0 - e, 0.0276, tau, scale, False).end) / (2 * e[j])  # fmt: skip
        # (to 1e-6: the variational step needs the Jacobians of all three converged stages)
        assert np.allclose(fl.sensitivity[:, j], fd, rtol=1e-6, atol=1e-8 * np.abs(fd).max())
    up = flow(fam.system(p + dp), y0, 0.0276, tau, scale, False).end
    down = flow(fam.system(p - dp), y0, 0.0276, tau, scale, False).end
    fd = (up - down) / (2 * dp)
    assert np.allclose(fl.sensitivity[:, n + 1], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_a_model_file_key_as_the_parameter(one_dof):
    # continue in the shaft damping at 2.5 bar: the Hopf damping is the one whose
    # critical normal force (eigenvalue root along the load) is 2.5 bar
    settings = ContinuationSettings(max_points=4)
    b = continuation(
        one_dof, "shaft.damping", 1.0, 3.0, speed=SPEED, pressure=2.5, settings=settings
    )
    assert b.fixed == {"speed": SPEED, "pressure": 2.5} and b.unit == "SI"
    model = resolve_model("idealized-brake", ["model.type=one-dof", f"shaft.damping={b.hopf!r}"])
    n_c = critical_normal_force(model, SPEED)
    assert abs(n_c / (2.5 * BAR * one_dof.pressure_area) - 1) < 1e-8
    # less damping than at the Hopf point: steady sliding is unstable, the cycle born
    # there is unstable and lives on the stable (more damped) side
    assert np.all(b.parameter[1:] > b.hopf) and not b.stable[1:].any()


# --- the test functions of period doubling and torus on multipliers with a known crossing ---


class _Mechanics:
    radius = 0.1


class _System:
    mechanics = _Mechanics()

    def speed(self, t):
        return 1.0


class _Shooter:
    n = 4

    def system(self, p):
        return _System()


def _synthetic_branch(multipliers_of, s_values):
    """Points along the arclength ``s`` with the multipliers ``multipliers_of(s)`` (plus
    the trivial one) and parameter ``p = 1 + s``: no fold, no grazing."""
    from creepgroan.analysis.continuation.driver import Point
    from creepgroan.analysis.continuation.orbit import Orbit

    points = []
    for s in s_values:
        mu = np.concatenate([[1.0], multipliers_of(s)]).astype(complex)
        mu = mu[np.argsort(-np.abs(mu), kind="stable")]
        orbit = Orbit(
            parameter=1.0 + s, period=0.03 + 0.01 * s, state=np.zeros(4), tau=np.linspace(0, 1, 3),
            monodromy=np.eye(4), multipliers=mu, trivial=1.0 + 0j, amplitude=0.1 * (1 + s),
            min_speed=0.05, error=0.0,
        )  # fmt: skip
        tangent = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        points.append(Point(np.zeros(6), tangent, float(s), orbit))
    return points


def _events(multipliers_of):
    from creepgroan.analysis.continuation.events import locate_events

    points = _synthetic_branch(multipliers_of, np.linspace(0.0, 1.0, 9))
    return locate_events(_Shooter(), points, ContinuationSettings())


def test_period_doubling_where_a_real_multiplier_crosses_minus_one():
    # mu(s) = -(0.73 + 0.6 s) crosses -1 at s = 0.45 (p = 1.45), linearly: located exactly
    ev = _events(lambda s: np.array([-(0.73 + 0.6 * s), 0.3, 0.01 * s]))
    assert [len(ev[k]) for k in ("period_doubling", "torus", "fold", "grazing")] == [1, 0, 0, 0]
    pd = ev["period_doubling"][0]
    assert abs(pd["parameter"] - 1.45) < 1e-12
    assert abs(pd["period"] - 0.0345) < 1e-12  # interpolated with the test function
    # nonlinear crossing (mu = -exp(s - 0.4) at s = 0.4): within the interpolation error
    ev = _events(lambda s: np.array([-np.exp(s - 0.4), 0.5, -0.2]))
    assert len(ev["period_doubling"]) == 1
    assert abs(ev["period_doubling"][0]["parameter"] - 1.4) < 2e-3


def test_torus_where_a_complex_pair_crosses_the_unit_circle():
    # r(s) e^(+-i 1.1), r = 0.8 + 0.5 s: crosses |mu| = 1 at s = 0.4
    def pair(s, r0=0.8, theta=1.1):
        r = r0 + 0.5 * s
        return np.array([r * np.exp(1j * theta), r * np.exp(-1j * theta), 0.2])

    ev = _events(pair)
    assert [len(ev[k]) for k in ("torus", "period_doubling", "fold")] == [1, 0, 0]
    assert abs(ev["torus"][0]["parameter"] - 1.4) < 1e-12
    # and back out of the unit circle along the branch: the reverse crossing is found too
    ev = _events(lambda s: pair(1.0 - s))
    assert len(ev["torus"]) == 1 and abs(ev["torus"][0]["parameter"] - 1.6) < 1e-12


def test_no_false_period_doubling_or_torus():
    # a real multiplier through +1 (a fold or a branch point, not a flip), a complex pair
    # inside the circle, a negative multiplier inside it, a complex pair through -1's
    # neighbourhood without leaving the circle: none is a period doubling or a torus
    cases = [
        lambda s: np.array([0.6 + 0.8 * s, 0.2, -0.5]),
        lambda s: np.array([0.9 * np.exp(1j * (2.5 + s)), 0.9 * np.exp(-1j * (2.5 + s)), -0.9]),
    ]
    for case in cases:
        ev = _events(case)
        assert not ev["period_doubling"] and not ev["torus"]


def test_trivial_multiplier_of_the_two_dof_brake_up_to_a_high_load():
    # The shift along the orbit has the multiplier 1 exactly (Phi f(y0) = f(y(T))): the
    # accuracy of the monodromy matrix, hardest on the stick-slip orbits at a high load.
    model = resolve_model("idealized-brake", [])
    b = continuation(model, "pressure", 1.0, 10.0, speed=SPEED)
    assert b.parameter.max() == pytest.approx(10.0) and b.stable.sum() >= 10
    assert np.all(b.trivial_error < 1e-6), b.trivial_error.max()
    for mu in b.multipliers[b.stable]:
        k = int(np.argmin(np.abs(mu - 1)))
        assert np.all(np.abs(np.delete(mu, k)) < 1.0)


def test_trivial_multiplier_and_stability_of_the_real_brake_across_the_fold():
    # The real brake (11 states, the pad modes up to 1.9 kHz) at 0.31 rad/s: from the Hopf
    # point (the calibrated 2.0 bar) through the fold onto the stick-slip branch.
    model = resolve_model("real-brake", [])
    settings = ContinuationSettings(max_points=18)
    b = continuation(model, "pressure", 1.75, 2.1, speed=0.31, settings=settings)
    assert abs(b.hopf / 2.0 - 1) < 1e-3
    assert np.all(b.trivial_error < 1e-6), b.trivial_error.max()
    k = b.events["fold"][0]["index"]
    assert not b.stable[1 : k + 1].any() and b.stable[k + 2 :].all() and b.stable.sum() >= 4
    for mu in b.multipliers[1 : k + 1]:
        j = int(np.argmin(np.abs(mu - 1)))
        assert np.count_nonzero(np.abs(np.delete(mu, j)) > 1) == 1
    # the I/II boundary of plain simulations from stick, bisected once to 1e-3 (1.8285 bar;
    # a measured number, not computed here: a regression guard against independent truth)
    assert abs(b.first("fold") / 1.8285 - 1) < 5e-3


def test_the_curve_continuation_passes_a_turning_point_in_the_speed():
    # the pseudo-arclength driver of the boundary curves on the unit circle, "speed" x:
    # from theta = -2.5 rad towards larger x, through the turning point x = 1, back to
    # the lower bound x = -0.85 on the upper half (a natural-parameter continuation in x
    # would stop at the turning point)
    from creepgroan.analysis.continuation.twoparam import _arclength_curve

    def solve(u_pred, row, target, u_prev):
        u = u_pred.copy()
        for _ in range(20):
            res = np.array([u @ u - 1.0, row @ u - target])
            du = np.linalg.solve(np.vstack([2 * u, row]), -res)
            u = u + du
            if np.max(np.abs(du)) < 1e-14:
                return u, np.array([-u[1], u[0]]), None
        return None

    u0 = np.array([math.cos(-2.5), math.sin(-2.5)])
    t0 = np.array([-u0[1], u0[0]])
    pts = _arclength_curve((u0, t0, None), t0, solve, 0, -0.85, 2.0, 0.05, 400)
    xy = np.array([u for u, _ in pts])
    assert np.allclose(np.hypot(xy[:, 0], xy[:, 1]), 1.0, atol=1e-12)
    assert xy[:, 0].max() > 1 - 2e-3  # passed the turning point
    assert xy[-1, 0] == pytest.approx(-0.85, abs=1e-12) and xy[-1, 1] > 0
    assert np.all(np.abs(np.diff(xy[:, 0])) <= 1.5 * 0.05)  # about the requested spacing
