"""Averaging of the 1-DOF bristle brake (thesis 3.2.1, Eq. 3.26-3.38) against physics.

Reference model: the thesis' idealized-brake 1-DOF (I = 0.2025, k = 1.036e4,
d = 2, r = 0.15, mu_s = 0.334, mu_d = 0.325, v_s = 0.025). The averaging is
the ``sigma0 -> inf`` limit, so the simulations use ``sigma0 = 1e12`` with
``sigma1`` scaled by ``sqrt(sigma0)`` (the bristle damping ratio of the thesis'
``sigma0 = 3.97e8, sigma1 = 3.84e5`` kept; the bristle state stays overdamped).
Derivation and measured numbers: ``docs/averaging.md``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from creepgroan import simulate
from creepgroan.analysis.averaging import (
    ORDERS,
    SlipOscillator,
    amplitude_rate,
    averaging_sweep,
    boundary_normal_force,
    hopf_normal_force,
    nondimensional_form,
    series_coefficients,
    slip_cycle_amplitude,
    slip_limit_cycles,
    stick_boundary_amplitude,
    stick_slip_amplitude,
)
from creepgroan.analysis.stability import critical_normal_force
from creepgroan.errors import ParameterError
from creepgroan.friction import Bristle, Coulomb
from creepgroan.models import BrakeModel, OneDof, Operating, Shaft
from creepgroan.simulation import compile_model, initial_state
from creepgroan.solvers.smooth import integrate

I, K, D_THETA, R = 0.2025, 1.036e4, 2.0, 0.15
MU_S, MU_D, V_S = 0.334, 0.325, 0.025
SHAFT = Shaft(I, K, D_THETA, R)
SIGMA0 = 1e12
SIGMA1 = 3.84e5 * math.sqrt(SIGMA0 / 3.97e8)


def brake(alpha: float = 1.0, sigma0: float = SIGMA0, sigma1: float = SIGMA1, **op) -> BrakeModel:
    law = Bristle(MU_S, MU_D, V_S, alpha, sigma0, sigma1)
    return BrakeModel(
        OneDof(SHAFT), law, Operating(**(op or {"speed": 0.2, "normal_force": 700.0}))
    )


OSC = SlipOscillator(I, K, D_THETA, R, MU_S, MU_D, V_S, 1.0)
OSC2 = SlipOscillator(I, K, D_THETA, R, MU_S, MU_D, V_S, 2.0)


def hand_constants(speed, force):
    """omega0, D, gamma, beta of Eq. 3.28 written out from Eq. 3.26 (alpha = 1)."""
    omega0 = math.sqrt(K / I)
    damping_ratio = D_THETA / (2 * I * omega0)
    beta = R / V_S
    gamma = R * force * (MU_S - MU_D) * np.exp(-speed * R / V_S) / I
    return omega0, damping_ratio, gamma, beta


# ------------------------------------------------------------------ the form and the series


def test_form_of_eq_3_28_is_the_dimensional_friction_perturbation():
    speed, force = 0.2, 740.0
    form = nondimensional_form(OSC, speed, force)
    omega0, dr, gamma, beta = hand_constants(speed, force)
    assert form.omega0 == pytest.approx(omega0, rel=1e-14)
    assert form.damping_ratio == pytest.approx(dr, rel=1e-14)
    assert form.beta == pytest.approx(beta, rel=1e-14)
    assert float(form.gamma) == pytest.approx(gamma, rel=1e-14)
    # Eq. 3.26 -> 3.28: (r N/I)(mu((Omega0 - x')r) - mu(Omega0 r)) = gamma (exp(beta x') - 1)
    xdot = np.linspace(-0.5, 0.19, 7) * speed  # slip: v = (Omega0 - x') r > 0
    mu = OSC.friction_coefficient
    lhs = R * force / I * (mu((speed - xdot) * R) - mu(speed * R))
    np.testing.assert_allclose(lhs, gamma * np.expm1(beta * xdot), rtol=1e-10)
    eq = R * force * (MU_D + (MU_S - MU_D) * math.exp(-speed * R / V_S)) / K
    assert float(form.equilibrium_angle) == pytest.approx(eq, rel=1e-14)


def test_series_coefficients_use_the_integral_of_cos_2k_errata_5():
    """Eq. 3.33: coefficient (beta omega0)^(2k-1)/(2k-1)! <C^2k>/(2 pi), <C^2k> = integral."""
    b = series_coefficients(OSC, 0.2, 11)
    for k in range(1, 7):
        integral = quad(lambda p, k=k: np.cos(p) ** (2 * k), 0, 2 * np.pi, epsabs=1e-14)[0]
        double = math.prod(range(2 * k - 1, 0, -2)) / math.prod(range(2 * k, 0, -2))
        assert integral == pytest.approx(2 * np.pi * double, rel=1e-12)
        assert b[k - 1] == pytest.approx(integral / (2 * np.pi) / math.factorial(2 * k - 1))
    # alpha = 2: Hermite coefficients; the cubic one (2 w^2 - 3)/8 changes sign at w^2 = 3/2
    w = np.array([0.6, math.sqrt(1.5), 2.0])
    b2 = series_coefficients(OSC2, w / OSC2.beta, 3)
    np.testing.assert_allclose(b2[:, 0], 0.5)
    np.testing.assert_allclose(b2[:, 1], (2 * w**2 - 3) / 8, atol=1e-15)


def test_order_3_amplitude_is_the_hand_closed_form():
    speed = np.array([[0.05], [0.2], [0.5]])
    force = np.array([[0.3, 0.6, 0.9, 0.99]]) * hopf_normal_force(OSC, speed)
    omega0, dr, gamma, beta = hand_constants(speed, force)
    # -D w0^2 A + gamma (beta w0 A/2 + (beta w0 A)^3/16) = 0
    closed = np.sqrt(8 * (2 * dr * omega0 - gamma * beta) / (gamma * beta**3 * omega0**2))
    np.testing.assert_allclose(slip_cycle_amplitude(OSC, speed, force, 3), closed, rtol=1e-12)
    # order 5 against the thesis' Eq. 3.37 (printed correctly)
    bw, g = beta * omega0, gamma
    root = np.sqrt(bw**6 * g**2 / 256 - 4 * bw**5 * g / 384 * (bw * g / 2 - dr * omega0**2))
    eq337 = np.sqrt((-(bw**3) * g / 16 + root) / (bw**5 * g / 192))
    np.testing.assert_allclose(slip_cycle_amplitude(OSC, speed, force, 5), eq337, rtol=1e-12)
    cycles = slip_limit_cycles(OSC, speed, force, 3)
    assert not cycles.stable.any()  # alpha = 1: subcritical, the slip cycle is unstable
    assert np.isnan(slip_cycle_amplitude(OSC, 0.2, 1.01 * hopf_normal_force(OSC, 0.2), 3))


def quad_amplitude(speed, force):
    """Full-exponential averaging from the dimensional f of Eq. 3.31, by scipy quad + brentq."""
    omega0, dr, gamma, beta = hand_constants(speed, force)

    def rate(amp):  # (1/(2 pi omega0)) int f cos(phi) dphi, f of Eq. 3.31
        def f(phi):
            c = math.cos(phi)
            return (-2 * dr * omega0**2 * amp * c + gamma * math.expm1(beta * omega0 * amp * c)) * c

        return quad(f, 0, 2 * math.pi, epsabs=1e-12 * gamma, epsrel=1e-10, limit=200)[0] / (
            2 * math.pi * omega0
        )

    a_max = 40 / (beta * omega0)
    return brentq(rate, 1e-3 * a_max / 40, a_max, xtol=1e-16, rtol=1e-14), rate


@pytest.mark.parametrize(("speed", "kappa"), [(0.2, 0.9), (0.5, 0.6), (0.5, 0.3)])
def test_truncation_converges_to_the_full_exponential(speed, kappa):
    force = kappa * float(hopf_normal_force(OSC, speed))
    exact, rate = quad_amplitude(speed, force)
    assert float(slip_cycle_amplitude(OSC, speed, force)) == pytest.approx(exact, rel=1e-9)
    for amp in (0.3 * exact, exact, 1.7 * exact):  # the averaged rate itself (Eq. 3.32)
        assert float(amplitude_rate(OSC, amp, speed, force)) == pytest.approx(
            rate(amp), rel=1e-9, abs=1e-12 * abs(rate(0.3 * exact))
        )
    errors = [abs(float(slip_cycle_amplitude(OSC, speed, force, n)) - exact) for n in ORDERS]
    assert all(e1 < e0 for e0, e1 in itertools.pairwise(errors)), errors
    assert errors[-1] / exact < 1e-3 * errors[0] / exact + 1e-12


# ------------------------------------------------------------------ Hopf point


@pytest.mark.parametrize("alpha", [1.0, 2.0])
@pytest.mark.parametrize("speed", [0.05, 0.2, 0.5])
def test_hopf_point_is_the_eigenvalue_boundary_in_the_stiff_limit(alpha, speed):
    osc = OSC if alpha == 1.0 else OSC2
    ours = float(hopf_normal_force(osc, speed))
    eig = critical_normal_force(brake(alpha), speed, lower=1.0, upper=1e7)
    # finite sigma0 shifts it by O(omega0 N mu/(sigma0 v)) < 1e-5 here (1.3e-6 at 3e5 N)
    assert ours == pytest.approx(eig, rel=1e-5)
    # the amplitude is born there with zero size, on the side set by the cubic coefficient
    # (alpha = 1: always below, subcritical; alpha = 2: above for w^2 < 3/2, supercritical)
    side = 1.0 if float(series_coefficients(osc, speed, 3)[..., 1]) > 0 else -1.0
    born = slip_limit_cycles(osc, speed, ours * (1 - side * 1e-6))
    assert float(born.amplitude[..., 0]) < 1e-5
    assert bool(born.stable[..., 0]) == (side < 0)
    assert np.isnan(slip_cycle_amplitude(osc, speed, ours * (1 + side * 1e-6), 3))
    if alpha == 1.0:
        # the thesis' finite sigma0 = 3.97e8 moves the Hopf point by only ~0.1 %
        thesis = critical_normal_force(brake(1.0, 3.97e8, 3.84e5), speed, lower=1.0, upper=1e5)
        assert thesis == pytest.approx(ours, rel=5e-3)


# ------------------------------------------------------------------ slip cycles vs simulation


def peaks(x: np.ndarray) -> np.ndarray:
    """Local maxima of a sampled oscillation, refined by parabolic interpolation."""
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    ym, y0, yp = x[i - 1], x[i], x[i + 1]
    return y0 - (yp - ym) ** 2 / (8 * (yp - 2 * y0 + ym))


def slip_run(model: BrakeModel, amp: float, duration: float) -> tuple[np.ndarray, float]:
    """Start at dtheta_eq + amp, rate 0, bristle at steady sliding; peaks of dtheta - dtheta_eq."""
    system = compile_model(model)
    y0 = initial_state(system, "equilibrium").state.copy()
    eq = y0[0]
    y0[0] += amp
    times = np.arange(0.0, duration, 1 / 20000)
    seg = integrate(system, y0, 0.0, duration, times, rtol=1e-9, raise_on_failure=True)
    states = seg.samples[: seg.n_samples]
    return peaks(states[:, 0] - eq), float(states[:, 1].max())


@pytest.mark.parametrize("kappa", [0.86, 0.93, 0.98])
def test_unstable_slip_cycle_amplitude_against_simulation(kappa):
    """alpha = 1: the slip cycle is the basin boundary; locate it by bisection on the start.

    Tolerance: first-order averaging neglects O(D) corrections relative to
    the nonlinear friction term, which is O(a^2) of the linear one: expect an
    amplitude error of order ``D a`` (D = 0.022, a = beta omega0 A = 1.1 .. 0.4),
    vanishing at the Hopf point where the linear balance is exact.
    """
    speed = 0.2
    force = kappa * float(hopf_normal_force(OSC, speed))
    model = brake(speed=speed, normal_force=force)
    predicted = float(slip_cycle_amplitude(OSC, speed, force))
    a = predicted * OSC.beta * OSC.omega0
    assert predicted < float(stick_boundary_amplitude(OSC, speed))  # a pure slip cycle

    def grows(amp):
        p, max_rate = slip_run(model, amp, 1.0)
        return p[-1] > p[0] or max_rate >= speed  # grew, or reached stick

    lo, hi = 0.9 * predicted, min(1.1 * predicted, 0.99 * speed / OSC.omega0)
    assert not grows(lo) and grows(hi)
    for _ in range(7):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    simulated = 0.5 * (lo + hi)
    tol = OSC.damping_ratio * a + (hi - lo) / simulated
    assert abs(predicted / simulated - 1) < tol, (predicted, simulated, tol)


@pytest.mark.parametrize("kappa", [1.1, 1.2])
def test_stable_slip_cycle_alpha_2_against_simulation(kappa):
    """alpha = 2, w = 0.6 < sqrt(3/2): supercritical Hopf, a stable pure-slip cycle.

    Runs started 10 % inside and outside converge onto the cycle from both
    sides and bracket it; first-order averaging within 1.5 % (~ D a = 0.9-1.2 % + margin).
    """
    speed = 0.1
    force = kappa * float(hopf_normal_force(OSC2, speed))
    cycles = slip_limit_cycles(OSC2, speed, force)
    predicted = float(cycles.amplitude[..., 0])
    assert cycles.stable[..., 0] and cycles.pure_slip[..., 0]
    model = brake(2.0, speed=speed, normal_force=force)
    inner, rate_in = slip_run(model, 0.9 * predicted, 4.0)
    outer, rate_out = slip_run(model, min(1.1 * predicted, 0.99 * speed / OSC2.omega0), 4.0)
    assert max(rate_in, rate_out) < speed  # never reaches stick
    assert inner[-1] < outer[-1]
    assert inner[-1] / 1.015 < predicted < outer[-1] * 1.015, (inner[-1], predicted, outer[-1])


# ------------------------------------------------------------------ stick-slip amplitude


def test_stick_slip_amplitude_against_coulomb_switch_simulation():
    """Eq. 3.36 corrected, against the exact Coulomb limit (event-driven switch method).

    The break-away radius is exact; the maximum of dtheta - r N mu_d/k comes a
    quarter period later, lower by the damping decay ~ D pi/2 = 3 %.
    """
    speed, force = 0.05, 2000.0
    model = BrakeModel(
        OneDof(SHAFT), Coulomb(MU_S, MU_D), Operating(speed=speed, normal_force=force)
    )
    ds = simulate(model, 0.3, initial="stick", sample_rate=50_000)
    x = ds.torsion_angle.values - R * force * MU_D / K
    half = x.size // 2
    stick = ds.stick.values
    ends = np.flatnonzero(stick[:-1] & ~stick[1:]) + 1
    ends = ends[ends > half]
    radius = np.hypot(x[ends], ds.torsion_rate.values[ends] / OSC.omega0)
    ours = float(stick_slip_amplitude(OSC, speed, force))
    np.testing.assert_allclose(radius, ours, rtol=1e-4)
    peak = x[half:].max()
    assert ours == pytest.approx(peak, rel=0.01)
    # errata 3 without the d Omega0 of the break-away condition: 2.7 % off
    no_damping_term = math.hypot(speed / OSC.omega0, force * (MU_S - MU_D) * R / K)
    assert abs(no_damping_term / peak - 1) > 2 * abs(ours / peak - 1)
    # the printed Eq. 3.36 adds a torque^2 to an angle^2: off by orders of magnitude
    printed = math.sqrt(I * speed**2 / K + (force * (MU_S - MU_D) * R - D_THETA * speed) ** 2)
    assert printed > 1e3 * peak


def test_stick_slip_amplitude_bristle_converges_to_coulomb_limit():
    """Bristle law with sigma0 -> inf and v_s -> 0 (mu(r Omega0) -> mu_d): error shrinks ~ v_s."""
    speed, force = 0.05, 2000.0
    ours = float(stick_slip_amplitude(OSC, speed, force))
    errors = []
    for v_s, sigma0 in ((1e-3, 1e12), (1e-4, 1e13)):
        law = Bristle(MU_S, MU_D, v_s, 1.0, sigma0, 3.84e5 * math.sqrt(sigma0 / 3.97e8))
        model = BrakeModel(OneDof(SHAFT), law, Operating(speed=speed, normal_force=force))
        ds = simulate(model, 0.25, initial="stick", sample_rate=50_000)
        x = ds.torsion_angle.values - R * force * MU_D / K
        errors.append(abs(ours / x[x.size // 2 :].max() - 1))
    assert errors[1] < 0.3 * errors[0]
    assert errors[1] < 0.03, errors


# ------------------------------------------------------------------ I/II boundary


def test_eq_3_38_corrected_is_the_order_5_crossing():
    """Eq. 3.38 with 1/k^2 (errata 3) and omega0^6 (errata 5) is our order-5 kinetic crossing."""
    speed = 0.3
    force = float(boundary_normal_force(OSC, speed, 5, center="kinetic"))

    def eq338(n, power):
        omega0, dr, g, beta = hand_constants(speed, n)
        bw = beta * omega0
        lhs = (I * speed**2 / K + (n * (MU_S - MU_D) * R - D_THETA * speed) ** 2 / K**2) * (
            beta**5 * omega0**5 * g / 192
        )
        root = math.sqrt(
            beta**6 * omega0**power * g**2 / 256
            - 4 * bw**5 * g / 384 * (bw * g / 2 - dr * omega0**2)
        )
        return lhs - (-(bw**3) * g / 16 + root), lhs

    residual, scale = eq338(force, 6)
    assert abs(residual) < 1e-9 * abs(scale)
    assert abs(eq338(force, 5)[0]) > 0.5 * abs(scale)  # the printed omega0^5 is far off


@pytest.mark.parametrize(("speed", "order5_error"), [(0.2, 0.0), (0.5, 0.02)])
def test_analytic_boundary_against_simulated_stick_slip_persistence(speed, order5_error):
    """Thesis' numerical I/II boundary: does stick-slip started from stick persist?

    Six bisection steps on [0.95, 1.05] x prediction (resolution +-0.08 %).
    Tolerance 1 %: the boundary sits at a ~ w (1.2 at 0.2 rad/s, 3 at 0.5 rad/s),
    where the first-order averaging error of the amplitude is ~0.6 D a (see the
    slip-cycle test); measured 0.08 % and 0.4 %. The order-5 series of Eq. 3.37
    drifts off as the boundary moves to large a (high force): 3 % at 0.5 rad/s.
    """
    predicted = float(boundary_normal_force(OSC, speed))
    grazing = float(boundary_normal_force(OSC, speed, criterion="grazing"))
    assert predicted < grazing < predicted * 1.005  # R_ss >= Omega0/omega0
    model = brake(speed=speed, normal_force=predicted)

    def persists(force):
        ds = simulate(model, 1.5, normal_force=force, initial="stick", sample_rate=10_000)
        return bool(ds.stick.values[-1500:].any())

    lo, hi = 0.95 * predicted, 1.05 * predicted
    assert not persists(lo) and persists(hi)
    for _ in range(6):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if persists(mid) else (mid, hi)
    simulated = 0.5 * (lo + hi)
    assert predicted == pytest.approx(simulated, rel=0.01)
    # order 5 (the thesis' Eq. 3.37/3.38) drifts off as the boundary moves to high force
    order5 = float(boundary_normal_force(OSC, speed, 5))
    assert abs(order5 / simulated - 1) >= order5_error


# ------------------------------------------------------------------ sweep and inputs


def test_sweep_dataset_layout_and_regions():
    speed = np.linspace(0.05, 0.6, 6)
    force = np.linspace(100.0, 4000.0, 7)
    ds = averaging_sweep(OSC, speed, force)
    assert ds.slip_amplitude.dims == ("order", "speed", "normal_force")
    assert list(ds.order.values) == list(ORDERS)
    for name in ("slip_amplitude", "slip_amplitude_exact", "stick_slip_amplitude"):
        assert ds[name].attrs["units"] == "rad"
    assert ds.speed.attrs["units"] == "rad/s" and ds.normal_force.attrs["units"] == "N"
    assert ds.hopf_normal_force.attrs["units"] == "N"
    above = ds.load_ratio >= 1
    assert bool(ds.slip_amplitude_exact.where(above).isnull().all())
    assert bool((ds.boundary_normal_force_exact < ds.hopf_normal_force).all())
    pure = ds.slip_amplitude_exact <= ds.stick_boundary_amplitude
    assert int(pure.sum()) > 3
    np.testing.assert_allclose(
        ds.slip_amplitude.sel(order=11).where(pure), ds.slip_amplitude_exact.where(pure), rtol=1e-4
    )


def test_invalid_inputs_are_rejected():
    with pytest.raises(ParameterError):
        SlipOscillator(I, K, D_THETA, R, MU_S, MU_D, V_S, 1.5)
    with pytest.raises(ParameterError):
        SlipOscillator(I, K, D_THETA, R, MU_D, MU_S, V_S, 1.0)
    with pytest.raises(ParameterError):
        slip_cycle_amplitude(OSC, 0.2, 700.0, order=4)
    with pytest.raises(ParameterError):
        hopf_normal_force(OSC, [0.2, 0.0])
    osc = SlipOscillator.from_model(brake())
    assert osc == OSC
