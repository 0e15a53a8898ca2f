"""Model files: TOML text <-> :class:`~creepgroan.models.BrakeModel`.

The format (units in brackets; every number may also be a string with a unit,
see :mod:`creepgroan.io.units`)::

    [meta]                       # optional, free text kept in BrakeModel.notes
    title = "..."                # also: name (the model's label), source, notes...
    [model]
    type = "two-dof"             # one-dof | two-dof | chain | modal
    friction = "bristle"         # a key of creepgroan.friction.FRICTION_LAWS
    [shaft]                      # every model type
    inertia = 0.2025             # [kg m^2]
    stiffness = 1.036e4          # [N m/rad]
    damping = 2.0                # [N m s/rad]
    radius = 0.15                # [m]
    [pad]                        # two-dof
    mass = 6.25                  # [kg]
    stiffness = 9.87e6           # [N/m]
    damping = 3e3                # [N s/m]
    [chain]                      # chain
    masses = [..]                # [kg]
    stiffnesses = [..]           # [N/m]
    beta = 1e-4                  # [s]
    pad_index = 0                # 0-based, optional (default 0)
    suspension_index = 1         # 0-based, optional (default 1)
    [[modes]]                    # modal, one table per mode
    alpha = 0.01028              # [1/kg]
    damping = 150.0              # [1/s]
    stiffness = 3.234e5          # [1/s^2]
    [friction]                   # the keys of the chosen law; other laws' keys are ignored
    mu_static = 0.334
    ...
    [brake]
    pressure_area = 2.8e-3       # [m^2], needed when the load is a pressure
    [operating]
    speed = 0.2                  # [rad/s], or {time = [..], value = [..]}
    pressure = 9.0               # [bar] (or normal_force [N]; exactly one)
    [calibration]                # optional, free-form: how the values were fitted
                                 # (written by creepgroan calibrate, kept as read)

Sections the chosen model type does not use are ignored (but their keys are
still checked for typos). Every problem is a
:class:`~creepgroan.errors.ParameterError` located in the file
(``model.toml: shaft.stifness: unknown key; did you mean "stiffness"? ...``).
"""

from __future__ import annotations

import copy
import dataclasses
import os
import re
import tomllib
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from creepgroan._validate import type_name
from creepgroan.errors import ParameterError
from creepgroan.friction import FRICTION_LAWS, FrictionLaw
from creepgroan.io.suggest import did_you_mean as _did_you_mean
from creepgroan.io.suggest import type_name as _type_name
from creepgroan.io.suggest import unknown as _unknown
from creepgroan.io.units import KEY_UNITS, KeyUnit, convert, convert_key
from creepgroan.models import STRUCTURES, BrakeModel, Operating, Schedule, Shaft, Structure
from creepgroan.models.serialize import dump_model
from creepgroan.models.tables import SHAFT_TABLE, Table, TableKey

__all__ = [
    "SECTIONS",
    "apply_overrides",
    "dump_model",
    "friction_keys",
    "load_model",
    "loads_model",
    "parse_model",
    "sections",
    "structure_tables",
]

_MODEL_KEYS = ("type", "friction")
_SHAFT_KEYS = SHAFT_TABLE.names
_BRAKE_KEYS = ("pressure_area",)
_OPERATING_KEYS = ("speed", "pressure", "normal_force")
_SCHEDULE_KEYS = ("time", "value")


def structure_tables() -> dict[str, Table]:
    """The sections the structures of ``STRUCTURES`` declare beside ``[shaft]``, by name."""
    out: dict[str, Table] = {}
    for cls in STRUCTURES.values():
        for table in cls.tables:
            out.setdefault(table.section, table)
    return out


def sections() -> tuple[str, ...]:
    """Sections of a model file, in the order :func:`dump_model` writes them."""
    return ("meta", "model", "shaft", *structure_tables(), "friction", "brake", "operating")


#: Sections of a model file with the built-in structures (:func:`sections` is always current).
SECTIONS: tuple[str, ...] = sections()
#: The optional free-form record of how the values were fitted (``creepgroan calibrate``),
#: kept as read and written back last; not a section of the model itself.
CALIBRATION = "calibration"


def friction_keys() -> tuple[str, ...]:
    """Every ``[friction]`` key known to some law of ``FRICTION_LAWS``, in field order.

    Returns
    -------
    tuple of str
    """
    seen: dict[str, None] = {}
    for law in FRICTION_LAWS.values():
        for f in dataclasses.fields(law):  # type: ignore[arg-type]
            seen.setdefault(f.name, None)
    return tuple(seen)


def _section_keys(section: str) -> tuple[str, ...] | None:
    """Allowed keys of a section; None for the free-form ``[meta]``."""
    fixed = {
        "meta": None,
        "model": _MODEL_KEYS,
        "shaft": _SHAFT_KEYS,
        "friction": friction_keys(),
        "brake": _BRAKE_KEYS,
        "operating": _OPERATING_KEYS,
    }
    if section in fixed:
        return fixed[section]
    return structure_tables()[section].names


# --------------------------------------------------------------------------- checks


def _check_tree(tree: Mapping[str, Any]) -> None:
    """Unknown sections and keys anywhere in the file, whether the model uses them or not."""
    known = sections()
    many = {name for name, table in structure_tables().items() if table.many}
    for section, body in tree.items():
        if section == CALIBRATION and isinstance(body, dict):
            continue
        if section not in known:
            if not isinstance(body, dict | list):
                raise ParameterError(
                    section,
                    "a key outside any section; every key belongs in a section "
                    f"(allowed sections: {', '.join(known)})",
                )
            raise _unknown(section, section, "section", known)
        allowed = _section_keys(section)
        if section in many:
            if not isinstance(body, list) or not all(isinstance(m, dict) for m in body):
                raise ParameterError(
                    section,
                    f"expected [[{section}]] tables (an array of tables), got {_type_name(body)}",
                )
            for i, entry in enumerate(body):
                _check_keys(f"{section}[{i}]", entry, allowed)
            continue
        if not isinstance(body, dict):
            raise ParameterError(section, f"expected a [{section}] table, got {_type_name(body)}")
        if allowed is not None:
            _check_keys(section, body, allowed)
        if section == "operating":
            for key, value in body.items():
                if isinstance(value, dict):
                    _check_keys(f"operating.{key}", value, _SCHEDULE_KEYS)


def _check_keys(where: str, body: Mapping[str, Any], allowed: Sequence[str]) -> None:
    for key in body:
        if key not in allowed:
            raise _unknown(f"{where}.{key}", key, "key", allowed)


def _require(where: str, body: Mapping[str, Any], required: Sequence[str], context: str = ""):
    missing = [k for k in required if k not in body]
    if missing:
        what = "missing key" + ("s " if len(missing) > 1 else " ")
        raise ParameterError(
            where,
            f"{what}{', '.join(missing)}{context} (required: {', '.join(required)})",
        )


def _section(tree: Mapping[str, Any], name: str, required: Sequence[str], context: str) -> dict:
    if name not in tree:
        raise ParameterError(
            name, f"missing section [{name}]{context} (required keys: {', '.join(required)})"
        )
    body = tree[name]
    _require(name, body, required, context)
    return body


# --------------------------------------------------------------------------- values


def _number(section: str, key: str, value: Any, where: str | None = None) -> float:
    return convert_key(f"{section}.{key}", value, where or f"{section}.{key}")


def _numbers(where: str, value: Any, spec: TableKey) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise ParameterError(
            where, f"expected an array of numbers [{spec.unit}], got {_type_name(value)}"
        )
    return tuple(convert(v, spec.unit, f"{where}[{i}]", spec.what) for i, v in enumerate(value))


def _table_values(where: str, body: Mapping[str, Any], table: Table) -> dict[str, Any]:
    """The keys of one declared table, converted to their SI units."""
    out: dict[str, Any] = {}
    for key, spec in table.keys.items():
        if key not in body:
            continue
        if spec.kind == "integer":
            out[key] = body[key]
        elif spec.kind == "numbers":
            out[key] = _numbers(f"{table.section}.{key}", body[key], spec)
        else:
            out[key] = convert(body[key], spec.unit, f"{where}.{key}", spec.what)
    return out


def _schedule(key: str, value: Any) -> Schedule:
    """A constant or a ``{time = [..], value = [..]}`` table of ``operating.<key>``."""
    where = f"operating.{key}"
    if not isinstance(value, dict):
        return Schedule.constant(convert_key(where, value))
    _require(where, value, _SCHEDULE_KEYS, " of a schedule table")
    spec = KEY_UNITS[where]
    out = []
    for part, unit in (("time", KEY_UNITS["schedule.time"]), ("value", spec)):
        seq = value[part]
        if not isinstance(seq, list):
            seq = [seq]
        out.append(
            tuple(
                convert(v, unit.unit, f"{where}.{part}[{i}]", unit.what) for i, v in enumerate(seq)
            )
        )
    try:
        return Schedule(out[0], out[1])
    except ParameterError as exc:
        sub = exc.where.removeprefix("schedule")
        sub = {".times": ".time", ".values": ".value"}.get(sub, sub)
        raise ParameterError(
            where + sub, exc.what + " (a schedule is {time = [..] s, value = [..]})"
        ) from None


def _shaft(tree: Mapping[str, Any], context: str) -> Shaft:
    body = _section(tree, "shaft", _SHAFT_KEYS, context)
    return Shaft(**_table_values("shaft", body, SHAFT_TABLE))


def _structure(tree: Mapping[str, Any], kind: str) -> Structure:
    """The structure ``kind`` from its declared tables (:attr:`Structure.tables`)."""
    context = f" for a {kind} model"
    shaft = _shaft(tree, context)
    cls = STRUCTURES[kind]
    values: dict[str, Any] = {}
    for table in cls.tables:
        if table.many:
            if not tree.get(table.section):
                raise ParameterError(
                    table.section,
                    f"missing [[{table.section}]] tables{context} "
                    f"(one per mode, keys: {', '.join(table.names)})",
                )
            entries = []
            for i, body in enumerate(tree[table.section]):
                where = f"{table.section}[{i}]"
                _require(where, body, table.required)
                entries.append(_table_values(where, body, table))
            values[table.section] = entries
        else:
            body = _section(tree, table.section, table.required, context)
            values[table.section] = _table_values(table.section, body, table)
    return cls.from_tables(shaft, values)


def _friction(tree: Mapping[str, Any], law_name: str) -> FrictionLaw:
    law = FRICTION_LAWS[law_name]
    fields = dataclasses.fields(law)  # type: ignore[arg-type]
    names = [f.name for f in fields]
    required = [
        f.name
        for f in fields
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    body = tree.get("friction", {})
    missing = [k for k in required if k not in body]
    if missing:
        optional = [n for n in names if n not in required]
        opt = f"; optional: {', '.join(optional)}" if optional else ""
        raise ParameterError(
            "friction",
            f"missing key{'s' if len(missing) > 1 else ''} {', '.join(missing)} of the "
            f"{law_name} law (required: {', '.join(required)}{opt})",
        )
    values = {}
    for k in names:
        if k in body:
            spec = KEY_UNITS.get(f"friction.{k}", KeyUnit("", "a number"))
            values[k] = convert(body[k], spec.unit, f"friction.{k}", spec.what)
    return law(**values)


def _operating(tree: Mapping[str, Any]) -> Operating:
    body = _section(tree, "operating", ("speed",), " [rad/s]")
    loads = [k for k in ("pressure", "normal_force") if k in body]
    if len(loads) != 1:
        got = "both" if loads else "neither"
        raise ParameterError(
            "operating", f"give exactly one of pressure [bar] and normal_force [N], got {got}"
        )
    load = loads[0]
    return Operating(_schedule("speed", body["speed"]), **{load: _schedule(load, body[load])})


def _model_kind(tree: Mapping[str, Any]) -> tuple[str, str]:
    body = _section(tree, "model", _MODEL_KEYS, "")
    kind, law = body["type"], body["friction"]
    kinds, laws = list(STRUCTURES), list(FRICTION_LAWS)
    if not isinstance(kind, str) or kind not in STRUCTURES:
        raise ParameterError(
            "model.type",
            f"unknown model type {kind!r}{_did_you_mean(str(kind), kinds)} "
            f"(allowed: {', '.join(kinds)})",
        )
    if not isinstance(law, str) or law not in FRICTION_LAWS:
        raise ParameterError(
            "model.friction",
            f"unknown friction law {law!r}{_did_you_mean(str(law), laws)} "
            f"(allowed: {', '.join(laws)})",
        )
    return kind, law


def _meta(tree: Mapping[str, Any]) -> tuple[str | None, dict[str, str]]:
    """``[meta] name`` (the label) and the other entries as text notes."""
    meta = dict(tree.get("meta", {}))
    name = meta.pop("name", None)
    if name is not None and not isinstance(name, str):
        raise ParameterError("meta.name", f"the model's label must be a string, got {name!r}")
    return name, {k: v if isinstance(v, str) else str(v) for k, v in meta.items()}


def parse_model(
    tree: Mapping[str, Any], name: str | None = None, *, default_name: str = ""
) -> BrakeModel:
    """Build a brake model from a parsed model-file tree (no file prefix on errors).

    Parameters
    ----------
    tree : mapping
        The model file as parsed by :mod:`tomllib`.
    name : str, optional
        The model's label; defaults to ``[meta] name``, else ``default_name``.
    default_name : str, optional
        Label used when neither ``name`` nor ``[meta] name`` is given (a file stem).

    Returns
    -------
    BrakeModel

    Raises
    ------
    ParameterError
        Located by ``section.key`` only; :func:`loads_model` adds the file.
    """
    _check_tree(tree)
    kind, law = _model_kind(tree)
    structure = _structure(tree, kind)
    friction = _friction(tree, law)
    brake = tree.get("brake", {})
    area = (
        _number("brake", "pressure_area", brake["pressure_area"])
        if "pressure_area" in brake
        else None
    )
    operating = _operating(tree)
    meta_name, notes = _meta(tree)
    if name is None:
        name = default_name if meta_name is None else meta_name
    calibration = tree.get(CALIBRATION)
    return BrakeModel(
        structure, friction, operating, area, name=name, notes=notes, calibration=calibration
    )


# --------------------------------------------------------------------------- overrides

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?$")


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def apply_overrides(tree: Mapping[str, Any], overrides: Sequence[str] = ()) -> dict[str, Any]:
    """Apply ``section.key=value`` overrides (the CLI's ``--set``) to a model-file tree.

    The value is parsed as a TOML value when possible (``0.2``, ``[1, 2]``,
    ``{time = [0, 5], value = [0, 9]}``), else kept as a string (``one-dof``,
    ``9 bar``). Keys may go deeper (``operating.speed.time``) and index arrays
    of tables (``modes[1].alpha``; the index one past the end appends a mode).

    Parameters
    ----------
    tree : mapping
        A parsed model file; it is not modified.
    overrides : sequence of str
        ``"section.key=value"`` items, applied in order.

    Returns
    -------
    dict
        A modified deep copy of ``tree``.

    Raises
    ------
    ParameterError
        Located at ``--set <item>``: no ``=``, no ``section.key``, an unknown
        section or key (with a did-you-mean), or a path through a non-table.
    """
    out = copy.deepcopy(dict(tree))
    for item in overrides:
        if "=" not in item:
            raise ParameterError(f"--set {item}", "expected section.key=value")
        path, text = item.split("=", 1)
        path = path.strip()
        where = f"--set {path}"
        parts = path.split(".")
        if len(parts) < 2 or not all(parts):
            raise ParameterError(
                where, f"expected section.key=value (sections: {', '.join(SECTIONS)})"
            )
        parsed = [_PART.match(p) for p in parts]
        if not all(parsed):
            raise ParameterError(
                where, "each part of the key is a name, optionally with an [index]"
            )
        steps = [(m.group(1), None if m.group(2) is None else int(m.group(2))) for m in parsed]
        section, index = steps[0]
        known = sections()
        if section not in known:
            raise _unknown(where, section, "section", known)
        table = structure_tables().get(section)
        many = table is not None and table.many
        if many != (index is not None):
            raise ParameterError(
                where,
                f"only [[{section}]] is an array of tables: write {section}[i].key (0-based)"
                if many
                else f"[{section}] is a table, not an array: write {section}.key",
            )
        allowed = _section_keys(section)
        key = steps[1][0]
        if allowed is not None and key not in allowed:
            raise _unknown(where, key, "key", allowed)
        _set_path(out, steps, _parse_value(text), where)
    return out


def _set_path(tree: dict, steps: list[tuple[str, int | None]], value: Any, where: str) -> None:
    node: Any = tree
    trail = ""
    for i, (name, index) in enumerate(steps):
        last = i == len(steps) - 1
        trail = f"{trail}.{name}" if trail else name
        if not isinstance(node, dict):
            raise ParameterError(where, f"{trail.rsplit('.', 1)[0]} is not a table")
        if index is None:
            if last:
                node[name] = value
                return
            node = node.setdefault(name, {})
            continue
        seq = node.setdefault(name, [])
        if not isinstance(seq, list):
            raise ParameterError(where, f"{trail} is not an array of tables")
        if index > len(seq):
            raise ParameterError(
                where, f"index {index} out of range: {trail} has {len(seq)} entries (0-based)"
            )
        if index == len(seq):
            seq.append({})
        trail = f"{trail}[{index}]"
        if last:
            seq[index] = value
            return
        node = seq[index]
    raise AssertionError("unreachable")  # pragma: no cover


# --------------------------------------------------------------------------- load / dump


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = " ".join(str(exc).split())
        raise ParameterError(
            source, f"TOML syntax error: {message} (the file must be valid TOML)"
        ) from None


def loads_model(
    text: str,
    name: str | None = None,
    overrides: Sequence[str] = (),
    *,
    source: str | None = None,
) -> BrakeModel:
    """Build a brake model from model-file text.

    Parameters
    ----------
    text : str
        TOML text in the model-file format (module docstring).
    name : str, optional
        The model's label; defaults to ``[meta] name``, else ``""``.
    overrides : sequence of str
        ``section.key=value`` items applied before building (:func:`apply_overrides`).
    source : str, optional
        What to call the text in messages (a file name); defaults to ``name``
        or ``"<model>"``.

    Returns
    -------
    BrakeModel

    Raises
    ------
    ParameterError
        ``<source>: <section.key>: <what is wrong and allowed>``.
    """
    return _loads(text, name, overrides, source or name or "<model>", "")


def _loads(
    text: str, name: str | None, overrides: Sequence[str], label: str, default_name: str
) -> BrakeModel:
    tree = apply_overrides(_parse_toml(text, label), overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            model = parse_model(tree, name, default_name=default_name)
        except ParameterError as exc:
            raise exc.within(label) from None
    for w in caught:  # re-emit outside, located in the file
        warnings.warn(f"{label}: {w.message}", w.category, stacklevel=3)
    return model


def load_model(
    source: str | Path, name: str | None = None, overrides: Sequence[str] = ()
) -> BrakeModel:
    """Read a model file.

    Parameters
    ----------
    source : str or Path
        Path of a TOML model file.
    name : str, optional
        The model's label; defaults to ``[meta] name``, else the file's stem.
    overrides : sequence of str
        ``section.key=value`` items applied before building.

    Returns
    -------
    BrakeModel

    Raises
    ------
    ParameterError
        Unreadable file, TOML syntax error (with its line), or any invalid
        value, each prefixed with the file name.
    """
    if not isinstance(source, (str, os.PathLike)):
        raise ParameterError(
            "source", f"expected the path of a TOML model file, got {type_name(source)}"
        )
    if isinstance(overrides, (str, bytes)) or not all(isinstance(o, str) for o in overrides):
        raise ParameterError("overrides", "expected a list of 'section.key=value' texts")
    path = Path(source)
    label = str(source)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ParameterError(label, "cannot read the model file: not UTF-8 text") from None
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError(
            label, f"cannot read the model file: {reason} (give a readable TOML file or a preset)"
        ) from None
    return _loads(text, name, overrides, label, path.stem)
