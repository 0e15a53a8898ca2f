"""The torsion rate from the measured torsion angle: a zero-phase filtered derivative.

The rig measures the torsion angle ``dtheta`` (strain gauges, thesis 2.1); its rate
``dtheta_dot`` is derived. Differentiating amplifies noise in proportion to frequency, so the
angle is first low-pass filtered, then differenced:

1. **Low-pass**: a Butterworth filter of order :data:`FILTER_ORDER` (4) with cut-off ``f_c``
   (default :data:`DEFAULT_CUTOFF` = 500 Hz), run forward and backward
   (:func:`scipy.signal.sosfiltfilt`, odd extension at the ends). The forward-backward pass
   has the magnitude response ``G(f) = |H(f)|^2``, i.e. ``1 / (1 + (f/f_c)^8)`` for the analog
   prototype: ``G(f_c) = 1/2`` (-6 dB), flat to 0.1 % up to ``0.42 f_c``, and **zero phase**:
   no delay at any frequency.
2. **Central difference**: ``(x[k+1] - x[k-1]) / (2 dt)`` (:func:`numpy.gradient`, second-order
   one-sided differences at the two end samples). Its response relative to the exact
   derivative ``j 2 pi f`` is ``sin(2 pi f dt) / (2 pi f dt)``, real (again no delay);
   at 20 kHz this is ``1 - 2e-5`` at 36 Hz and ``1 - 4e-3`` at 500 Hz.

So the derived rate is the exact rate of the angle seen through ``G(f) sin(2 pi f dt)/(2 pi f
dt)`` (:func:`derivative_response`): undistorted, undelayed below about ``0.4 f_c``. 500 Hz
keeps a creep-groan fundamental of 30-40 Hz and its first 12 harmonics (the kinks of the rate
at the stick/slip transitions are spread over about ``1/(2 f_c)`` = 1 ms) and lies far below
the DAQ's Nyquist frequency (10 kHz at 20 kHz). White angle noise of standard deviation
``sigma`` leaves rate noise ``sigma * white_noise_gain(...)`` (computed exactly from the
discrete impulse response, about ``sigma * 2 pi sqrt(2 f_c^3 / (3 f_s))`` times a factor
near 1): 1 % angle noise on the idealized rig (6e-6 rad at 20 kHz) becomes about 2e-3 rad/s.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.signal
import xarray as xr

from creepgroan._validate import positive
from creepgroan.errors import ParameterError
from creepgroan.signals.spectrum import _as_signal

__all__ = [
    "DEFAULT_CUTOFF",
    "FILTER_ORDER",
    "derivative",
    "derivative_response",
    "estimate_white_noise",
    "lowpass",
    "lowpass_response",
    "torsion_rate",
    "white_noise_gain",
]

#: Default cut-off of the low-pass before differentiating [Hz].
DEFAULT_CUTOFF = 500.0

#: Order of the Butterworth filter (run twice: forward and backward).
FILTER_ORDER = 4


def _check(sample_rate: float, cutoff: float, order: int) -> tuple[float, float, int]:
    fs = positive("sample_rate", sample_rate, " Hz")
    fc = positive("cutoff", cutoff, " Hz")
    if fc >= 0.45 * fs:
        raise ParameterError(
            "cutoff", f"{fc:g} Hz must lie below 0.45 x the sample rate ({0.45 * fs:g} Hz)"
        )
    if int(order) != order or not 1 <= order <= 10:
        raise ParameterError("order", f"must be an integer in 1..10, got {order!r}")
    return fs, fc, int(order)


@functools.lru_cache(maxsize=64)
def _sos(fs: float, fc: float, order: int) -> np.ndarray:
    return scipy.signal.butter(order, fc, btype="low", fs=fs, output="sos")


def _padlen(n: int, fs: float, fc: float) -> int:
    # several time constants of the filter, at most the signal length - 1
    return int(min(n - 1, max(27, round(3.0 * fs / fc))))


def lowpass(
    signal, sample_rate: float, cutoff: float = DEFAULT_CUTOFF, order: int = FILTER_ORDER
) -> np.ndarray:
    """Zero-phase Butterworth low-pass (forward and backward).

    Parameters
    ----------
    signal : array_like, shape (n,)
        Uniformly sampled samples [u].
    sample_rate : float
        [Hz].
    cutoff : float, default :data:`DEFAULT_CUTOFF`
        Cut-off ``f_c`` of the one-way filter [Hz]; the zero-phase result is -6 dB there.
    order : int, default :data:`FILTER_ORDER`
        Butterworth order of the one-way filter.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Filtered samples [u], not delayed.
    """
    x = _as_signal("signal", signal)
    fs, fc, order = _check(sample_rate, cutoff, order)
    if x.size < 4:
        raise ParameterError("signal", f"needs at least 4 samples, got {x.size}")
    return scipy.signal.sosfiltfilt(
        _sos(fs, fc, order), x, padtype="odd", padlen=_padlen(x.size, fs, fc)
    )


def derivative(
    signal, sample_rate: float, cutoff: float = DEFAULT_CUTOFF, order: int = FILTER_ORDER
) -> np.ndarray:
    """Filtered derivative: :func:`lowpass`, then central differences.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples [u].
    sample_rate : float
        [Hz].
    cutoff : float, default :data:`DEFAULT_CUTOFF`
        [Hz].
    order : int, default :data:`FILTER_ORDER`

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``d signal / dt`` [u/s], zero phase (no delay); see the module docstring.
    """
    fs = positive("sample_rate", sample_rate, " Hz")
    return np.gradient(lowpass(signal, fs, cutoff, order), 1.0 / fs, edge_order=2)


def lowpass_response(
    frequency, sample_rate: float, cutoff: float = DEFAULT_CUTOFF, order: int = FILTER_ORDER
) -> np.ndarray:
    """Magnitude response of :func:`lowpass` (real and >= 0: it has zero phase).

    Parameters
    ----------
    frequency : array_like
        [Hz], in ``[0, sample_rate / 2]``.
    sample_rate, cutoff, order
        As for :func:`lowpass`.

    Returns
    -------
    numpy.ndarray
        ``|H(f)|^2`` of the digital Butterworth filter (bilinear transform), ``1/2`` at the
        cut-off.
    """
    fs, fc, order = _check(sample_rate, cutoff, order)
    f = np.atleast_1d(np.asarray(frequency, dtype=float))
    _, h = scipy.signal.sosfreqz(_sos(fs, fc, order), worN=f, fs=fs)
    return np.abs(h) ** 2


def derivative_response(
    frequency, sample_rate: float, cutoff: float = DEFAULT_CUTOFF, order: int = FILTER_ORDER
) -> np.ndarray:
    """Response of :func:`derivative` relative to the exact derivative ``j 2 pi f``.

    Returns
    -------
    numpy.ndarray
        ``|H(f)|^2 sin(2 pi f dt) / (2 pi f dt)``: real, so the derived rate has no delay; 1
        at ``f = 0``.
    """
    fs = positive("sample_rate", sample_rate, " Hz")
    f = np.atleast_1d(np.asarray(frequency, dtype=float))
    w = 2.0 * np.pi * f / fs
    return lowpass_response(f, fs, cutoff, order) * np.sinc(w / np.pi)


@functools.lru_cache(maxsize=64)
def _impulse_energy(fs: float, fc: float, order: int, kind: str) -> float:
    n = 2 * round(20.0 * fs / fc) + 1
    delta = np.zeros(n)
    delta[n // 2] = 1.0
    y = scipy.signal.sosfiltfilt(_sos(fs, fc, order), delta, padtype=None)
    if kind == "derivative":
        y = np.gradient(y, 1.0 / fs)
    elif kind == "residual":
        y = delta - y
    return float(np.sqrt(np.sum(y * y)))


def white_noise_gain(
    sample_rate: float,
    cutoff: float = DEFAULT_CUTOFF,
    order: int = FILTER_ORDER,
    *,
    kind: str = "derivative",
) -> float:
    """Standard deviation of the output per unit standard deviation of white input noise.

    Parameters
    ----------
    sample_rate, cutoff, order
        As for :func:`lowpass`.
    kind : {"derivative", "lowpass", "residual"}
        :func:`derivative` [1/s], :func:`lowpass` [-], or the residual
        ``signal - lowpass(signal)`` [-].

    Returns
    -------
    float
        ``sqrt(sum h_k^2)`` over the discrete impulse response ``h`` (exact for white noise,
        away from the ends of the record).
    """
    if kind not in ("derivative", "lowpass", "residual"):
        raise ParameterError("kind", f"expected derivative, lowpass or residual, got {kind!r}")
    fs, fc, order = _check(sample_rate, cutoff, order)
    return _impulse_energy(fs, fc, order, kind)


def estimate_white_noise(signal, sample_rate: float, band_start: float | None = None) -> float:
    """Standard deviation of the white noise on a signal whose content is low-frequency.

    The signal is split at ``band_start`` by :func:`lowpass`; the residual above it holds
    (nearly) only noise for an oversampled signal. Its robust standard deviation
    (1.4826 x the median absolute deviation, so that the few samples near the kinks of a
    stick-slip signal do not count) is divided by :func:`white_noise_gain` of the residual.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples [u].
    sample_rate : float
        [Hz].
    band_start : float, optional
        [Hz]; default ``sample_rate / 8`` (2.5 kHz at 20 kHz).

    Returns
    -------
    float
        Estimated noise standard deviation [u] (0 for a noise-free smooth signal, up to the
        signal's own content above ``band_start``).
    """
    x = _as_signal("signal", signal)
    fs = positive("sample_rate", sample_rate, " Hz")
    fb = fs / 8.0 if band_start is None else positive("band_start", band_start, " Hz")
    if x.size < 64:
        raise ParameterError("signal", f"needs at least 64 samples, got {x.size}")
    residual = x - lowpass(x, fs, fb, FILTER_ORDER)
    pad = min(_padlen(x.size, fs, fb), x.size // 4)
    r = residual[pad : x.size - pad] if x.size > 2 * pad + 16 else residual
    mad = float(np.median(np.abs(r - np.median(r))))
    return 1.4826 * mad / white_noise_gain(fs, fb, FILTER_ORDER, kind="residual")


def torsion_rate(
    ds: xr.Dataset, cutoff: float = DEFAULT_CUTOFF, order: int = FILTER_ORDER
) -> xr.DataArray:
    """The torsion rate derived from a Dataset's ``torsion_angle``.

    Parameters
    ----------
    ds : xarray.Dataset
        A measurement (or simulation) on ``time`` with ``torsion_angle`` [rad].
    cutoff : float, default :data:`DEFAULT_CUTOFF`
        [Hz].
    order : int, default :data:`FILTER_ORDER`

    Returns
    -------
    xarray.DataArray
        ``torsion_rate`` [rad/s] on ``time``, with attributes recording the filter
        (``derivative``, ``cutoff`` [Hz], ``order``, ``delay`` = 0 s).
    """
    if "torsion_angle" not in ds:
        raise ParameterError(
            str(ds.attrs.get("source", "dataset")),
            "no torsion_angle channel to derive the torsion rate from",
        )
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size < 4:
        raise ParameterError("time", f"needs at least 4 samples, got {t.size}")
    fs = (t.size - 1) / (t[-1] - t[0])
    rate = derivative(ds["torsion_angle"].values, fs, cutoff, order)
    return xr.DataArray(
        rate,
        dims=("time",),
        coords={"time": ds["time"]},
        name="torsion_rate",
        attrs={
            "units": "rad/s",
            "long_name": "shaft torsion rate d(dtheta)/dt (derived)",
            "derivative": (
                f"zero-phase Butterworth order {order} (forward-backward), then central differences"
            ),
            "cutoff": float(cutoff),
            "cutoff_units": "Hz",
            "order": int(order),
            "delay": 0.0,
        },
    )
