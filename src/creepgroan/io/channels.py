"""The channel map: which channel of a rig file is which measured quantity.

A measurement file names its channels as the test rig's data acquisition did (``"SG shaft"``,
``"Rig/Pad acc"``, ``"p_brake"``); creepgroan works with canonical names and units
(:data:`CANONICAL`, the names of ``docs/dataset-schema.md``). A small TOML file says which file
channel is which canonical quantity, and may supply or override its unit::

    # channels.toml
    [channels]
    torsion_strain = { channel = "SG shaft", factor = 60.0 }   # strain -> angle [rad per m/m]
    pad_acceleration = "Pad acc"                                 # unit from the file
    pressure = { channel = "p_brake", unit = "MPa" }            # unit given here
    speed = { channel = "n_motor", unit = "rpm" }
    hammer_force = { channel = "Hammer", unit = "N", scale = 2.25e-3 }   # raw counts -> N

    [time]                      # optional
    channel = "Zeit"            # the time channel (default: a channel named time/Time/t)
    # sample_rate = 20000       # or a sample rate [Hz] when the file has no time base

An entry is either the file channel's name or a table with ``channel`` (required), ``unit``
(a pint unit expression; overrides the file's unit), ``scale`` and ``offset`` (a linear
calibration ``value = scale * raw + offset`` in ``unit``, for raw ADC counts) and, for
``torsion_strain`` only, ``factor``: the strain-to-angle factor [rad per unit strain, i.e. per
m/m]. The torsion angle is ``torsion_angle = factor * strain``; for a strain gauge rosette at
45 deg on a shaft of length ``L`` and radius ``r_s`` the surface shear strain is
``gamma = r_s dtheta / L`` and each gauge reads ``gamma / 2``, so ``factor = 2 L / r_s``.

A channel name matches a file channel exactly or, for grouped files (TDMS ``group/channel``,
HDF5 ``group/dataset``), by its last path component when that is unique in the file.

Without a channel map, every file channel whose name is a canonical name is taken as that
quantity (:meth:`ChannelMap.identity`), so a CSV written as
``time [s],torsion_angle [rad],torsion_rate [rad/s],pad_acceleration [m/s^2],pressure [bar],
speed [rad/s]`` needs none.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from creepgroan.errors import ParameterError
from creepgroan.io.units import unit_registry

__all__ = [
    "CANONICAL",
    "STRAIN",
    "Canonical",
    "ChannelMap",
    "ChannelSpec",
    "TimeSpec",
    "dumps_channel_map",
    "load_channel_map",
    "loads_channel_map",
]


@dataclass(frozen=True)
class Canonical:
    """A canonical measured quantity.

    Attributes
    ----------
    unit : str
        Its unit in creepgroan (pint expression; ``""`` for dimensionless).
    long_name : str
        What it is.
    """

    unit: str
    long_name: str


#: Canonical channel name -> unit and meaning (``docs/dataset-schema.md``,
#: ``docs/measurements.md``).
CANONICAL: dict[str, Canonical] = {
    "torsion_angle": Canonical("rad", "shaft torsion angle dtheta = Omega0 t - theta"),
    "torsion_strain": Canonical("", "shaft torsion strain (strain gauge); angle = factor * strain"),
    "torsion_rate": Canonical("rad/s", "shaft torsion rate d(dtheta)/dt"),
    "pad_displacement": Canonical("m", "pad displacement"),
    "pad_velocity": Canonical("m/s", "pad velocity"),
    "pad_acceleration": Canonical("m/s^2", "pad acceleration"),
    "suspension_acceleration": Canonical("m/s^2", "suspension (knuckle) acceleration"),
    "hammer_force": Canonical("N", "impact hammer force"),
    "friction_force": Canonical("N", "friction force F_R"),
    "normal_force": Canonical("N", "normal force N"),
    "pressure": Canonical("bar", "brake pressure"),
    "speed": Canonical("rad/s", "motor speed Omega0"),
}

#: The strain channel, turned into ``torsion_angle`` by its factor.
STRAIN = "torsion_strain"

#: Names a time channel may have when the channel map does not name one.
TIME_NAMES = ("time", "Time", "TIME", "t")

_ENTRY_KEYS = ("channel", "unit", "factor", "scale", "offset")
_TIME_KEYS = ("channel", "unit", "sample_rate", "start")


@dataclass(frozen=True)
class ChannelSpec:
    """Where one canonical quantity is in the file.

    Parameters
    ----------
    channel : str
        The file channel's name.
    unit : str or None
        Its unit, overriding the file's (None: take the file's).
    factor : float or None
        Strain-to-angle factor [rad per unit strain]; ``torsion_strain`` only.
    scale, offset : float
        Linear calibration of raw values: ``value = scale * raw + offset`` [unit].
    """

    channel: str
    unit: str | None = None
    factor: float | None = None
    scale: float = 1.0
    offset: float = 0.0

    @property
    def calibrated(self) -> bool:
        """Whether the map gives a calibration (so raw counts are expected)."""
        return self.scale != 1.0 or self.offset != 0.0


@dataclass(frozen=True)
class TimeSpec:
    """Where the time axis comes from.

    Parameters
    ----------
    channel : str or None
        A time channel of the file.
    unit : str or None
        Its unit, overriding the file's.
    sample_rate : float or None
        A sample rate [Hz] for files without a time base (then ``start`` [s] is the first time).
    start : float
        Time of the first sample with ``sample_rate`` [s].
    """

    channel: str | None = None
    unit: str | None = None
    sample_rate: float | None = None
    start: float = 0.0


@dataclass(frozen=True)
class ChannelMap:
    """Canonical name -> :class:`ChannelSpec`, plus the time axis.

    Parameters
    ----------
    channels : dict of str to ChannelSpec
        The mapped quantities (keys from :data:`CANONICAL`).
    time : TimeSpec
        The time axis (default: a channel named time/Time/t, else the file's own time base).
    source : str
        Where the map came from (for messages).
    identity : bool
        True for the default map (canonical names taken as they are, unmapped channels ignored).
    """

    channels: dict[str, ChannelSpec] = field(default_factory=dict)
    time: TimeSpec = field(default_factory=TimeSpec)
    source: str = "channel map"
    identity: bool = False

    @classmethod
    def default(cls) -> ChannelMap:
        """The map used when none is given: every canonical name maps to itself."""
        return cls(
            {name: ChannelSpec(name) for name in CANONICAL if name != STRAIN},
            TimeSpec(),
            "default channel map",
            identity=True,
        )

    def __post_init__(self) -> None:
        if "torsion_angle" in self.channels and STRAIN in self.channels and not self.identity:
            raise ParameterError(
                f"{self.source}: channels",
                "give torsion_angle or torsion_strain (with its factor), not both",
            )


def _did_you_mean(name: str, options) -> str:
    close = difflib.get_close_matches(name, list(options), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _number(where: str, value, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(where, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(where, f"must be finite, got {value!r}")
    if positive and x <= 0:
        raise ParameterError(where, f"must be > 0, got {value!r}")
    return x


def _unit(where: str, value) -> str:
    if not isinstance(value, str):
        raise ParameterError(where, f'expected a unit as a string (e.g. "mrad"), got {value!r}')

    try:
        unit_registry().Unit(value.strip() or "dimensionless")
    except Exception:
        raise ParameterError(where, f"unknown unit {value!r}") from None
    return value.strip()


def _entry(where: str, name: str, value) -> ChannelSpec:
    if isinstance(value, str):
        if not value:
            raise ParameterError(where, "the channel name is empty")
        if name == STRAIN:
            raise ParameterError(
                where,
                "torsion_strain needs its strain-to-angle factor: "
                '{ channel = "...", factor = <rad per unit strain> }',
            )
        return ChannelSpec(value)
    if not isinstance(value, dict):
        raise ParameterError(
            where, f'expected a channel name or a table {{ channel = "..." }}, got {value!r}'
        )
    for key in value:
        if key not in _ENTRY_KEYS:
            raise ParameterError(
                f"{where}.{key}",
                f"unknown key; allowed: {', '.join(_ENTRY_KEYS)}{_did_you_mean(key, _ENTRY_KEYS)}",
            )
    if "channel" not in value:
        raise ParameterError(where, 'missing key "channel" (the file channel\'s name)')
    channel = value["channel"]
    if not isinstance(channel, str) or not channel:
        raise ParameterError(f"{where}.channel", f"expected a channel name, got {channel!r}")
    unit = _unit(f"{where}.unit", value["unit"]) if "unit" in value else None
    factor = None
    if "factor" in value:
        if name != STRAIN:
            raise ParameterError(
                f"{where}.factor", "a strain-to-angle factor belongs to torsion_strain only"
            )
        factor = _number(f"{where}.factor", value["factor"], positive=True)
    elif name == STRAIN:
        raise ParameterError(
            where,
            "torsion_strain needs factor = <rad per unit strain> (2 L / r_s for 45 deg gauges)",
        )
    scale = _number(f"{where}.scale", value.get("scale", 1.0))
    if scale == 0:
        raise ParameterError(f"{where}.scale", "must not be 0")
    offset = _number(f"{where}.offset", value.get("offset", 0.0))
    return ChannelSpec(channel, unit, factor, scale, offset)


def loads_channel_map(text: str, source: str = "channel map") -> ChannelMap:
    """Parse a channel map from TOML text.

    Parameters
    ----------
    text : str
        The TOML (see the module docstring).
    source : str, optional
        Its name, for messages (a file path).

    Returns
    -------
    ChannelMap

    Raises
    ------
    ParameterError
        Invalid TOML, an unknown canonical name or key, a strain without its factor.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(source, f"not valid TOML ({exc})") from None
    for key in doc:
        if key not in ("channels", "time"):
            raise ParameterError(
                f"{source}: {key}",
                f"unknown section; allowed: [channels], [time]"
                f"{_did_you_mean(key, ('channels', 'time'))}",
            )
    raw = doc.get("channels", {})
    if not isinstance(raw, dict) or not raw:
        raise ParameterError(
            f"{source}: channels", "needs a [channels] table with at least one entry"
        )
    channels: dict[str, ChannelSpec] = {}
    for name, value in raw.items():
        where = f"{source}: channels.{name}"
        if name not in CANONICAL:
            raise ParameterError(
                where,
                f"unknown quantity; allowed: {', '.join(CANONICAL)}"
                f"{_did_you_mean(name, CANONICAL)}",
            )
        channels[name] = _entry(where, name, value)
    time = TimeSpec()
    if "time" in doc:
        t = doc["time"]
        if not isinstance(t, dict):
            raise ParameterError(f"{source}: time", "expected a table [time]")
        for key in t:
            if key not in _TIME_KEYS:
                raise ParameterError(
                    f"{source}: time.{key}",
                    f"unknown key; allowed: {', '.join(_TIME_KEYS)}"
                    f"{_did_you_mean(key, _TIME_KEYS)}",
                )
        if "channel" in t and "sample_rate" in t:
            raise ParameterError(f"{source}: time", "give channel or sample_rate, not both")
        channel = t.get("channel")
        if channel is not None and (not isinstance(channel, str) or not channel):
            raise ParameterError(f"{source}: time.channel", f"expected a name, got {channel!r}")
        time = TimeSpec(
            channel=channel,
            unit=_unit(f"{source}: time.unit", t["unit"]) if "unit" in t else None,
            sample_rate=(
                _number(f"{source}: time.sample_rate", t["sample_rate"], positive=True)
                if "sample_rate" in t
                else None
            ),
            start=_number(f"{source}: time.start", t.get("start", 0.0)),
        )
    return ChannelMap(channels, time, source)


def load_channel_map(path: str | Path) -> ChannelMap:
    """Read a channel map TOML file (see :func:`loads_channel_map`)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(str(path), "no such channel map file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(str(path), f"cannot read the channel map ({exc})") from None
    return loads_channel_map(text, str(path))


def _toml_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def dumps_channel_map(cmap: ChannelMap) -> str:
    """The channel map as TOML text (parsed back by :func:`loads_channel_map`)."""
    lines = ["# creepgroan channel map (docs/measurements.md)", "[channels]"]
    for name, spec in cmap.channels.items():
        parts = [f"channel = {_toml_string(spec.channel)}"]
        if spec.unit is not None:
            parts.append(f"unit = {_toml_string(spec.unit)}")
        if spec.factor is not None:
            parts.append(f"factor = {spec.factor!r}")
        if spec.scale != 1.0:
            parts.append(f"scale = {spec.scale!r}")
        if spec.offset != 0.0:
            parts.append(f"offset = {spec.offset!r}")
        if len(parts) == 1:
            lines.append(f"{name} = {_toml_string(spec.channel)}")
        else:
            lines.append(f"{name} = {{ {', '.join(parts)} }}")
    t = cmap.time
    if t.channel is not None or t.sample_rate is not None or t.unit is not None:
        lines.append("")
        lines.append("[time]")
        if t.channel is not None:
            lines.append(f"channel = {_toml_string(t.channel)}")
        if t.unit is not None:
            lines.append(f"unit = {_toml_string(t.unit)}")
        if t.sample_rate is not None:
            lines.append(f"sample_rate = {t.sample_rate!r}")
            lines.append(f"start = {t.start!r}")
    return "\n".join(lines) + "\n"
