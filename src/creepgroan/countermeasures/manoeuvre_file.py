"""Manoeuvre files: TOML text -> a :class:`~creepgroan.countermeasures.vehicle.Manoeuvre`.

The format (units in brackets; every number may also be a string with a unit, e.g.
``mass = "1.2 t"``, ``rate = "-0.08 bar/s"``, see :mod:`creepgroan.io.units`)::

    [meta]                         # optional free text: title, name, source, notes ...
    title = "Drive-off (thesis 6.3, Fig. 6.12)"
    [vehicle]                      # the two-wheel vehicle of Eq. 6.14
    mass = 1200.0                  # M [kg]
    wheel_radius = 0.3             # r_w [m] (the brake's friction radius R is shaft.radius)
    drive_torque = 180.0           # T_0 [N m] at the wheels, or {time = [..], value = [..]}
    resistance = 118.0             # F_r0 [N], optional (0)
    resistance_quadratic = 0.0     # c_2 [N s^2/m^2], optional (0)
    wheel_inertia = 0.0            # J_w [kg m^2] per braked wheel, optional (0)
    brakes = 2                     # braked wheels, optional (2)
    [brake]
    model = "idealized-brake"      # a preset, or a model file (relative to this file)
    set = ["shaft.damping=2.5"]    # optional section.key=value overrides
    [pressure]                     # the driver's pedal pressure p_d(t) [bar], one of:
    time = [0, 0.25, 0.3, 0.5, 63]     #   knots [s] and
    value = [5.1, 1.0, 1.0, 5.0, 0.0]  #   values [bar] (piecewise linear), or value = 5.0
    # initial = 5.1; rate = -0.08; final = 0.0   # a ramp p_0 + rate t [bar/s] down/up to final
    [manoeuvre]
    duration = 7.0                 # [s]
    initial_speed = 0.05           # Omega_0 [rad/s]
    initial = "stick"              # stick (standing, brake holding) | equilibrium (rolling)
    [abs]                          # optional: the ABS of Eq. 6.18-6.19
    b_de = 5.0                     # release rate [1/s]
    b_in = 10.0                    # re-apply rate [1/s]
    threshold = 0.1                # disk speed "near zero" below this x wheel speed [-]
    hold_time = 0.1                # [s]
    control_period = 0.005         # [s]
    min_reference_speed = 0.01     # [rad/s]
    compare = true                 # also run without the ABS (default true)
    [simulation]                   # optional numerics (creepgroan.countermeasures.vehicle)
    sample_rate = 4000             # [Hz]
    step = 0.005                   # coupling macro step [s]
    disturbance = 1e-3             # relative normal-force ripple [-]
    ...                            # tol [rad/s], max_iterations, rtol, seed, path_step [s],
                                   # groan_threshold [-], groan_window [s], min_groan [s]
    [map]                          # optional grid of the map of creep groan
    speed = [0.02, 1.0, 50]        # A, B [rad/s] and N points
    pressure = [0.0, 6.0, 41]      # A, B [bar] and M points

Every problem is a one-line :class:`~creepgroan.errors.ParameterError` located in the file
(``drive-off.toml: vehicle.mas: unknown key; did you mean "mass"? (allowed: ...)``).
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from creepgroan.analysis.maps import MapGrid
from creepgroan.countermeasures.abs import AbsSettings
from creepgroan.countermeasures.vehicle import (
    INITIAL_BRAKE_STATES,
    CouplingSettings,
    Manoeuvre,
    Vehicle,
)
from creepgroan.errors import ParameterError
from creepgroan.io.presets import list_presets, resolve_model
from creepgroan.io.suggest import did_you_mean as _did_you_mean
from creepgroan.io.suggest import type_name as _type_name
from creepgroan.io.suggest import unknown as _unknown
from creepgroan.io.units import convert
from creepgroan.models import Schedule

__all__ = ["SECTIONS", "ManoeuvreFile", "load_manoeuvre", "loads_manoeuvre"]

#: Sections of a manoeuvre file.
SECTIONS = ("meta", "vehicle", "brake", "pressure", "manoeuvre", "abs", "simulation", "map")

# key -> (pint unit, what it is); "" = dimensionless
_UNITS: dict[str, dict[str, tuple[str, str]]] = {
    "vehicle": {
        "mass": ("kg", "a mass"),
        "wheel_radius": ("m", "a wheel radius"),
        "drive_torque": ("N*m", "a torque"),
        "resistance": ("N", "a force"),
        "resistance_quadratic": ("N*s^2/m^2", "an aerodynamic coefficient"),
        "wheel_inertia": ("kg*m^2", "a moment of inertia"),
        "brakes": ("", "a number of braked wheels"),
    },
    "brake": {"model": ("", ""), "set": ("", "")},
    "pressure": {
        "time": ("s", "a time"),
        "value": ("bar", "a brake pressure"),
        "initial": ("bar", "a brake pressure"),
        "rate": ("bar/s", "a pressure rate"),
        "final": ("bar", "a brake pressure"),
    },
    "manoeuvre": {
        "duration": ("s", "a time"),
        "initial_speed": ("rad/s", "an angular speed"),
        "initial": ("", ""),
    },
    "abs": {
        "b_de": ("1/s", "a rate"),
        "b_in": ("1/s", "a rate"),
        "threshold": ("", "a fraction"),
        "hold_time": ("s", "a time"),
        "control_period": ("s", "a time"),
        "min_reference_speed": ("rad/s", "an angular speed"),
        "compare": ("", ""),
    },
    "simulation": {
        "sample_rate": ("Hz", "a sample rate"),
        "step": ("s", "a time"),
        "tol": ("rad/s", "an angular speed"),
        "max_iterations": ("", "a number of iterations"),
        "rtol": ("", "a relative tolerance"),
        "disturbance": ("", "a relative ripple"),
        "seed": ("", "a random seed"),
        "path_step": ("s", "a time"),
        "groan_threshold": ("", "a fraction"),
        "groan_window": ("s", "a time"),
        "min_groan": ("s", "a time"),
    },
    "map": {"speed": ("rad/s", "an angular speed"), "pressure": ("bar", "a brake pressure")},
}
_REQUIRED = {
    "vehicle": ("mass", "wheel_radius", "drive_torque"),
    "brake": ("model",),
    "manoeuvre": ("duration", "initial_speed"),
    "abs": ("b_de", "b_in"),
}
_SCHEDULE_KEYS = ("time", "value")


@dataclass(frozen=True)
class ManoeuvreFile:
    """A parsed manoeuvre file.

    Attributes
    ----------
    manoeuvre : Manoeuvre
    settings : CouplingSettings
    map_grid : MapGrid or None
        The ``[map]`` grid, or None for
        :func:`~creepgroan.countermeasures.vehicle.default_map_grid`.
    compare_abs : bool
        With an ABS, also run without it.
    title : str
    source : str
        The file (for messages and the result's attributes).
    text : str
        The file's TOML text (kept in the result, so a run is reproducible).
    """

    manoeuvre: Manoeuvre
    settings: CouplingSettings
    map_grid: object | None
    compare_abs: bool
    title: str
    source: str
    text: str


def _check_tree(tree: Mapping[str, Any]) -> None:
    for section, body in tree.items():
        if section not in SECTIONS:
            if not isinstance(body, dict):
                raise ParameterError(
                    section,
                    "a key outside any section; every key belongs in a section "
                    f"(allowed sections: {', '.join(SECTIONS)})",
                )
            raise _unknown(section, section, "section", SECTIONS)
        if not isinstance(body, dict):
            raise ParameterError(section, f"expected a [{section}] table, got {_type_name(body)}")
        if section == "meta":
            continue
        allowed = tuple(_UNITS[section])
        for key in body:
            if key not in allowed:
                raise _unknown(f"{section}.{key}", key, "key", allowed)
    for section, required in _REQUIRED.items():
        if section == "abs" and section not in tree:
            continue
        if section not in tree:
            raise ParameterError(
                section, f"missing section [{section}] (required keys: {', '.join(required)})"
            )
        missing = [k for k in required if k not in tree[section]]
        if missing:
            raise ParameterError(
                section,
                f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                f"(required: {', '.join(required)})",
            )
    if "pressure" not in tree:
        raise ParameterError(
            "pressure",
            "missing section [pressure]: the pedal pressure p_d(t) [bar] as time = [..] s and "
            "value = [..] bar, value = P, or initial = P, rate = R [bar/s]",
        )


def _number(section: str, key: str, value: Any, where: str | None = None) -> float:
    unit, what = _UNITS[section][key]
    x = convert(value, unit, where or f"{section}.{key}", what)
    if not math.isfinite(x):
        raise ParameterError(where or f"{section}.{key}", f"must be finite, got {x!r}")
    return x


def _integer(section: str, key: str, value: Any) -> int:
    where = f"{section}.{key}"
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(where, f"expected a whole number, got {value!r}")
    return int(value)


def _flag(section: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(f"{section}.{key}", f"expected true or false, got {value!r}")
    return value


def _text(section: str, key: str, value: Any, allowed: Sequence[str] | None = None) -> str:
    where = f"{section}.{key}"
    if not isinstance(value, str):
        raise ParameterError(where, f"expected a string, got {_type_name(value)}")
    if allowed is not None and value not in allowed:
        raise ParameterError(
            where,
            f"unknown {value!r}{_did_you_mean(value, allowed)} (allowed: {', '.join(allowed)})",
        )
    return value


def _knots(section: str, key: str, seq: Any, where: str) -> tuple[float, ...]:
    if not isinstance(seq, list):
        seq = [seq]
    if not seq:
        raise ParameterError(where, "needs at least one number")
    return tuple(_number(section, key, v, f"{where}[{i}]") for i, v in enumerate(seq))


def _schedule(where: str, times, values) -> Schedule:
    try:
        return Schedule(times, values)
    except ParameterError as exc:
        sub = exc.where.removeprefix("schedule")
        sub = {".times": ".time", ".values": ".value"}.get(sub, sub)
        raise ParameterError(where + sub, exc.what) from None


def _vehicle(body: Mapping[str, Any]) -> Vehicle:
    values: dict[str, Any] = {}
    for key, value in body.items():
        if key == "brakes":
            values[key] = _integer("vehicle", key, value)
        elif key == "drive_torque" and isinstance(value, dict):
            for k in value:
                if k not in _SCHEDULE_KEYS:
                    raise _unknown(f"vehicle.drive_torque.{k}", k, "key", _SCHEDULE_KEYS)
            missing = [k for k in _SCHEDULE_KEYS if k not in value]
            if missing:
                raise ParameterError(
                    "vehicle.drive_torque",
                    f"a schedule needs time = [..] s and value = [..] N m; missing "
                    f"{', '.join(missing)}",
                )
            if not isinstance(value["time"], list) or not isinstance(value["value"], list):
                raise ParameterError(
                    "vehicle.drive_torque", "time and value of a schedule must be arrays"
                )
            times = tuple(
                convert(v, "s", f"vehicle.drive_torque.time[{i}]", "a time")
                for i, v in enumerate(value["time"])
            )
            vals = tuple(
                _number("vehicle", "drive_torque", v, f"vehicle.drive_torque.value[{i}]")
                for i, v in enumerate(value["value"])
            )
            values[key] = _schedule("vehicle.drive_torque", times, vals)
        else:
            values[key] = _number("vehicle", key, value)
    return Vehicle(**values)


def _pedal(body: Mapping[str, Any]) -> Schedule:
    knots = [k for k in ("time", "value") if k in body]
    ramp = [k for k in ("initial", "rate", "final") if k in body]
    if knots and ramp:
        raise ParameterError(
            "pressure",
            f"give either time/value knots or initial/rate, not both (got {', '.join(body)})",
        )
    if ramp:
        if "initial" not in body or "rate" not in body:
            raise ParameterError(
                "pressure", "a ramp needs initial = p_0 [bar] and rate = dp/dt [bar/s]"
            )
        p0 = _number("pressure", "initial", body["initial"])
        rate = _number("pressure", "rate", body["rate"])
        if p0 < 0:
            raise ParameterError("pressure.initial", f"must be >= 0 bar, got {p0!r}")
        if rate == 0:
            return Schedule.constant(p0)
        final = _number("pressure", "final", body["final"]) if "final" in body else None
        if final is None:
            if rate > 0:
                raise ParameterError(
                    "pressure.final", "a rising ramp (rate > 0) needs final = the top [bar]"
                )
            final = 0.0
        if final < 0 or (final - p0) * rate <= 0:
            raise ParameterError(
                "pressure.final",
                f"must be >= 0 bar and lie in the ramp's direction from {p0:g} bar, got {final!r}",
            )
        return Schedule((0.0, (final - p0) / rate), (p0, final))
    if "value" not in body:
        raise ParameterError(
            "pressure",
            "give the pedal pressure as value = P [bar], as time = [..] s with value = [..] "
            "bar, or as initial = P with rate = R [bar/s]",
        )
    values = _knots("pressure", "value", body["value"], "pressure.value")
    if "time" not in body:
        if len(values) != 1:
            raise ParameterError("pressure.time", "several values need their times [s]")
        sched = Schedule.constant(values[0])
    else:
        times = _knots("pressure", "time", body["time"], "pressure.time")
        sched = _schedule("pressure", times, values)
    if min(sched.values) < 0:
        raise ParameterError("pressure.value", "the pedal pressure must be >= 0 bar")
    return sched


def _abs(body: Mapping[str, Any]) -> tuple[AbsSettings, bool]:
    compare = True
    values: dict[str, float] = {}
    for key, value in body.items():
        if key == "compare":
            compare = _flag("abs", key, value)
        else:
            values[key] = _number("abs", key, value)
    return AbsSettings(**values), compare


def _settings(body: Mapping[str, Any]) -> CouplingSettings:
    values: dict[str, Any] = {}
    for key, value in body.items():
        if key in ("max_iterations", "seed"):
            values[key] = _integer("simulation", key, value)
        else:
            values[key] = _number("simulation", key, value)
    return CouplingSettings(**values)


def _grid(body: Mapping[str, Any]):

    axes = {}
    for key in ("speed", "pressure"):
        where = f"map.{key}"
        if key not in body:
            raise ParameterError(where, "missing: give [A, B, N] (N points from A to B)")
        seq = body[key]
        if not isinstance(seq, list) or len(seq) != 3:
            raise ParameterError(where, f"expected [A, B, N] (N points from A to B), got {seq!r}")
        a = _number("map", key, seq[0], f"{where}[0]")
        b = _number("map", key, seq[1], f"{where}[1]")
        n = seq[2]
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ParameterError(f"{where}[2]", f"N must be a whole number >= 2, got {n!r}")
        if not b > a:
            raise ParameterError(where, f"needs B > A, got {a:g} and {b:g}")
        axes[key] = (a, b, n)
    try:
        return MapGrid.linspace(axes["speed"], axes["pressure"], "pressure")
    except ParameterError as exc:
        raise ParameterError(f"map.{exc.where}", exc.what) from None


def _model(body: Mapping[str, Any], base_dir: Path | None):

    name = _text("brake", "model", body["model"])
    overrides = body.get("set", [])
    if isinstance(overrides, str):
        overrides = [overrides]
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ParameterError(
            "brake.set",
            'expected a list of "section.key=value" strings, e.g. ["shaft.damping=2.5"]',
        )
    target: str | Path = name
    if name not in list_presets() and base_dir is not None and not os.path.isabs(name):
        candidate = base_dir / name
        if candidate.is_file() or name.endswith(".toml") or "/" in name:
            target = candidate
    try:
        return resolve_model(target, overrides)
    except ParameterError as exc:
        raise exc.within("brake.model") from None


def parse_manoeuvre(
    tree: Mapping[str, Any], *, base_dir: Path | None = None, default_name: str = ""
) -> tuple[Manoeuvre, CouplingSettings, object | None, bool, str]:
    """Build the parts of a manoeuvre from a parsed tree (errors without the file prefix)."""
    _check_tree(tree)
    vehicle = _vehicle(tree["vehicle"])
    model = _model(tree["brake"], base_dir)
    pedal = _pedal(tree["pressure"])
    man_body = tree["manoeuvre"]
    duration = _number("manoeuvre", "duration", man_body["duration"])
    initial_speed = _number("manoeuvre", "initial_speed", man_body["initial_speed"])
    initial = (
        _text("manoeuvre", "initial", man_body["initial"], INITIAL_BRAKE_STATES)
        if "initial" in man_body
        else "stick"
    )
    abs_settings, compare = (None, True)
    if "abs" in tree:
        abs_settings, compare = _abs(tree["abs"])
    settings = _settings(tree.get("simulation", {}))
    grid = _grid(tree["map"]) if "map" in tree else None
    meta = tree.get("meta", {})
    name = meta.get("name", default_name)
    if not isinstance(name, str):
        raise ParameterError("meta.name", f"must be a string, got {name!r}")
    title = meta.get("title", "")
    if not isinstance(title, str):
        raise ParameterError("meta.title", f"must be a string, got {title!r}")
    if duration * settings.sample_rate > 5e7:
        raise ParameterError(
            "simulation.sample_rate", "more than 5e7 samples; lower the sample rate"
        )
    manoeuvre = Manoeuvre(
        vehicle,
        model,
        pedal,
        duration,
        initial_speed,
        initial,
        abs_settings,
        name=name,
    )
    return manoeuvre, settings, grid, compare, title


def loads_manoeuvre(
    text: str, *, source: str = "<manoeuvre>", base_dir: str | Path | None = None
) -> ManoeuvreFile:
    """Build a manoeuvre from manoeuvre-file text.

    Parameters
    ----------
    text : str
        TOML text in the format of the module docstring.
    source : str
        What to call the text in messages.
    base_dir : path, optional
        Directory that relative model paths in ``[brake] model`` start from.

    Returns
    -------
    ManoeuvreFile

    Raises
    ------
    ParameterError
        ``<source>: <section.key>: <what is wrong and allowed>``.
    """
    try:
        tree = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = " ".join(str(exc).split())
        raise ParameterError(
            source, f"TOML syntax error: {message} (the file must be valid TOML)"
        ) from None
    stem = Path(source).stem if source != "<manoeuvre>" else ""
    try:
        manoeuvre, settings, grid, compare, title = parse_manoeuvre(
            tree, base_dir=None if base_dir is None else Path(base_dir), default_name=stem
        )
    except ParameterError as exc:
        raise exc.within(source) from None
    return ManoeuvreFile(manoeuvre, settings, grid, compare, title, source, text)


def load_manoeuvre(path: str | Path) -> ManoeuvreFile:
    """Read a manoeuvre file (relative model paths start from its directory).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    ManoeuvreFile

    Raises
    ------
    ParameterError
        Unreadable file, TOML syntax error or any invalid value, prefixed with the file name.
    """
    p = Path(path)
    label = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParameterError(label, "cannot read the manoeuvre file: not UTF-8 text") from None
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError(
            label, f"cannot read the manoeuvre file: {reason} (give a readable TOML file)"
        ) from None
    return loads_manoeuvre(text, source=label, base_dir=p.parent)
