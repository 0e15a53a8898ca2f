"""Active pad and carrier (thesis 6.1): averaged dither, voltage ramps, the kHz time domain.

References used here, none of them the code under test:

* the closed forms of Eq. 6.7 and 6.13 and tabulated values of J0;
* plain simulations from the stick state or a perturbed equilibrium on either side of the
  critical amplitudes (independent of the cycle search and of the Jacobian);
* the fast/slow averages of the bristle law under a prescribed modulation (derived in
  ``docs/countermeasures.md``): ``N mu`` for a slow normal modulation, the harmonic mean
  ``N mu sqrt(1 - a^2)`` for a fast one, ``N mu (2/pi) arcsin(v/V)`` for a slow in-plane
  velocity dither of amplitude ``V > v``;
* the kernel's own off state, bit for bit (the excitation block must not move anything).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

import creepgroan as cg
import creepgroan.cli.main
from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
from creepgroan.countermeasures.dither import (
    ActivePad,
    Excitation,
    amplitude_for_factor,
    amplitude_map,
    critical_amplitudes,
    dither_maps,
    dithered_friction,
    dithered_model,
    excited_system,
    groan_persists,
    simulate_excited,
    static_friction_factor,
    voltage_ramp,
)
from creepgroan.errors import ParameterError
from creepgroan.friction import Bristle, Dahl
from creepgroan.models import BrakeModel, OneDof, Operating, Shaft
from creepgroan.simulation import compile_model, initial_state
from creepgroan.solvers.smooth import integrate

MODEL = cg.load_preset("idealized-brake")
SPEED, PRESSURE = 0.2, 6.0  # thesis 6.1: region III without dither
GAIN = 1e-3  # alpha per volt (the thesis gives no calibration)


@pytest.fixture(scope="module")
def critical():
    return critical_amplitudes(MODEL, speed=SPEED, pressure=PRESSURE)


# ---------------------------------------------------------------------------------------------
# Eq. 6.7 and 6.13


def test_static_friction_factors_are_the_closed_forms():
    a = np.array([0.0, 0.1, 0.5, 1.0])
    np.testing.assert_allclose(static_friction_factor(a, "out-of-plane"), 1 - a, rtol=0, atol=0)
    # J0(1) = 0.7651976865579666, J0(2) = 0.2238907791412357 (Abramowitz & Stegun 9.1)
    np.testing.assert_allclose(
        static_friction_factor([0.0, 1.0, 2.0], "in-plane"),
        [1.0, 0.7651976865579666, 0.2238907791412357],
        rtol=1e-14,
    )
    # past the first zero 2.404825557695773 the largest mean force is |J0| (Eq. 6.12)
    assert static_friction_factor(3.0, "in-plane") == pytest.approx(0.2600519549019334)
    assert static_friction_factor(2.404825557695773, "in-plane") == pytest.approx(0.0, abs=1e-15)
    for d in ("out-of-plane", "in-plane"):
        f = np.array([1.0, 0.9, 0.5, 0.0])
        np.testing.assert_allclose(static_friction_factor(amplitude_for_factor(f, d), d), f,
                                   atol=1e-12)  # fmt: skip
    with pytest.raises(ParameterError, match="alpha lies in"):
        static_friction_factor(1.2, "out-of-plane")
    with pytest.raises(ParameterError, match="unknown 'sideways'"):
        static_friction_factor(0.1, "sideways")


def test_active_pad_links_voltage_and_amplitude():
    pad = ActivePad("in-plane", gain=0.02, frequency=8e3)
    assert pad.amplitude(50.0) == pytest.approx(1.0)
    assert pad.factor(50.0) == pytest.approx(0.7651976865579666)
    assert pad.voltage(pad.amplitude(37.0)) == pytest.approx(37.0)
    with pytest.raises(ParameterError, match=r"dither\.gain"):
        ActivePad(gain=0.0)


def test_dither_lowers_only_the_static_coefficient_without_a_swap_warning():
    law = MODEL.friction
    low = dithered_friction(law, 0.9)  # mu_s = 0.3006 < mu_d = 0.325: no warning (error here)
    assert low.mu_static == pytest.approx(0.9 * 0.334)
    assert low.mu_dynamic == law.mu_dynamic
    assert low.bristle_stiffness == law.bristle_stiffness
    m = dithered_model(MODEL, 0.02, "out-of-plane")
    assert m.friction.mu_static == pytest.approx(0.98 * 0.334)
    with pytest.raises(ParameterError, match="no static coefficient"):
        dithered_friction(Dahl(0.3, 1e7), 0.5)


# ---------------------------------------------------------------------------------------------
# critical amplitudes of the averaged model, checked by plain simulations


def _late_stick(model, duration=3.0):
    ds = cg.simulate(model, duration, rtol=1e-7, sample_rate=4000)
    return float(ds.stick.values[ds.time.values > duration - 0.3].mean())


def test_critical_amplitudes_exist_with_hysteresis(critical):
    # region III without dither (thesis 6.1), region II between the two amplitudes
    assert cg.stability(MODEL, speed=SPEED, pressure=PRESSURE).max_real_eigenvalue > 0
    assert 0 < critical.amplitude_c23 < critical.amplitude_c12 < 1 - 0.325 / 0.334
    assert critical.factor_c12 == pytest.approx(1 - critical.amplitude_c12)
    u1, u2 = critical.voltages(ActivePad(gain=GAIN))
    assert u1 > u2 > 0


def test_the_cycle_vanishes_at_the_critical_amplitude_in_plain_simulations(critical):
    op = {"speed": SPEED, "pressure": PRESSURE}
    a = critical.amplitude_c12
    below = dithered_model(MODEL, a - 0.0008).at(**op)
    above = dithered_model(MODEL, a + 0.0008).at(**op)
    assert _late_stick(below) > 0.02  # stick-slip goes on
    assert _late_stick(above) == 0.0  # it died out


def test_steady_sliding_turns_stable_at_the_hopf_amplitude_in_plain_simulations(critical):
    def growth(alpha):
        m = dithered_model(MODEL, alpha).at(speed=SPEED, pressure=PRESSURE)
        system = compile_model(m)
        y0 = initial_state(system, "equilibrium").state.copy()
        y0[2] += 1e-6  # a small kick of the torsion rate
        t = np.linspace(0.0, 2.5, 5001)
        seg = integrate(system, y0, 0.0, 2.5, t, rtol=1e-9)
        x = seg.samples[: seg.n_samples, 0] - y0[0]
        return np.ptp(x[t > 2.2]) / np.ptp(x[(t > 0.2) & (t < 0.5)])

    a = critical.amplitude_c23
    assert growth(a - 0.002) > 1.5  # unstable: the oscillation grows
    assert growth(a + 0.002) < 1 / 1.5  # stable: it decays


def test_more_dither_less_stick_slip_amplitude():
    # thesis 6.1 (Fig. 6.4): "the amplitude of the creep groan decreases with the voltage"
    amps = [
        find_stick_slip_cycle(dithered_model(MODEL, a), speed=SPEED, pressure=PRESSURE).amplitude
        for a in (0.0, 0.007, 0.014)
    ]
    assert amps[0] > amps[1] > amps[2] > 0


# ---------------------------------------------------------------------------------------------
# maps


def test_amplitude_map_boundaries_agree_with_the_point_searches(critical):
    pressures = [4.0, 6.0, 8.0]
    amps = np.linspace(0.0, 0.024, 13)  # cells of 0.002
    ds = amplitude_map(MODEL, amps, speed=SPEED, pressure=pressures, pad=ActivePad(gain=GAIN))
    assert ds.region.dims == ("dither_amplitude", "pressure")
    j = pressures.index(6.0)
    # grid interpolation of the eigenvalue vs Brent's method on the continuous amplitude
    assert ds["amplitude_c23"].values[j] == pytest.approx(critical.amplitude_c23, abs=3e-4)
    # the cycle's end is known to half a cell
    assert abs(ds["amplitude_c12"].values[j] - critical.amplitude_c12) <= 0.001 + 1e-12
    # more load needs more dither (both boundaries rise with the pressure)
    assert np.all(np.diff(ds["amplitude_c12"].values) > 0)
    assert np.all(np.diff(ds["amplitude_c23"].values) > 0)
    np.testing.assert_allclose(ds["voltage"].values, amps / GAIN)
    assert isinstance(ds.pipe(_plot_amplitude_map), Figure)


def _plot_amplitude_map(ds):
    from creepgroan.plot.countermeasures import plot_amplitude_map

    return plot_amplitude_map(ds)


def test_dither_maps_shrink_the_groan_region():
    grid = cg.MapGrid.linspace((0.1, 0.6, 4), (2.0, 10.0, 4), "pressure")
    ds = dither_maps(MODEL, grid, [0.0, 0.02], workers=1)
    groan = np.isin(ds.region.values, (2, 3))
    assert groan[0].sum() > groan[1].sum() > 0
    assert not np.any(groan[1] & ~groan[0])  # dither never adds groan
    np.testing.assert_allclose(ds["mu_static"].values, [0.334, 0.98 * 0.334])
    from creepgroan.plot.countermeasures import plot_dither_maps

    assert isinstance(plot_dither_maps(ds), Figure)


# ---------------------------------------------------------------------------------------------
# voltage ramps (Fig. 6.4)


@pytest.fixture(scope="module")
def ramp():
    return voltage_ramp(
        MODEL, ActivePad(gain=GAIN), 24.0, 20.0, speed=SPEED, pressure=PRESSURE, steps=200,
        predict=False,
    )  # fmt: skip


def test_voltage_ramp_stops_and_restarts_groan_with_hysteresis(ramp, critical):
    """Acceptance: 0.2 rad/s, 6 bar, a critical voltage above which groan stops; U_c1 > U_c2."""
    u1, u2 = critical.voltages(ramp.pad)  # 15.8 V and 13.9 V without a ramp
    assert math.isfinite(ramp.u_c1) and math.isfinite(ramp.u_c2)
    assert ramp.u_c1 > ramp.u_c2  # hysteresis: region II between them
    # the stop is the end of the cycle (I/II) up to the escape near the fold
    assert ramp.u_c1 == pytest.approx(u1, rel=0.05)
    # the restart comes after the Hopf point, delayed by the ramp (slow passage)
    assert 0.7 * u2 < ramp.u_c2 < u2
    kinds = [(e.kind, e.leg) for e in ramp.transitions]
    assert kinds == [("stop", "up"), ("start", "down")]
    # groan at both ends, silence at the top
    g = ramp.dataset["groan"].values
    t = ramp.dataset["time"].values
    assert g[t < 2].all() and g[t > 38].all() and not g[(t > 18) & (t < 23)].any()


def test_staircase_converges_with_the_number_of_steps(ramp):
    fine = voltage_ramp(
        MODEL, ActivePad(gain=GAIN), 24.0, 20.0, speed=SPEED, pressure=PRESSURE, steps=400,
        predict=False,
    )  # fmt: skip
    assert fine.u_c1 == pytest.approx(ramp.u_c1, rel=0.01)
    assert fine.u_c2 == pytest.approx(ramp.u_c2, rel=0.01)
    # the applied mu_s follows Eq. 6.7 at the applied voltage
    ds = fine.dataset
    np.testing.assert_allclose(ds["mu_static"].values, 0.334 * (1 - GAIN * ds["voltage"].values))


def test_voltage_ramp_dataset_and_picture(ramp, tmp_path):
    ds = ramp.to_dataset()
    for name in ("voltage", "mu_static", "torsion_oscillation", "envelope", "groan", "U_c1"):
        assert name in ds
    assert ds["U_c1"].attrs["units"] == "V"
    path = cg.write_netcdf(ds, tmp_path / "ramp.nc")
    back = cg.read_netcdf(path)
    assert float(back["U_c2"]) == pytest.approx(ramp.u_c2)
    assert back["groan"].dtype == bool
    fig = ramp.plot()
    assert isinstance(fig, Figure)
    fig.savefig(tmp_path / "ramp.png")
    assert (tmp_path / "ramp.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"u_max": 2000.0}, "alpha lies in"),
        ({"u_max": -1.0}, "u_max"),
        ({"steps": 3}, "steps"),
        ({"disturbance": 0.5}, "disturbance"),
    ],
)
def test_voltage_ramp_rejects_bad_settings(kwargs, match):
    args = {"u_max": 20.0, "ramp_time": 5.0, "speed": SPEED, "pressure": PRESSURE} | kwargs
    with pytest.raises(ParameterError, match=match):
        voltage_ramp(MODEL, ActivePad(gain=GAIN), **args)


# ---------------------------------------------------------------------------------------------
# time domain: the kHz excitation in the kernel


def test_excitation_off_is_bit_for_bit_the_plain_system():
    m = MODEL.at(speed=SPEED, pressure=PRESSURE)
    plain = compile_model(m)
    zero = excited_system(m, Excitation("out-of-plane", 0.0, 20e3))
    y = initial_state(plain, "stick").state
    for t in (0.0, 1.234e-4, 0.5):
        assert np.array_equal(plain.rhs(t, y), zero.rhs(t, y))
        assert np.array_equal(plain.jacobian(t, y), zero.jacobian(t, y))
    assert np.array_equal(plain.packed[0], excited_system(m, None).packed[0])


def test_excitation_terms_in_the_kernel():
    from creepgroan.solvers import _system

    m = MODEL.at(speed=SPEED, pressure=PRESSURE)
    plain = compile_model(m)
    y = initial_state(plain, "stick").state
    n0 = float(m.normal_force_schedule()(0.0))
    f, a, b = 3.0e3, 0.3, 2e-6
    normal = excited_system(m, Excitation("out-of-plane", a, f))
    inplane = excited_system(m, Excitation("in-plane", b, f))
    t = np.linspace(0.0, 1e-3, 7)
    fr, vel, spd, nf = (np.empty(t.size) for _ in range(4))
    dy = np.empty((t.size, y.size))
    ys = np.tile(y, (t.size, 1))
    _system.outputs(t, ys, *normal.packed, fr, vel, spd, nf, dy)
    np.testing.assert_allclose(nf, n0 * (1 + a * np.sin(2 * np.pi * f * t)), rtol=1e-14)
    v_plain = np.array([plain.sliding_velocity(tk, y) for tk in t])
    v_in = np.array([inplane.sliding_velocity(tk, y) for tk in t])
    np.testing.assert_allclose(
        v_in - v_plain, -2 * np.pi * f * b * np.cos(2 * np.pi * f * t), rtol=1e-9, atol=1e-16
    )
    # the Jacobian with excitation against central differences (guide errata 8)
    for system in (normal, inplane):
        tk = 0.37e-3
        yk = y.copy()
        yk[2] = SPEED - 0.05  # the disk slips: v well away from the kink at 0
        jac = system.jacobian(tk, yk)
        scale = np.maximum(np.abs(yk), system.typical_scales())
        for j in range(yk.size):
            h = 1e-6 * scale[j]
            e = np.zeros_like(yk)
            e[j] = h
            fd = (system.rhs(tk, yk + e) - system.rhs(tk, yk - e)) / (2 * h)
            row_scale = np.abs(jac) @ scale + 1e-300
            assert np.all(np.abs(fd - jac[:, j]) * scale[j] / row_scale < 1e-6)


_W, _N, _R = 0.2, 1000.0, 0.15


def _contact(mu_s, mu_d, sigma0):
    """A bristle contact sliding at a prescribed ``v = r Omega0``: a shaft too heavy to move."""
    law = Bristle(mu_s, mu_d, 0.025, 1.0, sigma0, 1e3)
    return BrakeModel(OneDof(Shaft(1e9, 1.0, 0.0, _R)), law, Operating(speed=_W, normal_force=_N))


def _mean_friction(model, ex, duration, sample_rate):
    ds = simulate_excited(
        model, duration, ex, initial="equilibrium", sample_rate=sample_rate, rtol=1e-8
    )
    t = ds.time.values
    period = 1 / ex.frequency
    sel = t >= duration - math.floor(0.5 * duration / period) * period  # whole periods
    return np.trapezoid(ds.friction_force.values[sel], t[sel]) / (t[sel][-1] - t[sel][0])


def test_bristle_law_under_normal_modulation_slow_and_fast_limits():
    """Slow (f << sigma0 v / g): the mean friction stays N mu(v); fast: the bristle sees the
    harmonic mean of g(t), N mu(v) sqrt(1 - a^2): the whole friction curve drops."""
    m = _contact(0.4, 0.3, 1e7)  # sigma0 v / g = 1e7 * 0.03 / 330 = 900 1/s (143 Hz)
    mu = float(m.friction.kinetic_coefficient(_W * _R))
    a = 0.6
    slow = _mean_friction(m, Excitation("out-of-plane", a, 5.0), 2.0, 2000.0)
    fast = _mean_friction(m, Excitation("out-of-plane", a, 50e3), 0.04, 2e6)
    assert slow == pytest.approx(_N * mu, rel=2e-3)
    assert fast == pytest.approx(_N * mu * math.sqrt(1 - a * a), rel=2e-3)


def test_bristle_law_under_slow_in_plane_dither_follows_the_arcsin_average():
    """A slow in-plane velocity dither of amplitude V = 2 v: mean friction
    N mu (2/pi) arcsin(v/V) = N mu / 3 (constant mu): the static friction is gone."""
    m = _contact(0.3, 0.3, 1e8)
    v0 = _W * _R
    f = 2.0
    mean = _mean_friction(m, Excitation("in-plane", 2 * v0 / (2 * np.pi * f), f), 2.0, 4000.0)
    assert mean == pytest.approx(_N * 0.3 / 3.0, rel=3e-3)


def test_brake_time_domain_normal_dither_needs_far_more_than_eq_6_7(critical):
    """Where the averaged model and the bristle model disagree: at 5 kHz a normal-force
    modulation of three times the averaged alpha_c12 leaves the groan on; 40 % stops it."""
    m = MODEL.at(speed=SPEED, pressure=PRESSURE)
    small = 3 * critical.amplitude_c12  # 0.047
    assert groan_persists(m, Excitation("out-of-plane", small, 5e3), duration=1.0)[0]
    assert not groan_persists(m, Excitation("out-of-plane", 0.4, 5e3), duration=1.0)[0]


def test_brake_time_domain_in_plane_dither_acts_through_its_velocity_amplitude():
    """In plane the bristle model reacts to 2 pi f b against the sliding speed r Omega0."""
    m = MODEL.at(speed=SPEED, pressure=PRESSURE)
    v0 = SPEED * 0.15
    f = 2e3
    weak = Excitation("in-plane", 0.3 * v0 / (2 * np.pi * f), f)
    strong = Excitation("in-plane", 2.0 * v0 / (2 * np.pi * f), f)
    assert strong.velocity_amplitude == pytest.approx(2 * v0)
    assert groan_persists(m, weak, duration=1.0)[0]
    assert not groan_persists(m, strong, duration=1.0)[0]


def test_excitation_rejects_bad_input():
    with pytest.raises(ParameterError, match=r"in \[0, 1\)"):
        Excitation("out-of-plane", 1.0, 20e3)
    with pytest.raises(ParameterError, match="frequency"):
        Excitation("in-plane", 1e-6, 0.0)
    coulomb = cg.load_preset("idealized-brake-coulomb")
    with pytest.raises(ParameterError, match="set-valued"):
        excited_system(coulomb, Excitation("out-of-plane", 0.1, 1e3))


# ---------------------------------------------------------------------------------------------
# CLI


def test_cli_dither_ramp_prints_the_critical_voltages(cli, capsys, tmp_path):
    out, png = tmp_path / "r.nc", tmp_path / "r.png"
    rc = cli([
        "countermeasure", "dither", "idealized-brake", "--speed", "0.2", "--pressure", "6",
        "--gain", "1e-3", "--max-voltage", "24", "--ramp-time", "10", "--steps", "100",
        "--out", str(out), "--plot", str(png),
    ])  # fmt: skip
    text = capsys.readouterr().out
    assert rc == 0
    assert "U_c1:" in text and "U_c2:" in text and "averaged model" in text
    u1 = float(text.split("U_c1: ")[1].split(" V")[0])
    u2 = float(text.split("U_c2: ")[1].split(" V")[0])
    assert u1 > u2
    assert out.is_file() and png.is_file()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--speed", "0.2", "--pressure", "6", "--direction", "up"], "--direction: unknown"),
        (["--speed", "0.2", "--pressure", "6", "--gain", "-1"], "--gain: must be > 0"),
        (["--speed", "0.2:0.5:3", "--pressure", "6"], "--speed: a voltage ramp holds one"),
        (["--speed", "0.2", "--pressure", "6", "--max-voltage", "5000"], "alpha lies in"),
        (["--speed", "0.2", "--pressure", "6", "--amplitudes", "0:2:3"], "alpha lies in"),
        (["--speed", "0.2", "--pressure", "6", "--set", "shaft.dampin=2"], "did you mean"),
    ],
)
def test_cli_dither_errors_are_one_line_and_write_nothing(cli, capsys, tmp_path, argv, message):
    out = tmp_path / "x.nc"
    rc = cli(["countermeasure", "dither", "idealized-brake", *argv, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]
    assert list(tmp_path.iterdir()) == []
