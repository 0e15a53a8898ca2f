"""One-sided amplitude spectra, spectral peaks and the dominant frequency of a signal.

The amplitude spectrum is window-corrected so that a sinusoid of amplitude ``A`` (in signal
units) shows a peak of height ``A`` when its frequency falls on a frequency bin; spectral peaks
found by :func:`find_peaks` are refined between bins by parabolic interpolation of the
log-magnitude, which also recovers the height of peaks that fall between bins. By default the
transform is zero-padded fourfold, which keeps the interpolation error of a Hann-windowed
sinusoid below 0.01 % in amplitude and 0.001 bins in frequency.

This module is part of the numerical core: it never imports matplotlib. It does not import
``scipy.signal`` either, unless a window other than Hann or boxcar is asked for: importing
that package takes seconds on its own (it loads ``scipy.stats``), which ``creepgroan simulate``
would pay for its summary line's dominant frequency. The periodic Hann window, the linear
detrend (a least-squares line) and the peak search (local maxima, their distance and
prominence, with the definitions of :func:`scipy.signal.find_peaks`) are therefore written
here with numpy.
"""

from __future__ import annotations

import math

import numpy as np

from creepgroan._validate import positive
from creepgroan.errors import ParameterError

__all__ = ["amplitude_spectrum", "dominant_frequency", "find_peaks"]


def _as_signal(where: str, signal) -> np.ndarray:
    """Return ``signal`` as a finite 1-d float array (a DataArray's values are taken)."""
    values = getattr(signal, "values", signal)
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(where, f"expected numbers, got {type(signal).__name__}") from None
    if x.ndim != 1:
        raise ParameterError(where, f"expected a 1-d signal, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ParameterError(where, "all samples must be finite (no NaN or inf)")
    return x


def _remove_line(x: np.ndarray) -> np.ndarray:
    """``x`` minus its least-squares straight line (the design of ``scipy.signal.detrend``)."""
    n = x.size
    a = np.ones((n, 2))
    a[:, 0] = np.arange(1, n + 1, dtype=float) / n
    coef = np.linalg.lstsq(a, x, rcond=None)[0]
    return x - a @ coef


def _detrend(x: np.ndarray, detrend: bool | str) -> np.ndarray:
    if detrend is True or detrend == "linear":
        return _remove_line(x) if x.size > 1 else x - x.mean()
    if detrend == "constant":
        return x - x.mean()
    if detrend is False or detrend is None:
        return x
    raise ParameterError("detrend", f"expected True/'linear', 'constant' or False, got {detrend!r}")


def amplitude_spectrum(
    signal,
    sample_rate: float,
    window: str | tuple = "hann",
    detrend: bool | str = True,
    *,
    pad: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided, window-corrected amplitude spectrum of a uniformly sampled signal.

    Parameters
    ----------
    signal : array_like or xarray.DataArray, shape (n,)
        Samples, in any unit [u].
    sample_rate : float
        Sampling rate [Hz].
    window : str or tuple, default ``"hann"``
        Window, as accepted by :func:`scipy.signal.get_window` (periodic form); ``"boxcar"``
        for none.
    detrend : bool or {"linear", "constant"}, default True
        Remove a least-squares straight line (``True`` or ``"linear"``) or the mean
        (``"constant"``) before windowing; ``False`` keeps the signal as it is.
    pad : int, default 4
        Zero-padding factor: the transform length is at least ``pad * n`` (rounded up to a
        fast FFT length). Padding only interpolates the spectrum, it does not sharpen it;
        ``pad=1`` gives the plain DFT bins.

    Returns
    -------
    freq : numpy.ndarray
        Frequencies from 0 to the Nyquist frequency [Hz].
    amplitude : numpy.ndarray
        Amplitude [u]: ``2 |X(f)| / sum(w)`` (the DC and Nyquist bins not doubled), so that
        ``A cos(2 pi f t)`` with ``f`` on a bin gives a peak of exactly ``A``.

    Raises
    ------
    ParameterError
        For a non-finite or non-1-d signal, fewer than two samples, a non-positive sample
        rate, an unknown window or a padding factor below 1.
    """
    x = _as_signal("signal", signal)
    fs = positive("sample_rate", sample_rate, " Hz")
    n = x.size
    if n < 2:
        raise ParameterError("signal", f"needs at least 2 samples, got {n}")
    if int(pad) != pad or pad < 1:
        raise ParameterError("pad", f"must be an integer >= 1, got {pad!r}")
    w = _window(window, n)
    x = _detrend(x, detrend)
    nfft = _next_fast_len(int(pad) * n)
    spec = np.abs(np.fft.rfft(x * w, nfft))
    amp = spec * (2.0 / w.sum())
    amp[0] *= 0.5
    if nfft % 2 == 0:
        amp[-1] *= 0.5
    freq = np.fft.rfftfreq(nfft, d=1.0 / fs)
    return freq, amp


def _window(window, n: int) -> np.ndarray:
    """The periodic (DFT-even) window of ``n`` samples, as ``scipy.signal.get_window`` gives it."""
    if window == "hann":
        # general cosine window [0.5, 0.5] on n + 1 points, the last one dropped
        fac = np.linspace(-np.pi, np.pi, n + 1)
        w = np.zeros(n + 1)
        for k, coefficient in enumerate((0.5, 0.5)):
            w += coefficient * np.cos(k * fac)
        return w[:-1]
    if window == "boxcar":
        return np.ones(n)
    import scipy.signal

    try:
        return scipy.signal.get_window(window, n, fftbins=True)
    except (ValueError, TypeError) as exc:
        raise ParameterError("window", f"unknown window {window!r}: {exc}") from None


def _next_fast_len(target: int) -> int:
    """The smallest ``n >= target`` with no prime factor above 5 (a fast real FFT length)."""
    if target <= 6:
        return target
    best = 1 << (target - 1).bit_length()  # a power of two always qualifies
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            n = p35
            while n < target:
                n *= 2
            best = min(best, n)
            p35 *= 3
        p5 *= 5
    return best


def _refine(amp: np.ndarray, i: int) -> tuple[float, float]:
    """Parabolic interpolation around bin ``i``: (fractional offset in bins, peak height)."""
    if i <= 0 or i >= amp.size - 1:
        return 0.0, float(amp[i])
    a, b, c = amp[i - 1], amp[i], amp[i + 1]
    if a > 0.0 and b > 0.0 and c > 0.0:
        la, lb, lc = math.log(a), math.log(b), math.log(c)
        den = la - 2.0 * lb + lc
        if den < 0.0:
            p = 0.5 * (la - lc) / den
            return p, math.exp(lb - 0.25 * (la - lc) * p)
    den = a - 2.0 * b + c
    if den < 0.0:
        p = 0.5 * (a - c) / den
        return p, float(b - 0.25 * (a - c) * p)
    return 0.0, float(b)


def _local_maxima(a: np.ndarray) -> np.ndarray:
    """Indices of the local maxima: a rise, a top (the middle of a flat one), a fall."""
    d = np.sign(np.diff(a))
    nz = np.flatnonzero(d)
    top = (d[nz[:-1]] > 0) & (d[nz[1:]] < 0)
    left = nz[:-1][top] + 1
    right = nz[1:][top]
    return (left + right) // 2


def _nearest_higher(a: np.ndarray, p: int, step: int) -> int:
    """Index of the nearest sample above ``a[p]`` in direction ``step`` (-1 or n if none).

    Searched in windows growing eightfold, so that a peak next to a higher one costs little.
    """
    level = a[p]
    width = 64
    edge = p
    while True:
        if step > 0:
            lo, hi = edge + 1, min(a.size, p + 1 + width)
            hit = np.flatnonzero(a[lo:hi] > level)
            if hit.size:
                return lo + int(hit[0])
            if hi >= a.size:
                return a.size
            edge = hi - 1
        else:
            lo, hi = max(0, p - width), edge
            hit = np.flatnonzero(a[lo:hi] > level)
            if hit.size:
                return lo + int(hit[-1])
            if lo == 0:
                return -1
            edge = lo
        width *= 8


def _prominence(a: np.ndarray, p: int) -> float:
    left = a[_nearest_higher(a, p, -1) + 1 : p + 1].min()
    right = a[p : _nearest_higher(a, p, 1)].min()
    return float(a[p] - max(left, right))


def _far_enough(a: np.ndarray, peaks: np.ndarray, distance: int) -> np.ndarray:
    """Which maxima survive the distance rule of :func:`scipy.signal.find_peaks`.

    Highest first (in the order of ``np.argsort``, as there), each surviving maximum drops
    the others closer than ``distance`` samples.
    """
    keep = np.ones(peaks.size, dtype=bool)
    for j in np.argsort(a[peaks])[::-1]:
        if keep[j]:
            lo = np.searchsorted(peaks, peaks[j] - distance, side="right")
            hi = np.searchsorted(peaks, peaks[j] + distance, side="left")
            keep[lo:hi] = False
            keep[j] = True
    return keep


def _largest_peaks(a: np.ndarray, n: int, min_prominence: float, distance: int) -> np.ndarray:
    """The ``n`` highest local maxima with at least ``min_prominence``, highest first.

    With ``distance`` > 0, a maximum closer than ``distance`` samples to a higher one that
    survived this rule is dropped first (whatever the prominence of either), as
    :func:`scipy.signal.find_peaks` does. Prominences are computed for the candidates
    only, highest first, until ``n`` are found: a spectrum has many small maxima.
    """
    peaks = _local_maxima(a)
    if distance > 0:
        peaks = peaks[_far_enough(a, peaks, distance)]
    found: list[int] = []
    for j in np.argsort(a[peaks], kind="stable")[::-1]:  # ties: the later peak first
        if len(found) >= n:
            break
        p = int(peaks[j])
        if _prominence(a, p) >= min_prominence:
            found.append(p)
    return np.array(found, dtype=np.int64)


def find_peaks(
    freq,
    amp,
    n: int = 5,
    min_prominence: float | None = None,
    *,
    min_separation: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The largest peaks of an amplitude spectrum, located between bins.

    Each local maximum is refined by fitting a parabola through the log-magnitude of the
    maximum bin and its two neighbours (through the magnitude itself where a neighbour is
    zero).

    Parameters
    ----------
    freq : array_like, shape (m,)
        Uniformly spaced, increasing frequencies [Hz], e.g. from :func:`amplitude_spectrum`.
    amp : array_like, shape (m,)
        Non-negative amplitudes [u] at ``freq``.
    n : int, default 5
        Maximum number of peaks returned.
    min_prominence : float, optional
        Minimum prominence of a peak [u]: its height above the higher of the two lowest points
        between it and the nearest higher sample on either side (or the end), the definition
        of :func:`scipy.signal.find_peaks`. Default: 5 % of the largest amplitude, which
        rejects the side lobes of a Hann window (-31 dB).
    min_separation : float, optional
        Minimum distance between two reported peaks [Hz]; the smaller one is dropped.

    Returns
    -------
    peak_freq : numpy.ndarray
        Peak frequencies [Hz], ordered by decreasing amplitude (at most ``n``; empty when there
        is no peak).
    peak_amp : numpy.ndarray
        Interpolated peak amplitudes [u], same order.
    """
    f = np.asarray(freq, dtype=float)
    a = np.asarray(amp, dtype=float)
    if f.ndim != 1 or a.shape != f.shape:
        raise ParameterError(
            "find_peaks", f"freq and amp must be 1-d of equal length, got {f.shape}, {a.shape}"
        )
    if int(n) != n or n < 0:
        raise ParameterError("n", f"must be a non-negative integer, got {n!r}")
    empty = (np.empty(0), np.empty(0))
    if f.size < 3 or n == 0 or not np.any(a > 0.0):
        return empty
    df = (f[-1] - f[0]) / (f.size - 1)
    if min_prominence is None:
        min_prominence = 0.05 * float(np.nanmax(a))
    distance = 0
    if min_separation is not None and min_separation > 0.0:
        distance = math.ceil(max(1.0, min_separation / df))
    idx = _largest_peaks(a, int(n), float(min_prominence), distance)
    if idx.size == 0:
        return empty
    peak_f = np.empty(idx.size)
    peak_a = np.empty(idx.size)
    for j, i in enumerate(idx):
        p, height = _refine(a, int(i))
        peak_f[j] = f[i] + p * df
        peak_a[j] = height
    resort = np.argsort(peak_a, kind="stable")[::-1]
    return peak_f[resort], peak_a[resort]


def dominant_frequency(
    signal,
    sample_rate: float,
    *,
    window: str | tuple = "hann",
    min_frequency: float = 0.0,
) -> float:
    """Frequency of the largest spectral peak of a signal.

    Parameters
    ----------
    signal : array_like or xarray.DataArray, shape (n,)
        Samples [u]; a straight line is removed first.
    sample_rate : float
        Sampling rate [Hz].
    window : str or tuple, default ``"hann"``
        Window for :func:`amplitude_spectrum`.
    min_frequency : float, default 0
        Ignore peaks below this frequency [Hz] (e.g. a slow drift).

    Returns
    -------
    float
        The dominant frequency [Hz], refined between bins; NaN when the signal is a straight
        line (up to round-off, 1e-12 of its largest magnitude) or has no spectral peak above
        ``min_frequency``.
    """
    x = _as_signal("signal", signal)
    if x.size >= 2:
        # a straight line up to round-off has no frequency (not the peak of the round-off)
        residual = _detrend(x, True)
        if np.max(np.abs(residual)) <= 1e-12 * np.max(np.abs(x)):
            return math.nan
    freq, amp = amplitude_spectrum(x, sample_rate, window=window, detrend=True)
    keep = freq >= min_frequency
    if min_frequency > 0.0:
        # keep one bin below the cut so a peak just above it can still be interpolated
        first = max(int(np.argmax(keep)) - 1, 0)
        keep[first:] = True
    peak_f, _ = find_peaks(freq[keep], amp[keep], n=1)
    if peak_f.size == 0 or peak_f[0] < min_frequency:
        return math.nan
    return float(peak_f[0])
