"""Stick/slip segmentation of measured signals and creep-groan events.

A simulation knows when the contact sticks; a measurement must infer it. While sticking, the
disk surface moves with the pads: the sliding velocity

    v = (Omega0 - dtheta_dot) r - xdot = r u - xdot,   u = Omega0 - dtheta_dot (the disk speed)

is zero, while in slip ``u`` swings up to about ``2 Omega0`` (thesis 3.1, Fig. 3.2). The
segmentation (:func:`segment_stick_slip`) thresholds ``|v| / r``:

1. **Rates.** ``dtheta_dot`` is the measured torsion rate low-passed at ``cutoff``, or, when
   only the angle is recorded, its zero-phase filtered derivative
   (:mod:`creepgroan.signals.derivative`); the motor speed ``Omega0`` is the ``speed`` channel
   low-passed at :data:`SPEED_CUTOFF` (the motor is speed-controlled), or a given constant.
2. **Pad velocity.** ``xdot`` is the running integral of the pad acceleration (low-passed like
   the rate). Its unknown constant and drift (the random walk of the noise, and the
   integration error at each jump of a sampled acceleration) are removed by anchoring: a
   first pass with a wider threshold (:data:`ANCHOR_TOLERANCE`) finds the stick phases, where
   ``v = 0`` by definition; the mismatch ``u - xdot/r`` measured in each of them (its median)
   is the drift there, interpolated linearly in between and subtracted. Without a pad
   acceleration or a friction radius the criterion is the disk speed ``u`` alone: it carries
   the vibration of disk and pads on the carrier while sticking (2-DOF idealized rig: up to
   about 10 % of ``Omega0``), so its threshold floor is :data:`DISK_TOLERANCE` of ``Omega0``
   and the stick phases it finds are less precise (a warning in the docs, not an error).
3. **Threshold.** The white noise of each recorded channel is estimated from its content above
   ``f_s/8`` (:func:`~creepgroan.signals.derivative.estimate_white_noise`) and carried through
   the filters exactly (:func:`~creepgroan.signals.derivative.white_noise_gain`), giving the
   standard deviation ``sigma`` of the criterion. A sample sticks where
   ``|criterion| < max(k sigma, tol |Omega0|)``: ``k`` = :data:`DEFAULT_K` = 4 (noise pushes a
   stick sample out of the band once in 16 000 samples, and such blips are shorter than
   ``min_phase``), ``tol`` = :data:`STICK_TOLERANCE` = 1 % (the simulation's own
   stick tolerance, for noise-free data). Phases shorter than ``min_phase`` are merged into
   their neighbours.
4. **Transition times.** The threshold crossing (interpolated between samples) is late at
   break-away and early at arrest by ``threshold / |d criterion/dt|`` (up to 0.6 ms on the
   idealized rig at 1 % noise, a sixth of a stick phase), and the low-pass rounds the corner
   there. So the criterion on the slip side, from :data:`EXTRAPOLATION_SKIP` ``/ cutoff``
   past the crossing (beyond the rounded corner) over :data:`EXTRAPOLATION_WINDOW`, is fitted
   by a straight line and followed back to zero, which is where the sliding velocity leaves
   (or reaches) zero (kept only when the line rises away from the stick phase and the shift
   is short). The stick flag is the union of the ``[arrest, break-away)`` intervals; the
   stick fraction and the event times use them. Precision on the idealized rig: see
   ``docs/measurements.md`` (stick fraction within 0.02 with a measured rate and the pad
   acceleration, within 0.05 with a rate derived from a noisy angle).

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
    derivative,
    estimate_white_noise,
    lowpass,
    white_noise_gain,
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

#: Stick threshold in standard deviations of the disk-speed noise.
DEFAULT_K = 4.0
#: Threshold floor as a fraction of the motor speed (the simulation's stick tolerance).
STICK_TOLERANCE = 0.01
#: Shortest stick or slip phase kept [s].
MIN_PHASE = 5e-4
#: How far from a transition the jump of the pad acceleration is sought [s] ...
IMPULSE_SEARCH = 5e-4
#: ... with at least this much data on either side of it [s].
IMPULSE_FIT = 2.5e-4
#: Longest time between two stick onsets of one creep-groan event [s].
MAX_PERIOD = 0.5
#: Low-pass of the motor-speed channel [Hz].
SPEED_CUTOFF = 10.0
#: Threshold floor on the disk speed alone, as a fraction of the motor speed: while sticking,
#: disk and pads vibrate together on the carrier (2-DOF idealized rig: |u| up to 9 % of
#: Omega0 at 0.2 rad/s, 15 % at 0.1 rad/s), which only the sliding velocity removes.
DISK_TOLERANCE = 0.1
#: Stretch of the slip side used to follow a transition back to zero [s] ...
EXTRAPOLATION_WINDOW = 1e-3
#: ... starting this many low-pass time constants ``1 / cutoff`` past the crossing.
EXTRAPOLATION_SKIP = 0.25
#: Threshold floor of the first (anchoring) pass of the sliding velocity [fraction of Omega0].
ANCHOR_TOLERANCE = 0.05


# ---------------------------------------------------------------------------------------------
# segmentation


@dataclass(frozen=True)
class Segmentation:
    """Stick and slip phases of a measured record.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times [s].
    stick : numpy.ndarray of bool
        The stick flag.
    disk_speed : numpy.ndarray
        ``u = Omega0 - dtheta_dot`` [rad/s] (low-passed).
    criterion : numpy.ndarray
        What the threshold is applied to [rad/s]: ``u``, or the sliding velocity over the
        radius ``u - xdot / r``.
    criterion_name : str
        ``"disk speed"`` or ``"sliding velocity / r"``.
    torsion_rate : numpy.ndarray
        The torsion rate used [rad/s] (measured and low-passed, or derived).
    rate_source : str
        ``"measured"`` or ``"derived"`` (from the angle).
    speed : numpy.ndarray
        The motor speed used [rad/s].
    noise : float
        Standard deviation of the noise on ``disk_speed`` [rad/s].
    threshold : numpy.ndarray
        Stick threshold on ``|u|`` per sample [rad/s].
    phases : numpy.ndarray, shape (m, 2)
        ``[start, end)`` of every stick phase [s]; a phase cut by the record starts at the
        first sample or ends one sample past the last.
    arrested : numpy.ndarray of bool, shape (m,)
        The phase's start is an observed slip-to-stick transition.
    released : numpy.ndarray of bool, shape (m,)
        The phase's end is an observed stick-to-slip transition.
    settings : dict
        ``k``, ``cutoff`` [Hz], ``min_phase`` [s], ``tolerance`` (the
        threshold floor over ``|Omega0|``), ``radius`` [m], ``fixed_threshold``.
    """

    time: np.ndarray = field(repr=False)
    stick: np.ndarray = field(repr=False)
    disk_speed: np.ndarray = field(repr=False)
    criterion: np.ndarray = field(repr=False)
    criterion_name: str
    torsion_rate: np.ndarray = field(repr=False)
    rate_source: str
    speed: np.ndarray = field(repr=False)
    noise: float
    threshold: np.ndarray = field(repr=False)
    phases: np.ndarray
    arrested: np.ndarray
    released: np.ndarray
    settings: dict = field(default_factory=dict)

    @property
    def sample_rate(self) -> float:
        """[Hz]."""
        t = self.time
        return (t.size - 1) / (t[-1] - t[0])

    @property
    def stick_fraction(self) -> float:
        """Fraction of the samples in stick."""
        return float(np.mean(self.stick)) if self.stick.size else math.nan

    @property
    def arrests(self) -> np.ndarray:
        """Times of the observed slip-to-stick transitions [s]."""
        return self.phases[self.arrested, 0]

    @property
    def releases(self) -> np.ndarray:
        """Times of the observed stick-to-slip transitions [s]."""
        return self.phases[self.released, 1]


def _runs(flag: np.ndarray):
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    return flag[starts], starts, stops


def _merge_short_runs(flag: np.ndarray, m: int) -> np.ndarray:
    """Absorb interior runs shorter than ``m`` samples into the surrounding state."""
    if m <= 1 or flag.size == 0:
        return flag
    out = flag.copy()
    for _ in range(4):  # a few passes: merging can create new short runs
        values, starts, stops = _runs(out)
        lengths = stops - starts
        short = lengths < m
        short[0] = short[-1] = False
        if not np.any(short):
            break
        # shortest first, so that chatter collapses into the longer neighbour
        for j in np.argsort(lengths, kind="stable"):
            if short[j]:
                out[starts[j] : stops[j]] = not values[j]
        out = out.copy()
    return out


def _motor_speed(ds: xr.Dataset, speed, fs: float, n: int) -> tuple[np.ndarray, float]:
    """Motor speed [rad/s] per sample and the standard deviation of its noise."""
    if speed is not None:
        w = float(speed)
        if not math.isfinite(w):
            raise ParameterError("speed", f"must be finite, got {speed!r}")
        return np.full(n, w), 0.0
    if "speed" not in ds:
        raise ParameterError(
            str(ds.attrs.get("source", "dataset")),
            "no speed channel: the stick/slip segmentation needs the motor speed Omega0 "
            "(map a speed channel, or give the speed, e.g. --speed 0.2 rad/s)",
        )
    raw = np.asarray(ds["speed"].values, dtype=float)
    fc = min(SPEED_CUTOFF, 0.2 * fs)
    w = lowpass(raw, fs, fc)
    sigma = 0.0
    if raw.size >= 64:
        sigma = estimate_white_noise(raw, fs) * white_noise_gain(fs, fc, kind="lowpass")
    return w, sigma


def _crossing(t: np.ndarray, c: np.ndarray, thr: np.ndarray, i: int) -> float:
    """Time between samples ``i - 1`` and ``i`` where ``|c|`` crosses ``thr`` (linear)."""
    a0 = abs(c[i - 1]) - thr[i - 1]
    a1 = abs(c[i]) - thr[i]
    if a0 == a1:
        return float(t[i])
    f = min(max(a0 / (a0 - a1), 0.0), 1.0)
    return float(t[i - 1] + f * (t[i] - t[i - 1]))


def _transition(
    t: np.ndarray, c: np.ndarray, thr: np.ndarray, i: int, side: int, skip: int, limit: int
) -> float:
    """Transition time at the threshold crossing before sample ``i``, moved to ``c = 0``.

    ``side`` = +1 for break-away (slip after ``i``), -1 for arrest (slip before ``i``). The
    slip-side criterion from ``skip`` samples past the crossing (beyond the corner the
    low-pass rounds) over ``limit`` samples is fitted by a straight line, which is followed
    back to zero. The shift is kept when the line rises away from the stick phase and moves
    the time by less than ``skip + limit`` samples; otherwise the crossing itself is returned.
    """
    cross = _crossing(t, c, thr, i)
    if side > 0:
        idx = np.arange(i + skip, min(i + skip + limit, t.size))
    else:
        idx = np.arange(i - 1 - skip, max(i - 1 - skip - limit, -1), -1)
    if idx.size < 3:
        return cross
    slope, icpt = np.polyfit(t[idx] - cross, np.abs(c[idx]), 1)
    if side * slope <= 0:
        return cross
    t0 = cross - icpt / slope
    dt = t[1] - t[0]
    if abs(t0 - cross) > (skip + limit) * dt:
        return cross
    return float(t0)


def _stick_runs(flag: np.ndarray) -> list[tuple[int, int]]:
    values, starts, stops = _runs(flag)
    return [(int(a), int(b)) for v, a, b in zip(values, starts, stops, strict=True) if v]


def _anchor_distance(flag: np.ndarray, span: float, fs: float) -> np.ndarray:
    """Time [s] from each sample to the nearest sample of ``flag`` (``span`` if none)."""
    idx = np.flatnonzero(flag)
    n = flag.size
    if idx.size == 0:
        return np.full(n, span)
    k = np.arange(n)
    pos = np.clip(np.searchsorted(idx, k), 1, idx.size - 1) if idx.size > 1 else None
    if pos is None:
        d = np.abs(k - idx[0])
    else:
        d = np.minimum(np.abs(k - idx[pos - 1]), np.abs(idx[pos] - k))
    return np.maximum(d, 1) / fs


def _anchored_pad_speed(
    u: np.ndarray, pad_rate: np.ndarray, radius: float, flag: np.ndarray, margin: int
) -> np.ndarray:
    """``xdot / r`` with its drift removed so that ``u - xdot/r`` is zero in the stick phases."""
    raw = pad_rate / radius
    runs = _stick_runs(flag)
    centres, drift = [], []
    for a, b in runs:
        a2, b2 = a + margin, b - margin
        if b2 - a2 < 3:
            a2, b2 = a, b
        if b2 - a2 < 1:
            continue
        centres.append(0.5 * (a2 + b2 - 1))
        drift.append(float(np.median(raw[a2:b2] - u[a2:b2])))
    if not centres:
        return raw - np.median(raw - u)
    return raw - np.interp(np.arange(u.size), centres, drift)


def segment_stick_slip(
    ds: xr.Dataset,
    *,
    speed: float | None = None,
    radius: float | None = None,
    k: float = DEFAULT_K,
    threshold: float | None = None,
    cutoff: float = DEFAULT_CUTOFF,
    min_phase: float = MIN_PHASE,
    rate: str = "auto",
) -> Segmentation:
    """Stick and slip phases of a measured record (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A measurement on ``time`` (:func:`creepgroan.io.measurements.read_measurement`) or a
        simulation, with ``torsion_angle`` [rad] and/or ``torsion_rate`` [rad/s], and
        ``speed`` [rad/s] unless ``speed`` is given; ``pad_acceleration`` [m/s^2] is used
        with ``radius``.
    speed : float, optional
        Constant motor speed [rad/s], overriding (or replacing) the ``speed`` channel.
    radius : float, optional
        Friction radius ``r`` [m]. With it and a ``pad_acceleration`` channel the criterion
        is the sliding velocity ``v / r = u - xdot / r``; without, the disk speed ``u``.
    k : float, default :data:`DEFAULT_K`
        Threshold in noise standard deviations.
    threshold : float, optional
        A fixed threshold on the criterion [rad/s] instead of ``k`` sigma.
    cutoff : float, default 500
        Low-pass of the torsion rate and the pad velocity [Hz].
    min_phase : float, default :data:`MIN_PHASE`
        Shortest phase kept [s].
    rate : {"auto", "measured", "derived"}
        Use the measured ``torsion_rate`` (auto: when present) or derive it from the angle.

    Returns
    -------
    Segmentation
    """
    if rate not in ("auto", "measured", "derived"):
        raise ParameterError("rate", f"expected auto, measured or derived, got {rate!r}")
    if not (math.isfinite(k) and k > 0):
        raise ParameterError("k", f"must be > 0, got {k!r}")
    if threshold is not None and not (math.isfinite(threshold) and threshold > 0):
        raise ParameterError("threshold", f"must be > 0 rad/s, got {threshold!r}")
    if radius is not None and not (math.isfinite(radius) and radius > 0):
        raise ParameterError("radius", f"must be > 0 m, got {radius!r}")
    if not (math.isfinite(min_phase) and min_phase >= 0):
        raise ParameterError("min_phase", f"must be >= 0 s, got {min_phase!r}")
    source = str(ds.attrs.get("source", "dataset"))
    if "time" not in ds.coords:
        raise ParameterError(source, "has no time axis")
    t = np.asarray(ds["time"].values, dtype=float)
    n = t.size
    if n < 64:
        raise ParameterError(source, f"needs at least 64 samples, got {n}")
    fs = (n - 1) / (t[-1] - t[0])
    has_rate = "torsion_rate" in ds
    use_measured = rate == "measured" or (rate == "auto" and has_rate)
    if use_measured and not has_rate:
        raise ParameterError(source, "no torsion_rate channel (rate='measured')")
    if not use_measured and "torsion_angle" not in ds:
        raise ParameterError(source, "no torsion_angle or torsion_rate channel: nothing to segment")
    if use_measured:
        raw_rate = np.asarray(ds["torsion_rate"].values, dtype=float)
        rate_lp = lowpass(raw_rate, fs, cutoff)
        sigma_rate = estimate_white_noise(raw_rate, fs) * white_noise_gain(
            fs, cutoff, kind="lowpass"
        )
        rate_source = "measured"
    else:
        angle = np.asarray(ds["torsion_angle"].values, dtype=float)
        rate_lp = derivative(angle, fs, cutoff)
        sigma_rate = estimate_white_noise(angle, fs) * white_noise_gain(fs, cutoff)
        rate_source = "derived"
    w, sigma_w = _motor_speed(ds, speed, fs, n)
    u = w - rate_lp
    merge = round(min_phase * fs)
    sliding = radius is not None and "pad_acceleration" in ds
    if sliding:
        acc = np.asarray(ds["pad_acceleration"].values, dtype=float)
        pad_rate = lowpass(scipy.integrate.cumulative_trapezoid(acc, t, initial=0.0), fs, cutoff)
        # White acceleration noise integrated over a time T gives sigma_a sqrt(T / f_s).
        # The pad velocity is re-anchored in every stick phase, so T is the time to the
        # nearest anchor, not the record: MAX_PERIOD (a stick-slip period at most) for
        # the first pass, then each sample's distance to the anchoring stick phases.
        sigma_a = estimate_white_noise(acc, fs)
        span = t[-1] - t[0]
        sigma_v = sigma_a * math.sqrt(min(span, MAX_PERIOD) / fs) / radius
        sigma1 = math.sqrt(sigma_rate**2 + sigma_w**2 + sigma_v**2)
        floor = STICK_TOLERANCE
        # first pass: the stick phases that anchor the pad velocity
        detrended = pad_rate - np.polyval(np.polyfit(t - t[0], pad_rate, 1), t - t[0])
        thr1 = np.maximum(k * sigma1, ANCHOR_TOLERANCE * np.abs(w))
        # ... and, where that threshold is coarser than the disk criterion's (a large noise
        # estimate of the acceleration, e.g. a coarse record), only where the disk sticks.
        thr_disk = np.maximum(k * math.hypot(sigma_rate, sigma_w), DISK_TOLERANCE * np.abs(w))
        anchor = np.abs(u - detrended / radius) < thr1
        coarse1 = thr1 >= thr_disk
        anchor[coarse1] &= np.abs(u[coarse1]) < thr_disk[coarse1]
        flag1 = _merge_short_runs(anchor, merge)
        margin = max(round(2e-4 * fs), 1)
        criterion = u - _anchored_pad_speed(u, pad_rate, radius, flag1, margin)
        sigma_v = sigma_a * np.sqrt(_anchor_distance(flag1, span, fs) / fs) / radius
        sigma = np.sqrt(sigma_rate**2 + sigma_w**2 + sigma_v**2)
    else:
        criterion = u
        sigma = math.hypot(sigma_rate, sigma_w)
        floor = DISK_TOLERANCE
    if threshold is None:
        thr = np.maximum(k * sigma, floor * np.abs(w))
        if sliding:
            # Far from every anchor the pad velocity is too uncertain to help: there the
            # disk criterion, with its own threshold, is the sharper test.
            coarse = thr >= thr_disk
            criterion = np.where(coarse, u, criterion)
            thr = np.where(coarse, thr_disk, thr)
    else:
        thr = np.full(n, float(threshold))
    flag = _merge_short_runs(np.abs(criterion) < thr, merge)
    runs = _stick_runs(flag)
    dt = 1.0 / fs
    m = len(runs)
    phases = np.empty((m, 2))
    arrested = np.zeros(m, dtype=bool)
    released = np.zeros(m, dtype=bool)
    limit = max(round(EXTRAPOLATION_WINDOW * fs), 3)
    skip = round(EXTRAPOLATION_SKIP * fs / cutoff)
    for j, (a, b) in enumerate(runs):
        arrested[j] = a > 0
        released[j] = b < n
        phases[j, 0] = _transition(t, criterion, thr, a, -1, skip, limit) if a > 0 else t[0]
        phases[j, 1] = _transition(t, criterion, thr, b, +1, skip, limit) if b < n else t[-1] + dt
    # a boundary may not cross its neighbours: fall back to the crossings where it would
    for j, (a, b) in enumerate(runs):
        lo = phases[j - 1, 1] if j else -np.inf
        if not lo < phases[j, 0] < phases[j, 1]:
            phases[j, 0] = _crossing(t, criterion, thr, a) if a > 0 else t[0]
            phases[j, 1] = _crossing(t, criterion, thr, b) if b < n else t[-1] + dt
    stick = np.zeros(n, dtype=bool)
    for s0, s1 in phases:
        stick[int(np.searchsorted(t, s0)) : int(np.searchsorted(t, s1))] = True
    return Segmentation(
        time=t,
        stick=stick,
        disk_speed=u,
        criterion=criterion,
        criterion_name="sliding velocity / r" if sliding else "disk speed",
        torsion_rate=rate_lp,
        rate_source=rate_source,
        speed=w,
        noise=float(np.median(sigma)),
        threshold=thr,
        phases=phases,
        arrested=arrested,
        released=released,
        settings={
            "k": float(k),
            "cutoff": float(cutoff),
            "min_phase": float(min_phase),
            "tolerance": floor,
            "radius": float(radius) if radius is not None else math.nan,
            "fixed_threshold": threshold is not None,
        },
    )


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
    """

    segmentation: Segmentation
    events: tuple[GroanEvent, ...]
    transition_time: np.ndarray = field(repr=False)
    transition_kind: np.ndarray = field(repr=False)
    transition_angle: np.ndarray = field(repr=False)
    transition_impulse: np.ndarray = field(repr=False)
    transition_impulse_time: np.ndarray = field(repr=False)
    source: str = ""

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

    def to_dataset(self, ds: xr.Dataset) -> xr.Dataset:
        """``ds`` plus the detection: ready for :func:`creepgroan.io.netcdf.write_netcdf`.

        Adds ``stick`` (bool), ``disk_speed`` and ``stick_threshold`` [rad/s], the torsion rate
        used as ``torsion_rate_used``; the events on dim ``event`` (``event_start``,
        ``event_end`` [s], ``event_frequency``, ``event_cycle_frequency`` [Hz],
        ``event_cycles``, ``event_amplitude`` [rad], ``event_stick_fraction``,
        ``event_release_impulse``, ``event_arrest_impulse`` [m/s^2]) and the transitions on dim
        ``transition``.
        """
        seg = self.segmentation
        out = ds.copy()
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
    )
