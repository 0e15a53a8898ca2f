"""Boundary curves of set-valued laws (Coulomb, Stribeck) over speed x load.

Checked against closed forms (the damped one-dof Coulomb grazing, Eq. 3.6-3.7; the
one-dof Stribeck Hopf point, Eq. 3.25), the eigenvalue roots of steady sliding, the
grid map's bisected boundaries and plain switch-method simulations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from creepgroan.analysis.continuation import boundary_curve
from creepgroan.friction import Coulomb, Stribeck
from creepgroan.models import BrakeModel, OneDof, Operating, Shaft

I_D, K_TH, D_TH, R, MU_S, MU_D = 1.0, 100.0, 1.0, 1.0, 0.35, 0.3
V_S, D_STRIBECK = 0.01, 0.2


def coulomb_one_dof():
    return BrakeModel(
        OneDof(Shaft(I_D, K_TH, D_TH, R)), Coulomb(MU_S, MU_D),
        Operating(speed=0.1, normal_force=20.0), name="one-dof coulomb",
    )  # fmt: skip


def grazing_excess(speed: float, force: float) -> float:
    """Peak of ``dtheta/dt`` in the damped slip from break-away, minus ``Omega0``.

    Independent of the code under test: the slip is ``I u'' + d u' + k u = 0`` about the
    sliding equilibrium from ``u(0) = ((mu_s - mu_d) N r - d Omega0) / k``, ``u'(0) =
    Omega0`` (stick ends with ``dtheta/dt = Omega0``, ``k theta + d Omega0 = mu_s N r``,
    Eq. 3.6-3.7); it returns to ``v = 0`` where ``u'`` climbs back to ``Omega0``. The
    first maximum of ``u'`` (an extremum of the damped sinusoid, in closed form) equals
    ``Omega0`` at the grazing.
    """
    w0 = math.sqrt(K_TH / I_D)
    zeta = D_TH / (2 * math.sqrt(K_TH * I_D))
    sig, wd = zeta * w0, w0 * math.sqrt(1 - zeta**2)
    u0 = ((MU_S - MU_D) * force * R - D_TH * speed) / K_TH
    c1, c2 = u0, (speed + sig * u0) / wd
    # u'(t) = e^{-sig t} (a cos wd t - b sin wd t); its extrema: tan(wd t) = -(a sig + b wd)
    # / (a wd - b sig); the first maximum after the first minimum is the second root
    a, b = c2 * wd - sig * c1, c1 * wd + sig * c2
    phase = math.atan2(-(a * sig + b * wd), a * wd - b * sig)
    roots = [(phase + k * math.pi) / wd for k in range(-2, 4)]
    roots = sorted(t for t in roots if t > 1e-12)

    def rate(t):
        return math.exp(-sig * t) * (a * math.cos(wd * t) - b * math.sin(wd * t))

    peak = max(rate(t) for t in roots[:3])
    return peak - speed


@pytest.fixture(scope="module")
def coulomb_curve():
    return boundary_curve(coulomb_one_dof(), "I/II", 0.05, 0.2, points=4, load_range=(1.0, 100.0))


def test_one_dof_coulomb_curve_is_the_grazing_closed_form(coulomb_curve):
    c = coulomb_curve
    assert c.speed[0] == pytest.approx(0.05) and c.speed[-1] == pytest.approx(0.2, rel=1e-12)
    assert c.speed.size >= 4 and np.all(np.isfinite(c.load))
    for w, force in zip(c.speed, c.load, strict=True):
        w_c = brentq(grazing_excess, 0.2 * w, 5 * w, args=(force,), xtol=1e-15, rtol=1e-14)
        assert w == pytest.approx(w_c, rel=1e-6)
    assert "fold (grazing)" in c.note and "Hopf" not in c.summary()


def test_coulomb_has_no_ii_iii_boundary_and_says_so():
    c = boundary_curve(coulomb_one_dof(), "II/III", 0.05, 0.2, points=3)
    assert np.all(np.isnan(c.load)) and c.speed.size == 3
    assert "no II/III boundary" in c.summary()
    assert c.to_dataset().attrs["note"] == c.note


def stribeck_one_dof(speed=0.08, force=2.0):
    return BrakeModel(
        OneDof(Shaft(I_D, K_TH, D_STRIBECK, R)), Stribeck(MU_S, MU_D, V_S, 1.0),
        Operating(speed=speed, normal_force=force), name="one-dof stribeck",
    )  # fmt: skip


def test_stribeck_hopf_curve_is_the_closed_form_eigenvalue_root():
    """One-dof Stribeck: steady sliding loses stability where the falling slope cancels
    the damping, ``d = r^2 N |mu'(r Omega0)|``, i.e. ``N_H = d v_s e^{r Omega0 / v_s} /
    (r^2 (mu_s - mu_d))``."""
    c = boundary_curve(stribeck_one_dof(), "II/III", 0.05, 0.08, points=4,
                       load_range=(0.1, 1e4))  # fmt: skip
    expected = D_STRIBECK * V_S * np.exp(R * c.speed / V_S) / (R**2 * (MU_S - MU_D))
    np.testing.assert_allclose(c.load, expected, rtol=1e-6)
    assert c.speed[-1] == pytest.approx(0.08, rel=1e-12)
    # the period is that of the critical mode, 2 pi / sqrt(k / I) (no damping left)
    np.testing.assert_allclose(c.period, 2 * np.pi / math.sqrt(K_TH / I_D), rtol=1e-9)


def test_two_dof_stribeck_hopf_curve_is_the_eigenvalue_root():
    from creepgroan.analysis.stability import max_real_eigenvalue
    from creepgroan.io.presets import resolve_model

    model = resolve_model("idealized-brake", ["model.friction=stribeck"])
    c = boundary_curve(model, "II/III", 0.1, 0.3, points=3)
    for w, p in zip(c.speed, c.load, strict=True):
        root = brentq(
            lambda x, w=w: max_real_eigenvalue(model, w, float(model.pressure_to_force(x))),
            0.5 * p, 2 * p, xtol=1e-13,
        )  # fmt: skip
        assert p == pytest.approx(root, rel=1e-6)


def test_stribeck_end_curve_where_the_stick_time_vanishes_matches_simulations():
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle

    model = stribeck_one_dof()
    c = boundary_curve(model, "I/II", 0.05, 0.08, points=3, load_range=(0.1, 1e4))
    assert "stick time" in c.note
    assert np.all(np.diff(c.speed) > 0) and np.all(np.diff(c.load) > 0)
    # the Hopf load (closed form above) lies far above: region II in between
    assert np.all(c.hopf > 5 * c.load)
    w, force = float(c.speed[1]), float(c.load[1])
    assert find_stick_slip_cycle(model, speed=w, normal_force=1.003 * force).exists
    assert not find_stick_slip_cycle(model, speed=w, normal_force=0.997 * force).exists


def test_map_boundaries_by_continuation_one_dof_coulomb(tmp_path):
    """`creepgroan map --boundaries continuation` on the one-dof Coulomb preset: the break-away
    state is unique, so the end of the branch is the map's stick-start boundary; they agree
    within the map's bisection resolution at every speed, and neither has a II/III one. At
    the lowest speed the boundary lies below the map's pressures: NaN in both (the curve
    starts at the next speed)."""
    import xarray as xr

    from creepgroan.analysis.maps import MapOptions
    from creepgroan.cli.main import main

    out = tmp_path / "map.nc"
    argv = ["map", "idealized-brake-coulomb", "--set", "model.type=one-dof", "--speed",
            "0.05:0.25:3", "--pressure", "0.5:6:12", "--boundaries", "continuation",
            "--out", str(out), "--workers", "1"]  # fmt: skip
    assert main(argv) == 0
    resolution = 0.5 / 2 ** MapOptions().refine
    with xr.open_dataset(out) as ds:
        cont, grid = ds["boundary_12"].values, ds["boundary_12_grid"].values
        assert np.isnan(cont[0]) and np.isnan(grid[0])
        assert np.all(np.isfinite(cont[1:])) and np.all(np.isfinite(grid[1:]))
        assert np.max(np.abs(cont[1:] - grid[1:])) <= resolution
        assert "no II/III boundary" in ds.attrs["boundaries_note"]
        assert np.all(np.isnan(ds["boundary_23"].values))
        assert np.all(np.isnan(ds["boundary_23_grid"].values))


def test_two_dof_coulomb_existence_boundary_lies_below_the_stick_start_one():
    """Two-dof Coulomb (idealized brake at 0.2 rad/s): stable stick-slip exists down to the
    grazing fold, but the cycle search from stick (the map's criterion) reaches it only
    higher up. Started on the branch's last orbit before the fold, the switch method stays
    in stick-slip; below the fold, from the fold orbit's state, it ends in steady sliding."""
    from creepgroan.analysis.continuation.driver import ContinuationSettings
    from creepgroan.analysis.continuation.family import Family
    from creepgroan.analysis.continuation.switch_boundary import start_point
    from creepgroan.analysis.continuation.switch_family import branch_end_toward_low_load
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.io.presets import resolve_model
    from creepgroan.solvers.switch import STICK, solve_switch

    model = resolve_model("idealized-brake-coulomb")
    c = boundary_curve(model, "I/II", 0.2, 0.3, points=2, load_range=(0.5, 9.0))
    p_fold = float(c.load[0])
    assert c.speed[0] == pytest.approx(0.2)
    fam = Family.of(model, "pressure", speed=0.2, set_valued=True)
    sh, guesses, kind = branch_end_toward_low_load(fam, 0.5, 9.0)
    assert kind == "fold"
    n = sh.n
    u_near, p_near = sh.unpack(guesses[0])  # the last admissible orbit before the fold
    assert sh.admissible(guesses[0]) and p_fold < p_near < 1.05 * p_fold
    period = float(u_near[n] + u_near[n + 1])

    def sticks_late(pressure, state):
        t_end = 200 * period
        res = solve_switch(model.structure.mechanics(), model.friction, 0.2,
                           float(model.pressure_to_force(pressure)), state, True, 0.0, t_end,
                           [t_end], rtol=1e-9)  # fmt: skip
        return any(e.kind == STICK and e.time > 0.9 * t_end for e in res.events)

    # the bordered fold condition found the grazing: the slip ends tangentially, where the
    # stick force equals the kinetic friction force
    plane, _, x, _ = start_point(model, "pressure", 0.2, (0.5, 9.0), ContinuationSettings())
    u, load, _ = plane.unpack(x)
    assert load == pytest.approx(p_fold, rel=1e-12)
    sysm = plane.system(0.2, load)
    x1 = sysm.slip(u[:n], u[n], False)[0]
    assert abs(sysm.phases.velocity_output @ sysm.slip_rate(x1)) < 1e-9 * 0.2 * 0.15 / period
    assert sysm.phases.stick_force(x1) == pytest.approx(sysm.mu_k0 * sysm.normal_force, rel=1e-9)
    assert sticks_late(p_near, u_near[:n])
    assert not sticks_late(0.99 * p_fold, u_near[:n])
    # from stick the map's criterion finds no cycle 20 % above the fold
    assert not find_stick_slip_cycle(model, speed=0.2, pressure=1.2 * p_fold).exists


def test_cli_boundaries_of_a_coulomb_preset(tmp_path, capsys):
    import xarray as xr

    from creepgroan.cli.main import main

    base = ["continuation", "table-3.1-coulomb", "--speed", "0.005:0.03", "--points", "3"]
    out = tmp_path / "b12.nc"
    assert main([*base, "--boundary", "I/II", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "fold (grazing)" in text and "normal_force" in text
    with xr.open_dataset(out) as ds:
        load = ds["boundary_12"].values
        assert np.all(np.isfinite(load)) and ds.attrs["note"].startswith("I/II of a set-valued")
        # Coulomb with a linear structure: speed and load enter as their ratio only
        np.testing.assert_allclose(load / ds["speed"].values, load[0] / 0.005, rtol=1e-9)
    png = tmp_path / "b23.png"
    assert main([*base, "--boundary", "II/III", "--plot", str(png)]) == 0
    assert "no II/III boundary" in capsys.readouterr().out
    assert png.stat().st_size > 5_000  # the picture says why
    bad = tmp_path / "bad.nc"
    code = main(["continuation", "table-3.1-coulomb", "--speed", "0.03:0.005", "--boundary",
                 "I/II", "--out", str(bad)])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --speed:")
    assert not bad.exists()


def test_map_without_a_boundary_in_range_keeps_nan_and_says_why(tmp_path, capsys):
    """A map entirely in region I, its boundary far above (more than ten times the
    highest pressure the curves look in): neither the grid nor continuation has an I/II
    boundary; the map is kept, the boundaries are NaN and the reason is printed and stored."""
    import xarray as xr

    from creepgroan.cli.main import main

    out = tmp_path / "map.nc"
    argv = ["map", "idealized-brake-coulomb", "--set", "model.type=one-dof", "--speed",
            "0.5:1:2", "--pressure", "0.02:0.1:3", "--boundaries", "continuation", "--out",
            str(out), "--workers", "1"]  # fmt: skip
    assert main(argv) == 0
    assert "no I/II curve" in capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        assert np.all(np.isnan(ds["boundary_12"].values))
        assert np.all(np.isnan(ds["boundary_12_grid"].values))
        assert "no I/II curve" in ds.attrs["boundaries_note"]
