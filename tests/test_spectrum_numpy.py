"""The numpy pieces of ``signals.spectrum`` against scipy, their independent implementation.

``signals/spectrum.py`` writes the periodic Hann window, the linear detrend, the fast FFT
length and the peak search (local maxima, distance, prominence) with numpy so that the
summary of ``creepgroan simulate`` need not import ``scipy.signal``; scipy's versions are the
reference here, on random signals with flat tops and ties.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft
import scipy.signal

from creepgroan.signals import spectrum


@pytest.mark.parametrize("n", [2, 3, 7, 100, 1001, 40_000])
def test_periodic_hann_is_scipys(n):
    assert np.array_equal(spectrum._window("hann", n), scipy.signal.get_window("hann", n))
    assert np.array_equal(spectrum._window("boxcar", n), scipy.signal.get_window("boxcar", n))


def test_fast_length_is_scipys():
    for target in [*range(1, 3000), 160_000, 160_001, 1_234_567]:
        assert spectrum._next_fast_len(target) == scipy.fft.next_fast_len(target, real=True)


def test_linear_detrend_is_scipys():
    x = np.random.default_rng(3).normal(size=5000).cumsum()
    ref = scipy.signal.detrend(x, type="linear")
    assert np.max(np.abs(spectrum._remove_line(x) - ref)) <= 1e-12 * np.max(np.abs(x))


def _scipy_largest(a, n, prominence, distance):
    idx, _ = scipy.signal.find_peaks(a, prominence=prominence, distance=distance)
    return idx[np.argsort(a[idx], kind="stable")[::-1][:n]]


def test_peak_search_selects_what_scipy_selects():
    rng = np.random.default_rng(7)
    for trial in range(300):
        m = int(rng.integers(5, 2000))
        if trial % 3 == 0:
            a = np.abs(rng.normal(size=m))
        elif trial % 3 == 1:
            a = np.round(np.abs(rng.normal(size=m)) * 3.0) / 3.0  # flat tops and ties
        else:
            _, a = spectrum.amplitude_spectrum(rng.normal(size=m) + np.sin(0.3 * np.arange(m)), 1.0)
        n = int(rng.integers(1, 20))
        prominence = float(rng.uniform(0.0, 0.5)) * float(a.max())
        distance = None if trial % 2 else float(rng.uniform(1.0, 30.0))
        mine = spectrum._largest_peaks(
            a, n, prominence, 0 if distance is None else int(np.ceil(distance))
        )
        assert np.array_equal(mine, _scipy_largest(a, n, prominence, distance)), trial
