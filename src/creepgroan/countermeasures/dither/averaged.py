"""The averaged dither model (thesis 6.1, Eq. 6.1-6.13): the lowered static friction of the
active pad and carrier, maps over the amplitude, the critical amplitudes.

See :mod:`creepgroan.countermeasures.dither` for the model and its limits.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import brentq
from scipy.special import j0

from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.analysis.stability import stability
from creepgroan.errors import ParameterError, SuspiciousParameterWarning
from creepgroan.friction import FrictionLaw
from creepgroan.models import BrakeModel
from creepgroan.progress import Progress
from creepgroan.simulation import model_attributes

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
    progress: Progress | None = None,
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


def dither_maps_summary(ds: xr.Dataset, pad: ActivePad) -> str:
    """One line per amplitude of :func:`dither_maps`: the cells of each region."""
    out = []
    for a in ds["dither_amplitude"].values:
        sel = ds.sel(dither_amplitude=a)
        counts = {k: int((sel.region.values == k).sum()) for k in (1, 2, 3, 4)}
        out.append(
            f"{pad.symbol} = {a:.4g} ({pad.voltage(a):.4g} V): "
            f"I {counts[1]}, II {counts[2]}, III {counts[3]}, 4 {counts[4]} cells"
        )
    return "\n".join(out)


def amplitude_map_summary(ds: xr.Dataset, pad: ActivePad) -> str:
    """One line per point of :func:`amplitude_map`'s axis: the critical amplitudes, voltages."""
    axis = next(a for a in _AXES if a in ds.dims)
    out = []
    for v, a12, a23 in zip(
        ds[axis].values, ds["amplitude_c12"].values, ds["amplitude_c23"].values, strict=True
    ):
        out.append(
            f"{axis} {v:.4g}: {pad.symbol}_c12 = {a12:.4g} (U_c1 {pad.voltage(a12):.4g} V), "
            f"{pad.symbol}_c23 = {a23:.4g} (U_c2 {pad.voltage(a23):.4g} V)"
        )
    return "\n".join(out)
