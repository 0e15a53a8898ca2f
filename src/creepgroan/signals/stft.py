"""Short-time Fourier transform (spectrogram) of a signal, as an xarray DataArray.

Built on :class:`scipy.signal.ShortTimeFFT`. As in the thesis (3.2.2, Fig. 3.24/3.25), the
default window is a Hamming window, and each slice is detrended so that a slowly moving
equilibrium (a ramped normal force or speed) does not swamp the stick-slip vibration. Only
slices that lie completely inside the signal are returned, so no slice is distorted by padding.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.signal
import xarray as xr

from creepgroan._validate import positive
from creepgroan.errors import ParameterError
from creepgroan.signals.spectrum import _as_signal

__all__ = ["spectrogram"]


def spectrogram(
    signal,
    sample_rate: float,
    window_length: float,
    overlap: float = 0.75,
    window: str | tuple = "hamming",
    *,
    detrend: Literal["linear", "constant"] | None = "linear",
    scaling: Literal["magnitude", "psd"] = "magnitude",
    pad: int = 1,
    max_frequency: float | None = None,
    t0: float | None = None,
    units: str | None = None,
) -> xr.DataArray:
    """Spectrogram of a uniformly sampled signal.

    Parameters
    ----------
    signal : array_like or xarray.DataArray, shape (n,)
        Samples [u]. A DataArray lends its ``units`` attribute and, if it has a ``time``
        coordinate, its first time as ``t0``.
    sample_rate : float
        Sampling rate [Hz].
    window_length : float
        Length of one window [s] (rounded to whole samples); the frequency resolution is
        about ``1 / window_length`` [Hz].
    overlap : float, default 0.75
        Fraction of a window shared by consecutive slices, in [0, 1).
    window : str or tuple, default ``"hamming"``
        Window, as accepted by :func:`scipy.signal.get_window` (periodic form).
    detrend : {"linear", "constant", None}, default ``"linear"``
        Per-slice detrending (:meth:`scipy.signal.ShortTimeFFT.stft_detrend`).
    scaling : {"magnitude", "psd"}, default ``"magnitude"``
        ``"magnitude"``: amplitude [u], a sinusoid of amplitude ``A`` on a bin gives ``A``;
        ``"psd"``: power spectral density [u^2/Hz].
    pad : int, default 1
        Zero-padding factor of each slice's FFT (interpolates the frequency axis).
    max_frequency : float, optional
        Drop frequencies above this [Hz] (saves memory for long windows).
    t0 : float, optional
        Time of the first sample [s]; default 0 (or the DataArray's first ``time``).
    units : str, optional
        Units of the signal; default the DataArray's ``units`` attribute, else ``"1"``.

    Returns
    -------
    xarray.DataArray
        Dims ``("frequency", "time")``: frequency [Hz] from 0 upwards, time [s] of each slice
        centre. Attribute ``units`` is ``u`` (magnitude) or ``u^2/Hz`` (psd); ``window``,
        ``window_length`` [s], ``overlap`` and ``scaling`` record the settings.

    Raises
    ------
    ParameterError
        For invalid settings or a signal shorter than one window.
    """
    x = _as_signal("signal", signal)
    fs = positive("sample_rate", sample_rate, " Hz")
    positive("window_length", window_length, " s")
    if not 0.0 <= overlap < 1.0:
        raise ParameterError("overlap", f"must lie in [0, 1), got {overlap!r}")
    if scaling not in ("magnitude", "psd"):
        raise ParameterError("scaling", f"expected 'magnitude' or 'psd', got {scaling!r}")
    if detrend not in ("linear", "constant", None):
        raise ParameterError("detrend", f"expected 'linear', 'constant' or None, got {detrend!r}")
    if int(pad) != pad or pad < 1:
        raise ParameterError("pad", f"must be an integer >= 1, got {pad!r}")

    attrs = getattr(signal, "attrs", {}) or {}
    if units is None:
        units = str(attrs.get("units", "1"))
    if t0 is None:
        coords = getattr(signal, "coords", {})
        t0 = float(coords["time"].values[0]) if "time" in coords and x.size else 0.0

    nperseg = round(window_length * fs)
    if nperseg < 4:
        raise ParameterError(
            "window_length", f"{window_length} s is fewer than 4 samples at {fs} Hz"
        )
    if nperseg > x.size:
        raise ParameterError(
            "window_length",
            f"{window_length} s is longer than the signal ({x.size / fs:g} s)",
        )
    noverlap = min(round(overlap * nperseg), nperseg - 1)
    mfft = int(pad) * nperseg
    try:
        sft = scipy.signal.ShortTimeFFT.from_window(
            window,
            fs,
            nperseg,
            noverlap,
            fft_mode="onesided2X",
            mfft=mfft,
            scale_to=scaling,
        )
    except (ValueError, TypeError) as exc:
        raise ParameterError("window", f"unusable window {window!r}: {exc}") from None

    # Slices whose window lies entirely inside the signal: with ``k_offset = m_num_mid``
    # slice 0 covers x[0:nperseg], slice p starts at sample p * hop.
    k_offset = sft.m_num_mid
    n_slices = (x.size - nperseg) // sft.hop + 1
    s = sft.stft_detrend(x, detrend, p0=0, p1=n_slices, k_offset=k_offset)
    freq = sft.f
    keep = slice(None)
    if max_frequency is not None:
        keep = freq <= max_frequency
    if scaling == "magnitude":
        values = np.abs(s[keep])
        out_units = units
        long_name = "amplitude"
    else:
        values = np.abs(s[keep]) ** 2
        out_units = f"({units})^2/Hz" if "/" in units or " " in units else f"{units}^2/Hz"
        long_name = "power spectral density"
    times = sft.t(x.size, p0=0, p1=n_slices, k_offset=k_offset) + float(t0)
    return xr.DataArray(
        values,
        dims=("frequency", "time"),
        coords={
            "frequency": ("frequency", freq[keep], {"units": "Hz", "long_name": "frequency"}),
            "time": ("time", times, {"units": "s", "long_name": "time"}),
        },
        name="spectrogram",
        attrs={
            "units": out_units,
            "long_name": long_name,
            "window": str(window),
            "window_length": nperseg / fs,
            "overlap": noverlap / nperseg,
            "scaling": scaling,
        },
    )
