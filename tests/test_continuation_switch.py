"""Stick-slip orbits of set-valued laws (Coulomb): shooting through events, saltation, continuation.

Checked against the thesis' closed forms (one-dof, undamped: Eq. 3.8-3.12 with errata 3),
against finite differences of the switch method's own flow map (an independent
integration through the events) and against long switch-method simulations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from creepgroan.analysis.continuation import continuation
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.switch_family import simulated_guess, switch_system
from creepgroan.analysis.continuation.switch_orbit import SwitchSystem, make_orbit
from creepgroan.friction import Coulomb
from creepgroan.models import BrakeModel, OneDof, Operating, Pad, Shaft, TwoDof
from creepgroan.solvers.switch import solve_switch

I_D, K_TH, D_TH, R, N0, MU_S, MU_D, OMEGA = 1.0, 100.0, 1.0, 1.0, 5.0, 0.35, 0.3, 0.01
M_PAD, K_X, D_X = 0.1, 1000.0, 10.0


def one_dof_model(damping=0.0, speed=OMEGA):
    return BrakeModel(
        OneDof(Shaft(I_D, K_TH, damping, R)), Coulomb(MU_S, MU_D),
        Operating(speed=speed, normal_force=N0), name="one-dof coulomb",
    )  # fmt: skip


def closed_form_period(speed: float) -> float:
    """Eq. 3.8-3.12 (errata 3): stick time plus slip time of the undamped one-dof cycle."""
    w0 = math.sqrt(K_TH / I_D)
    delta = N0 * (MU_S - MU_D) * R / K_TH
    rate_amp = math.sqrt(speed**2 + w0**2 * delta**2)
    return 2 * delta / speed + 2 / w0 * math.asin(speed / rate_amp) + math.pi / w0


@pytest.fixture(scope="module")
def undamped_branch():
    return continuation(one_dof_model(), "speed", 0.004, 0.05)


def test_one_dof_undamped_branch_period_equals_closed_form(undamped_branch):
    b = undamped_branch
    assert b.parameter.size > 5
    assert b.parameter.min() == pytest.approx(0.004) and b.parameter.max() == pytest.approx(0.05)
    expected = np.array([closed_form_period(w) for w in b.parameter])
    np.testing.assert_allclose(b.period, expected, rtol=1e-9)
    # no damping: the slip always returns to v = 0, no fold in the range
    assert not b.events["fold"]
    # the one-dof cycle is superstable: multipliers exactly 1 (the shift) and 0 (the stick)
    np.testing.assert_allclose(np.abs(b.multipliers[:, 0]), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(b.multipliers[:, 1]), 0.0, atol=1e-9)
    assert b.stable.all()


def _mid_slip_monodromy(sysm: SwitchSystem, u: np.ndarray, frac: float = 0.5):
    """The orbit's monodromy from a point inside the slip phase, and that point."""
    n = sysm.n
    x0, t1 = u[:n], float(u[n])
    xm, phi_a, _ = sysm.slip(x0, frac * t1)
    # Phi_mid = Phi_slip(a) Phi_0 Phi_slip(a)^-1 (Phi_0 from just after break-away)
    mono = sysm.monodromy(u)
    return xm, phi_a @ mono @ np.linalg.inv(phi_a)


@pytest.mark.parametrize("d_theta", [1.0, 0.4])
def test_saltation_monodromy_matches_finite_differences_of_the_switch_flow(d_theta):
    model = BrakeModel(
        TwoDof(Shaft(I_D, K_TH, d_theta, R), Pad(M_PAD, K_X, D_X)), Coulomb(MU_S, MU_D),
        Operating(speed=OMEGA, normal_force=N0),
    )  # fmt: skip
    fam = Family.of(model, "speed", set_valued=True)
    sysm = switch_system(fam, OMEGA)
    u = simulated_guess(sysm)
    assert u is not None
    n = sysm.n
    g, _, _ = sysm.residual(u)
    assert np.max(np.abs(g[2:]) / (np.abs(u[:n]) + 1e-3)) < 1e-6  # the simulation's cycle
    period = float(u[n] + u[n + 1])
    xm, mono = _mid_slip_monodromy(sysm, u)
    mech = model.structure.mechanics()

    def flow_map(x):
        res = solve_switch(mech, model.friction, OMEGA, N0, x, False, 0.0, period, [period])
        return res.final_state

    base = flow_map(xm)
    fd = np.empty((n, n))
    size = np.abs(xm) + 1e-3 * np.max(np.abs(xm))
    for j in range(n):
        h = 1e-6 * size[j]
        e = np.zeros(n)
        e[j] = h
        fd[:, j] = (flow_map(xm + e) - flow_map(xm - e)) / (2 * h)
    # the product of phase Jacobians and saltation matrices is the derivative of the map
    assert np.max(np.abs(fd - mono)) < 1e-5 * np.max(np.abs(mono))
    # without the saltation matrices it is not
    phi_plain = sysm.stick(sysm.slip(u[:n], u[n])[0], u[n + 1])[1] @ sysm.slip(u[:n], u[n])[1]
    assert np.max(np.abs(fd - phi_plain)) > 1e-2 * np.max(np.abs(mono))
    # the base point returns to itself (periodic orbit of the full event-driven flow)
    assert np.max(np.abs(base - xm) / size) < 1e-6
    orbit = make_orbit(sysm, u, OMEGA)
    mu = np.sort(np.abs(orbit.multipliers))
    assert abs(orbit.trivial - 1.0) < 1e-6  # the shift along the orbit
    assert mu[0] < 1e-9  # the stick phase forgets the sliding velocity
