"""Signal tools: amplitude spectrum and peaks, STFT, stick/slip segmentation and summary."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.signals.spectrum import amplitude_spectrum, dominant_frequency, find_peaks
from creepgroan.signals.stft import spectrogram
from creepgroan.signals.stickslip import (
    Summary,
    count_cycles,
    stick_fraction,
    stick_segments,
    summarize,
)

# ---------------------------------------------------------------------------------------------
# synthetic signals


def stick_slip_dataset(
    frequency: float = 36.0,
    stick_share: float = 0.3,
    duration: float = 1.0,
    sample_rate: float = 20_000.0,
    amplitude: float = 1.2e-4,
    offset: float = 3.0e-3,
) -> xr.Dataset:
    """A hand-made stick-slip limit cycle: linear rise in stick, half-cosine return in slip."""
    t = np.arange(round(duration * sample_rate)) / sample_rate
    period = 1.0 / frequency
    tau = np.mod(t, period)
    t_stick = stick_share * period
    t_slip = period - t_stick
    stick = tau < t_stick
    rise = 2.0 * amplitude / t_stick  # rad/s during stick
    s = (tau - t_stick) / t_slip
    angle = np.where(stick, -amplitude + rise * tau, amplitude * np.cos(np.pi * s)) + offset
    rate = np.where(stick, rise, -amplitude * np.pi / t_slip * np.sin(np.pi * s))
    return xr.Dataset(
        {
            "torsion_angle": ("time", angle, {"units": "rad", "long_name": "torsion angle"}),
            "torsion_rate": ("time", rate, {"units": "rad/s", "long_name": "torsion rate"}),
            "stick": (
                "time",
                stick.astype(np.int8),
                {"units": "1", "flag_values": [0, 1], "flag_meanings": "slip stick"},
            ),
        },
        coords={"time": ("time", t, {"units": "s"})},
        attrs={"model_name": "synthetic", "sample_rate": sample_rate},
    )


def decaying_dataset(duration: float = 1.0, sample_rate: float = 20_000.0) -> xr.Dataset:
    """A decaying sinusoid about an equilibrium, never in stick."""
    t = np.arange(round(duration * sample_rate)) / sample_rate
    w = 2.0 * np.pi * 36.0
    angle = 3.0e-3 + 1.0e-4 * np.exp(-t / 0.15) * np.sin(w * t)
    rate = np.gradient(angle, t)
    return xr.Dataset(
        {
            "torsion_angle": ("time", angle, {"units": "rad"}),
            "torsion_rate": ("time", rate, {"units": "rad/s"}),
            "stick": ("time", np.zeros(t.size, dtype=np.int8)),
        },
        coords={"time": t},
        attrs={"model_name": "decay", "sample_rate": sample_rate},
    )


# ---------------------------------------------------------------------------------------------
# amplitude spectrum and peaks

MULTI_SINE = [(36.3, 1.0), (73.77, 0.4), (146.1, 0.25), (256.42, 0.1)]  # (Hz, amplitude)


def multi_sine(fs: float = 1000.0, duration: float = 2.0) -> np.ndarray:
    t = np.arange(round(fs * duration)) / fs
    x = 0.7 + 0.3 * t  # offset and drift, removed by the linear detrend
    for k, (f, a) in enumerate(MULTI_SINE):
        x = x + a * np.cos(2.0 * np.pi * f * t + 0.7 * k)
    return x


def test_multisine_amplitudes_and_subbin_frequencies():
    fs, duration = 1000.0, 2.0  # bin spacing of the plain DFT: 0.5 Hz
    freq, amp = amplitude_spectrum(multi_sine(fs, duration), fs)
    assert freq[0] == 0.0 and freq[-1] == pytest.approx(fs / 2.0)
    pf, pa = find_peaks(freq, amp, n=10)
    assert pf.size == len(MULTI_SINE)
    expected = sorted(MULTI_SINE, key=lambda fa: -fa[1])  # returned by decreasing amplitude
    for f, a, (f_true, a_true) in zip(pf, pa, expected, strict=True):
        assert abs(f - f_true) < 0.05
        assert a == pytest.approx(a_true, rel=0.01)


def test_on_bin_sinusoid_peak_equals_amplitude_for_any_window():
    fs, n = 1000.0, 1000
    t = np.arange(n) / fs
    x = 2.5 * np.sin(2.0 * np.pi * 50.0 * t)  # on a bin
    for window in ("hann", "hamming", "boxcar", "blackmanharris"):
        freq, amp = amplitude_spectrum(x, fs, window=window, detrend=False, pad=1)
        i = int(np.argmax(amp))
        assert freq[i] == pytest.approx(50.0)
        assert amp[i] == pytest.approx(2.5, rel=1e-9)


def test_spectrum_options_and_errors():
    fs = 100.0
    x = np.full(200, 3.0)
    freq, amp = amplitude_spectrum(x, fs, detrend=False, pad=1)
    assert amp[0] == pytest.approx(3.0)  # DC of a constant, not doubled
    _, amp = amplitude_spectrum(x, fs)
    assert np.max(amp) < 1e-12
    assert find_peaks(freq, np.zeros_like(freq))[0].size == 0
    assert math.isnan(dominant_frequency(x, fs))
    assert math.isnan(dominant_frequency(1e-3 + 2e-3 * np.arange(200) / fs, fs))
    with pytest.raises(ParameterError):
        amplitude_spectrum([1.0, np.nan, 2.0], fs)
    with pytest.raises(ParameterError):
        amplitude_spectrum(np.ones(10), -1.0)
    with pytest.raises(ParameterError):
        amplitude_spectrum(np.ones(10), fs, window="no-such-window")


def test_find_peaks_n_and_separation():
    fs = 1000.0
    freq, amp = amplitude_spectrum(multi_sine(fs), fs)
    pf, pa = find_peaks(freq, amp, n=2)
    assert pf == pytest.approx([36.3, 73.77], abs=0.05)
    assert pa[0] >= pa[1]
    pf, _ = find_peaks(freq, amp, n=10, min_prominence=0.3)
    assert pf.size == 2
    pf, _ = find_peaks(freq, amp, n=10, min_separation=80.0)
    assert np.all(np.diff(np.sort(pf)) >= 80.0)


def test_dominant_frequency():
    fs = 2000.0
    t = np.arange(3000) / fs
    x = 0.2 * np.sin(2.0 * np.pi * 36.25 * t) + 0.05 * np.sin(2.0 * np.pi * 146.0 * t)
    assert dominant_frequency(x, fs) == pytest.approx(36.25, abs=0.02)
    assert dominant_frequency(x, fs, min_frequency=100.0) == pytest.approx(146.0, abs=0.05)


# ---------------------------------------------------------------------------------------------
# spectrogram


def test_spectrogram_tracks_chirp():
    fs, duration = 1000.0, 10.0
    t = np.arange(round(fs * duration)) / fs
    f0, f1 = 5.0, 80.0
    x = 0.5 * scipy.signal.chirp(t, f0=f0, t1=duration, f1=f1, method="linear")
    spec = spectrogram(x, fs, window_length=0.5)
    assert spec.dims == ("frequency", "time")
    assert spec.attrs["units"] == "1"
    assert spec["frequency"].attrs["units"] == "Hz"
    assert spec["time"].attrs["units"] == "s"
    assert spec.attrs["window"] == "hamming"
    times = spec["time"].values
    # only complete windows: centres between half a window and the end minus half a window
    assert times[0] == pytest.approx(0.25) and times[-1] <= duration - 0.25 + 1e-9
    assert np.diff(times) == pytest.approx(np.full(times.size - 1, 0.125))
    ridge = spec["frequency"].values[spec.argmax("frequency").values]
    instantaneous = f0 + (f1 - f0) * times / duration
    resolution = 1.0 / 0.5
    assert np.max(np.abs(ridge - instantaneous)) <= resolution
    # magnitude scaling: the ridge stays near the chirp's amplitude (scalloping < 20 %)
    assert np.median(spec.max("frequency").values) == pytest.approx(0.5, rel=0.2)


def test_spectrogram_of_dataarray_units_time_and_amplitude():
    fs = 500.0
    t = 2.0 + np.arange(2000) / fs
    x = xr.DataArray(
        1e-4 * np.sin(2.0 * np.pi * 40.0 * t) + 1e-3 * t,
        dims="time",
        coords={"time": t},
        attrs={"units": "rad"},
    )
    spec = spectrogram(x, fs, window_length=1.0, max_frequency=100.0)
    assert spec.attrs["units"] == "rad"
    assert spec["frequency"].values[-1] <= 100.0
    assert spec["time"].values[0] == pytest.approx(2.5)
    peak = spec.sel(frequency=40.0)  # on a bin: 1 Hz spacing
    assert peak.values == pytest.approx(1e-4, rel=0.01)
    psd = spectrogram(x, fs, window_length=1.0, scaling="psd")
    assert psd.attrs["units"] == "rad^2/Hz"
    with pytest.raises(ParameterError):
        spectrogram(x, fs, window_length=10.0)  # longer than the signal
    with pytest.raises(ParameterError):
        spectrogram(x, fs, window_length=1.0, overlap=1.0)


# ---------------------------------------------------------------------------------------------
# stick/slip segmentation


def test_stick_segments_of_synthetic_flag():
    flag = np.array([0, 0, 1, 1, 1, 0, 0, 1, 1, 0, 0, 0, 1, 1], dtype=np.int8)
    time = 10.0 + 0.1 * np.arange(flag.size)
    segs = stick_segments(flag, time)
    assert segs == pytest.approx(np.array([[10.2, 10.5], [10.7, 10.9], [11.2, 11.4]]))
    assert np.sum(segs[:, 1] - segs[:, 0]) == pytest.approx(0.1 * flag.sum())
    assert stick_fraction(flag) == pytest.approx(7 / 14)
    # stick onsets at 2, 7, 12 -> two complete stick->slip->stick cycles
    assert count_cycles(flag) == 2
    assert count_cycles(flag.astype(bool)) == 2
    assert count_cycles(np.zeros(10, dtype=bool)) == 0
    assert count_cycles(np.array([1, 1, 0, 0, 1], dtype=np.int8)) == 0  # no complete cycle
    assert stick_segments(np.zeros(5, dtype=bool), np.arange(5.0)).shape == (0, 2)
    assert math.isnan(stick_fraction(np.array([], dtype=bool)))


def test_stick_segments_merge_chatter():
    flag = np.array([1, 1, 1, 0, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1], dtype=bool)
    t = np.arange(flag.size, dtype=float)
    assert stick_segments(flag, t).shape == (3, 2)
    segs = stick_segments(flag, t, min_samples=2)
    assert segs == pytest.approx(np.array([[0.0, 6.0], [10.0, 14.0]]))
    assert count_cycles(flag) == 1
    assert count_cycles(flag, min_samples=2) == 0
    with pytest.raises(ParameterError):
        stick_segments(flag, t[:-1])


# ---------------------------------------------------------------------------------------------
# summary


def test_summarize_stick_slip():
    ds = stick_slip_dataset(frequency=36.0, stick_share=0.3)
    summary = summarize(ds)
    assert isinstance(summary, Summary)
    assert summary.stick_slip is True
    assert summary.dominant_frequency == pytest.approx(36.0, rel=0.01)
    assert summary.stick_fraction == pytest.approx(0.3, abs=0.01)
    assert summary.n_cycles >= 16  # 18 periods in the analysed 0.5 s
    assert summary.peak_to_peak == pytest.approx(2.4e-4, rel=1e-3)
    line = summary.line()
    assert line.startswith("stick-slip: yes  frequency: 36.0 Hz  ")
    assert "peak-to-peak dtheta: 2.40e-04 rad" in line
    assert line.endswith("stick fraction: 0.30")
    assert "\n" not in line
    with pytest.raises(AttributeError):
        summary.stick_slip = False  # frozen


def test_summarize_analyses_second_half_only():
    ds = stick_slip_dataset(duration=1.0)
    stick = ds["stick"].values.copy()
    stick[stick.size // 2 :] = 0  # stick-slip only in the transient
    angle = ds["torsion_angle"].values.copy()
    angle[angle.size // 2 :] = 3.0e-3
    summary = summarize(ds.assign(stick=("time", stick), torsion_angle=("time", angle)))
    assert summary.stick_slip is False
    assert summary.n_cycles == 0
    assert summary.peak_to_peak == pytest.approx(0.0, abs=1e-15)


def test_summarize_decaying_sinusoid_is_no():
    summary = summarize(decaying_dataset())
    assert summary.stick_slip is False
    assert summary.stick_fraction == 0.0
    assert summary.n_cycles == 0
    assert math.isnan(summary.dominant_frequency)
    assert summary.line().startswith("stick-slip: no  frequency: n/a  ")


def test_summarize_one_cycle_is_not_enough():
    ds = stick_slip_dataset(frequency=36.0, duration=1.0)
    t = ds["time"].values
    stick = ds["stick"].values.copy()
    # keep a single complete cycle (two stick onsets) in the analysed window
    stick[t >= 0.5] = 0
    stick[(t >= 0.52) & (t < 0.53)] = 1
    stick[(t >= 0.55) & (t < 0.56)] = 1
    summary = summarize(ds.assign(stick=("time", stick)))
    assert summary.n_cycles == 1
    assert summary.stick_slip is False
