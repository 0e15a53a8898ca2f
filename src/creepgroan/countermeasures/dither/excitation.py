"""The actual kHz excitation in the time domain (beyond the thesis): the excited system, its
simulation, the critical excitation amplitude and the study against the averaged model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.analysis.ramps import stick_slip_reference
from creepgroan.countermeasures.dither.averaged import _direction, critical_amplitudes
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, Schedule
from creepgroan.progress import Progress
from creepgroan.simulation import (
    compile_model,
    initial_state,
    model_attributes,
    run_system,
    to_dataset,
)
from creepgroan.solvers.smooth import CompiledSystem

# ---------------------------------------------------------------------------------------------
# time domain: the actual kHz excitation (beyond the thesis)


@dataclass(frozen=True)
class Excitation:
    """The actual high-frequency vibration of an active pad or carrier, for the time domain.

    Parameters
    ----------
    direction : {"out-of-plane", "in-plane"}
        ``out-of-plane``: ``N(t) = N (1 + amplitude sin 2 pi f t)``, ``amplitude`` the relative
        normal-force modulation ``a_n`` [-] in [0, 1); ``in-plane``: the contact surface of the
        pad displaced by ``u(t) = amplitude sin 2 pi f t`` along the sliding direction,
        ``amplitude`` the displacement ``b`` [m] (the sliding velocity becomes ``v - du/dt``).
    amplitude : float
    frequency : float
        ``f`` [Hz], > 0.
    """

    direction: str
    amplitude: float
    frequency: float

    def __post_init__(self) -> None:
        _direction(self.direction)
        a = float(self.amplitude)
        f = float(self.frequency)
        if not (math.isfinite(f) and f > 0):
            raise ParameterError("excitation.frequency", f"must be > 0 Hz, got {f!r}")
        if not (math.isfinite(a) and a >= 0):
            raise ParameterError("excitation.amplitude", f"must be >= 0, got {a!r}")
        if self.direction == "out-of-plane" and a >= 1:
            raise ParameterError(
                "excitation.amplitude",
                f"the relative normal-force modulation must lie in [0, 1) (N > 0), got {a!r}",
            )
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "frequency", f)

    @property
    def velocity_amplitude(self) -> float:
        """In-plane: ``2 pi f b`` [m/s], the amplitude of ``du/dt``; 0 out of plane."""
        if self.direction != "in-plane":
            return 0.0
        return 2.0 * math.pi * self.frequency * self.amplitude

    def kernel_block(self) -> np.ndarray:
        """``[a_n, f_n, b_t, f_t]``: the excitation block of ``CompiledSystem.from_parts``."""
        if self.direction == "out-of-plane":
            return np.array([self.amplitude, self.frequency, 0.0, 0.0])
        return np.array([0.0, 0.0, self.amplitude, self.frequency])


def excited_system(model: BrakeModel, excitation: Excitation | None):
    """The compiled system of ``model`` at its operating point with ``excitation`` switched on."""

    base = compile_model(model)
    if excitation is None:
        return base
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"the time-domain excitation needs a smooth law; {model.friction.name!r} is "
            "set-valued (use --set model.friction=bristle)",
        )
    return CompiledSystem.from_parts(
        base.mechanics,
        base.law,
        base.speed,
        base.normal_force,
        excitation=excitation.kernel_block(),
    )


def simulate_excited(
    model: BrakeModel,
    duration: float,
    excitation: Excitation,
    *,
    speed: float | Schedule | None = None,
    pressure: float | Schedule | None = None,
    normal_force: float | Schedule | None = None,
    initial: str = "stick",
    sample_rate: float = 20_000.0,
    rtol: float = 1e-7,
    atol=None,
    stick_tolerance: float = 0.01,
) -> xr.Dataset:
    """Simulate ``model`` with the actual high-frequency excitation through the stiff integrator.

    Like :func:`creepgroan.simulate` (same Dataset, ``docs/dataset-schema.md``), with the
    excitation of :class:`Excitation` in the compiled right-hand side: the integrator resolves
    every period of it (tens of steps per period: about 3e5 steps per simulated second at
    20 kHz). ``normal_force`` in the Dataset is the modulated ``N(t)`` and
    ``relative_velocity`` includes ``-du/dt``; sampled below twice the excitation frequency
    they alias (the slow signals, torsion angle and rate, do not). Attributes ``excitation.*``
    record it.
    """

    if not isinstance(excitation, Excitation):
        raise ParameterError("excitation", "give an Excitation (direction, amplitude, frequency)")
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError("duration", f"must be a finite time > 0 s, got {duration}")
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ParameterError("sample-rate", f"must be > 0 Hz, got {sample_rate}")
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    system = excited_system(model, excitation)
    y0 = initial_state(system, initial).state
    times = np.arange(int(np.floor(duration * sample_rate + 1e-9)) + 1) / sample_rate
    states = run_system(system, y0, times, rtol, atol, duration=duration)
    ds = to_dataset(model, system, times, states, None, None, stick_tolerance)
    ds.attrs.update(
        {
            "initial": initial,
            "solver": "radau",
            "rtol": float(rtol),
            "sample_rate": float(sample_rate),
            "excitation.direction": excitation.direction,
            "excitation.amplitude": excitation.amplitude,
            "excitation.amplitude_units": "1" if excitation.direction == "out-of-plane" else "m",
            "excitation.frequency": excitation.frequency,
        }
    )
    return ds


def groan_persists(
    model: BrakeModel,
    excitation: Excitation | None,
    *,
    duration: float = 1.5,
    observe: float = 0.3,
    threshold: float = 0.3,
    rtol: float = 1e-6,
) -> tuple[bool, float]:
    """Whether the stick-slip started from stick is still there after ``duration`` seconds.

    Criterion: the peak-to-peak torsion angle over the last ``observe`` seconds exceeds
    ``threshold`` times the stick-slip reference of :mod:`creepgroan.analysis.ramps` (the
    torsion angle is slow: the shaft filters the kHz excitation out). Returns
    ``(persists, peak_to_peak [rad])``.
    """

    if not 0 < observe < duration:
        raise ParameterError("observe", f"needs 0 < observe < duration, got {observe!r}")
    system = excited_system(model, excitation)
    y0 = initial_state(system, "stick").state
    shaft = model.structure.shaft
    rate = 40.0 * math.sqrt(shaft.stiffness / shaft.inertia) / (2 * math.pi)
    times = np.arange(duration - observe, duration, 1.0 / rate)
    states = run_system(system, y0, times, rtol, duration=duration)
    w = float(model.operating.speed(0.0))
    n = float(model.normal_force_schedule()(0.0))
    ptp = float(np.ptp(states[:, 0]))
    return ptp > threshold * float(stick_slip_reference(model, w, n)), ptp


@dataclass(frozen=True)
class CriticalExcitation:
    """The amplitude above which the time-domain excitation stops the groan.

    Attributes
    ----------
    excitation_direction : str
    frequency : float
        [Hz].
    amplitude : float
        The critical amplitude (``a_n`` [-] or ``b`` [m]); NaN if the groan persisted up to the
        top of the bracket, 0 if it was absent already at its bottom.
    bracket : tuple of float
        The final bracket (groan at the low end, none at the high end).
    evaluations : tuple of (float, bool, float)
        ``(amplitude, persists, peak_to_peak)`` of every run.
    """

    direction: str
    frequency: float
    amplitude: float
    bracket: tuple[float, float]
    evaluations: tuple


def critical_excitation(
    model: BrakeModel,
    direction: str,
    frequency: float,
    bracket: tuple[float, float],
    *,
    iterations: int = 6,
    duration: float = 1.5,
    observe: float = 0.3,
    rtol: float = 1e-6,
) -> CriticalExcitation:
    """Bisect the excitation amplitude above which the groan dies out (time domain).

    Every evaluation is a :func:`groan_persists` run from the stick state with
    :class:`Excitation` ``(direction, amplitude, frequency)`` at the model's operating point.
    The result is the bracket's midpoint after ``iterations`` halvings.
    """
    lo, hi = (float(bracket[0]), float(bracket[1]))
    if not 0 <= lo < hi:
        raise ParameterError("bracket", f"needs 0 <= lo < hi, got {bracket}")
    evals = []

    def persists(a: float) -> bool:
        ex = None if a == 0 else Excitation(direction, a, frequency)
        p, ptp = groan_persists(model, ex, duration=duration, observe=observe, rtol=rtol)
        evals.append((a, p, ptp))
        return p

    if not persists(lo):
        return CriticalExcitation(direction, float(frequency), 0.0, (lo, hi), tuple(evals))
    if persists(hi):
        return CriticalExcitation(direction, float(frequency), math.nan, (lo, hi), tuple(evals))
    for _ in range(int(iterations)):
        mid = 0.5 * (lo + hi)
        if persists(mid):
            lo = mid
        else:
            hi = mid
    return CriticalExcitation(direction, float(frequency), 0.5 * (lo + hi), (lo, hi), tuple(evals))


def excitation_study(
    model: BrakeModel,
    direction: str,
    frequencies: Sequence[float],
    bracket: tuple[float, float],
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    corrugation_length: float | None = None,
    iterations: int = 6,
    duration: float = 1.5,
    observe: float = 0.3,
    rtol: float = 1e-6,
    progress: Progress | None = None,
) -> xr.Dataset:
    """Time-domain critical excitation over frequency, beside the averaged model's.

    Parameters
    ----------
    model : BrakeModel
    direction : {"out-of-plane", "in-plane"}
    frequencies : sequence of float
        [Hz].
    bracket : (float, float)
        Amplitudes (``a_n`` [-] or ``b`` [m]) searched at every frequency.
    speed, pressure, normal_force : float, optional
        The operating point.
    corrugation_length : float, optional
        In plane: the corrugation period ``a`` [m] that turns Eq. 6.13's critical ``beta`` into
        a displacement ``b = beta a / (2 pi)``; without it that line is NaN.

    Returns
    -------
    xarray.Dataset
        over ``frequency`` [Hz]: ``critical_amplitude`` (time domain, NaN where the groan
        survived the whole bracket) and, in plane, ``critical_velocity_amplitude``
        ``2 pi f b_c`` [m/s]; scalars ``averaged_amplitude_c12`` / ``_c23`` (Eq. 6.7: ``alpha``
        taken as ``a_n``; Eq. 6.13: ``beta``), ``averaged_displacement_c12`` (in plane, with a
        corrugation length) and ``sliding_speed`` ``r Omega0`` [m/s].
    """
    direction = _direction(direction)
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    freqs = np.asarray(frequencies, dtype=float).ravel()
    if freqs.size == 0 or not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
        raise ParameterError("frequencies", "give excitation frequencies > 0 Hz")
    if direction == "out-of-plane" and bracket[1] >= 1:
        raise ParameterError("bracket", "the relative normal-force amplitude must stay < 1")
    if int(iterations) != iterations or not 0 <= iterations <= 30:
        raise ParameterError("iterations", "must be an integer in [0, 30]")
    if not duration > observe + 0.1:
        raise ParameterError(
            "duration", f"must be > {observe + 0.1:g} s (the last {observe:g} s are observed)"
        )
    crit = []
    lows = []
    highs = []
    for k, f in enumerate(freqs):
        c = critical_excitation(
            model, direction, float(f), bracket,
            iterations=iterations, duration=duration, observe=observe, rtol=rtol,
        )  # fmt: skip
        crit.append(c.amplitude)
        lows.append(c.bracket[0])
        highs.append(c.bracket[1])
        if progress is not None:
            progress(k + 1, freqs.size)
    crit = np.asarray(crit)
    averaged = critical_amplitudes(model, direction=direction)
    unit = "1" if direction == "out-of-plane" else "m"
    ds = xr.Dataset(
        {
            "critical_amplitude": (
                "frequency",
                crit,
                {"units": unit, "long_name": "time domain: amplitude above which groan dies out"},
            ),
            "bracket_low": ("frequency", np.asarray(lows), {"units": unit}),
            "bracket_high": ("frequency", np.asarray(highs), {"units": unit}),
            "averaged_amplitude_c12": (
                (),
                averaged.amplitude_c12,
                {"units": "1" if direction == "out-of-plane" else "rad",
                 "long_name": "averaged model: groan stops (I/II), Eq. 6.7 or 6.13"},
            ),
            "averaged_amplitude_c23": (
                (),
                averaged.amplitude_c23,
                {"units": "1" if direction == "out-of-plane" else "rad",
                 "long_name": "averaged model: steady sliding turns stable (II/III)"},
            ),
        },
        coords={"frequency": ("frequency", freqs, {"units": "Hz"})},
    )  # fmt: skip
    w = float(model.operating.speed(0.0))
    ds["sliding_speed"] = ((), w * model.structure.shaft.radius, {"units": "m/s"})
    if direction == "in-plane":
        ds["critical_velocity_amplitude"] = (
            "frequency",
            2 * np.pi * freqs * crit,
            {"units": "m/s", "long_name": "2 pi f b_c"},
        )
        b_avg = math.nan
        if corrugation_length is not None:
            b_avg = averaged.amplitude_c12 * float(corrugation_length) / (2 * math.pi)
        ds["averaged_displacement_c12"] = (
            (),
            b_avg,
            {"units": "m", "long_name": "Eq. 6.13: b = beta_c12 a / (2 pi)"},
        )

    ds.attrs.update(model_attributes(model))
    ds.attrs.update(
        {
            "excitation.direction": direction,
            "speed": w,
            "normal_force": float(model.normal_force_schedule()(0.0)),
            "duration": float(duration),
            "observe": float(observe),
            "iterations": int(iterations),
        }
    )
    return ds


def excitation_summary(ds: xr.Dataset) -> str:
    """The text of ``creepgroan countermeasure excite``: per frequency, then the averaged model."""
    direction = ds.attrs.get("excitation.direction", "out-of-plane")
    unit = "" if direction == "out-of-plane" else " m"
    out = []
    for f, a, b_lo, b_hi in zip(
        ds["frequency"].values,
        ds["critical_amplitude"].values,
        ds["bracket_low"].values,
        ds["bracket_high"].values,
        strict=True,
    ):
        if math.isnan(a):
            text = f"groan persists up to {b_hi:.4g}{unit}"
        elif a == 0:
            text = f"no groan even at {b_lo:.4g}{unit}"
        else:
            text = f"groan dies out above {a:.4g}{unit} (bracket {b_lo:.4g}..{b_hi:.4g})"
        out.append(f"f = {f:g} Hz: {text}")
    a12 = float(ds["averaged_amplitude_c12"])
    sym = "alpha" if direction == "out-of-plane" else "beta"
    out.append(f"averaged model: {sym}_c12 = {a12:.4g} (Eq. {'6.7' if sym == 'alpha' else '6.13'})")
    return "\n".join(out)
