"""Ramp experiments (thesis 3.2.2, 4.2, 5.4): detection on synthetic signals, and the physics.

Physics on ``idealized-brake`` (pressure area calibrated so that the Hopf point at 0.2 rad/s is
2.9 bar): a pressure ramp starts groan at or above the Hopf point (delayed by the ramp), the
delay shrinks as the ramp is slowed, and groan stops on the way down below it (region II); a
speed ramp at 8 bar shows the reversed order. The ramps go only through the interesting range
(2 -> 4 -> 2 bar) to keep each test well under 30 s; ``docs/ramps.md`` has the full ramps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

import creepgroan
from creepgroan.analysis.ramps import (
    RampResult,
    detect_groan,
    groan_envelope,
    ramp_experiment,
    ramp_schedule,
    stick_slip_reference,
    torsion_equilibrium,
    transitions,
)
from creepgroan.errors import ParameterError

FS = 2000.0
WINDOW = 0.11  # s, about 4 periods of 36 Hz


# ---------------------------------------------------------------------------------------------
# synthetic signals with known transitions


def _burst(t, t_on, t_off, amplitude=1e-3, freq=36.0, noise=1e-6, seed=0):
    """A stick-slip-like oscillation between t_on and t_off, stick near its troughs."""
    rng = np.random.default_rng(seed)
    on = (t >= t_on) & (t < t_off)
    phase = 2 * np.pi * freq * t
    x = np.where(on, amplitude * np.sin(phase), 0.0) + noise * rng.standard_normal(t.size)
    stick = on & (np.sin(phase) < -0.9)
    return x, stick


def _one_window(a, b):
    assert abs(a - b) <= WINDOW, (a, b)


def test_detection_finds_known_start_and_stop_within_one_window():
    t = np.arange(0, 20, 1 / FS)
    x, stick = _burst(t, 6.3, 14.7)
    groan, env = detect_groan(x, stick, 2e-3, FS, WINDOW)
    events = transitions(t, groan)
    assert [k for _, k in events] == ["start", "stop"]
    _one_window(events[0][0], 6.3)
    _one_window(events[1][0], 14.7)
    # the envelope is the peak-to-peak value: 2 x amplitude inside, the noise outside
    assert env[(t > 7) & (t < 14)] == pytest.approx(2e-3, rel=0.01)
    assert np.all(env[t < 6.0] < 1e-5)


def test_detection_of_a_growing_and_decaying_oscillation():
    """Groan begins where the grown oscillation first sticks, ends where sticking ends."""
    t = np.arange(0, 20, 1 / FS)
    amp = 1e-3 * np.minimum(1.0, np.exp((t - 8.0) / 0.4)) * np.minimum(1.0, np.exp((13 - t) / 0.4))
    phase = 2 * np.pi * 36.0 * t
    x = amp * np.sin(phase)
    stick = (amp > 0.95e-3) & (np.sin(phase) < -0.9)  # sticking only at (nearly) full amplitude
    t_on = 8.0 + 0.4 * math.log(0.95)
    t_off = 13.0 - 0.4 * math.log(0.95)
    groan, _ = detect_groan(x, stick, 2e-3, FS, WINDOW)
    (s0, k0), (s1, k1) = transitions(t, groan)
    assert (k0, k1) == ("start", "stop")
    _one_window(s0, t_on)
    _one_window(s1, t_off)


def test_detection_needs_both_stick_and_envelope():
    t = np.arange(0, 10, 1 / FS)
    x, stick = _burst(t, 2.0, 8.0)
    # a large oscillation that never sticks is not groan (a forced vibration)
    groan, _ = detect_groan(x, np.zeros_like(stick), 2e-3, FS, WINDOW)
    assert not groan.any()
    # stick samples with a tiny oscillation are not groan either (near-zero speed, no cycle)
    groan, _ = detect_groan(1e-3 * x, stick, 2e-3, FS, WINDOW)
    assert not groan.any()
    # below the threshold fraction of the reference: no groan; above: groan
    assert not detect_groan(x, stick, 2e-3 / 0.35, FS, WINDOW, threshold=0.4)[0].any()
    assert detect_groan(x, stick, 2e-3 / 0.45, FS, WINDOW, threshold=0.4)[0].any()


def test_detection_bridges_short_pauses_and_drops_short_bursts():
    t = np.arange(0, 20, 1 / FS)
    x1, s1 = _burst(t, 3.0, 9.0)
    x2, s2 = _burst(t, 9.2, 12.0, seed=1)  # 0.2 s pause: bridged (< 5 windows)
    x3, s3 = _burst(t, 16.0, 16.2, seed=2)  # 0.2 s burst: dropped
    x, stick = x1 + x2 + x3, s1 | s2 | s3
    groan, _ = detect_groan(x, stick, 2e-3, FS, WINDOW)
    events = transitions(t, groan)
    assert [k for _, k in events] == ["start", "stop"]
    _one_window(events[0][0], 3.0)
    _one_window(events[1][0], 12.0)
    # with no minimum duration the pause and the burst are kept
    groan, _ = detect_groan(x, stick, 2e-3, FS, WINDOW, min_duration=0.0)
    assert len(transitions(t, groan)) == 6


def test_envelope_and_transitions_basics():
    x = np.zeros(101)
    x[50] = 1.0
    env = groan_envelope(x, 100.0, 0.05)  # 5 samples
    assert np.flatnonzero(env).tolist() == [48, 49, 50, 51, 52]
    assert transitions([0, 1, 2, 3], [True, True, False, True]) == [(2.0, "stop"), (3.0, "start")]
    with pytest.raises(ParameterError, match="window"):
        groan_envelope(x, 100.0, 0.01)
    with pytest.raises(ParameterError, match="threshold"):
        detect_groan(x, x > 0, 1.0, 100.0, 0.05, threshold=0.0)


def test_ramp_schedule_knots():
    s = ramp_schedule(1.0, 5.0, 10.0)
    assert s.times == (0.0, 10.0, 20.0) and s.values == (1.0, 5.0, 1.0)
    s = ramp_schedule(1.0, 5.0, 10.0, hold=3.0)
    assert s.times == (0.0, 10.0, 13.0, 23.0) and s.values == (1.0, 5.0, 5.0, 1.0)
    assert float(s(5.0)) == pytest.approx(3.0) and float(s(18.0)) == pytest.approx(3.0)


def test_equilibrium_and_reference_match_the_model():
    model = creepgroan.load_preset("idealized-brake")
    st = creepgroan.stability(model, speed=0.2, pressure=3.0)
    force = model.pressure_to_force(3.0)
    assert torsion_equilibrium(model, 0.2, force) == pytest.approx(st.equilibrium[0], rel=1e-12)
    # guide errata 3: 2 sqrt((W/w0)^2 + (N (mu_s - mu_d) r / k)^2)
    w0 = math.sqrt(1.036e4 / 0.2025)
    expected = 2 * math.hypot(0.2 / w0, force * 0.009 * 0.15 / 1.036e4)
    assert stick_slip_reference(model, 0.2, force) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"quantity": "torque", "low": 1, "high": 2}, "quantity"),
        ({"quantity": "pressure", "low": 3, "high": 2}, "low < high"),
        ({"quantity": "pressure", "low": 1}, "both ends"),
        ({"quantity": "speed", "low": 0, "high": 1}, "low > 0"),
        ({"quantity": "pressure", "low": 1, "high": 2, "ramp_time": 0}, "ramp_time"),
        ({"quantity": "pressure", "low": 1, "high": 2, "hold": -1}, "hold"),
        ({"quantity": "pressure", "low": 1, "high": 2, "disturbance": 0.5}, "disturbance"),
        ({"quantity": "pressure", "low": 1, "high": 2, "fixed": 0.0}, "speed"),
    ],
)
def test_ramp_experiment_rejects_bad_settings(kwargs, match):
    model = creepgroan.load_preset("idealized-brake")
    with pytest.raises(ParameterError, match=match):
        ramp_experiment(model, **kwargs)


# ---------------------------------------------------------------------------------------------
# physics on the idealized brake


@pytest.fixture(scope="module")
def idealized():
    return creepgroan.load_preset("idealized-brake")


@pytest.fixture(scope="module")
def pressure_ramp(idealized) -> RampResult:
    """2 -> 4 -> 2 bar at 0.2 rad/s, 0.08 bar/s (docs/ramps.md: doubling the ramp time moves
    p_c23 by about 2 % and p_c12 by under 1 %)."""
    calls = []
    res = ramp_experiment(
        idealized,
        "pressure",
        2.0,
        4.0,
        25.0,
        fixed=0.2,
        progress=lambda done, total: calls.append(done / total),
    )
    assert calls and calls[-1] == pytest.approx(1.0) and calls == sorted(calls)
    return res


def test_pressure_ramp_starts_above_hopf_and_stops_below_it(pressure_ramp):
    r = pressure_ramp
    # the eigenvalue Hopf point is the calibration point
    assert r.hopf == pytest.approx(2.9, abs=0.005)
    assert set(r.critical) == {"p_c23", "p_c12"}
    # up leg: groan starts at or above the Hopf point (ramp delay), not far above
    assert r.hopf <= r.c23 <= r.hopf + 0.6
    # down leg: it persists through region II and stops below the Hopf point
    assert r.c12 < r.hopf
    assert 2.1 < r.c12 < 2.7
    assert r.hysteresis == pytest.approx(r.c23 - r.c12) and r.hysteresis > 0.3
    # exactly one start on the up leg and one stop on the down leg
    assert [(e.kind, e.leg) for e in r.transitions] == [("start", "up"), ("stop", "down")]
    # transition values are the nominal ramp at the transition times
    for e in r.transitions:
        assert e.value == pytest.approx(float(r.ramp_value(e.time)))
    assert r.critical_time["p_c23"] < r.ramp_time < r.critical_time["p_c12"]


def test_pressure_ramp_envelope_is_the_stick_slip_amplitude(pressure_ramp):
    r = pressure_ramp
    top = np.abs(r.time - r.ramp_time) < 1.0  # around 4 bar: groan everywhere
    assert r.groan[top].all()
    ref = r.threshold[top] / r.settings["threshold"]
    assert np.median(r.envelope[top] / ref) == pytest.approx(1.0, abs=0.2)
    # well below the Hopf point only the small response to the load ripple
    quiet = (r.time < r.ramp_time) & (r.ramp_value(r.time) < 2.6)
    assert not r.groan[r.time < r.critical_time["p_c23"]].any()
    assert np.all(r.envelope[quiet] < 0.2 * r.threshold[quiet])


def test_slower_pressure_ramp_starts_closer_to_the_hopf_point(idealized, pressure_ramp):
    """The start delay shrinks (about as sqrt of the ramp rate); the stop hardly moves."""
    fast = ramp_experiment(idealized, "pressure", 2.0, 4.0, 10.0, fixed=0.2)
    slow = ramp_experiment(idealized, "pressure", 2.0, 4.0, 40.0, fixed=0.2)
    hopf = pressure_ramp.hopf
    delays = [r.c23 - hopf for r in (fast, pressure_ramp, slow)]
    assert all(d >= 0 for d in delays), delays
    assert delays[2] < 0.75 * delays[0], delays
    assert slow.c12 == pytest.approx(pressure_ramp.c12, rel=0.03)
    assert slow.c12 == pytest.approx(fast.c12, rel=0.05)


def test_without_disturbance_the_start_is_delayed_past_the_hopf_point_much_more(idealized):
    """Noise-free: slow passage through the Hopf point, the start is set by where the ramp
    began (delayed loss of stability), not by the Hopf point."""
    quiet = ramp_experiment(idealized, "pressure", 2.0, 4.0, 12.5, fixed=0.2, disturbance=0.0)
    noisy = ramp_experiment(idealized, "pressure", 2.0, 4.0, 12.5, fixed=0.2)
    first_quiet = next(e for e in quiet.transitions if e.kind == "start")
    first_noisy = next(e for e in noisy.transitions if e.kind == "start")
    assert first_quiet.time > first_noisy.time + 2.0
    assert first_quiet.leg == "down" and math.isnan(quiet.c23)  # not even on the up leg
    assert quiet.c12 == pytest.approx(noisy.c12, rel=0.03)


def test_speed_ramp_shows_the_reversed_hysteresis(idealized):
    """8 bar, speed up from region III: groan stops at Omega_c12; down: starts at Omega_c23."""
    r = ramp_experiment(idealized, "speed", 0.2, 0.8, 30.0, fixed=8.0)
    assert r.fixed_quantity == "pressure" and r.units == "rad/s"
    assert set(r.critical) == {"Omega_c23", "Omega_c12"}
    # Regression guard: the model's own Hopf speed (docs/calibration.md), not a measurement
    # (the rig's Omega_c23 is 0.42 rad/s; docs/validation.md compares the two).
    assert r.hopf == pytest.approx(0.369, abs=0.002)
    assert r.c23 <= r.hopf < r.c12  # start on the way down at or below the Hopf point
    assert r.hopf - r.c23 < 0.1
    assert r.hysteresis == pytest.approx(r.c12 - r.c23) and r.hysteresis > 0.1
    kinds = [(e.kind, e.leg) for e in r.transitions]
    # groan develops at once in region III (unstable equilibrium), stops, starts again
    assert kinds == [("start", "up"), ("stop", "up"), ("start", "down")]
    assert r.transitions[0].value < 0.25
    assert r.critical_time["Omega_c12"] < r.ramp_time < r.critical_time["Omega_c23"]


# ---------------------------------------------------------------------------------------------
# output: Dataset, NetCDF, picture


def test_to_dataset_round_trips_through_netcdf(pressure_ramp, tmp_path):
    ds = pressure_ramp.to_dataset()
    for name in ("envelope", "torsion_oscillation", "groan_threshold", "ramp_value"):
        assert ds[name].attrs["units"] in ("rad", "bar")
    assert ds["p_c23"].attrs["units"] == "bar" and float(ds["p_c23"]) == pressure_ramp.c23
    assert float(ds["hysteresis"]) == pytest.approx(pressure_ramp.hysteresis)
    assert ds["hopf_pressure"].attrs["units"] == "bar"
    assert ds.attrs["ramp.quantity"] == "pressure" and ds.attrs["ramp.fixed_units"] == "rad/s"
    # decimated for storage: 1 kHz
    assert ds.sizes["time"] == pytest.approx(50 * 1000 + 1, abs=1)
    # the stored model is the nominal one (the ripple is rebuilt from the seed)
    assert len(ds.attrs["model_toml"]) < 10_000
    path = creepgroan.write_netcdf(ds, tmp_path / "ramp.nc")
    back = creepgroan.read_netcdf(path)
    assert back["groan"].dtype == bool
    assert float(back["p_c12"]) == pytest.approx(pressure_ramp.c12)
    np.testing.assert_allclose(back["envelope"].values, pressure_ramp.envelope)
    assert list(back["transition_kind"].values) == ["start up", "stop down"]


def test_plot_has_the_ramp_and_its_stft(pressure_ramp, tmp_path):
    fig = pressure_ramp.plot(window_length=2.0)
    assert isinstance(fig, Figure)
    labels = " ".join(a.get_ylabel() for a in fig.axes)
    assert "brake pressure" in labels and "frequency" in labels
    texts = [t.get_text() for a in fig.axes for t in a.texts]
    assert any("p_{c23}" in s for s in texts) and any("p_{c12}" in s for s in texts)
    assert "Hamming window 2 s" in fig.axes[1].get_title()
    fig.savefig(tmp_path / "ramp.png", dpi=60)
    assert (tmp_path / "ramp.png").stat().st_size > 0


# ---------------------------------------------------------------------------------------------
# the command line


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def test_cli_prints_critical_values_and_writes_files(cli, capsys, tmp_path):
    out, png = tmp_path / "r.nc", tmp_path / "r.png"
    argv = ["ramp", "idealized-brake", "--pressure", "2:4", "--ramp-time", "12.5", "--at", "0.2"]
    assert cli([*argv, "--out", str(out), "--plot", str(png)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("p_c23: ") and "bar" in lines[0]
    assert lines[1].startswith("p_c12: ")
    assert lines[2].startswith("hysteresis: ") and "2.9 bar" in lines[2]
    assert creepgroan.read_netcdf(out).attrs["ramp.ramp_time"] == 12.5
    assert png.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc", "r.png"]


@pytest.mark.parametrize(
    ("extra", "where"),
    [
        (["--pressure", "4:2"], "--pressure"),
        (["--pressure", "2"], "--pressure"),
        (["--speed", "0:1"], "--speed"),
        (["--pressure", "2:4", "--ramp-time", "-1"], "--ramp-time"),
        (["--pressure", "2:4", "--at", "x"], "--at"),
        (["--pressure", "2:4", "--disturbance", "0.5"], "--disturbance"),
        (["--pressure", "2:4", "--threshold", "2"], "--threshold"),
        (["--pressure", "2:4", "--seed", "1.5"], "--seed"),
        (["--normal-force", "1:2", "--sample-rate", "0"], "--sample-rate"),
        (["--pressure", "2:4", "--out", "/nonexistent/dir/r.nc"], "--out"),
        (["--pressure", "2:4", "--plot", "r.jpg2"], "--plot"),
        (["--pressure", "2:4", "--set", "shaft.dampin=2"], "dampin"),
        (["--pressure", "2:4", "--speed", "1:2"], "ramp"),
        ([], "ramp"),
    ],
)
def test_cli_errors_are_one_line_and_write_nothing(
    cli, capsys, tmp_path, monkeypatch, extra, where
):
    monkeypatch.chdir(tmp_path)
    assert cli(["ramp", "idealized-brake", *extra]) == 2
    assert where in _one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_cli_passes_a_speed_ramp_and_the_held_pressure(cli, capsys, monkeypatch):
    import creepgroan.analysis.ramps as ramps

    calls = []

    class _Result:
        def lines(self):
            return ["Omega_c12: ...", "Omega_c23: ...", "hysteresis: ..."]

    def fake(model, quantity, low, high, ramp_time, **kw):
        calls.append((quantity, low, high, ramp_time, kw["fixed"], kw["hold"]))
        return _Result()

    monkeypatch.setattr(ramps, "ramp_experiment", fake)
    argv = ["ramp", "idealized-brake", "--speed", "0.1:0.8", "--at", "8", "--hold", "5"]
    assert cli(argv) == 0
    assert calls == [("speed", 0.1, 0.8, 60.0, 8.0, 5.0)]
    assert capsys.readouterr().out.splitlines()[0].startswith("Omega_c12")
