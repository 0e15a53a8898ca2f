"""Creep groan in a sampled record: the envelope of the torsion oscillation, the groan flag
and its transitions (thesis 5.4, the detection of the ramp experiments).

These work on plain arrays (a simulated or a measured record alike); the model-based
reference scale and the ramp experiments themselves are in :mod:`creepgroan.analysis.ramps`.
"""

from __future__ import annotations

import numpy as np
import scipy.ndimage

from creepgroan.errors import ParameterError

__all__ = [
    "MIN_DURATION_WINDOWS",
    "detect_groan",
    "groan_envelope",
    "transitions",
    "window_samples",
]

#: Default shortest pause or burst of groan, in windows.
MIN_DURATION_WINDOWS = 5.0


def window_samples(window: float, sample_rate: float) -> int:
    """Samples of a centred window of ``window`` seconds: odd, at least 3.

    Raises
    ------
    ParameterError
        Fewer than 3 samples.
    """
    n = round(window * sample_rate)
    if n < 3:
        raise ParameterError(
            "window", f"{window:g} s is fewer than 3 samples at {sample_rate:g} Hz"
        )
    return n | 1  # odd: a centred window


def groan_envelope(oscillation, sample_rate: float, window: float) -> np.ndarray:
    """Peak-to-peak value of an oscillation over a centred sliding window.

    Parameters
    ----------
    oscillation : array_like, shape (n,)
        The equilibrium-free signal, e.g. ``dtheta - dtheta_eq`` [u], uniformly sampled.
    sample_rate : float
        [Hz].
    window : float
        Window length [s] (rounded to an odd number of samples, at least 3); a few periods of
        the oscillation.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``max - min`` over the window centred on each sample [u] (the window is clipped at the
        ends of the record).
    """
    x = np.asarray(oscillation, dtype=float)
    if x.ndim != 1:
        raise ParameterError("oscillation", f"expected a 1-d signal, got shape {x.shape}")
    if x.size == 0:
        return x.copy()
    n = window_samples(window, sample_rate)
    hi = scipy.ndimage.maximum_filter1d(x, n, mode="nearest")
    lo = scipy.ndimage.minimum_filter1d(x, n, mode="nearest")
    return hi - lo


def detect_groan(
    oscillation,
    stick,
    reference,
    sample_rate: float,
    window: float,
    threshold: float = 0.3,
    min_duration: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Flag the samples in creep groan.

    Groan = stick samples inside the centred window AND the envelope (:func:`groan_envelope`)
    above ``threshold * reference``; the result is then eroded by one window (a minimum
    filter), which takes back the half window the centred filters add on each side. Last,
    pauses shorter than ``min_duration`` inside groan are bridged and bursts of groan shorter
    than it dropped (the flicker of a dying stick-slip cycle near the I/II boundary).

    Parameters
    ----------
    oscillation : array_like, shape (n,)
        ``dtheta - dtheta_eq`` [rad].
    stick : array_like of bool, shape (n,)
        The stick flag.
    reference : float or array_like, shape (n,)
        Stick-slip peak-to-peak scale [rad] (:func:`stick_slip_reference`).
    sample_rate : float
        [Hz].
    window : float
        [s].
    threshold : float, default 0.3
        Fraction of ``reference`` the envelope must exceed, in (0, 1].
    min_duration : float, optional
        Shortest pause or burst kept [s]; default :data:`MIN_DURATION_WINDOWS` windows.

    Returns
    -------
    groan : numpy.ndarray of bool, shape (n,)
    envelope : numpy.ndarray, shape (n,)
        Peak-to-peak envelope [rad].
    """
    if not 0.0 < threshold <= 1.0:
        raise ParameterError("threshold", f"must lie in (0, 1], got {threshold!r}")
    x = np.asarray(oscillation, dtype=float)
    flag = np.asarray(getattr(stick, "values", stick))
    flag = flag > 0.5 if np.issubdtype(flag.dtype, np.floating) else flag.astype(bool)
    if flag.shape != x.shape:
        raise ParameterError(
            "stick", f"must have the shape of the oscillation {x.shape}, got {flag.shape}"
        )
    ref = np.broadcast_to(np.asarray(reference, dtype=float), x.shape)
    envelope = groan_envelope(x, sample_rate, window)
    if x.size == 0:
        return flag.copy(), envelope
    n = window_samples(window, sample_rate)
    stick_near = scipy.ndimage.maximum_filter1d(flag.astype(np.uint8), n, mode="nearest") > 0
    raw = stick_near & (envelope > threshold * ref)
    groan = scipy.ndimage.minimum_filter1d(raw.astype(np.uint8), n, mode="nearest") > 0
    if min_duration is None:
        min_duration = MIN_DURATION_WINDOWS * window
    if min_duration < 0:
        raise ParameterError("min_duration", f"must be >= 0 s, got {min_duration!r}")
    m = round(min_duration * sample_rate)
    if m > 1:
        groan = _drop_short_runs(groan, m, value=False)  # bridge short pauses first
        groan = _drop_short_runs(groan, m, value=True)  # then drop short bursts
    return groan, envelope


def _drop_short_runs(flag: np.ndarray, m: int, value: bool) -> np.ndarray:
    """Flip interior runs equal to ``value`` shorter than ``m`` samples (edge runs kept)."""
    out = flag.copy()
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    for k, (a, b) in enumerate(zip(starts, stops, strict=True)):
        if flag[a] == value and b - a < m and 0 < k < starts.size - 1:
            out[a:b] = not value
    return out


def transitions(time, flag) -> list[tuple[float, str]]:
    """Changes of a groan flag: ``(time, "start" | "stop")`` in time order.

    The time of a transition is that of the first sample in the new state; a flag already set
    at the first sample gives no event.
    """
    t = np.asarray(time, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if t.shape != f.shape:
        raise ParameterError("time", f"must have the shape of the flag, got {t.shape}, {f.shape}")
    idx = np.flatnonzero(f[1:] != f[:-1]) + 1
    return [(float(t[i]), "start" if f[i] else "stop") for i in idx]
