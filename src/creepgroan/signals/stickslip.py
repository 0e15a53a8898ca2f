"""Stick/slip phases of a simulation and the one-line verdict on creep groan.

The simulation Dataset (see ``docs/dataset-schema.md``) carries a ``stick`` flag (int8 0/1) on
the ``time`` dimension. This module cuts it into stick phases, counts complete stick-slip
cycles and condenses a Dataset into a :class:`Summary`: stick-slip or not, its frequency, the
peak-to-peak torsion of the shaft and the stick fraction, all over the second half of the
record (the first half is treated as the transient from the initial state).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan.errors import ParameterError
from creepgroan.signals.spectrum import dominant_frequency

__all__ = [
    "MIN_CYCLES",
    "Summary",
    "analysis_window",
    "count_cycles",
    "stick_fraction",
    "stick_segments",
    "summarize",
]

#: Complete stick -> slip -> stick cycles needed in the analysed window to call it stick-slip.
MIN_CYCLES = 2


def _as_flag(stick) -> np.ndarray:
    """A 1-d boolean array from a bool/int8/float flag (NaN counts as slip)."""
    values = np.asarray(getattr(stick, "values", stick))
    if values.ndim != 1:
        raise ParameterError("stick", f"expected a 1-d flag, got shape {values.shape}")
    if values.dtype == bool:
        return values
    if np.issubdtype(values.dtype, np.floating):
        return values > 0.5  # NaN -> False
    if np.issubdtype(values.dtype, np.integer):
        return values != 0
    raise ParameterError("stick", f"expected a boolean or 0/1 flag, got dtype {values.dtype}")


def _runs(flag: np.ndarray, min_samples: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Runs of equal values: (value, start index, stop index (exclusive)).

    Interior runs shorter than ``min_samples`` are absorbed by the preceding run (chatter of
    the flag around a transition); the first and last run are kept whatever their length.
    """
    if flag.size == 0:
        empty = np.empty(0, dtype=int)
        return np.empty(0, dtype=bool), empty, empty
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    values = flag[starts]
    if min_samples > 1 and starts.size > 2:
        lengths = stops - starts
        short = lengths < min_samples
        short[0] = short[-1] = False
        if np.any(short):
            merged = flag.copy()
            for s0, s1, keep in zip(starts, stops, ~short, strict=True):
                if not keep:
                    merged[s0:s1] = merged[s0 - 1]
            return _runs(merged, 1)
    return values, starts, stops


def _check_min_samples(min_samples: int) -> int:
    if int(min_samples) != min_samples or min_samples < 1:
        raise ParameterError("min_samples", f"must be an integer >= 1, got {min_samples!r}")
    return int(min_samples)


def stick_segments(stick, time, *, min_samples: int = 1) -> np.ndarray:
    """Stick phases of a stick flag as (start, end) times.

    Parameters
    ----------
    stick : array_like of bool or 0/1, shape (n,)
        The stick flag, sampled at ``time``.
    time : array_like, shape (n,)
        Uniformly spaced, increasing sample times [s].
    min_samples : int, default 1
        Interior runs (stick or slip) shorter than this many samples are merged into the
        preceding phase.

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        ``[start, end)`` of each stick phase [s]: ``start`` is the time of its first stick
        sample, ``end`` the time of the first slip sample after it (one sample interval past
        the last sample for a phase still running at the end of the record), so that
        ``end - start`` sums to ``stick_fraction * duration``. A phase cut by the start or end
        of the record is included as far as it is observed.
    """
    flag = _as_flag(stick)
    t = np.asarray(getattr(time, "values", time), dtype=float)
    if t.shape != flag.shape:
        raise ParameterError(
            "time", f"must have the same shape as stick, got {t.shape} and {flag.shape}"
        )
    values, starts, stops = _runs(flag, _check_min_samples(min_samples))
    if flag.size == 0:
        return np.empty((0, 2))
    dt = (t[-1] - t[0]) / (t.size - 1) if t.size > 1 else 0.0
    t_ext = np.concatenate((t, [t[-1] + dt]))
    sel = values.astype(bool)
    return np.column_stack((t_ext[starts[sel]], t_ext[stops[sel]]))


def stick_fraction(stick) -> float:
    """Fraction of samples in stick.

    Parameters
    ----------
    stick : array_like of bool or 0/1, shape (n,)
        The stick flag.

    Returns
    -------
    float
        Stick samples / all samples, in [0, 1]; NaN for an empty flag.
    """
    flag = _as_flag(stick)
    return float(flag.mean()) if flag.size else math.nan


def count_cycles(stick, *, min_samples: int = 1) -> int:
    """Number of complete stick -> slip -> stick cycles in a stick flag.

    A complete cycle is the interval between two consecutive transitions of the same kind
    (two stick onsets, or two slip onsets), so it contains one whole stick phase and one whole
    slip phase. Counted for both kinds, the larger count is returned.

    Parameters
    ----------
    stick : array_like of bool or 0/1, shape (n,)
        The stick flag.
    min_samples : int, default 1
        Interior runs shorter than this many samples are merged into the preceding phase
        before counting (see :func:`stick_segments`).

    Returns
    -------
    int
        The number of complete cycles (0 when the flag never alternates).
    """
    flag = _as_flag(stick)
    values, _, _ = _runs(flag, _check_min_samples(min_samples))
    # transitions: entries 1.. of ``values`` are the runs' states right after each one
    onsets = values[1:]
    n_stick_onsets = int(np.count_nonzero(onsets))
    n_slip_onsets = int(onsets.size - n_stick_onsets)
    return max(n_stick_onsets - 1, n_slip_onsets - 1, 0)


@dataclass(frozen=True)
class Summary:
    """Creep groan verdict of one simulation, over the analysed (second) half of the record.

    Attributes
    ----------
    stick_slip : bool
        At least :data:`MIN_CYCLES` complete stick -> slip -> stick cycles were found.
    dominant_frequency : float
        Frequency of the largest spectral peak of ``torsion_angle`` [Hz]; NaN without
        stick-slip (the spectrum of a decaying transient or of a resting shaft is not a creep
        groan frequency).
    peak_to_peak : float
        Peak-to-peak value of ``torsion_angle`` [rad].
    stick_fraction : float
        Fraction of the time in stick, in [0, 1]; NaN when the Dataset has no ``stick``.
    n_cycles : int
        Number of complete stick-slip cycles (:func:`count_cycles`).
    """

    stick_slip: bool
    dominant_frequency: float
    peak_to_peak: float
    stick_fraction: float
    n_cycles: int

    def line(self) -> str:
        """The one-line summary printed by the CLI.

        Returns
        -------
        str
            E.g. ``stick-slip: yes  frequency: 36.2 Hz  peak-to-peak dtheta: 2.31e-04 rad
            stick fraction: 0.12`` (one line; ``n/a`` for NaN values).
        """
        freq = "n/a" if math.isnan(self.dominant_frequency) else f"{self.dominant_frequency:.1f} Hz"
        ptp = "n/a" if math.isnan(self.peak_to_peak) else f"{self.peak_to_peak:.2e} rad"
        frac = "n/a" if math.isnan(self.stick_fraction) else f"{self.stick_fraction:.2f}"
        return (
            f"stick-slip: {'yes' if self.stick_slip else 'no'}  frequency: {freq}  "
            f"peak-to-peak dtheta: {ptp}  stick fraction: {frac}"
        )


def analysis_window(ds) -> slice:
    """Index range analysed by :func:`summarize`: the second half of the record.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result with a ``time`` dimension.

    Returns
    -------
    slice
        Positional slice over ``time`` (use with ``ds.isel(time=...)``).
    """
    n = int(ds.sizes.get("time", 0))
    return slice(n // 2, n)


def _sample_rate(ds) -> float:
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size >= 2 and t[-1] > t[0]:
        return (t.size - 1) / (t[-1] - t[0])
    rate = ds.attrs.get("sample_rate")
    if rate is None:
        raise ParameterError("time", "needs at least two samples (or a sample_rate attribute)")
    return float(rate)


def _in_window(var, window: slice) -> np.ndarray:
    """The values of a variable over ``window`` of its ``time`` dimension."""
    values = np.asarray(var.values)
    if "time" not in var.dims:
        return values
    index = [slice(None)] * values.ndim
    index[tuple(var.dims).index("time")] = window
    return values[tuple(index)]


def summarize(ds, *, min_samples: int = 1) -> Summary:
    """Condense a simulation Dataset into a :class:`Summary`.

    Parameters
    ----------
    ds : xarray.Dataset or DatasetDescription
        A simulation result (``docs/dataset-schema.md``) with ``torsion_angle`` [rad] and,
        normally, ``stick`` (:func:`creepgroan.simulation.simulate_description` gives its
        parts without xarray).
    min_samples : int, default 1
        Passed to :func:`count_cycles` to ignore chatter of the stick flag.

    Returns
    -------
    Summary
        Evaluated over the second half of the record (:func:`analysis_window`).
    """
    if "torsion_angle" not in ds:
        raise ParameterError("torsion_angle", "the Dataset has no torsion_angle variable")
    window = analysis_window(ds)
    angle = np.asarray(_in_window(ds["torsion_angle"], window), dtype=float)
    if angle.size == 0:
        raise ParameterError("time", "the Dataset has no samples")
    peak_to_peak = float(np.ptp(angle)) if np.all(np.isfinite(angle)) else math.nan
    if "stick" in ds:
        flag = _in_window(ds["stick"], window)
        fraction = stick_fraction(flag)
        n_cycles = count_cycles(flag, min_samples=min_samples)
    else:
        fraction, n_cycles = math.nan, 0
    stick_slip = n_cycles >= MIN_CYCLES
    frequency = math.nan
    if stick_slip and angle.size >= 4 and np.isfinite(peak_to_peak):
        frequency = dominant_frequency(angle, _sample_rate(ds))
    return Summary(
        stick_slip=bool(stick_slip),
        dominant_frequency=float(frequency),
        peak_to_peak=peak_to_peak,
        stick_fraction=float(fraction),
        n_cycles=int(n_cycles),
    )
