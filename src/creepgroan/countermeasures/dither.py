"""Active pad and active carrier: high-frequency vibration against creep groan (thesis 6.1).

Averaged model (the thesis'). A vibration far above the stick-slip frequency lowers the
static friction coefficient and leaves the kinetic one alone (Prandtl-Tomlinson, Eq. 6.1-6.13):

* out of plane (active pad, normal vibration): ``mu_s = mu_s0 (1 - alpha)`` (Eq. 6.7), ``alpha``
  the relative modulation of the surface corrugation, ``0 <= alpha <= 1``;
* in plane (active carrier, tangential vibration): ``mu_s = |J0(beta)| mu_s0`` (Eq. 6.13), with
  ``beta = 2 pi b / a`` the vibration amplitude ``b`` as a phase of the corrugation period
  ``a``. Eq. 6.9 writes ``beta`` as a length inside ``(2 pi / a)(x_t + beta sin)``; Eq. 6.10
  then uses ``cos(beta sin)``, i.e. the phase: we take the phase. Past the first zero of
  ``J0`` (2.405) the largest mean force of Eq. 6.12 is ``|J0(beta)|``, hence the modulus.

The amplitude follows the actuator voltage through a gain the user sets (``alpha = g U`` or
``beta = g U``, :class:`ActivePad`). Everything else of the brake model stays: the dithered
model is the same :class:`~creepgroan.models.BrakeModel` with ``friction.mu_static`` scaled, so
the whole map machinery applies (:func:`dither_maps`, :func:`amplitude_map`,
:func:`critical_amplitudes`).

Voltage ramps (Fig. 6.4, 6.8). A :class:`~creepgroan.Schedule` modulates speed and load, not a
friction coefficient, so :func:`voltage_ramp` ramps the static coefficient as a staircase:
each leg is cut into ``steps`` equal intervals, and in each the compiled system is integrated
with ``mu_s`` at the interval's mid-voltage, the state carried over exactly (positions, rates
and the bristle deflection are continuous; only the law's parameter jumps by
``Delta mu_s = mu_s0 g U_max / steps``). The staircase converges to the continuous ramp as
``steps`` grows (``docs/countermeasures.md`` measures it). Groan is detected as in
:mod:`creepgroan.analysis.ramps`; on the way up it stops at ``U_c1`` (the I/II boundary: the
stick-slip cycle ceases to exist), on the way down it restarts only at ``U_c2 < U_c1`` (the
II/III boundary, where steady sliding loses stability) — the hysteresis of region II.

Time domain (beyond the thesis). :func:`simulate_excited` integrates the brake with the actual
kHz excitation through the stiff integrator (the excitation block of
:mod:`creepgroan.solvers._system`): ``N(t) = N (1 + a_n sin 2 pi f t)`` for the active pad, or
the in-plane displacement ``u = b sin 2 pi f t`` of the contact (relative velocity
``v - du/dt``) for the active carrier. :func:`critical_excitation` finds the amplitude above
which the groan dies out and :func:`excitation_study` sets it against the averaged model over
frequency. The bristle law has no corrugation: its response to dither is not Eq. 6.7 (see the
docs for where they agree and where not).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.optimize import brentq
from scipy.special import j0

from creepgroan.errors import ParameterError, SuspiciousParameterWarning
from creepgroan.friction import FrictionLaw
from creepgroan.models import BrakeModel, Schedule

__all__ = [
    "DIRECTIONS",
    "J0_FIRST_ZERO",
    "ActivePad",
    "CriticalAmplitudes",
    "CriticalExcitation",
    "Excitation",
    "VoltageRampResult",
    "amplitude_for_factor",
    "amplitude_map",
    "critical_amplitudes",
    "critical_excitation",
    "dither_maps",
    "dithered_friction",
    "dithered_model",
    "excitation_study",
    "excited_system",
    "groan_persists",
    "simulate_excited",
    "static_friction_factor",
    "voltage_ramp",
]

#: Directions of the vibration: the active pad (normal) and the active carrier (tangential).
DIRECTIONS = ("out-of-plane", "in-plane")

#: First zero of the Bessel function J0: the in-plane factor |J0(beta)| falls monotonically
#: from 1 to 0 on [0, J0_FIRST_ZERO].
J0_FIRST_ZERO = 2.404825557695773

_SYMBOL = {"out-of-plane": "alpha", "in-plane": "beta"}


def _direction(direction: str) -> str:
    if direction not in DIRECTIONS:
        raise ParameterError(
            "direction", f"unknown {direction!r}; allowed: {', '.join(DIRECTIONS)}"
        )
    return direction


def _amplitudes(where: str, amplitude, direction: str) -> np.ndarray:
    a = np.asarray(amplitude, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ParameterError(where, "dither amplitudes must be finite")
    if np.any(a < 0):
        raise ParameterError(where, f"dither amplitudes must be >= 0, got {a.min():g}")
    if direction == "out-of-plane" and np.any(a > 1):
        raise ParameterError(
            where,
            f"the out-of-plane amplitude alpha lies in [0, 1] (Eq. 6.7), got {a.max():g}",
        )
    return a


# ---------------------------------------------------------------------------------------------
# the averaged static friction (Eq. 6.7, 6.13)


def static_friction_factor(amplitude, direction: str = "out-of-plane"):
    """Factor ``mu_s / mu_s0`` of the averaged model at a dither amplitude.

    Parameters
    ----------
    amplitude : float or array_like
        ``alpha`` [-] (out-of-plane, in [0, 1]) or ``beta`` [rad] (in-plane, >= 0).
    direction : {"out-of-plane", "in-plane"}

    Returns
    -------
    float or numpy.ndarray
        ``1 - alpha`` (Eq. 6.7) or ``|J0(beta)|`` (Eq. 6.13, modulus past the first zero).
    """
    direction = _direction(direction)
    a = _amplitudes("amplitude", amplitude, direction)
    out = 1.0 - a if direction == "out-of-plane" else np.abs(j0(a))
    return float(out) if out.ndim == 0 else out


def amplitude_for_factor(factor, direction: str = "out-of-plane"):
    """The smallest amplitude whose averaged factor ``mu_s / mu_s0`` is ``factor``.

    Inverse of :func:`static_friction_factor`: ``alpha = 1 - factor`` (Eq. 6.7); ``beta`` on
    ``[0, 2.405]`` with ``J0(beta) = factor`` (Eq. 6.13).

    Parameters
    ----------
    factor : float or array_like
        In [0, 1].
    direction : {"out-of-plane", "in-plane"}
    """
    direction = _direction(direction)
    f = np.asarray(factor, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0) or np.any(f > 1):
        raise ParameterError("factor", "the static friction factor lies in [0, 1]")
    if direction == "out-of-plane":
        out = 1.0 - f
    else:
        flat = [
            0.0
            if x >= 1.0
            else J0_FIRST_ZERO
            if x <= 0.0
            else brentq(lambda b, x=x: j0(b) - x, 0.0, J0_FIRST_ZERO, xtol=1e-14)
            for x in f.ravel()
        ]
        out = np.asarray(flat, dtype=float).reshape(f.shape)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class ActivePad:
    """A piezo actuator that vibrates the pad (out of plane) or the carrier (in plane).

    Parameters
    ----------
    direction : {"out-of-plane", "in-plane"}
        ``out-of-plane``: the active pad of 6.1 (Fig. 6.3 a, c), Eq. 6.7;
        ``in-plane``: the active carrier (Fig. 6.3 b), Eq. 6.13.
    gain : float
        Vibration amplitude per volt of the voltage amplitude ``U_p`` (Eq. 6.8) [1/V]:
        ``alpha = gain U_p`` or ``beta = gain U_p``. The thesis gives no such calibration;
        it is the user's (e.g. from a measured ``U_c1``).
    frequency : float
        Excitation frequency ``f_0`` [Hz] (20 kHz for the idealized rig's active pad, 8 kHz
        for its active carrier, 15.8 kHz on the real brake); the averaged model assumes it
        far above the stick-slip frequency, and only records it.
    """

    direction: str = "out-of-plane"
    gain: float = 1.0e-3
    frequency: float = 20.0e3

    def __post_init__(self) -> None:
        _direction(self.direction)
        for name in ("gain", "frequency"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                unit = "1/V" if name == "gain" else "Hz"
                raise ParameterError(f"dither.{name}", f"must be > 0 {unit}, got {v!r}")
            object.__setattr__(self, name, v)

    @property
    def symbol(self) -> str:
        """``alpha`` (out-of-plane) or ``beta`` (in-plane)."""
        return _SYMBOL[self.direction]

    def amplitude(self, voltage):
        """Vibration amplitude ``alpha`` or ``beta`` at voltage amplitude(s) ``U_p`` [V]."""
        u = np.asarray(voltage, dtype=float)
        if not np.all(np.isfinite(u)) or np.any(u < 0):
            raise ParameterError("voltage", "voltage amplitudes must be finite and >= 0 V")
        a = self.gain * u
        return float(a) if a.ndim == 0 else a

    def voltage(self, amplitude):
        """Voltage amplitude [V] giving the vibration amplitude(s) ``alpha`` or ``beta``."""
        a = np.asarray(amplitude, dtype=float) / self.gain
        return float(a) if a.ndim == 0 else a

    def factor(self, voltage):
        """``mu_s / mu_s0`` at voltage amplitude(s) ``U_p`` [V] (Eq. 6.7 or 6.13)."""
        return static_friction_factor(self.amplitude(voltage), self.direction)


def dithered_friction(law: FrictionLaw, factor: float) -> FrictionLaw:
    """The friction law with its static coefficient scaled: ``mu_s = factor mu_s0``.

    The kinetic coefficient stays (thesis 6.1: "the dynamic coefficient will not change until
    the tip separates from the surface"). A dithered ``mu_s`` below ``mu_d`` is the averaged
    model's prediction, not a swapped input, so the law's swap warning is not raised here.

    Parameters
    ----------
    law : FrictionLaw
        A law with a ``mu_static`` field (bristle, Coulomb, Stribeck, Prandtl-Tomlinson).
    factor : float
        In [0, 1].
    """
    factor = float(factor)
    if not (math.isfinite(factor) and 0.0 <= factor <= 1.0):
        raise ParameterError("factor", f"the static friction factor lies in [0, 1], got {factor}")
    if "mu_static" not in {f.name for f in dataclasses.fields(law)}:  # type: ignore[arg-type]
        raise ParameterError(
            "friction",
            f"the {law.name!r} law has no static coefficient mu_static to lower by dither; "
            "use bristle, coulomb, stribeck or tomlinson",
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SuspiciousParameterWarning)
        return dataclasses.replace(law, mu_static=factor * law.mu_static)


def dithered_model(
    model: BrakeModel, amplitude: float, direction: str = "out-of-plane"
) -> BrakeModel:
    """``model`` under the averaged dither of amplitude ``alpha`` or ``beta`` (Eq. 6.7, 6.13)."""
    factor = static_friction_factor(float(amplitude), direction)
    return model.replace(friction=dithered_friction(model.friction, factor))


# ---------------------------------------------------------------------------------------------
# maps


def _dither_coords(ds: xr.Dataset, amplitudes: np.ndarray, direction: str, mu_s0: float, pad):
    name = "dither_amplitude"
    ds = ds.assign_coords(
        {
            name: (
                name,
                amplitudes,
                {
                    "units": "1" if direction == "out-of-plane" else "rad",
                    "long_name": f"dither amplitude {_SYMBOL[direction]} ({direction})",
                },
            )
        }
    )
    factor = np.asarray(static_friction_factor(amplitudes, direction))
    ds["static_friction_factor"] = (
        name,
        factor,
        {"units": "1", "long_name": "mu_s / mu_s0 (Eq. 6.7 or 6.13)"},
    )
    ds["mu_static"] = (name, factor * mu_s0, {"units": "1", "long_name": "dithered mu_s"})
    if pad is not None:
        ds = ds.assign_coords(
            voltage=(name, pad.voltage(amplitudes), {"units": "V", "long_name": "voltage U_p"})
        )
        ds.attrs["dither.gain"] = pad.gain
        ds.attrs["dither.frequency"] = pad.frequency
    ds.attrs["dither.direction"] = direction
    ds.attrs["dither.mu_static_0"] = mu_s0
    return ds


def dither_maps(
    model: BrakeModel,
    grid,
    amplitudes: Sequence[float],
    *,
    direction: str = "out-of-plane",
    pad: ActivePad | None = None,
    options=None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> xr.Dataset:
    """Maps of creep groan over (speed, load) at several dither amplitudes.

    Parameters
    ----------
    model : BrakeModel
    grid : creepgroan.analysis.maps.MapGrid
    amplitudes : sequence of float
        ``alpha`` or ``beta`` values (0 is the brake without dither).
    direction : {"out-of-plane", "in-plane"}
        Taken from ``pad`` if one is given.
    pad : ActivePad, optional
        Adds the voltage of each amplitude as a coordinate.
    options : MapOptions, optional
    workers : int, optional
        Local processes per map (default: all cores).
    progress : callable, optional
        ``progress(done_maps, total_maps)``.

    Returns
    -------
    xarray.Dataset
        The variables of :func:`~creepgroan.creep_groan_map` with a leading dimension
        ``dither_amplitude``, plus ``static_friction_factor`` and ``mu_static`` over it.
    """
    from creepgroan.analysis.maps import creep_groan_map

    if pad is not None:
        direction = pad.direction
    direction = _direction(direction)
    amps = _amplitudes("amplitudes", amplitudes, direction).ravel()
    if amps.size == 0:
        raise ParameterError("amplitudes", "give at least one dither amplitude")
    parts = []
    for k, a in enumerate(amps):
        parts.append(
            creep_groan_map(
                dithered_model(model, float(a), direction), grid, options, workers=workers
            )
        )
        if progress is not None:
            progress(k + 1, amps.size)
    ds = xr.concat(parts, dim="dither_amplitude", combine_attrs="override")
    from creepgroan.simulation import model_attributes

    ds.attrs.update(model_attributes(model))
    return _dither_coords(ds, amps, direction, float(model.friction.mu_static), pad)


_AXES = ("speed", "pressure", "normal_force")
_UNITS = {"speed": "rad/s", "pressure": "bar", "normal_force": "N"}


def _axis_and_fixed(speed, pressure, normal_force):
    given = {
        k: v
        for k, v in (("speed", speed), ("pressure", pressure), ("normal_force", normal_force))
        if v is not None
    }
    if "pressure" in given and "normal_force" in given:
        raise ParameterError("load", "give pressure or normal_force, not both")
    if len(given) != 2 or "speed" not in given:
        raise ParameterError(
            "amplitude_map", "give the speed and one load (pressure or normal_force)"
        )
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in given.items()}
    multi = [k for k, v in arrays.items() if v.size > 1 or np.ndim(given[k]) > 0]
    if len(multi) != 1:
        raise ParameterError(
            "amplitude_map", "exactly one of speed and load is a sequence (the map's axis)"
        )
    axis = multi[0]
    fixed_kind = next(k for k in arrays if k != axis)
    return axis, arrays[axis], fixed_kind, float(arrays[fixed_kind][0])


def amplitude_map(
    model: BrakeModel,
    amplitudes: Sequence[float],
    *,
    speed=None,
    pressure=None,
    normal_force=None,
    direction: str = "out-of-plane",
    pad: ActivePad | None = None,
    options=None,
) -> xr.Dataset:
    """The map of creep groan over (dither amplitude, load) or (dither amplitude, speed).

    Give the speed and one load; exactly one of the two is a sequence (the second axis), the
    other a number (held). Each amplitude is one line of the map machinery
    (:func:`~creepgroan.creep_groan_map` on a one-line grid: eigenvalues at every cell, the
    stick-slip cycle searched around its boundary).

    Returns
    -------
    xarray.Dataset
        dims ``dither_amplitude`` x the axis: ``region``, ``max_real_eigenvalue``,
        ``stick_slip``, ``cycle_amplitude`` [rad] (peak-to-peak torsion), ``frequency``,
        ``stick_fraction``; over the axis the critical amplitudes read off the grid:
        ``amplitude_c23`` (steady sliding turns stable: linear interpolation of the largest
        real eigenvalue, II/III) and ``amplitude_c12`` (the cycle ceases: midway between the
        last amplitude with and the first without it, I/II); NaN where the grid shows none.
    """
    from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map

    if pad is not None:
        direction = pad.direction
    direction = _direction(direction)
    amps = _amplitudes("amplitudes", amplitudes, direction).ravel()
    if amps.size < 2 or np.any(np.diff(amps) <= 0):
        raise ParameterError("amplitudes", "give at least two increasing dither amplitudes")
    axis, values, fixed_kind, fixed = _axis_and_fixed(speed, pressure, normal_force)
    options = options or MapOptions()
    if axis == "speed":
        grid = MapGrid(tuple(values), (fixed,), fixed_kind)
    else:
        grid = MapGrid((fixed,), tuple(values), axis)
    rows = []
    for a in amps:
        ds = creep_groan_map(dithered_model(model, float(a), direction), grid, options, workers=1)
        rows.append(ds.isel({fixed_kind: 0}) if axis == "speed" else ds.isel(speed=0))
    keep = ["region", "max_real_eigenvalue", "stick_slip", "amplitude", "frequency"]
    keep += ["stick_fraction", "cycle_computed", "failure"]
    dim = "dither_amplitude"
    data = {k: (np.stack([r[k].values for r in rows]), dict(rows[0][k].attrs)) for k in keep}
    out = xr.Dataset(
        {
            ("cycle_amplitude" if k == "amplitude" else k): ((dim, axis), v, attrs)
            for k, (v, attrs) in data.items()
        },
        coords={
            axis: (
                axis,
                values,
                {"units": _UNITS[axis], "long_name": axis.replace("_", " ")},
            )
        },
    )
    region = out["region"].values
    maxre = out["max_real_eigenvalue"].values
    c23 = np.full(values.size, np.nan)
    c12 = np.full(values.size, np.nan)
    for j in range(values.size):
        g = maxre[:, j]
        for i in range(amps.size - 1):
            if g[i] > 0 >= g[i + 1]:
                c23[j] = amps[i] + (amps[i + 1] - amps[i]) * g[i] / (g[i] - g[i + 1])
                break
        cyc = np.isin(region[:, j], (2, 3))
        for i in range(amps.size - 1):
            if cyc[i] and not cyc[i + 1 :].any():
                c12[j] = 0.5 * (amps[i] + amps[i + 1])
                break
    unit = "1" if direction == "out-of-plane" else "rad"
    out["amplitude_c23"] = (
        axis,
        c23,
        {"units": unit, "long_name": "dither amplitude where steady sliding turns stable (II/III)"},
    )
    out["amplitude_c12"] = (
        axis,
        c12,
        {"units": unit, "long_name": "dither amplitude where the stick-slip cycle ceases (I/II)"},
    )
    from creepgroan.simulation import model_attributes

    out.attrs.update(model_attributes(model))
    out.attrs[f"held_{fixed_kind}"] = fixed
    out.attrs[f"held_{fixed_kind}_units"] = _UNITS[fixed_kind]
    out.attrs["regions"] = rows[0].attrs.get("regions", "")
    return _dither_coords(out, amps, direction, float(model.friction.mu_static), pad)


# ---------------------------------------------------------------------------------------------
# critical amplitudes of the averaged model


@dataclass(frozen=True)
class CriticalAmplitudes:
    """Where the averaged dither stops and restarts creep groan at one operating point.

    Attributes
    ----------
    direction : str
    speed : float
        [rad/s].
    normal_force : float
        [N].
    factor_c23, factor_c12 : float
        ``mu_s / mu_s0`` where steady sliding turns stable (II/III, Hopf) and where the
        stick-slip cycle from stick ceases (I/II); ``factor_c12 < factor_c23``. NaN where the
        brake does not groan without dither (no such boundary below ``mu_s0``).
    amplitude_c23, amplitude_c12 : float
        The same as ``alpha`` or ``beta`` (:func:`amplitude_for_factor`):
        ``amplitude_c12 > amplitude_c23``.
    """

    direction: str
    speed: float
    normal_force: float
    factor_c23: float
    factor_c12: float
    amplitude_c23: float
    amplitude_c12: float

    def voltages(self, pad: ActivePad) -> tuple[float, float]:
        """``(U_c1, U_c2)`` [V]: groan stops above ``U_c1`` on the way up, restarts below
        ``U_c2`` on the way down (Fig. 6.4); ``U_c1 > U_c2``."""
        return pad.voltage(self.amplitude_c12), pad.voltage(self.amplitude_c23)


def critical_amplitudes(
    model: BrakeModel,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    direction: str = "out-of-plane",
    settings=None,
    rel_tol: float = 1e-4,
) -> CriticalAmplitudes:
    """The critical dither amplitudes of the averaged model at one operating point.

    The II/III point by Brent's method on the largest real eigenvalue of steady sliding as a
    function of ``mu_s``; the I/II point by bisection on the existence of the stick-slip cycle
    from a stick start (:func:`~creepgroan.analysis.find_stick_slip_cycle`). Both are searched
    over ``mu_s`` in ``[mu_d, mu_s0]``: at ``mu_s = mu_d`` the law has no velocity weakening
    left.
    """
    from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
    from creepgroan.analysis.stability import stability

    direction = _direction(direction)
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    law = model.friction
    mu_s0 = float(getattr(law, "mu_static", math.nan))
    mu_d = float(getattr(law, "mu_dynamic", 0.0))
    if math.isnan(mu_s0):
        dithered_friction(law, 1.0)  # raises the located error
    w = float(model.operating.speed(0.0))
    force = float(model.normal_force_schedule()(0.0))

    def at(factor: float) -> BrakeModel:
        return model.replace(friction=dithered_friction(law, factor))

    def maxre(factor: float) -> float:
        return stability(at(factor)).max_real_eigenvalue

    def cycle(factor: float) -> bool:
        return find_stick_slip_cycle(at(factor), settings=settings).exists

    lo = min(max(mu_d / mu_s0, 0.0), 1.0) if mu_s0 > 0 else 0.0
    nan = math.nan
    f23 = f12 = nan
    if lo < 1.0:
        g_hi, g_lo = maxre(1.0), maxre(lo)
        if g_hi > 0 >= g_lo:
            f23 = float(brentq(maxre, lo, 1.0, xtol=rel_tol * 1e-3, rtol=1e-12))
        if cycle(1.0) and not cycle(lo):
            a, b = lo, 1.0  # no cycle at a, cycle at b
            while b - a > rel_tol * (1.0 - lo):
                mid = 0.5 * (a + b)
                if cycle(mid):
                    b = mid
                else:
                    a = mid
            f12 = 0.5 * (a + b)

    def amp(f: float) -> float:
        return nan if math.isnan(f) else float(amplitude_for_factor(f, direction))

    return CriticalAmplitudes(direction, w, force, f23, f12, amp(f23), amp(f12))


# ---------------------------------------------------------------------------------------------
# voltage ramps (Fig. 6.4, 6.8)


@dataclass(frozen=True)
class VoltageRampResult:
    """Outcome of :func:`voltage_ramp`.

    Attributes
    ----------
    pad : ActivePad
    u_max, ramp_time, hold, settle : float
        Voltage amplitude at the top [V]; time per leg, held at the top, and at 0 V before the
        ramp [s].
    speed : float
        [rad/s].
    normal_force : float
        [N].
    pressure : float or None
        [bar].
    steps : int
        Staircase intervals per leg.
    dataset : xarray.Dataset
        The simulation (``docs/dataset-schema.md``) plus ``voltage`` (applied, stepped),
        ``voltage_nominal``, ``mu_static``, ``torsion_equilibrium``,
        ``torsion_oscillation``, ``envelope``, ``groan_threshold``, ``groan``.
    transitions : tuple of creepgroan.analysis.ramps.Transition
        Starts and stops of groan; ``leg`` is ``settle``, ``up``, ``hold`` or ``down``;
        ``value`` is the applied voltage [V].
    u_c1 : float
        Groan stops on the way up [V] (last stop on the up leg); NaN if it did not.
    u_c2 : float
        Groan restarts on the way down [V] (first start on the down leg); NaN if it did not.
    predicted : CriticalAmplitudes or None
        The averaged model's boundaries at the operating point, without a ramp.
    settings : dict
    """

    pad: ActivePad
    u_max: float
    ramp_time: float
    hold: float
    settle: float
    speed: float
    normal_force: float
    pressure: float | None
    steps: int
    dataset: xr.Dataset = field(repr=False)
    transitions: tuple
    u_c1: float
    u_c2: float
    predicted: CriticalAmplitudes | None
    settings: dict = field(default_factory=dict)

    @property
    def hysteresis(self) -> float:
        """``U_c1 - U_c2`` [V]; > 0 confirms region II between them."""
        return self.u_c1 - self.u_c2

    def lines(self) -> list[str]:
        """What ``creepgroan countermeasure dither`` prints."""

        def fmt(x: float) -> str:
            return "not detected" if math.isnan(x) else f"{x:.4g} V"

        out = [
            f"U_c1: {fmt(self.u_c1)}  (groan stops on the way up, I/II boundary)",
            f"U_c2: {fmt(self.u_c2)}  (groan restarts on the way down, II/III boundary)",
        ]
        h = self.hysteresis
        out.append(f"hysteresis U_c1 - U_c2: {'n/a' if math.isnan(h) else f'{h:.4g} V'}")
        if self.predicted is not None:
            u1, u2 = self.predicted.voltages(self.pad)
            s = self.pad.symbol
            p = self.predicted
            out.append(
                f"averaged model without ramp: U_c1 = {fmt(u1)} ({s}_c12 = {p.amplitude_c12:.4g}),"
                f" U_c2 = {fmt(u2)} ({s}_c23 = {p.amplitude_c23:.4g})"
            )
        return out

    def to_dataset(self) -> xr.Dataset:
        """The ramp with its detection and the critical voltages, for NetCDF."""
        ds = self.dataset.copy()
        for key, value, what in (
            ("U_c1", self.u_c1, "voltage where groan stops on the way up (I/II)"),
            ("U_c2", self.u_c2, "voltage where groan restarts on the way down (II/III)"),
            ("hysteresis", self.hysteresis, "U_c1 - U_c2"),
        ):
            ds[key] = ((), float(value), {"units": "V", "long_name": what})
        if self.predicted is not None:
            u1, u2 = self.predicted.voltages(self.pad)
            ds["U_c1_averaged"] = ((), float(u1), {"units": "V", "long_name": "I/II, no ramp"})
            ds["U_c2_averaged"] = ((), float(u2), {"units": "V", "long_name": "II/III, no ramp"})
        ds["transition_time"] = (
            "transition",
            np.array([tr.time for tr in self.transitions], dtype=float),
            {"units": "s"},
        )
        ds["transition_voltage"] = (
            "transition",
            np.array([tr.value for tr in self.transitions], dtype=float),
            {"units": "V"},
        )
        ds["transition_kind"] = (
            "transition",
            np.array([f"{tr.kind} {tr.leg}" for tr in self.transitions], dtype=str),
        )
        ds.attrs.update(
            {
                "dither.direction": self.pad.direction,
                "dither.gain": self.pad.gain,
                "dither.frequency": self.pad.frequency,
                "ramp.u_max": self.u_max,
                "ramp.ramp_time": self.ramp_time,
                "ramp.hold": self.hold,
                "ramp.settle": self.settle,
                "ramp.steps": self.steps,
            }
        )
        ds.attrs.update({f"ramp.{k}": v for k, v in self.settings.items()})
        return ds

    def plot(self, **kwargs):
        """Fig. 6.4: see :func:`creepgroan.plot.countermeasures.plot_voltage_ramp`."""
        from creepgroan.plot.countermeasures import plot_voltage_ramp

        return plot_voltage_ramp(self, **kwargs)


def _leg(t: float, settle: float, ramp_time: float, hold: float) -> str:
    if t < settle:
        return "settle"
    if t < settle + ramp_time:
        return "up"
    if t < settle + ramp_time + hold:
        return "hold"
    return "down"


def _check_positive(name: str, value: float, unit: str, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        op = ">=" if allow_zero else ">"
        raise ParameterError(name, f"must be {op} 0 {unit}, got {value!r}")
    return v


def voltage_ramp(
    model: BrakeModel,
    pad: ActivePad,
    u_max: float,
    ramp_time: float = 30.0,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    hold: float = 0.0,
    settle: float = 0.5,
    steps: int = 200,
    initial: str = "stick",
    disturbance: float = 1e-3,
    seed: int = 0,
    threshold: float = 0.3,
    window: float | None = None,
    min_duration: float | None = None,
    sample_rate: float = 2000.0,
    rtol: float = 1e-8,
    predict: bool = True,
    progress: Callable[[float], None] | None = None,
) -> VoltageRampResult:
    """Ramp the actuator voltage up and back down; detect ``U_c1`` and ``U_c2`` (Fig. 6.4).

    ``U_p``: 0 for ``settle`` seconds (the run starts in the ``initial`` state, the thesis'
    measurement starts in a settled stick-slip cycle), up to ``u_max`` over ``ramp_time``,
    held ``hold``, back to 0 over ``ramp_time``. The static coefficient follows as a staircase
    of ``steps`` intervals per leg (module docstring); speed and load are held.

    Parameters
    ----------
    model : BrakeModel
        A smooth law with a static coefficient: bristle or Prandtl-Tomlinson.
    pad : ActivePad
        Direction and gain [1/V].
    u_max : float
        Top voltage amplitude [V]; out of plane ``gain u_max <= 1``.
    ramp_time : float
        Time per leg [s].
    speed, pressure, normal_force : float, optional
        The held operating point (rad/s; bar or N); default the model's at t = 0.
    hold, settle : float
        [s].
    steps : int
        Staircase intervals per leg, >= 10.
    initial : {"stick", "equilibrium", "rest"}
    disturbance : float
        Relative RMS of the load ripple of :mod:`creepgroan.analysis.ramps` (it lets the
        groan restart near the II/III point instead of after a long delayed loss of
        stability); 0 for none.
    seed : int
    threshold, window, min_duration :
        Groan detection (:func:`creepgroan.analysis.ramps.detect_groan`).
    sample_rate : float
        [Hz].
    rtol : float
    predict : bool
        Also compute the averaged model's boundaries without a ramp
        (:func:`critical_amplitudes`).
    progress : callable, optional
        Called with the fraction done.

    Returns
    -------
    VoltageRampResult
    """
    from creepgroan.analysis.ramps import (
        MIN_DURATION_WINDOWS,
        WINDOW_PERIODS,
        Transition,
        _disturbed,
        _window_samples,
        detect_groan,
        stick_slip_reference,
        torsion_equilibrium,
        transitions,
    )
    from creepgroan.simulation import _dataset, initial_state
    from creepgroan.solvers.smooth import CompiledSystem, integrate, raise_failure

    if not isinstance(pad, ActivePad):
        raise ParameterError("pad", "give an ActivePad (direction, gain)")
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"voltage ramps integrate a smooth law; {model.friction.name!r} is set-valued "
            "(use --set model.friction=bristle, or the averaged maps)",
        )
    dithered_friction(model.friction, 1.0)  # a law with mu_static, else a located error
    u_max = _check_positive("u_max", u_max, "V")
    _amplitudes("u_max", pad.amplitude(u_max), pad.direction)
    ramp_time = _check_positive("ramp_time", ramp_time, "s")
    hold = _check_positive("hold", hold, "s", allow_zero=True)
    settle = _check_positive("settle", settle, "s", allow_zero=True)
    if int(steps) != steps or steps < 10:
        raise ParameterError("steps", f"must be an integer >= 10, got {steps!r}")
    steps = int(steps)
    if not (math.isfinite(disturbance) and 0.0 <= disturbance < 0.1):
        raise ParameterError("disturbance", f"must lie in [0, 0.1), got {disturbance!r}")
    sample_rate = _check_positive("sample_rate", sample_rate, "Hz")
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    op = model.operating
    w = float(op.speed(0.0))
    if w <= 0:
        raise ParameterError("speed", f"the ramp needs a motor speed > 0 rad/s, got {w}")
    model = model.at(speed=w, **(
        {"pressure": float(op.pressure(0.0))}
        if op.pressure is not None
        else {"normal_force": float(op.normal_force(0.0))}
    ))  # fmt: skip
    shaft = model.structure.shaft
    omega0 = math.sqrt(shaft.stiffness / shaft.inertia)
    if window is None:
        window = WINDOW_PERIODS * 2.0 * math.pi / omega0
    _window_samples(window, sample_rate)
    if min_duration is None:
        min_duration = MIN_DURATION_WINDOWS * window
    duration = settle + 2.0 * ramp_time + hold
    if duration * sample_rate > 5e7:
        raise ParameterError("sample_rate", "more than 5e7 samples; lower the sample rate")

    # Staircase intervals: [edges[k], edges[k+1]) at voltage levels[k].
    nominal = _nominal_voltage(settle, ramp_time, hold, u_max)
    edges, levels = _staircase(settle, ramp_time, hold, u_max, steps)

    force_nominal = model.normal_force_schedule()
    force = _disturbed(force_nominal, duration, float(disturbance), int(seed))
    mech, law0 = model.structure.mechanics(), model.friction
    base = CompiledSystem.from_parts(mech, law0, op.speed, force)
    sf0, si = base.packed
    from creepgroan.solvers import _system

    op_params = int(si[_system.OFF_P])
    n_params = law0.kernel_params().size

    y = initial_state(base, initial).state
    times = np.arange(int(np.floor(duration * sample_rate + 1e-9)) + 1) / sample_rate
    n_t = times.size
    states = np.empty((n_t, base.n_states))
    applied = np.empty(n_t)
    mu_applied = np.empty(n_t)
    friction_out = np.empty(n_t)
    rates_out = np.empty((n_t, base.n_states))
    eq = np.empty(n_t)
    ref = np.empty(n_t)
    scratch = [np.empty(n_t) for _ in range(3)]
    n_nominal = force_nominal(times)
    k = 0
    first = 0.0
    system = None
    u_prev = math.nan
    for j in range(levels.size):
        a, b = float(edges[j]), float(edges[j + 1])
        u = float(levels[j])
        if u != u_prev:
            law = dithered_friction(law0, float(pad.factor(u)))
            sf = sf0.copy()
            sf[op_params : op_params + n_params] = law.kernel_params()
            system = CompiledSystem(mech, law, op.speed, force, (sf, si))
            dm = model.replace(friction=law)
            u_prev = u
        last = j == levels.size - 1
        stop = n_t if last else int(np.searchsorted(times, b, side="left"))
        seg = integrate(system, y, a, b, times[k:stop], rtol=rtol, first_step=first)
        if seg.status != 0:
            raise_failure(seg, system)
        sl = slice(k, stop)
        states[sl] = seg.samples[: seg.n_samples]
        _system.outputs(
            times[sl], np.ascontiguousarray(states[sl]), *system.packed,
            friction_out[sl], scratch[0][sl], scratch[1][sl], scratch[2][sl], rates_out[sl],
        )  # fmt: skip
        applied[sl] = u
        mu_applied[sl] = system.law.mu_static
        eq[sl] = torsion_equilibrium(dm, w, n_nominal[sl])
        ref[sl] = stick_slip_reference(dm, w, n_nominal[sl])
        k = stop
        y = seg.y_end
        first = seg.stats["last_step"]
        if progress is not None:
            progress(b / duration)
    ds = _dataset(model, base, times, states, None, None, 0.01)
    # The friction force (and the pad acceleration it drives) of each interval's own law;
    # the sliding velocity, hence the stick flag, does not depend on the law.
    ds["friction_force"].values[:] = friction_out
    if "pad_acceleration" in ds and mech.pad_row is not None:
        m = mech.n_positions
        ds["pad_acceleration"].values[:] = rates_out[:, m : 2 * m] @ mech.pad_row
    from creepgroan.io.model_file import dump_model

    ds.attrs["model_toml"] = dump_model(model)
    oscillation = ds["torsion_angle"].values - eq
    groan, envelope = detect_groan(
        oscillation, ds["stick"].values, ref, sample_rate, window, threshold, min_duration
    )
    events = [
        Transition(
            tt, kind, _leg(tt, settle, ramp_time, hold), float(np.interp(tt, times, applied))
        )
        for tt, kind in transitions(times, groan)
    ]
    stops_up = [e for e in events if e.kind == "stop" and e.leg == "up"]
    starts_down = [e for e in events if e.kind == "start" and e.leg == "down"]
    u_c1 = stops_up[-1].value if stops_up else math.nan
    u_c2 = starts_down[0].value if starts_down else math.nan
    ds["voltage"] = ("time", applied, {"units": "V", "long_name": "applied voltage amplitude U_p"})
    ds["voltage_nominal"] = (
        "time",
        nominal(times),
        {"units": "V", "long_name": "nominal (continuous) voltage ramp"},
    )
    ds["mu_static"] = ("time", mu_applied, {"units": "1", "long_name": "dithered mu_s"})
    ds["torsion_equilibrium"] = ("time", eq, {"units": "rad", "long_name": "dtheta_eq"})
    ds["torsion_oscillation"] = (
        "time",
        oscillation,
        {"units": "rad", "long_name": "torsion oscillation dtheta - dtheta_eq"},
    )
    ds["envelope"] = (
        "time",
        envelope,
        {"units": "rad", "long_name": "peak-to-peak over the detection window", "window": window},
    )
    ds["groan_threshold"] = ("time", threshold * ref, {"units": "rad"})
    ds["groan"] = ("time", groan.astype(bool), {"long_name": "creep groan detected"})
    predicted = None
    if predict:
        predicted = critical_amplitudes(model, direction=pad.direction)
    pressure_bar = float(op.pressure(0.0)) if op.pressure is not None else None
    return VoltageRampResult(
        pad=pad,
        u_max=u_max,
        ramp_time=ramp_time,
        hold=hold,
        settle=settle,
        speed=w,
        normal_force=float(force_nominal(0.0)),
        pressure=pressure_bar,
        steps=steps,
        dataset=ds,
        transitions=tuple(events),
        u_c1=float(u_c1),
        u_c2=float(u_c2),
        predicted=predicted,
        settings={
            "initial": initial,
            "disturbance": float(disturbance),
            "seed": int(seed),
            "threshold": float(threshold),
            "window": float(window),
            "min_duration": float(min_duration),
            "sample_rate": float(sample_rate),
            "rtol": float(rtol),
        },
    )


def _nominal_voltage(settle: float, ramp_time: float, hold: float, u_max: float) -> Schedule:
    """``0`` for ``settle``, up to ``u_max`` over ``ramp_time``, ``hold``, down to 0 [V]."""
    knots = [(0.0, 0.0)]
    if settle > 0:
        knots.append((settle, 0.0))
    knots.append((settle + ramp_time, u_max))
    if hold > 0:
        knots.append((settle + ramp_time + hold, u_max))
    knots.append((settle + 2 * ramp_time + hold, 0.0))
    t, u = zip(*knots, strict=True)
    return Schedule(t, u)


def _staircase(settle: float, ramp_time: float, hold: float, u_max: float, steps: int):
    """Interval edges [s] and voltage levels [V] of the stepped ramp (mid-interval values).

    The settle and hold phases are cut into intervals of at most 1 s (a step budget per
    integrator call that does not grow with the run).
    """
    edges = [0.0]
    levels: list[float] = []

    def flat(t0: float, length: float, u: float) -> None:
        n = max(1, math.ceil(length / 1.0))
        for i in range(1, n + 1):
            edges.append(t0 + length * i / n)
            levels.append(u)

    if settle > 0:
        flat(0.0, settle, 0.0)
    t_up = settle
    du = 1.0 / steps
    for i in range(steps):
        edges.append(t_up + ramp_time * (i + 1) / steps if i < steps - 1 else t_up + ramp_time)
        levels.append(u_max * (i + 0.5) * du)
    if hold > 0:
        flat(t_up + ramp_time, hold, u_max)
    t_down = settle + ramp_time + hold
    for i in range(steps):
        end = t_down + ramp_time
        edges.append(t_down + ramp_time * (i + 1) / steps if i < steps - 1 else end)
        levels.append(u_max * (1.0 - (i + 0.5) * du))
    return np.asarray(edges), np.asarray(levels)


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
        """``[a_n, f_n, b_t, f_t]``: the excitation block of ``solvers._system.pack``."""
        if self.direction == "out-of-plane":
            return np.array([self.amplitude, self.frequency, 0.0, 0.0])
        return np.array([0.0, 0.0, self.amplitude, self.frequency])


def excited_system(model: BrakeModel, excitation: Excitation | None):
    """The compiled system of ``model`` at its operating point with ``excitation`` switched on."""
    from creepgroan.simulation import compile_model
    from creepgroan.solvers import _system
    from creepgroan.solvers.smooth import CompiledSystem

    base = compile_model(model)
    if excitation is None:
        return base
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"the time-domain excitation needs a smooth law; {model.friction.name!r} is "
            "set-valued (use --set model.friction=bristle)",
        )
    mech, law = base.mechanics, base.law
    st, sv = base.speed.arrays()
    ft, fv = base.normal_force.arrays()
    packed = _system.pack(
        np.asarray(mech.state_matrix, dtype=float),
        np.asarray(mech.force_input, dtype=float),
        np.asarray(mech.acceleration_input, dtype=float),
        np.asarray(mech.velocity_output, dtype=float),
        float(mech.radius),
        int(law.kernel_id),
        np.asarray(law.kernel_params(), dtype=float),
        st,
        sv,
        ft,
        fv,
        excitation=excitation.kernel_block(),
    )
    return CompiledSystem(mech, law, base.speed, base.normal_force, packed)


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
    from creepgroan.simulation import _dataset, _run_smooth, initial_state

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
    states = _run_smooth(system, y0, times, duration, rtol, atol, None)
    ds = _dataset(model, system, times, states, None, None, stick_tolerance)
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
    from creepgroan.analysis.ramps import stick_slip_reference
    from creepgroan.simulation import _run_smooth, initial_state

    if not 0 < observe < duration:
        raise ParameterError("observe", f"needs 0 < observe < duration, got {observe!r}")
    system = excited_system(model, excitation)
    y0 = initial_state(system, "stick").state
    shaft = model.structure.shaft
    rate = 40.0 * math.sqrt(shaft.stiffness / shaft.inertia) / (2 * math.pi)
    times = np.arange(duration - observe, duration, 1.0 / rate)
    states = _run_smooth(system, y0, times, duration, rtol, None, None)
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
    progress: Callable[[int, int], None] | None = None,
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
    from creepgroan.simulation import model_attributes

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
