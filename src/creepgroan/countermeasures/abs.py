"""An anti-lock braking system against creep groan (thesis 6.3, Eq. 6.18-6.19).

The thesis lets the ABS imitate cadence braking: once creep groan is detected the brake
pressure is released, once it is gone the pressure returns to the driver's (the pedal's)
pressure ``p_d``. Three parts, each usable alone:

* **Detection** (:func:`detect_creep_groan`). During creep groan the disk alternately sticks
  to the pad and slips; while it sticks, the disk stands still for about 10 ms (thesis 6.3),
  too short for the ordinary wheel-speed sensor, so a high-resolution one (an angle encoder)
  is needed. Creep groan is detected when *one disk's speed approaches zero while the
  other's does not*: disk ``i`` is flagged while ``|omega_i| < threshold * omega_ref`` and
  ``omega_ref > min_reference_speed``, where ``omega_ref`` is the largest speed of the other
  disks, or a reference speed the ECU is given (the vehicle speed over the wheel radius).
  Two identical brakes driven in the same way groan in phase, so comparing them with each
  other detects nothing; the coupled simulation of :mod:`creepgroan.countermeasures.vehicle`
  therefore compares the disk with the wheel (vehicle reference) speed, which is the speed
  the other, non-sticking disk would have.
* **The ECU** (:class:`AbsController`). A sample flagged by the detection marks groan; the
  ECU keeps "creep groan" set until no flagged sample was seen for ``hold_time`` (longer
  than the slip phase between two stick phases, else every slip phase would count as the
  end of groan) and decides once per ``control_period`` whether to release or re-apply.
* **The pressure** (:func:`abs_pressure`), Eq. 6.19 with errata 9 (docs/errata.md)::

      dp/dt = -b_de p              with creep groan (release)
      dp/dt = b_in (p_d - p)       without creep groan and p < p_d (re-apply)
      p = p_d                      otherwise

  The printed re-apply branch ``-b_in p + p_d`` settles at ``p_d / b_in``, not at ``p_d``
  (errata 9). The thesis' third branch ``dp/dt = 0`` is written for a constant ``p_d``
  (5 bar in its simulation); with a pedal that moves, the ABS can only lower the pedal
  pressure, never raise it: ``p <= p_d(t)`` always (the inlet valve passes the pedal's
  pressure once it is reached, and a released pedal vents the wheel cylinder).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan._validate import finite, positive
from creepgroan.errors import ParameterError

__all__ = [
    "AbsController",
    "AbsSettings",
    "abs_pressure",
    "detect_creep_groan",
    "reference_speeds",
]


@dataclass(frozen=True)
class AbsSettings:
    """Settings of the ABS control loop (Eq. 6.19 with errata 9).

    Parameters
    ----------
    b_de : float
        Release rate ``b_de`` [1/s]: with creep groan ``dp/dt = -b_de p``.
    b_in : float
        Re-apply rate ``b_in`` [1/s]: without creep groan ``dp/dt = b_in (p_d - p)``.
    threshold : float, default 0.1
        A disk's speed is "near zero" below ``threshold`` times the reference speed [-],
        in (0, 1).
    hold_time : float, default 0.1
        Creep groan stays declared until no disk was flagged for this long [s]; longer
        than a stick-slip period (28 ms at 36 Hz on the idealized rig, longer at creep
        speed): a shorter hold re-applies between two stick phases, and the pressure
        modulation can then keep the cycle alive (``docs/manoeuvres.md``).
    control_period : float, default 0.005
        Cycle time of the ECU [s]: the valves are switched at multiples of it.
    min_reference_speed : float, default 0.01
        Below this reference speed [rad/s] the vehicle counts as standing and nothing is
        detected (a held disk at rest is not creep groan).
    """

    b_de: float
    b_in: float
    threshold: float = 0.1
    hold_time: float = 0.1
    control_period: float = 0.005
    min_reference_speed: float = 0.01

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "b_de", positive("abs.b_de", self.b_de, " 1/s"))
        s(self, "b_in", positive("abs.b_in", self.b_in, " 1/s"))
        s(self, "threshold", finite("abs.threshold", self.threshold))
        if not 0.0 < self.threshold < 1.0:
            raise ParameterError("abs.threshold", f"must lie in (0, 1), got {self.threshold!r}")
        hold = finite("abs.hold_time", self.hold_time)
        if hold < 0.0:
            raise ParameterError("abs.hold_time", f"must be >= 0 s, got {hold!r}")
        s(self, "hold_time", hold)
        s(
            self,
            "control_period",
            positive("abs.control_period", self.control_period, " s"),
        )
        if self.control_period > 0.1:
            raise ParameterError(
                "abs.control_period",
                f"must be <= 0.1 s (an ECU cycles in milliseconds), got {self.control_period!r}",
            )
        ref = finite("abs.min_reference_speed", self.min_reference_speed)
        if ref < 0.0:
            raise ParameterError("abs.min_reference_speed", f"must be >= 0 rad/s, got {ref!r}")
        s(self, "min_reference_speed", ref)


def reference_speeds(disk_speeds) -> np.ndarray:
    """For every disk, the largest speed magnitude of the *other* disks [rad/s].

    Parameters
    ----------
    disk_speeds : array_like, shape (n_disks, n)
        Angular speeds of the disks [rad/s], ``n_disks >= 2``.

    Returns
    -------
    numpy.ndarray, shape (n_disks, n)
    """
    w = np.abs(np.asarray(disk_speeds, dtype=float))
    if w.ndim != 2 or w.shape[0] < 2:
        raise ParameterError(
            "disk_speeds",
            f"needs the speeds of at least 2 disks as shape (n_disks, n), got {w.shape}",
        )
    out = np.empty_like(w)
    for i in range(w.shape[0]):
        out[i] = np.max(np.delete(w, i, axis=0), axis=0)
    return out


def detect_creep_groan(
    disk_speeds,
    reference_speed=None,
    *,
    threshold: float = 0.1,
    min_reference_speed: float = 0.01,
) -> np.ndarray:
    """Flag the samples where a disk nearly stands still while the other does not.

    Parameters
    ----------
    disk_speeds : array_like, shape (n,) or (n_disks, n)
        High-resolution angular speeds of the disks [rad/s].
    reference_speed : array_like, shape (n,), optional
        Speed a disk is compared with [rad/s] (e.g. the vehicle speed over the wheel
        radius). Default: for each disk the largest speed of the other disks
        (:func:`reference_speeds`), which needs at least two disks.
    threshold : float, default 0.1
        "Near zero": ``|omega_i| < threshold * omega_ref``, in (0, 1).
    min_reference_speed : float, default 0.01
        No detection while ``omega_ref <= min_reference_speed`` [rad/s].

    Returns
    -------
    numpy.ndarray of bool, the shape of ``disk_speeds``
    """
    if not 0.0 < threshold < 1.0:
        raise ParameterError("threshold", f"must lie in (0, 1), got {threshold!r}")
    w = np.asarray(disk_speeds, dtype=float)
    if reference_speed is None:
        ref = reference_speeds(w)
    else:
        ref = np.abs(np.broadcast_to(np.asarray(reference_speed, dtype=float), w.shape))
    return (np.abs(w) < threshold * ref) & (ref > min_reference_speed)


def abs_pressure(
    pressure: float,
    pedal_start: float,
    pedal_end: float,
    duration: float,
    release: bool,
    b_de: float,
    b_in: float,
    times=None,
) -> np.ndarray:
    """Brake pressure under the ABS over one control period, in closed form (Eq. 6.19).

    The pedal pressure moves linearly from ``pedal_start`` to ``pedal_end`` over
    ``duration``; the valve state (``release`` or re-apply) is held. With
    ``s = (pedal_end - pedal_start) / duration`` and ``p_d(t) = pedal_start + s t``:

    * release: ``p(t) = p0 exp(-b_de t)``;
    * re-apply: ``p(t) = p_d(t) - s/b_in + (p0 - pedal_start + s/b_in) exp(-b_in t)``, the
      exact solution of ``dp/dt = b_in (p_d(t) - p)``;

    and in both cases ``p <= p_d(t)`` (the ABS only lowers the pedal pressure).

    Parameters
    ----------
    pressure : float
        Pressure at the start of the period [bar].
    pedal_start, pedal_end : float
        Pedal pressure ``p_d`` at the start and end [bar].
    duration : float
        Length of the period [s], > 0.
    release : bool
        True: creep groan, the release valve is open.
    b_de, b_in : float
        Release and re-apply rates [1/s].
    times : array_like, optional
        Times inside ``[0, duration]`` where ``p`` is wanted [s]; default the end only.

    Returns
    -------
    numpy.ndarray
        ``p`` at ``times`` [bar].
    """
    if not duration > 0:
        raise ParameterError("duration", f"must be > 0 s, got {duration!r}")
    t = np.atleast_1d(np.asarray(duration if times is None else times, dtype=float))
    slope = (pedal_end - pedal_start) / duration
    pedal = pedal_start + slope * t
    if release:
        p = pressure * np.exp(-b_de * t)
    else:
        lag = slope / b_in
        p = pedal - lag + (pressure - pedal_start + lag) * np.exp(-b_in * t)
    return np.minimum(p, np.maximum(pedal, 0.0))


class AbsController:
    """The ECU: creep-groan flags in, valve decision and pressure out.

    Parameters
    ----------
    settings : AbsSettings
    pressure : float
        Brake pressure at the start [bar] (normally the pedal's).
    """

    def __init__(self, settings: AbsSettings, pressure: float) -> None:
        self.settings = settings
        self.pressure = float(pressure)
        self.last_detection = -math.inf

    def observe(self, times, flags) -> None:
        """Record the detection flags of a stretch of sensor samples.

        Parameters
        ----------
        times : array_like, shape (n,)
            Sample times [s].
        flags : array_like of bool, shape (n,) or (n_disks, n)
            :func:`detect_creep_groan` on those samples.
        """
        f = np.asarray(flags, dtype=bool)
        if f.ndim == 2:
            f = f.any(axis=0)
        hit = np.flatnonzero(f)
        if hit.size:
            self.last_detection = max(self.last_detection, float(np.asarray(times)[hit[-1]]))

    def groan(self, t: float) -> bool:
        """Whether the ECU declares creep groan at time ``t`` [s]."""
        return t - self.last_detection <= self.settings.hold_time

    def advance(
        self, t0: float, t1: float, pedal, times=None, release: bool | None = None
    ) -> tuple[bool, np.ndarray]:
        """Decide the valve at ``t0`` (or take ``release``) and move the pressure to ``t1``.

        Parameters
        ----------
        t0, t1 : float
            The control period (or a part of it) [s].
        pedal : callable
            ``p_d(t)`` [bar] (a :class:`~creepgroan.Schedule`).
        times : array_like, optional
            Absolute times in ``[t0, t1]`` where the pressure is wanted; default ``t1``.
        release : bool, optional
            The valve state decided at the start of the control period; default: decide
            now (:meth:`groan` at ``t0``).

        Returns
        -------
        release : bool
            The valve state over the period.
        pressure : numpy.ndarray
            The pressure at ``times`` [bar]; the controller keeps the one at ``t1``.
        """
        if release is None:
            release = self.groan(t0)
        s = self.settings
        ts = np.atleast_1d(np.asarray(t1 if times is None else times, dtype=float))
        p = abs_pressure(
            self.pressure,
            float(pedal(t0)),
            float(pedal(t1)),
            t1 - t0,
            release,
            s.b_de,
            s.b_in,
            ts - t0,
        )
        self.pressure = float(
            abs_pressure(
                self.pressure, float(pedal(t0)), float(pedal(t1)), t1 - t0, release, s.b_de, s.b_in
            )[0]
        )
        return release, p
