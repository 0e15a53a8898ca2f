"""Creep-groan events in measured signals, on the stick/slip segmentation.

The segmentation itself lives in :mod:`creepgroan.signals.segmentation` (its names are
re-exported here); in short, the contact sticks where the sliding velocity
``v = (Omega0 - dtheta_dot) r - xdot`` (or, without a pad acceleration, the disk speed
``Omega0 - dtheta_dot``) stays within a threshold set by the channels' noise
(:func:`segment_stick_slip`).

Creep-groan events (:func:`find_events`): runs of at least ``MIN_CYCLES + 1`` stick phases
(``MIN_CYCLES`` complete stick-slip cycles, as :mod:`creepgroan.signals.stickslip` counts them)
with stick onsets less than ``max_period`` apart. Each event reports its start (first stick
onset) and end (last break-away), the dominant frequency of the torsion angle in it, the mean
cycle frequency from the stick onsets, the amplitude (half the peak-to-peak torsion angle), the
stick fraction over its complete cycles, and the pad-acceleration impulses at stick-to-slip and
slip-to-stick (thesis 4.1, Fig. 4.3: the friction force jumps from ``mu_s N`` to ``mu_d N`` at
break-away, so the pad acceleration jumps by ``(mu_s - mu_d) N / m``).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.integrate
import scipy.optimize
import scipy.signal
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.signals.derivative import (
    DEFAULT_CUTOFF,
    lowpass,
)
from creepgroan.signals.segmentation import (
    ANCHOR_TOLERANCE,
    DEFAULT_K,
    DISK_TOLERANCE,
    EXTRAPOLATION_SKIP,
    EXTRAPOLATION_WINDOW,
    MAX_PERIOD,
    MIN_PHASE,
    SPEED_CUTOFF,
    STICK_TOLERANCE,
    Segmentation,
    segment_stick_slip,
)
from creepgroan.signals.spectrum import dominant_frequency
from creepgroan.signals.stickslip import MIN_CYCLES

__all__ = [
    "ANCHOR_TOLERANCE",
    "DEFAULT_K",
    "DISK_TOLERANCE",
    "EXTRAPOLATION_SKIP",
    "EXTRAPOLATION_WINDOW",
    "IMPULSE_FIT",
    "IMPULSE_SEARCH",
    "MAX_PERIOD",
    "MIN_PHASE",
    "SPEED_CUTOFF",
    "STICK_TOLERANCE",
    "Detection",
    "GroanEvent",
    "Segmentation",
    "detect",
    "find_events",
    "pad_impulses",
    "segment_stick_slip",
]

#: How far from a transition the jump of the pad acceleration is sought [s] ...
IMPULSE_SEARCH = 5e-4
#: ... with at least this much data on either side of it [s].
IMPULSE_FIT = 2.5e-4

# ---------------------------------------------------------------------------------------------
# pad-acceleration impulses


def _side_fit(tau: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Quadratic least squares through ``(tau, y)``: (value at tau = 0, residual sum)."""
    basis = np.column_stack([np.ones_like(tau), tau, tau * tau])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    r = y - basis @ coef
    return float(coef[0]), float(r @ r)


def _jumps(ds: xr.Dataset, times: np.ndarray, search: float, fit: float):
    """Jumps of the pad acceleration near ``times``: (signed size [m/s^2], time [s])."""
    out = np.full(times.shape, np.nan)
    at = np.full(times.shape, np.nan)
    if "pad_acceleration" not in ds:
        return out, at
    t = np.asarray(ds["time"].values, dtype=float)
    acc = np.asarray(ds["pad_acceleration"].values, dtype=float)
    fs = (t.size - 1) / (t[-1] - t[0])
    m = max(round(fit * fs), 4)
    s = max(round(search * fs), 1)
    for j, t0 in enumerate(times):
        k0 = int(np.searchsorted(t, t0))
        a, b = k0 - s - m, k0 + s + m
        if a < 0 or b > t.size:
            continue
        best = None
        for k in range(a + m, b - m + 1):
            mid = 0.5 * (t[k - 1] + t[k])
            left, rss_l = _side_fit(t[a:k] - mid, acc[a:k])
            right, rss_r = _side_fit(t[k:b] - mid, acc[k:b])
            if best is None or rss_l + rss_r < best[0]:
                best = (rss_l + rss_r, right - left, mid)
        out[j], at[j] = best[1], best[2]
    return out, at


def pad_impulses(
    ds: xr.Dataset, times, *, search: float = IMPULSE_SEARCH, fit: float = IMPULSE_FIT
) -> np.ndarray:
    """Pad-acceleration impulse at each transition: the jump of ``xdd`` across it.

    Thesis 4.1, Fig. 4.3: the friction force changes suddenly at a transition, and so does
    the pad acceleration; for a Coulomb contact at break-away by ``-(mu_s - mu_d) N / m`` (a pad
    of mass ``m`` on its carrier; the force drops by ``(mu_s - mu_d) N``). Near each time the
    split between two samples is sought (within ``search``) where one quadratic on each side
    (over the window ``+- (search + fit)``, at least ``fit`` on either side) fits best; the
    impulse is the difference of the two at the split.

    Parameters
    ----------
    ds : xarray.Dataset
        With ``pad_acceleration`` [m/s^2] on ``time``.
    times : array_like
        Transition times [s].
    search : float, default :data:`IMPULSE_SEARCH`
        [s].
    fit : float, default :data:`IMPULSE_FIT`
        [s].

    Returns
    -------
    numpy.ndarray
        Signed jumps [m/s^2]; NaN near the ends of the record or without the channel.
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    return _jumps(ds, times, search, fit)[0]


# ---------------------------------------------------------------------------------------------
# events


@dataclass(frozen=True)
class GroanEvent:
    """One creep-groan event: consecutive stick-slip cycles.

    Attributes
    ----------
    start : float
        First stick onset (or the first sample, if the record starts in groan) [s].
    end : float
        Last break-away [s].
    n_cycles : int
        Complete stick-slip cycles (stick phases - 1).
    frequency : float
        Dominant frequency of the torsion angle over the event [Hz].
    cycle_frequency : float
        Mean rate of the stick onsets [Hz] (NaN with fewer than two).
    amplitude : float
        Half the peak-to-peak torsion angle (low-passed) [rad].
    stick_fraction : float
        Stick time over the complete cycles (first to last stick onset) / their duration.
    release_impulse : float
        Median pad-acceleration impulse at stick-to-slip [m/s^2] (NaN without the channel).
    arrest_impulse : float
        Median pad-acceleration impulse at slip-to-stick [m/s^2].
    """

    start: float
    end: float
    n_cycles: int
    frequency: float
    cycle_frequency: float
    amplitude: float
    stick_fraction: float
    release_impulse: float
    arrest_impulse: float

    @property
    def duration(self) -> float:
        """[s]."""
        return self.end - self.start

    def line(self, number: int) -> str:
        """One line for ``creepgroan detect``."""

        def g(x, fmt):
            return "n/a" if not math.isfinite(x) else format(x, fmt)

        impulses = ""
        if math.isfinite(self.release_impulse) or math.isfinite(self.arrest_impulse):
            impulses = (
                f"  pad impulse stick->slip {g(self.release_impulse, '.3g')} m/s^2, "
                f"slip->stick {g(self.arrest_impulse, '.3g')} m/s^2"
            )
        return (
            f"event {number}: {self.start:.4f}-{self.end:.4f} s  "
            f"frequency {g(self.frequency, '.2f')} Hz  cycles {self.n_cycles}  "
            f"peak-to-peak {g(2.0 * self.amplitude, '.3e')} rad  "
            f"stick fraction {g(self.stick_fraction, '.3f')}{impulses}"
        )


def find_events(
    ds: xr.Dataset,
    segmentation: Segmentation,
    *,
    min_cycles: int = MIN_CYCLES,
    max_period: float = MAX_PERIOD,
) -> list[GroanEvent]:
    """Creep-groan events of a segmented record (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        The record (``torsion_angle`` or ``torsion_rate``; ``pad_acceleration`` optional).
    segmentation : Segmentation
        From :func:`segment_stick_slip` on ``ds``.
    min_cycles : int, default ``MIN_CYCLES`` (2)
        Complete cycles an event needs.
    max_period : float, default :data:`MAX_PERIOD`
        Longest gap between stick onsets inside one event [s].

    Returns
    -------
    list of GroanEvent
        In time order; empty when the record has no stick-slip.
    """
    if int(min_cycles) != min_cycles or min_cycles < 1:
        raise ParameterError("min_cycles", f"must be an integer >= 1, got {min_cycles!r}")
    if not (math.isfinite(max_period) and max_period > 0):
        raise ParameterError("max_period", f"must be > 0 s, got {max_period!r}")
    seg = segmentation
    ph = seg.phases
    if ph.shape[0] == 0:
        return []
    groups: list[list[int]] = [[0]]
    for j in range(1, ph.shape[0]):
        if ph[j, 0] - ph[j - 1, 0] > max_period:
            groups.append([j])
        else:
            groups[-1].append(j)
    t = seg.time
    fs = seg.sample_rate
    if "torsion_angle" in ds:
        angle = np.asarray(ds["torsion_angle"].values, dtype=float)
    else:
        angle = scipy.integrate.cumulative_trapezoid(seg.torsion_rate, t, initial=0.0)
    smooth = lowpass(angle, fs, min(seg.settings.get("cutoff", DEFAULT_CUTOFF), 0.4 * fs))
    events = []
    for grp in groups:
        if len(grp) < int(min_cycles) + 1:
            continue
        idx = np.asarray(grp)
        start, end = float(ph[idx[0], 0]), float(ph[idx[-1], 1])
        onsets = ph[idx[seg.arrested[idx]], 0]
        if onsets.size >= 2:
            span = onsets[-1] - onsets[0]
            cycle_f = (onsets.size - 1) / span
            inner = idx[(ph[idx, 0] >= onsets[0]) & (ph[idx, 0] < onsets[-1])]
            stick_f = float(np.sum(ph[inner, 1] - ph[inner, 0]) / span)
        else:
            cycle_f = math.nan
            stick_f = math.nan
        i0 = int(np.searchsorted(t, start))
        i1 = int(np.searchsorted(t, end, side="right"))
        window = angle[i0:i1]
        freq = math.nan
        if window.size >= 16:
            floor = 0.3 * cycle_f if math.isfinite(cycle_f) else 1.0
            freq = dominant_frequency(window, fs, min_frequency=floor)
        amplitude = 0.5 * float(np.ptp(smooth[i0:i1])) if i1 > i0 else math.nan
        rel = pad_impulses(ds, ph[idx[seg.released[idx]], 1])
        arr = pad_impulses(ds, ph[idx[seg.arrested[idx]], 0])
        events.append(
            GroanEvent(
                start=start,
                end=end,
                n_cycles=len(grp) - 1,
                frequency=float(freq),
                cycle_frequency=float(cycle_f),
                amplitude=amplitude,
                stick_fraction=stick_f,
                release_impulse=_median_abs(rel),
                arrest_impulse=_median_abs(arr),
            )
        )
    return events


def _median_abs(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.median(np.abs(x))) if x.size else math.nan


# ---------------------------------------------------------------------------------------------
# the detection behind ``creepgroan detect``


@dataclass(frozen=True)
class Detection:
    """Segmentation, events and per-transition pad impulses of one record.

    Attributes
    ----------
    segmentation : Segmentation
    events : tuple of GroanEvent
    transition_time : numpy.ndarray
        Every observed transition [s], in time order.
    transition_kind : numpy.ndarray of str
        ``"stick->slip"`` or ``"slip->stick"``.
    transition_angle : numpy.ndarray
        Torsion angle at the transition [rad] (interpolated).
    transition_impulse : numpy.ndarray
        Pad-acceleration impulse [m/s^2] (NaN without the channel).
    transition_impulse_time : numpy.ndarray
        Time of the jump [s].
    source : str
        The record's file.
    record : xarray.Dataset or None
        The record the detection ran on (what :meth:`to_dataset` and :meth:`plot` draw on).
    """

    segmentation: Segmentation
    events: tuple[GroanEvent, ...]
    transition_time: np.ndarray = field(repr=False)
    transition_kind: np.ndarray = field(repr=False)
    transition_angle: np.ndarray = field(repr=False)
    transition_impulse: np.ndarray = field(repr=False)
    transition_impulse_time: np.ndarray = field(repr=False)
    source: str = ""
    record: xr.Dataset | None = field(default=None, repr=False, compare=False)

    @property
    def groan_time(self) -> float:
        """Total duration of the events [s]."""
        return float(sum(e.duration for e in self.events))

    def lines(self) -> list[str]:
        """What ``creepgroan detect`` prints."""
        seg = self.segmentation
        fixed = seg.settings.get("fixed_threshold", False)
        thr = float(np.median(seg.threshold))
        how = (
            "fixed"
            if fixed
            else f"max({seg.settings['k']:g} x noise {seg.noise:.2e} rad/s, "
            f"{100 * seg.settings['tolerance']:g} % of Omega0)"
        )
        out = [
            f"stick: |{seg.criterion_name}| < {thr:.3e} rad/s ({how}); "
            f"torsion rate {seg.rate_source}, "
            f"cut-off {seg.settings['cutoff']:g} Hz; {seg.phases.shape[0]} stick phases, "
            f"stick fraction {seg.stick_fraction:.3f}"
        ]
        out += [e.line(k + 1) for k, e in enumerate(self.events)]
        duration = float(seg.time[-1] - seg.time[0])
        if self.events:
            out.append(
                f"creep groan: {len(self.events)} event(s), {self.groan_time:.3f} s of "
                f"{duration:.3f} s"
            )
        else:
            out.append(
                f"creep groan: none detected ({seg.phases.shape[0]} stick phase(s), "
                f"no run of {MIN_CYCLES} complete stick-slip cycles)"
            )
        return out

    def summary(self) -> str:
        """What ``creepgroan detect`` prints (:meth:`lines`, one string)."""
        return "\n".join(self.lines())

    def plot(self):
        """The record with its stick phases, events and impulses: a matplotlib Figure."""
        from creepgroan.plot.measurements import plot_events

        return plot_events(self._record(), self)

    def _record(self, ds: xr.Dataset | None = None) -> xr.Dataset:
        if ds is not None:
            return ds
        if self.record is None:
            raise ParameterError("detection", "holds no record; pass the record it ran on")
        return self.record

    def to_dataset(self, ds: xr.Dataset | None = None) -> xr.Dataset:
        """The record plus the detection: ready for :func:`creepgroan.io.netcdf.write_netcdf`.

        ``ds`` is the record (default: the one :func:`detect` ran on, :attr:`record`).

        Adds ``stick`` (bool), ``disk_speed`` and ``stick_threshold`` [rad/s], the torsion rate
        used as ``torsion_rate_used``; the events on dim ``event`` (``event_start``,
        ``event_end`` [s], ``event_frequency``, ``event_cycle_frequency`` [Hz],
        ``event_cycles``, ``event_amplitude`` [rad], ``event_stick_fraction``,
        ``event_release_impulse``, ``event_arrest_impulse`` [m/s^2]) and the transitions on dim
        ``transition``.
        """
        seg = self.segmentation
        out = self._record(ds).copy()
        if "stick" in out:
            out = out.rename({"stick": "stick_reference"})
        out["stick"] = ("time", seg.stick, {"long_name": "stick (detected from the disk speed)"})
        out["disk_speed"] = (
            "time",
            seg.disk_speed,
            {"units": "rad/s", "long_name": "disk speed Omega0 - dtheta_dot (low-passed)"},
        )
        out["stick_criterion"] = (
            "time",
            seg.criterion,
            {"units": "rad/s", "long_name": f"stick criterion: {seg.criterion_name}"},
        )
        out["stick_threshold"] = (
            "time",
            seg.threshold,
            {"units": "rad/s", "long_name": f"stick threshold on |{seg.criterion_name}|"},
        )
        out["torsion_rate_used"] = (
            "time",
            seg.torsion_rate,
            {
                "units": "rad/s",
                "long_name": f"torsion rate used for the segmentation ({seg.rate_source})",
                "cutoff": seg.settings["cutoff"],
                "cutoff_units": "Hz",
            },
        )
        ev = self.events

        def col(name, unit, values, long_name):
            attrs = {"long_name": long_name}
            if unit:
                attrs["units"] = unit
            out[name] = ("event", np.asarray(values, dtype=float), attrs)

        col("event_start", "s", [e.start for e in ev], "first stick onset of the event")
        col("event_end", "s", [e.end for e in ev], "last break-away of the event")
        col("event_frequency", "Hz", [e.frequency for e in ev], "dominant frequency")
        col("event_cycle_frequency", "Hz", [e.cycle_frequency for e in ev], "stick-onset rate")
        out["event_cycles"] = (
            "event",
            np.asarray([e.n_cycles for e in ev], dtype=np.int64),
            {"long_name": "complete stick-slip cycles"},
        )
        col("event_amplitude", "rad", [e.amplitude for e in ev], "half peak-to-peak torsion")
        col("event_stick_fraction", "", [e.stick_fraction for e in ev], "stick fraction")
        col(
            "event_release_impulse",
            "m/s^2",
            [e.release_impulse for e in ev],
            "median pad-acceleration impulse at stick->slip",
        )
        col(
            "event_arrest_impulse",
            "m/s^2",
            [e.arrest_impulse for e in ev],
            "median pad-acceleration impulse at slip->stick",
        )
        out["transition_time"] = (
            "transition",
            self.transition_time,
            {"units": "s", "long_name": "stick/slip transition"},
        )
        out["transition_kind"] = (
            "transition",
            self.transition_kind.astype(str),
            {"long_name": "stick->slip or slip->stick"},
        )
        out["transition_angle"] = (
            "transition",
            self.transition_angle,
            {"units": "rad", "long_name": "torsion angle at the transition"},
        )
        out["transition_impulse"] = (
            "transition",
            self.transition_impulse,
            {"units": "m/s^2", "long_name": "pad-acceleration impulse"},
        )
        out.attrs.update(
            {
                "detect.noise": seg.noise,
                "detect.k": seg.settings["k"],
                "detect.cutoff": seg.settings["cutoff"],
                "detect.rate_source": seg.rate_source,
                "detect.stick_fraction": seg.stick_fraction,
                "detect.events": len(ev),
            }
        )
        return out


def detect(
    ds: xr.Dataset,
    *,
    speed: float | None = None,
    radius: float | None = None,
    k: float = DEFAULT_K,
    threshold: float | None = None,
    cutoff: float = DEFAULT_CUTOFF,
    min_cycles: int = MIN_CYCLES,
    max_period: float = MAX_PERIOD,
    rate: str = "auto",
) -> Detection:
    """Segment a record, find its creep-groan events and the pad impulses.

    Parameters
    ----------
    ds : xarray.Dataset
        A measurement or simulation on ``time``.
    speed, radius, k, threshold, cutoff, rate
        See :func:`segment_stick_slip`.
    min_cycles, max_period
        See :func:`find_events`.

    Returns
    -------
    Detection
    """
    seg = segment_stick_slip(
        ds, speed=speed, radius=radius, k=k, threshold=threshold, cutoff=cutoff, rate=rate
    )
    events = find_events(ds, seg, min_cycles=min_cycles, max_period=max_period)
    times = np.concatenate([seg.arrests, seg.releases])
    kinds = np.array(
        ["slip->stick"] * seg.arrests.size + ["stick->slip"] * seg.releases.size, dtype=str
    )
    order = np.argsort(times, kind="stable")
    times, kinds = times[order], kinds[order]
    t = seg.time
    if "torsion_angle" in ds:
        angle = np.interp(times, t, np.asarray(ds["torsion_angle"].values, dtype=float))
    else:
        angle = np.full(times.shape, np.nan)
    impulse, impulse_time = _jumps(ds, times, IMPULSE_SEARCH, IMPULSE_FIT)
    return Detection(
        segmentation=seg,
        events=tuple(events),
        transition_time=times,
        transition_kind=kinds,
        transition_angle=angle,
        transition_impulse=impulse,
        transition_impulse_time=impulse_time,
        source=str(ds.attrs.get("source", "")),
        record=ds,
    )
