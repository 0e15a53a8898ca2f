"""A raw file's channels into the canonical measurement: the channel map, units, checks.

:func:`to_measurement` applies a channel map (:mod:`creepgroan.io.channels`) to the channels
of a file as :func:`creepgroan.io.measurements.read_raw` read them: the canonical names and
units of :data:`creepgroan.io.channels.CANONICAL`, units converted with pint
(:func:`convert_values`), the time axis found and checked (strictly increasing, uniformly
sampled), every sample finite. :func:`require_channels` and :func:`sample_rate` serve the
analyses that read the result. The formats themselves: :mod:`creepgroan.io.measurements`.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io.channels import (
    CANONICAL,
    STRAIN,
    TIME_NAMES,
    ChannelMap,
    ChannelSpec,
    dumps_channel_map,
)
from creepgroan.io.units import convert

if TYPE_CHECKING:
    from creepgroan.io.measurements import RawChannel, RawFile

__all__ = [
    "UNIFORM_TOLERANCE",
    "UnscaledDataWarning",
    "convert_values",
    "require_channels",
    "sample_rate",
    "to_measurement",
]

#: Largest deviation of one time step from the mean step, as a fraction of it.
UNIFORM_TOLERANCE = 0.01


class UnscaledDataWarning(UserWarning):
    """A TDMS channel holds raw, unscaled data (ADC counts), not engineering units."""


#: Spellings of revolutions per minute on motor-speed channels (pint reads ``1/min`` as rad/min).
_REVOLUTIONS_PER_MINUTE = ("1/min", "U/min", "r/min", "rev/min", "min^-1")


def _is_dimensionless(unit: str) -> bool:
    return unit.strip() in ("", "1", "-", "dimensionless")


def convert_values(values, unit: str | None, target: str, where: str, what: str = "") -> np.ndarray:
    """Convert samples from ``unit`` to ``target``.

    Parameters
    ----------
    values : array_like
        Samples in ``unit``.
    unit : str or None
        A pint unit expression (``"mrad"``, ``"MPa"``, ``"rpm"``; ``""``/``"1"`` dimensionless;
        ``"g"`` on an acceleration is the standard gravity).
    target : str
        The canonical unit (``""`` for dimensionless).
    where : str
        For messages (``"rig.csv: Pressure"``).
    what : str, optional
        What the quantity is, for messages.

    Returns
    -------
    numpy.ndarray
        The samples in ``target`` (multiplicative conversion through
        :func:`creepgroan.io.units.convert`).

    Raises
    ------
    ParameterError
        No unit, an unknown unit, or one that does not convert to ``target``.
    """

    suffix = f" ({what})" if what else ""
    x = np.asarray(values, dtype=float)
    shown_target = target if target else "a dimensionless number"
    if unit is None:
        raise ParameterError(
            where, f"has no unit; expected one convertible to {shown_target}{suffix}"
        )
    u = unit.strip()
    if u in ("g", "G") and target == "m/s^2":
        u = "g_n"  # standard gravity, not the gram
    if u in _REVOLUTIONS_PER_MINUTE and target == "rad/s":
        u = "rpm"  # a motor speed "1/min" is revolutions per minute, not radians
    if _is_dimensionless(u):
        if _is_dimensionless(target) or target == "rad":
            return x
        raise ParameterError(
            where, f"is dimensionless; expected a unit convertible to {shown_target}{suffix}"
        )
    try:
        factor = convert(f"1 ({u})", target, where, what)
    except ParameterError:
        raise ParameterError(
            where, f'unit "{unit}" does not convert to {shown_target}{suffix}'
        ) from None
    return x * factor


def _time_axis(raw: RawFile, cmap: ChannelMap, selected: dict[str, RawChannel]):
    """The time axis [s] and the name of the file's time channel (or None)."""
    where = raw.path
    spec = cmap.time
    if spec.sample_rate is not None:
        lengths = {c.values.size for c in selected.values()}
        n = lengths.pop() if len(lengths) == 1 else None
        if n is None:
            raise ParameterError(where, "the channels have different lengths")
        return spec.start + np.arange(n) / spec.sample_rate, None
    channel = None
    if spec.channel is not None:
        channel = raw.find(spec.channel)
        if channel is None:
            raise ParameterError(
                f"{cmap.source}: time.channel",
                f"no channel {spec.channel!r} in {where}; channels: {_listing(raw)}",
            )
    else:
        for name in TIME_NAMES:
            channel = raw.find(name)
            if channel is not None:
                break
    if channel is not None:
        unit = spec.unit or channel.unit or "s"
        t = convert_values(channel.values, unit, "s", f"{where}: {channel.name}", "a time")
        return t, channel.name
    if raw.format in ("hdf5", "mat") and "sample_rate" in raw.attrs:
        fs = raw.attrs["sample_rate"]
        if not (math.isfinite(fs) and fs > 0):
            raise ParameterError(where, f"root attribute sample_rate must be > 0 Hz, got {fs!r}")
        lengths = {c.values.size for c in selected.values()}
        if len(lengths) != 1:
            raise ParameterError(where, "the channels have different lengths")
        return raw.attrs.get("start_time", 0.0) + np.arange(lengths.pop()) / fs, None
    bases = [(c.name, c.time, c.time_unit) for c in selected.values()]
    if bases and all(b[1] is not None for b in bases):
        name0, t0, u0 = bases[0]
        t = convert_values(t0, u0, "s", f"{where}: {name0}", "a time")
        for name, tk, uk in bases[1:]:
            tk = convert_values(tk, uk, "s", f"{where}: {name}", "a time")
            if tk.shape != t.shape or not np.allclose(tk, t, rtol=0, atol=1e-9 * max(1, t[-1])):
                raise ParameterError(
                    where,
                    f"channels {name0!r} and {name!r} have different time bases; "
                    "resample them to one time axis",
                )
        return t, None
    raise ParameterError(
        where,
        "no time axis: no time channel (time/Time/t) and no time base in the file; "
        "give [time] channel = ... or sample_rate = ... in the channel map",
    )


def _listing(raw: RawFile, limit: int = 12) -> str:
    names = list(raw.channels)
    text = ", ".join(repr(n) for n in names[:limit])
    return text + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def _check_time(where: str, t: np.ndarray) -> float:
    if t.size < 2:
        raise ParameterError(where, f"needs at least 2 samples, got {t.size}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ParameterError(where, f"time is not finite at sample {bad[0]}")
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise ParameterError(
            where,
            f"time is not strictly increasing: sample {i} at {t[i]:.9g} s follows {t[i - 1]:.9g} s",
        )
    step = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(dt - step)
    worst = int(np.argmax(dev))
    if dev[worst] > UNIFORM_TOLERANCE * step:
        raise ParameterError(
            where,
            f"time is not uniformly sampled: step {dt[worst]:.6g} s at sample {worst + 1}, "
            f"mean step {step:.6g} s (samples dropped?); the signal tools need a uniform rate",
        )
    return 1.0 / step


def _check_finite(where: str, values: np.ndarray, t: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        kind = "NaN" if np.isnan(values[i]) else "inf"
        raise ParameterError(
            where,
            f"{bad.size} sample(s) not finite, first {kind} at sample {i} (t = {t[i]:.6g} s); "
            "cut the record or fill the gap before analysing it",
        )


def to_measurement(raw: RawFile, channels: ChannelMap | None = None) -> xr.Dataset:
    """Apply a channel map to a raw file: canonical names, units converted, checks done.

    Parameters
    ----------
    raw : RawFile
        From :func:`read_raw`.
    channels : ChannelMap, optional
        Default :meth:`ChannelMap.default` (canonical names taken as they are).

    Returns
    -------
    xarray.Dataset
        Dim ``time`` [s]; one variable per mapped quantity in its canonical unit (a
        ``torsion_strain`` becomes ``torsion_angle``), with ``units``, ``long_name``,
        ``file_channel``, ``file_units``. Attributes ``source``, ``format``, ``sample_rate``
        [Hz], ``channel_map`` (TOML text).

    Warns
    -----
    UnscaledDataWarning
        A mapped TDMS channel holds raw integer counts and the map gives no calibration.
    """
    cmap = channels if channels is not None else ChannelMap.default()
    where = raw.path
    selected: dict[str, tuple[ChannelSpec, RawChannel]] = {}
    for name, spec in cmap.channels.items():
        ch = raw.find(spec.channel)
        if ch is None:
            if cmap.identity:
                continue
            raise ParameterError(
                f"{where}: {spec.channel}",
                f"no such channel (mapped to {name} by {cmap.source}); "
                f"channels in the file: {_listing(raw)}",
            )
        selected[name] = (spec, ch)
    if not selected:
        raise ParameterError(
            where,
            f"no channel with a canonical name ({', '.join(n for n in CANONICAL if n != STRAIN)});"
            f" channels in the file: {_listing(raw)}; give a channel map (--channels MAP.toml)",
        )
    t, time_name = _time_axis(raw, cmap, {k: ch for k, (_, ch) in selected.items()})
    for name, (_, ch) in selected.items():
        if ch.name == time_name:
            raise ParameterError(f"{where}: {ch.name}", f"is the time axis and cannot be {name}")
    fs = _check_time(f"{where}: time", t)
    data_vars = {}
    for name, (spec, ch) in selected.items():
        chwhere = f"{where}: {ch.name}"
        if ch.values.size != t.size:
            raise ParameterError(chwhere, f"has {ch.values.size} samples, the time axis {t.size}")
        if ch.unscaled and not spec.calibrated:
            warnings.warn(
                f"{where}: {ch.name}: RAW UNSCALED DATA (integer ADC counts, no NI scaling in "
                f"the file): the values are NOT in {spec.unit or ch.unit or 'engineering units'}"
                "; give scale/offset for this channel in the channel map",
                UnscaledDataWarning,
                stacklevel=3,
            )
        values = ch.values * spec.scale + spec.offset
        _check_finite(chwhere, values, t)
        unit = spec.unit if spec.unit is not None else ch.unit
        info = CANONICAL[name]
        converted = convert_values(values, unit, info.unit, chwhere, info.long_name)
        attrs = {
            "units": info.unit if info.unit else "1",
            "long_name": info.long_name,
            "file_channel": ch.name,
            "file_units": unit if unit is not None else "",
        }
        if name == STRAIN:
            angle = CANONICAL["torsion_angle"]
            attrs.update(
                {
                    "units": angle.unit,
                    "long_name": f"{angle.long_name} (strain gauge x {spec.factor:g} rad)",
                    "strain_factor": float(spec.factor),
                    "strain_factor_units": "rad",
                }
            )
            data_vars["torsion_angle"] = ("time", converted * spec.factor, attrs)
        else:
            data_vars[name] = ("time", converted, attrs)
    ds = xr.Dataset(
        data_vars,
        coords={"time": ("time", t, {"units": "s", "long_name": "time"})},
        attrs={
            "source": raw.path,
            "format": raw.format,
            "sample_rate": float(fs),
            "channel_map": dumps_channel_map(cmap),
            "creepgroan_kind": "measurement",
        },
    )
    return ds


def require_channels(ds: xr.Dataset, names, purpose: str = "") -> None:
    """Raise a one-line :class:`ParameterError` unless every quantity in ``names`` is in ``ds``.

    ``names`` may hold alternatives as tuples: ``("torsion_angle", ("speed", "pressure"))``.
    """
    source = str(ds.attrs.get("source", "measurement"))
    present = [str(v) for v in ds.data_vars]
    for entry in names:
        options = (entry,) if isinstance(entry, str) else tuple(entry)
        if not any(o in ds for o in options):
            need = " or ".join(options)
            why = f" (needed {purpose})" if purpose else ""
            raise ParameterError(
                source,
                f"no {need} channel{why}; the record has: {', '.join(present) or 'nothing'}"
                " (map file channels with --channels MAP.toml)",
            )


def sample_rate(ds: xr.Dataset) -> float:
    """Sample rate of a Dataset on ``time`` [Hz] (from its time axis)."""
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size < 2 or not t[-1] > t[0]:
        rate = ds.attrs.get("sample_rate")
        if rate is None:
            raise ParameterError("time", "needs at least two samples")
        return float(rate)
    return (t.size - 1) / (t[-1] - t[0])
