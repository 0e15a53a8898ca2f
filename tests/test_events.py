"""Signal tools on measured data: the filtered derivative, stick/slip segmentation, events.

References: the exact derivative of a synthetic multi-sine, the closed-form response of the
zero-phase Butterworth filter, the simulation's own stick flag and frequency (noise-free), and
the pad-acceleration jump ``(mu_s - mu_d) N / m`` of a Coulomb contact at break-away.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

import creepgroan
import creepgroan.cli.main
from creepgroan.errors import ParameterError
from creepgroan.io.measurements import read_measurement
from creepgroan.io.synthetic import add_noise, write_recording, write_rig_recording
from creepgroan.plot.measurements import plot_events
from creepgroan.signals.derivative import (
    derivative,
    derivative_response,
    estimate_white_noise,
    lowpass_response,
    torsion_rate,
    white_noise_gain,
)
from creepgroan.signals.events import detect, segment_stick_slip
from creepgroan.signals.stickslip import stick_segments, summarize

FS = 20_000.0
T = np.arange(0, 0.5, 1 / FS)


def _multisine():
    amps, freqs, phases = (1e-3, 3e-4, 1e-4), (36.3, 108.9, 181.5), (0.3, 1.0, 2.0)
    x = 0.012 + sum(
        a * np.sin(2 * np.pi * f * T + p) for a, f, p in zip(amps, freqs, phases, strict=True)
    )
    dx = sum(
        a * 2 * np.pi * f * np.cos(2 * np.pi * f * T + p)
        for a, f, p in zip(amps, freqs, phases, strict=True)
    )
    return x, dx


def test_derivative_of_a_noisy_signal_matches_the_exact_one_within_the_predicted_noise():
    x, dx = _multisine()
    sigma = 6e-6  # 1 % of the idealized rig's torsion oscillation
    y = x + sigma * np.random.default_rng(1).standard_normal(T.size)
    d = derivative(y, FS)
    inner = slice(100, -100)  # the first and last 1/f_c carry the end transient
    rms = float(np.sqrt(np.mean((d - dx)[inner] ** 2)))
    predicted = sigma * white_noise_gain(FS)
    assert rms == pytest.approx(predicted, rel=0.1)
    # the closed form of a white-noise derivative through a brick-wall low-pass at f_c
    assert predicted == pytest.approx(
        sigma * 2 * np.pi * math.sqrt(2 * 500.0**3 / (3 * FS)), rel=0.15
    )
    # without noise the output is the exact derivative seen through the documented response
    amps, freqs, phases = (1e-3, 3e-4, 1e-4), (36.3, 108.9, 181.5), (0.3, 1.0, 2.0)
    expected = sum(
        a * 2 * np.pi * f * float(derivative_response(f, FS)[0]) * np.cos(2 * np.pi * f * T + p)
        for a, f, p in zip(amps, freqs, phases, strict=True)
    )
    far = slice(1000, -1000)  # the end transient has died out after 10 / f_c
    assert np.max(np.abs(derivative(x, FS) - expected)[far]) < 1e-6 * np.max(np.abs(dx))


def test_derivative_has_zero_delay_and_minus_6_db_at_the_cutoff():
    for f in (36.3, 250.0, 500.0):
        x = np.sin(2 * np.pi * f * T)
        d = derivative(x, FS)[2000:-2000]
        tt = T[2000:-2000]
        basis = np.column_stack([np.cos(2 * np.pi * f * tt), np.sin(2 * np.pi * f * tt)])
        (c, s), *_ = np.linalg.lstsq(basis, d, rcond=None)
        gain = math.hypot(c, s) / (2 * np.pi * f)
        assert abs(math.atan2(s, c)) < 1e-6  # a pure cosine: no phase shift, no delay
        assert gain == pytest.approx(float(derivative_response(f, FS)[0]), rel=1e-4)
    assert float(lowpass_response(500.0, FS)[0]) == pytest.approx(0.5, rel=1e-9)
    assert float(derivative_response(36.3, FS)[0]) == pytest.approx(1.0, abs=3e-5)


def test_noise_estimate_recovers_the_added_white_noise():
    x, _ = _multisine()
    for sigma in (1e-6, 6e-6, 3e-5):
        y = x + sigma * np.random.default_rng(2).standard_normal(T.size)
        assert estimate_white_noise(y, FS) == pytest.approx(sigma, rel=0.05)


def test_torsion_rate_of_a_dataset_records_the_filter():
    sim = creepgroan.simulate(
        creepgroan.load_preset("idealized-brake-coulomb"), 0.1, speed=0.1, pressure=9.0
    )
    rate = torsion_rate(sim)
    assert rate.attrs["units"] == "rad/s" and rate.attrs["delay"] == 0.0
    assert rate.attrs["cutoff"] == 500.0
    with pytest.raises(ParameterError, match=r"below 0\.45"):
        derivative(sim.torsion_angle.values, FS, cutoff=9500.0)


# ---------------------------------------------------------------------------------------------
# detection on simulated rig data


@pytest.fixture(scope="module")
def groaning():
    """Idealized brake rig at 0.2 rad/s, 9 bar (thesis 2.1: 36.25 Hz measured)."""
    model = creepgroan.load_preset("idealized-brake")
    return model, creepgroan.simulate(model, 0.5, speed=0.2, pressure=9.0)


def _second_half(flag):
    return float(np.mean(flag[flag.size // 2 :]))


def test_detection_finds_the_groan_at_its_frequency_and_stick_fraction(groaning):
    model, sim = groaning
    truth = summarize(sim)
    assert truth.stick_slip and truth.dominant_frequency == pytest.approx(36.3, abs=0.05)
    noisy = add_noise(sim, 0.01, seed=11)
    det = detect(noisy, radius=model.structure.shaft.radius)
    assert len(det.events) == 1
    ev = det.events[0]
    assert ev.frequency == pytest.approx(36.3, rel=0.01)
    assert ev.frequency == pytest.approx(truth.dominant_frequency, rel=0.005)
    assert ev.cycle_frequency == pytest.approx(truth.dominant_frequency, rel=0.01)
    assert ev.n_cycles >= 15 and ev.start < 0.05 and ev.end > 0.45
    # measured torsion rate and sliding velocity: within 0.02 of the simulation's stick flag
    true_fraction = _second_half(sim.stick.values)
    assert _second_half(det.segmentation.stick) == pytest.approx(true_fraction, abs=0.02)
    assert ev.stick_fraction == pytest.approx(true_fraction, abs=0.02)
    # amplitude: half the peak-to-peak torsion of the noise-free signal over the event
    span = (sim.time.values >= ev.start) & (sim.time.values <= ev.end)
    assert ev.amplitude == pytest.approx(0.5 * np.ptp(sim.torsion_angle.values[span]), rel=0.01)
    lines = det.lines()
    assert lines[-1].startswith("creep groan: 1 event")
    assert "36.29 Hz" in lines[1] or "36.30 Hz" in lines[1]


def test_rig_like_recording_derived_rate_finds_the_same_groan(tmp_path, groaning):
    """Strain in um/m, pad acc in g, rpm, no rate channel: the rate is derived."""
    model, sim = groaning
    rig = write_rig_recording(sim, tmp_path, noise=0.01, seed=2, formats=("csv",))
    ds = read_measurement(rig.files["csv"], rig.channel_map)
    det = detect(ds, radius=model.structure.shaft.radius)
    assert det.segmentation.rate_source == "derived"
    assert len(det.events) == 1
    assert det.events[0].frequency == pytest.approx(36.3, rel=0.01)
    # the derived rate is 7x noisier: the threshold is wider and the stick fraction a bit high
    true_fraction = _second_half(sim.stick.values)
    assert _second_half(det.segmentation.stick) == pytest.approx(true_fraction, abs=0.05)
    # without the pad (disk speed only) the same events, the stick less precise
    disk = detect(ds)
    assert disk.segmentation.criterion_name == "disk speed"
    assert len(disk.events) == 1 and disk.events[0].frequency == pytest.approx(36.3, rel=0.01)


def test_a_decaying_run_has_no_event():
    """2 bar at 0.2 rad/s is region I (below p_c12 = 2.4 bar): the start from stick dies out."""
    model = creepgroan.load_preset("idealized-brake")
    sim = creepgroan.simulate(model, 0.5, speed=0.2, pressure=2.0)
    assert not summarize(sim).stick_slip
    for noise in (0.0, 0.01):
        det = detect(add_noise(sim, noise, seed=3), radius=0.15)
        assert det.events == ()
        assert det.lines()[-1].startswith("creep groan: none")
        # the initial stick phase and at most one more before the motion settles
        assert det.segmentation.phases.shape[0] <= 2


def test_coulomb_transitions_and_break_away_impulse():
    """Noise-free Coulomb 2-DOF: stick phases as simulated; the pad jumps by (mu_s - mu_d) N / m."""
    model = creepgroan.load_preset("idealized-brake-coulomb")
    sim = creepgroan.simulate(model, 0.3, speed=0.1, pressure=9.0)
    seg = segment_stick_slip(sim, radius=model.structure.shaft.radius)
    truth = stick_segments(sim.stick.values, sim.time.values, min_samples=10)
    truth = truth[truth[:, 0] > 0]
    found = seg.phases[seg.arrested & seg.released]
    assert found.shape == truth.shape
    # within 0.4 ms (8 samples, 6 % of a stick phase): the pad rings after break-away, which
    # bends the sliding velocity the transition is followed back on
    np.testing.assert_allclose(found, truth, atol=4e-4)
    det = detect(sim, radius=model.structure.shaft.radius)
    normal = float(sim.normal_force.values[0])
    jump = (
        (model.friction.mu_static - model.friction.mu_dynamic) * normal / model.structure.pad.mass
    )
    assert det.events[0].release_impulse == pytest.approx(jump, rel=0.05)
    rel = det.transition_kind == "stick->slip"
    assert np.all(det.transition_impulse[rel][1:] < 0)  # the pad springs back


def test_segmentation_needs_a_speed(groaning):
    _, sim = groaning
    with pytest.raises(ParameterError, match="speed"):
        segment_stick_slip(sim.drop_vars("speed"))
    seg = segment_stick_slip(sim.drop_vars("speed"), speed=0.2)
    assert seg.phases.shape[0] > 10


# ---------------------------------------------------------------------------------------------
# the command


def test_detect_command_prints_events_and_writes_picture_and_data(tmp_path, capsys, cli, groaning):
    _, sim = groaning
    path = write_recording(sim, tmp_path / "rec.csv", noise=0.01, seed=4)
    png, nc = tmp_path / "ev.png", tmp_path / "ev.nc"
    code = cli(
        ["detect", str(path), "--model", "idealized-brake", "--plot", str(png), "--out", str(nc)]
    )
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("stick: |sliding velocity / r|")
    assert (
        out[1].startswith("event 1:") and "frequency 36.2" in out[1]
    ) or "frequency 36.3" in out[1]
    assert out[-1].startswith("creep groan: 1 event")
    assert png.stat().st_size > 10_000
    ds = creepgroan.read_netcdf(nc)
    assert ds.stick.dtype == bool and ds.sizes["event"] == 1
    assert float(ds.event_frequency[0]) == pytest.approx(36.3, rel=0.01)
    assert ds.event_start.attrs["units"] == "s" and ds.transition_time.size > 30


@pytest.mark.parametrize(
    ("extra", "where"),
    [
        (["--speed", "fast"], "--speed"),
        (["--k", "0"], "--k"),
        (["--cutoff", "12000"], "--cutoff"),
        (["--radius", "0.15", "--model", "idealized-brake"], "--radius"),
        (["--plot", "/nonexistent/dir/x.png"], "--plot"),
        (["--plot", "pic.jpg"], "--plot"),
        (["--model", "no-such-brake"], "no-such-brake"),
    ],
)
def test_detect_command_bad_options(tmp_path, capsys, cli, groaning, extra, where):
    _, sim = groaning
    path = write_recording(sim.isel(time=slice(0, 2000)), tmp_path / "rec.csv", noise=0.0)
    out = tmp_path / "never.nc"
    code = cli(["detect", str(path), *extra, "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and where in err[0], err
    assert not out.exists()


def test_detect_without_speed_channel_needs_the_speed(tmp_path, capsys, cli, groaning):
    _, sim = groaning
    path = write_recording(sim.drop_vars("speed"), tmp_path / "nospeed.csv", noise=0.0)
    assert cli(["detect", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "speed" in err and "\n" not in err
    assert cli(["detect", str(path), "--speed", "0.2"]) == 0
    assert "event 1:" in capsys.readouterr().out


def test_event_picture(groaning):
    _, sim = groaning
    det = detect(sim, radius=0.15)
    fig = plot_events(sim, det, time_range=(0.1, 0.2))
    assert isinstance(fig, Figure) and len(fig.axes) == 3
