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


def _grazing_speed_closed_form(damping: float) -> float:
    """Speed where the damped one-dof slip from break-away just returns to v = 0.

    Independent of the code under test: the slip is ``I u'' + d u' + k u = 0`` about
    the sliding equilibrium, from ``u(0) = ((mu_s - mu_d) N r - d Omega0) / k``,
    ``u'(0) = Omega0`` (stick ends with ``dtheta_dot = Omega0`` and ``k dtheta + d Omega0 =
    mu_s N r``, Eq. 3.6-3.7); the slip ends where ``u'`` climbs back to ``Omega0`` (``v =
    r (Omega0 - dtheta_dot) = 0``). Grazing: the first maximum of ``u'`` equals ``Omega0``.
    """
    from scipy.optimize import brentq

    w0 = math.sqrt(K_TH / I_D)
    zeta = damping / (2 * math.sqrt(K_TH * I_D))
    sig, wd = zeta * w0, w0 * math.sqrt(1 - zeta**2)

    def excess(speed):
        u0 = ((MU_S - MU_D) * N0 * R - damping * speed) / K_TH
        c1, c2 = u0, (speed + sig * u0) / wd

        def rate(t):
            e = math.exp(-sig * t)
            return e * (
                (c2 * wd - sig * c1) * math.cos(wd * t) - (c1 * wd + sig * c2) * math.sin(wd * t)
            )

        ts = np.linspace(1e-9, 2 * math.pi / wd, 4001)
        r = np.array([rate(t) for t in ts])
        k = int(np.argmin(r))
        k_max = k + int(np.argmax(r[k:]))
        from scipy.optimize import minimize_scalar

        best = minimize_scalar(
            lambda t: -rate(t),
            bounds=(ts[max(k_max - 1, 0)], ts[min(k_max + 1, 4000)]),
            method="bounded",
            options={"xatol": 1e-14},
        )
        return -best.fun - speed

    return brentq(excess, 1e-4, 1.0, xtol=1e-14)


@pytest.fixture(scope="module")
def damped_branch():
    return continuation(one_dof_model(damping=D_TH, speed=0.005), "speed", 0.002, 0.1)


def test_one_dof_damped_fold_is_the_grazing_closed_form_and_the_simulated_boundary(damped_branch):
    b = damped_branch
    w_c = _grazing_speed_closed_form(D_TH)
    fold = b.first("fold")
    assert fold == pytest.approx(w_c, rel=1e-6)
    assert b.first("grazing") == pytest.approx(fold)
    assert b._fold_is_boundary(b.events["fold"][0])
    assert b.parameter.max() <= fold * (1 + 1e-6) and b.parameter.min() == pytest.approx(0.002)
    # the I/II boundary by plain simulations from stick (what the map bisects), 0.5 %
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle

    model = one_dof_model(damping=D_TH)
    assert find_stick_slip_cycle(model, speed=0.995 * fold).exists
    assert not find_stick_slip_cycle(model, speed=1.005 * fold).exists
    # the summary names the fold as the I/II boundary
    assert "(I/II boundary)" in b.summary() and "hopf: none" in b.summary()


def test_stable_orbit_equals_long_simulation_two_dof():
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.io.presets import resolve_model

    model = resolve_model("idealized-brake-coulomb")
    b = continuation(model, "pressure", 2.6, 3.0, speed=0.2)
    assert b.parameter.max() == pytest.approx(3.0, rel=1e-12)
    k = int(np.argmax(b.parameter))
    assert b.stable[k]
    cyc = find_stick_slip_cycle(model, speed=0.2, pressure=3.0)
    assert cyc.exists and cyc.converged
    assert b.period[k] == pytest.approx(cyc.period, rel=5e-3)
    assert b.amplitude[k] == pytest.approx(cyc.amplitude, rel=5e-3)
    np.testing.assert_allclose(b.trivial_error, 0.0, atol=1e-6)
    ds = b.to_dataset()
    assert math.isnan(ds.attrs["hopf"]) and ds.sizes["multiplier"] == 4


def test_stribeck_branch_matches_simulation_and_has_trivial_multiplier():
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.friction import Stribeck

    model = BrakeModel(
        OneDof(Shaft(I_D, K_TH, 0.2, R)), Stribeck(MU_S, MU_D, 0.01, 1.0),
        Operating(speed=0.03, normal_force=N0),
    )  # fmt: skip
    b = continuation(model, "speed", 0.025, 0.03)
    k = int(np.argmax(b.parameter))
    assert b.parameter[k] == pytest.approx(0.03, rel=1e-12)
    cyc = find_stick_slip_cycle(model, speed=0.03)
    assert b.period[k] == pytest.approx(cyc.period, rel=5e-3)
    assert b.amplitude[k] == pytest.approx(cyc.amplitude, rel=5e-3)
    np.testing.assert_allclose(b.trivial_error, 0.0, atol=1e-6)
    np.testing.assert_allclose(np.abs(b.multipliers[:, 1]), 0.0, atol=1e-9)


def test_stribeck_exponent_two_is_refused():
    from creepgroan.errors import ParameterError
    from creepgroan.friction import Stribeck

    model = BrakeModel(
        OneDof(Shaft(I_D, K_TH, 0.2, R)), Stribeck(MU_S, MU_D, 0.01, 2.0),
        Operating(speed=0.03, normal_force=N0),
    )  # fmt: skip
    with pytest.raises(ParameterError, match="stribeck_exponent = 1"):
        continuation(model, "speed", 0.025, 0.03)


def test_cli_on_the_coulomb_preset_fold_is_the_map_boundary(tmp_path, capsys):
    """`creepgroan continuation` on a Coulomb preset (one-dof: the break-away state is
    unique, so the branch's end is the stick-start I/II boundary of the map)."""
    import xarray as xr

    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
    from creepgroan.cli.main import main
    from creepgroan.io.presets import resolve_model

    sets = ["--set", "model.type=one-dof"]
    out, png = tmp_path / "b.nc", tmp_path / "b.png"
    argv = ["continuation", "idealized-brake-coulomb", *sets, "--pressure", "0.5:6"]
    assert main([*argv, "--at", "speed=0.2", "--out", str(out), "--plot", str(png)]) == 0
    lines = {ln.split(":")[0]: ln for ln in capsys.readouterr().out.splitlines() if ":" in ln}
    assert {"hopf", "grazing", "fold"} <= set(lines)
    assert "(I/II boundary)" in lines["fold"]
    with xr.open_dataset(out) as ds:
        fold = float(ds.attrs["fold"])
        assert math.isnan(ds.attrs["hopf"]) and ds.attrs["grazing"] == pytest.approx(fold)
        assert f"{fold:.6g}" in lines["fold"]
        assert bool(ds["stable"].all())
    assert png.stat().st_size > 10_000
    model = resolve_model("idealized-brake-coulomb", ["model.type=one-dof"])
    # plain simulations from stick, 0.1 % either side of the fold
    assert find_stick_slip_cycle(model, speed=0.2, pressure=1.001 * fold).exists
    assert not find_stick_slip_cycle(model, speed=0.2, pressure=0.999 * fold).exists
    # the grid map's bisected boundary, within its bisection resolution
    grid = MapGrid((0.2,), tuple(np.linspace(0.5, 6.0, 12)), "pressure")
    opts = MapOptions()
    ds = creep_groan_map(model, grid, opts, workers=1)
    resolution = 0.5 / 2**opts.refine
    assert abs(float(ds["boundary_12"].values[0]) - fold) <= resolution


def test_stribeck_branch_ends_where_the_stick_time_vanishes():
    """Stribeck (alpha = 1): the stick-slip branch ends where the stick phase shrinks to
    zero (the cycle only touches v = 0, a grazing); plain simulations from stick agree."""
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.friction import Stribeck

    model = BrakeModel(
        OneDof(Shaft(I_D, K_TH, 0.2, R)), Stribeck(MU_S, MU_D, 0.01, 1.0),
        Operating(speed=0.21, normal_force=N0),
    )  # fmt: skip
    b = continuation(model, "speed", 0.2, 0.22)
    graze = b.first("grazing")
    assert 0.2 < graze < 0.22 and b.parameter.max() == pytest.approx(graze)
    assert find_stick_slip_cycle(model, speed=0.999 * graze).exists
    assert not find_stick_slip_cycle(model, speed=1.001 * graze).exists


def test_multiplier_crossings_on_synthetic_orbits():
    """Detection of period doubling and torus from multipliers with a known crossing."""
    from creepgroan.analysis.continuation.switch_family import _multiplier_crossings, _Point
    from creepgroan.analysis.continuation.switch_orbit import StickSlipOrbit

    def point(p, mults):
        mu = np.array(mults, dtype=complex)
        orbit = StickSlipOrbit(p, 1.0 + p, 0.5, 0.5, np.zeros(3), np.eye(3), mu, 1.0, 2 * p, 0.0)
        return _Point(np.zeros(4), np.zeros(4), p, orbit)

    events = {"period_doubling": [], "torus": []}
    _multiplier_crossings([point(1.0, [1, -0.9, 0]), point(2.0, [1, -1.3, 0])], events)
    assert [e["parameter"] for e in events["period_doubling"]] == [pytest.approx(1.25)]
    events = {"period_doubling": [], "torus": []}
    pair = lambda r: [1, r * np.exp(1j), r * np.exp(-1j), 0]  # noqa: E731
    _multiplier_crossings([point(1.0, pair(0.8)), point(2.0, pair(1.2))], events)
    assert [e["parameter"] for e in events["torus"]] == [pytest.approx(1.5)]
    assert not events["period_doubling"]


def test_coulomb_fold_scales_with_the_speed_to_load_ratio(damped_branch):
    """With Coulomb friction and a linear structure the motion depends on speed and load
    only through their ratio (states scale with both), so the fold along the normal force
    at speed W is N0 W / Omega_fold."""
    b = continuation(one_dof_model(damping=D_TH), "normal_force", 1.0, 20.0, speed=OMEGA)
    expected = N0 * OMEGA / damped_branch.first("fold")
    assert b.first("fold") == pytest.approx(expected, rel=1e-6)
    assert b._fold_is_boundary(b.events["fold"][0])
