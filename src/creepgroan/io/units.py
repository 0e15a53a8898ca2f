"""Units of model-file values: plain numbers or strings with units, converted with pint.

Every numeric key of a model file has a documented unit (:data:`KEY_UNITS`). A
plain number is taken in that unit; a string such as ``"9 bar"``, ``"0.9 MPa"``,
``"2 N*m*s"`` or ``"150 mm"`` is parsed by pint, checked for the key's
dimension and converted to the documented unit. All documented units are SI
except the brake pressure, whose model unit is bar (so ``"0.9 MPa"`` gives
``9.0``). Radians are dimensionless, so ``"100 N*m"`` is a valid torsional
stiffness [N m/rad].

A single :class:`pint.UnitRegistry` is created on first use and cached; no
global pint settings are changed.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

from creepgroan.errors import ParameterError
from creepgroan.models import STRUCTURES
from creepgroan.models.tables import SHAFT_TABLE

__all__ = [
    "CLI_QUANTITIES",
    "DISPLAY_UNITS",
    "KEY_UNITS",
    "CliQuantity",
    "KeyUnit",
    "convert",
    "convert_key",
    "quantity",
    "unit_registry",
    "wheel_radius_of",
]


@dataclass(frozen=True)
class KeyUnit:
    """The documented unit of a model-file key.

    Parameters
    ----------
    unit : str
        A pint expression of the unit the model uses (``""`` for dimensionless).
    what : str
        What the quantity is, for messages (e.g. ``"a torsional damping"``).
    """

    unit: str
    what: str


def _structure_units() -> dict[str, KeyUnit]:
    """``[shaft]`` and the structures' tables, from their own declarations."""
    out = {}
    for table in (SHAFT_TABLE, *(t for cls in STRUCTURES.values() for t in cls.tables)):
        for key, spec in table.keys.items():
            if spec.kind != "integer":
                out.setdefault(f"{table.section}.{key}", KeyUnit(spec.unit, spec.what))
    return out


#: ``section.key`` -> documented unit; the structures' keys as their tables declare them.
#: Schedule knots of ``operating.*`` use the unit of their key for ``value`` and seconds for
#: ``time``.
KEY_UNITS: dict[str, KeyUnit] = {
    **_structure_units(),
    "friction.mu_static": KeyUnit("", "a friction coefficient"),
    "friction.mu_dynamic": KeyUnit("", "a friction coefficient"),
    "friction.stribeck_velocity": KeyUnit("m/s", "a velocity"),
    "friction.stribeck_exponent": KeyUnit("", "an exponent"),
    "friction.bristle_stiffness": KeyUnit("N/m", "a contact stiffness"),
    "friction.bristle_damping": KeyUnit("N*s/m", "a contact damping"),
    "friction.viscous_damping": KeyUnit("N*s/m", "a viscous friction coefficient"),
    "friction.corrugation_length": KeyUnit("m", "a length"),
    "friction.contact_stiffness": KeyUnit("N/m", "a contact stiffness"),
    "friction.tip_damping": KeyUnit("N*s/m", "a damping"),
    "brake.pressure_area": KeyUnit("m^2", "an area"),
    "operating.speed": KeyUnit("rad/s", "an angular speed"),
    "operating.pressure": KeyUnit("bar", "a brake pressure"),
    "operating.normal_force": KeyUnit("N", "a force"),
    "schedule.time": KeyUnit("s", "a time"),
}


@functools.lru_cache(maxsize=1)
def unit_registry():
    """The pint unit registry used for model files (created once, on first use).

    Returns
    -------
    pint.UnitRegistry
    """
    import pint

    return pint.UnitRegistry()


def _shown(unit: str) -> str:
    return unit if unit else "a dimensionless number"


def convert(value, unit: str, where: str, what: str = "") -> float:
    """Convert one model-file value to ``unit``.

    Parameters
    ----------
    value : float, int or str
        A plain number (already in ``unit``) or a string with a unit
        (``"9 bar"``); a string holding only a number counts as a plain number.
    unit : str
        Target unit as a pint expression; ``""`` for dimensionless.
    where : str
        The key, for messages (``"shaft.damping"``).
    what : str, optional
        What the quantity is, for messages (``"a torsional damping"``).

    Returns
    -------
    float
        The value in ``unit`` (may be NaN or inf if given so; range checks are
        the parameter dataclasses' job).

    Raises
    ------
    ParameterError
        The value is not a number or a quantity, or its unit does not convert
        to ``unit``.
    """
    suffix = f" ({what})" if what else ""
    if isinstance(value, bool):
        raise ParameterError(
            where,
            f"expected a number in {_shown(unit)}{suffix} or a string with a unit, got {value!r}",
        )
    if isinstance(value, int | float):
        return float(value)
    if not isinstance(value, str):
        raise ParameterError(
            where,
            f"expected a number in {_shown(unit)}{suffix} or a string with a unit "
            f'(e.g. "{_example(unit)}"), got {value!r}',
        )
    text = value.strip()
    try:
        return float(text)
    except ValueError:
        pass
    ureg = unit_registry()
    import pint

    try:
        quantity = ureg.Quantity(text)
    except Exception as exc:  # pint raises a zoo of errors for malformed input
        reason = _reason(exc)
        raise ParameterError(
            where,
            f'"{value}" is not a quantity with a unit{reason}; expected {_shown(unit)}{suffix}',
        ) from None
    try:
        magnitude = quantity.to(unit if unit else "dimensionless").magnitude
    except pint.errors.DimensionalityError:
        raise ParameterError(
            where, f'"{value}" does not convert to {_shown(unit)}{suffix}'
        ) from None
    except Exception as exc:
        raise ParameterError(
            where, f'"{value}" does not convert to {_shown(unit)}{suffix}{_reason(exc)}'
        ) from None
    try:
        return float(magnitude)
    except (TypeError, ValueError):
        raise ParameterError(where, f'"{value}" is not a single number') from None


def convert_key(key: str, value, where: str | None = None) -> float:
    """Convert the value of a documented model-file key to its model unit.

    Parameters
    ----------
    key : str
        ``section.key`` of :data:`KEY_UNITS` (e.g. ``"operating.pressure"``).
    value : float, int or str
        Plain number in the key's unit, or a string with a unit.
    where : str, optional
        Location for messages; defaults to ``key`` (e.g. ``"modes[2].alpha"``).

    Returns
    -------
    float
        The value in the key's documented unit (SI; bar for pressure).
    """
    spec = KEY_UNITS[key]
    return convert(value, spec.unit, where or key, spec.what)


def _example(unit: str) -> str:
    return f"1 {unit}" if unit else "0.3"


def _reason(exc: Exception) -> str:
    import pint

    if isinstance(exc, pint.errors.UndefinedUnitError):
        names = ", ".join(f'"{u}"' for u in exc.unit_names) if exc.unit_names else ""
        return f": unknown unit {names}" if names else ": unknown unit"
    return ""


# ----------------------------------------------------------------------------------------
# Quantities on the command line
# ----------------------------------------------------------------------------------------

#: Names pint gives the units of an angle (a speed in 1/s without one is ambiguous: pint
#: takes the radian as dimensionless, so "1 Hz" would silently become 1 rad/s).
_ANGLE_UNITS = ("radian", "revolution", "degree", "turn", "arcminute", "arcsecond", "grade")


@dataclass(frozen=True)
class CliQuantity:
    """A quantity the command line takes with a unit.

    Parameters
    ----------
    unit : str
        The library's unit (pint expression).
    what : str
        What it is, for messages.
    allowed : str
        The units accepted, for messages.
    """

    unit: str
    what: str
    allowed: str


#: Quantity kind -> the library's unit and the units the command line accepts.
CLI_QUANTITIES: dict[str, CliQuantity] = {
    "speed": CliQuantity(
        "rad/s",
        "a motor (disk) speed",
        "rad/s, rpm, deg/s, rev/s, or a vehicle speed km/h, m/s, mph with the model's wheel radius",
    ),
    "pressure": CliQuantity("bar", "a brake pressure", "bar, MPa, kPa, Pa, psi"),
    "normal_force": CliQuantity("N", "a normal force", "N, kN"),
    "time": CliQuantity("s", "a time", "s, ms, min"),
}

#: Units a result may be shown in (``--units``): kind -> unit -> factor from the library's unit
#: (``None``: the vehicle speed, which needs the wheel radius).
DISPLAY_UNITS: dict[str, dict[str, float | None]] = {
    "pressure": {"bar": 1.0, "MPa": 0.1, "kPa": 100.0},
    "speed": {"rad/s": 1.0, "rpm": 30.0 / math.pi, "km/h": None},
}


def quantity(text: str, kind: str, where: str, *, wheel_radius=None, model: str = "") -> float:
    """One command-line value with or without a unit, in the library's unit.

    Parameters
    ----------
    text : str
        ``"9"`` (already in the library's unit), ``"0.9 MPa"``, ``"30 rpm"``, ``"1.5 km/h"``.
    kind : str
        A key of :data:`CLI_QUANTITIES`.
    where : str
        The option, for messages (``--pressure``).
    wheel_radius : float or callable, optional
        The wheel radius [m] that turns a vehicle speed into a disk speed,
        ``omega = v / r_w``; a callable is asked only when a vehicle speed is given
        (it returns the radius or None when the model has none).
    model : str, optional
        The model's name, for the message when it has no wheel radius.

    Returns
    -------
    float
        The value in ``CLI_QUANTITIES[kind].unit`` (bar for pressure, rad/s for speed).

    Raises
    ------
    ParameterError
        Not a number or a quantity; a unit of another dimension (the message lists the
        allowed ones); a vehicle speed without a wheel radius.
    """
    spec = CLI_QUANTITIES[kind]
    stripped = text.strip()
    try:
        return float(stripped)
    except ValueError:
        pass
    ureg = unit_registry()
    import pint

    bad = f"allowed units: {spec.allowed}"
    try:
        q = ureg.Quantity(re.sub(r"\brev\b", "revolution", stripped))
        float(q.magnitude)
    except Exception as exc:  # pint raises a zoo of errors for malformed input
        raise ParameterError(
            where, f'"{text}" is not a number or a quantity{_reason(exc)} ({bad})'
        ) from None
    if kind == "speed":
        names = str(q.units)
        if q.dimensionality == ureg.Quantity("1 m/s").dimensionality:
            radius = wheel_radius() if callable(wheel_radius) else wheel_radius
            if radius is None:
                who = f"model {model!r}" if model else "the model"
                raise ParameterError(
                    where,
                    f'"{text}" is a vehicle speed; turning it into a disk speed needs the '
                    f"wheel radius, which {who} does not give (add [meta] wheel_radius = "
                    '"0.3 m" to the model file, or give the speed in rad/s or rpm)',
                )
            return q.to("m/s").magnitude / radius
        if (
            not any(a in names for a in _ANGLE_UNITS)
            or q.dimensionality != ureg.Quantity("1 rad/s").dimensionality
        ):
            raise ParameterError(where, f'"{text}" is not {spec.what} ({bad})')
    try:
        return float(q.to(spec.unit).magnitude)
    except pint.errors.DimensionalityError:
        raise ParameterError(where, f'"{text}" is not {spec.what} ({bad})') from None
    except Exception as exc:
        raise ParameterError(where, f'"{text}" is not {spec.what}{_reason(exc)} ({bad})') from None


def wheel_radius_of(notes) -> float | None:
    """The wheel radius [m] a model file gives in ``[meta] wheel_radius`` (None if absent)."""
    value = notes.get("wheel_radius") if notes else None
    if value is None:
        return None
    r = convert(value, "m", "meta.wheel_radius", "a wheel radius")
    if not (math.isfinite(r) and r > 0):
        raise ParameterError("meta.wheel_radius", f"must be > 0 m, got {value!r}")
    return r
