"""PI friction observer (thesis 4.3, Eq. 4.4-4.7): closed forms, observability, acceptance."""

from __future__ import annotations

import numpy as np
import pytest

import creepgroan as cg
import creepgroan.cli.main as cli_main
from creepgroan.errors import ParameterError
from creepgroan.identify.bristle import prepare_record
from creepgroan.identify.observer import (
    FrictionObserver,
    augmented_system,
    compare_friction,
    default_poles,
    observability_matrix,
    observe,
    pad_velocity,
)

SHAFT = cg.load_preset("idealized-brake").structure.shaft


def _runs(flag):
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    keep = flag[starts]
    return starts[keep], stops[keep]


@pytest.fixture(scope="module")
def rig():
    """0.3 s of the idealized rig (0.2 rad/s, 9 bar) from stick, 1 % noise; stick at 10 %."""
    model = cg.load_preset("idealized-brake").at(speed=0.2, pressure=9.0)
    clean = cg.simulate(model, 0.3, stick_tolerance=0.1)
    noisy = clean.copy(deep=True)
    rng = np.random.default_rng(1)
    for name in ("torsion_angle", "torsion_rate"):
        v = noisy[name].values
        noisy[name].values = v + rng.normal(0.0, 0.01 * np.ptp(v), v.size)
    return model, clean, noisy


# ---------------------------------------------------------------------------------------------
# the continuous observer


def test_augmented_system_is_eq_4_4_with_the_force_as_a_state():
    a, b = augmented_system(SHAFT)
    i, k, d, r = SHAFT.inertia, SHAFT.stiffness, SHAFT.damping, SHAFT.radius
    np.testing.assert_allclose(a, [[0, 1, 0], [-k / i, -d / i, r / i], [0, 0, 0]])
    np.testing.assert_allclose(b, [0, r / i])


def test_observability_angle_and_rate_or_angle_alone_but_not_rate_alone():
    """Rate alone: a force offset dF and a torsion offset r dF / k_theta give the same rate."""
    a, _ = augmented_system(SHAFT)
    rank = {
        name: np.linalg.matrix_rank(observability_matrix(a, np.atleast_2d(c)), tol=1e-9)
        for name, c in {
            "angle+rate": [[1, 0, 0], [0, 1, 0]],
            "angle": [[1, 0, 0]],
            "rate": [[0, 1, 0]],
        }.items()
    }
    assert rank == {"angle+rate": 3, "angle": 3, "rate": 2}
    # The unobservable direction: a static force/torsion pair, invisible in the rate.
    null = np.array([SHAFT.radius / SHAFT.stiffness, 0.0, 1.0])
    np.testing.assert_allclose(observability_matrix(a, [[0, 1, 0]]) @ null, 0.0, atol=1e-12)
    FrictionObserver.place(SHAFT, outputs="angle")
    with pytest.raises(ParameterError, match="unobservable"):
        FrictionObserver.place(SHAFT, outputs="rate")


def test_thesis_gains_give_the_hand_derived_characteristic_polynomial():
    """L1 = diag(l, l), L2 = [m, m]: det(sI - (A_a - LC)) =
    s^3 + (b + 2l) s^2 + (a + l(b + l) + c m) s + c m (l + 1), a = k/I, b = d/I, c = r/I."""
    obs = FrictionObserver.thesis(SHAFT)
    a, b, c = SHAFT.stiffness / SHAFT.inertia, SHAFT.damping / SHAFT.inertia, SHAFT.radius
    c /= SHAFT.inertia
    l, m = 1e3, 1e7
    coeffs = [1.0, b + 2 * l, a + l * (b + l) + c * m, c * m * (l + 1)]
    np.testing.assert_allclose(np.sort_complex(obs.poles), np.sort_complex(np.roots(coeffs)))
    assert np.all(obs.poles.real < 0)  # the thesis' "convergent criterion"


@pytest.mark.parametrize(
    ("poles", "outputs"),
    [
        ([-3000.0, -3750.0, -4500.0], "angle+rate"),
        ([-800 + 2500j, -800 - 2500j, -1500.0], "angle+rate"),
        ([-1000.0, -1200.0, -1400.0], "angle"),
    ],
)
def test_pole_placement_puts_the_error_dynamics_where_asked(poles, outputs):
    obs = FrictionObserver.place(SHAFT, poles, outputs)
    np.testing.assert_allclose(
        np.sort_complex(obs.poles), np.sort_complex(np.asarray(poles, complex)), rtol=1e-8
    )


def test_unstable_poles_are_rejected():
    with pytest.raises(ParameterError, match="left half plane"):
        FrictionObserver.place(SHAFT, [-100.0, 50.0, -200.0])
    with pytest.raises(ParameterError, match="unstable"):
        FrictionObserver(SHAFT, -np.vstack([np.diag([1e3, 1e3]), [[1e7, 1e7]]]))


# ---------------------------------------------------------------------------------------------
# the discretised observer on exact shaft responses


def _shaft_response_to_ramp(t, f0, rate):
    """Exact steady response of I dtheta'' + d dtheta' + k dtheta = r (f0 + rate t)."""
    k, d, r = SHAFT.stiffness, SHAFT.damping, SHAFT.radius
    angle = r / k * (f0 + rate * t) - r * rate * d / k**2
    return angle, np.full_like(t, r * rate / k)


@pytest.mark.parametrize("method", ["zoh", "foh", "bilinear"])
def test_constant_force_is_observed_exactly(method):
    """Integral action: a constant F_R is estimated without steady error."""
    t = np.arange(4000) / 20_000.0
    angle, rate = _shaft_response_to_ramp(t, 830.0, 0.0)
    obs = FrictionObserver.place(SHAFT)
    est = obs.run(t, angle, rate, method=method, initial=np.array([angle[0], 0.0, 700.0]))
    assert abs(est[-1, 2] - 830.0) < 1e-6 * 830.0


def test_force_ramp_lag_matches_the_closed_form():
    """Thesis gains under dF/dt = c: F - F_hat -> (a + (b + l) l) c / (c_r m (1 + l))
    (steady state of Eq. 4.7 with the ramp as input; a = k/I, b = d/I, c_r = r/I)."""
    rate = 1.38e4  # [N/s]: k_theta Omega0 / r of the stick phase at 0.2 rad/s
    fs = 20_000.0
    t = np.arange(round(0.05 * fs)) / fs
    angle, dangle = _shaft_response_to_ramp(t, 800.0, rate)
    obs = FrictionObserver.thesis(SHAFT)
    a, b, cr = SHAFT.stiffness / SHAFT.inertia, SHAFT.damping / SHAFT.inertia, SHAFT.radius
    cr /= SHAFT.inertia
    l, m = 1e3, 1e7
    lag = (a + (b + l) * l) * rate / (cr * m * (1 + l))
    np.testing.assert_allclose(obs.ramp_lag(rate)[2], lag, rtol=1e-10)
    truth = 800.0 + rate * t
    foh = obs.run(t, angle, dangle, method="foh")
    assert abs((truth - foh[:, 2])[-1] - lag) < 1e-6 * lag + 1e-9  # foh: exact for ramps
    zoh = obs.run(t, angle, dangle, method="zoh")
    assert abs((truth - zoh[:, 2])[-1] - lag) < rate / fs  # zoh: within a sample's change


def test_pad_velocity_of_a_static_force_ramp():
    """Pad on its carrier under F = c t: xdot -> c / k_x (quasi-static, after the transient)."""
    model = cg.load_preset("idealized-brake")
    fs = 20_000.0
    t = np.arange(round(0.1 * fs)) / fs
    c = 1.38e4
    xdot = pad_velocity(model.structure.mechanics(), 800.0 + c * t, fs)
    assert xdot[0] == pytest.approx(0.0, abs=1e-9)  # starts at rest in static equilibrium
    assert xdot[-1] == pytest.approx(c / model.structure.pad.stiffness, rel=1e-3)
    one = cg.load_preset("idealized-brake", ["model.type=one-dof"]).structure.mechanics()
    np.testing.assert_array_equal(pad_velocity(one, 800.0 + c * t, fs), 0.0)


# ---------------------------------------------------------------------------------------------
# acceptance on a simulated record


def test_observed_friction_within_2_percent_with_the_true_segmentation(rig):
    model, clean, noisy = rig
    out = observe(noisy, model)
    conv = out.converged.values
    assert out.attrs["settling_time"] < 0.01
    true_f = clean.friction_force.values
    true_stick = clean.stick.values
    slip = conv & ~true_stick
    err = out.friction_force.values[slip] - true_f[slip]
    rel = np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(true_f[slip] ** 2))
    assert rel < 0.02, rel
    # Segmentation: the simulator's stick flag at the same tolerance (|v| < 0.1 r Omega0).
    stick = out.stick.values
    assert np.mean(stick[conv] == true_stick[conv]) > 0.97
    first = np.flatnonzero(conv)[0]
    s_true, e_true = _runs(true_stick[first:])
    s_obs, e_obs = _runs(stick[first:])
    assert len(s_obs) == len(s_true) >= 8
    inner = slice(1, -1)  # phases cut by the window's edges are not compared
    assert np.max(np.abs(s_obs - s_true)[inner]) <= 5  # stick onset within 0.25 ms
    assert np.max(np.abs(e_obs - e_true)[inner]) <= 20  # break-away within 1 ms


def test_noise_free_record_the_observer_is_nearly_exact(rig):
    model, clean, _ = rig
    out = observe(clean, model, discretization="foh")
    conv = out.converged.values
    err = out.friction_force.values[conv] - clean.friction_force.values[conv]
    assert np.sqrt(np.mean(err**2)) < 0.005 * np.abs(clean.friction_force.values).mean()


def test_thesis_gains_also_meet_the_acceptance(rig):
    model, clean, noisy = rig
    out = observe(noisy, model, gains="thesis")
    conv, stick = out.converged.values, clean.stick.values
    slip = conv & ~stick
    true_f = clean.friction_force.values[slip]
    rel = np.sqrt(np.mean((out.friction_force.values[slip] - true_f) ** 2))
    assert rel / np.sqrt(np.mean(true_f**2)) < 0.02


def test_table_4_4_the_bristle_model_matches_the_observed_force_better(rig):
    """Table 4.4's comparison, on SYNTHETIC data only: the record is made by the bristle
    model, so the bristle model matching it better is expected by construction; this checks
    the comparison machinery, not the thesis' conclusion (no measured record is available)."""
    model, _, noisy = rig
    coulomb = cg.load_preset("idealized-brake-coulomb")
    out = observe(noisy, model)
    table = compare_friction(out, {"bristle": model, "coulomb": coulomb}, prepare_record(noisy))
    rel = dict(zip(table.source.values, table.relative_rms_difference.values, strict=True))
    assert rel["observed"] == 0.0
    assert rel["bristle"] < 0.01 < rel["coulomb"]
    slip = dict(zip(table.source.values, table.slip_mean.values, strict=True))
    assert slip["bristle"] == pytest.approx(slip["observed"], rel=0.005)
    # Coulomb slides at mu_d N exactly (Table 4.1: mu_d = 0.325, N = 9 bar x area).
    n = 9e5 * model.pressure_area
    assert slip["coulomb"] == pytest.approx(0.325 * n, rel=1e-9)


def test_bad_input(rig):
    model, _, noisy = rig
    with pytest.raises(ParameterError, match="unobservable"):
        observe(noisy, model, outputs="rate")
    with pytest.raises(ParameterError, match="discretization"):
        observe(noisy, model, discretization="euler")
    t = noisy.time.values.copy()
    t[10:] += 1e-5
    with pytest.raises(ParameterError, match="uniform"):
        observe(noisy.assign_coords(time=t), model)
    assert default_poles(SHAFT).shape == (3,)


# ---------------------------------------------------------------------------------------------
# command line


def test_cli_observe(tmp_path, capsys, monkeypatch, rig):
    monkeypatch.setitem(cli_main.COMMANDS, "observe", "creepgroan.cli.observe")
    _, _, noisy = rig
    data = tmp_path / "rec.nc"
    cg.write_netcdf(noisy, data)
    out, png = tmp_path / "observed.nc", tmp_path / "observed.png"
    args = ["observe", str(data), "--model", "idealized-brake"]
    args += ["--compare", "idealized-brake", "--compare", "idealized-brake-coulomb"]
    assert cli_main.main([*args, "--out", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "observer poles" in text and "idealized-brake-coulomb" in text
    ds = cg.read_netcdf(out)
    assert ds.friction_force.attrs["units"] == "N" and ds.stick.dtype == bool
    assert list(ds.source.values) == ["observed", "idealized-brake", "idealized-brake-coulomb"]
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("extra", "where"),
    [
        (["--outputs", "rate"], "outputs"),
        (["--poles=-100,50,-200"], "poles"),
        (["--poles", "1,2"], "--poles"),
        (["--discretization", "euler"], "--discretization"),
    ],
)
def test_cli_observe_bad_input_exits_2_without_output(
    tmp_path, capsys, monkeypatch, rig, extra, where
):
    monkeypatch.setitem(cli_main.COMMANDS, "observe", "creepgroan.cli.observe")
    _, _, noisy = rig
    data = tmp_path / "rec.nc"
    cg.write_netcdf(noisy, data)
    out = tmp_path / "observed.nc"
    code = cli_main.main(
        ["observe", str(data), "--model", "idealized-brake", *extra, "--out", str(out)]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and where in err[0], err
    assert not out.exists()


def test_pad_velocity_of_the_modal_model_matches_its_transfer_functions():
    """Real brake (4 pad modes, Eq. 5.9): xdot = sum alpha_i s / (s^2 + d_i s + k_i) F; under a
    sinusoid the steady response has each mode's gain and phase (zero-order hold: half a
    sample late)."""
    model = cg.load_preset("real-brake")
    fs = 20_000.0
    t = np.arange(round(0.4 * fs)) / fs
    w = 2 * np.pi * 60.0
    xdot = pad_velocity(model.structure.mechanics(), 100.0 * np.sin(w * t), fs)
    h = sum(
        m.alpha * 1j * w / (-(w**2) + 1j * w * m.damping + m.stiffness)
        for m in model.structure.modes
    )
    expected = 100.0 * np.imag(h * np.exp(1j * w * (t - 0.5 / fs)))
    late = t > 0.2
    np.testing.assert_allclose(xdot[late], expected[late], atol=2e-3 * np.abs(expected).max())
