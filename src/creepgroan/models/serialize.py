"""A brake model as model-file TOML text (the writer; :mod:`creepgroan.io.model_file` reads).

It lives with the models so that every layer above (the simulation's provenance, the maps,
the ramps) can stamp a result with the model that made it without reaching up into the
file layer. The tables come from the parts' own declarations: the structure's
:meth:`~creepgroan.models.Structure.to_tables`, the friction law's dataclass fields.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import tomli_w

from creepgroan.models.brake import BrakeModel

__all__ = ["dump_model", "toml_table"]


def _fmt(value: Any) -> str:
    """One TOML value (floats keep full precision)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return tomli_w.dumps({"v": value})[4:].rstrip("\n")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_fmt(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")  # pragma: no cover


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _fmt(key)


def toml_table(header: str, body: Mapping[str, Any]) -> str:
    """``header`` (``"[pad]"`` or ``"[[modes]]"``) and one ``key = value`` line per entry."""
    lines = [header] + [f"{_key(k)} = {_fmt(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


def _structure_tables(structure) -> list[str]:
    out = []
    for section, body in structure.to_tables().items():
        if isinstance(body, list):
            out.extend(toml_table(f"[[{section}]]", entry) for entry in body)
        else:
            out.append(toml_table(f"[{section}]", body))
    return out


def dump_model(model: BrakeModel) -> str:
    """Write a brake model as model-file TOML text.

    ``loads_model(dump_model(m)) == m`` (the label travels as ``[meta] name``;
    floats are written with full precision).

    Parameters
    ----------
    model : BrakeModel

    Returns
    -------
    str
        TOML text.
    """
    meta = {k: v for k, v in model.notes.items() if k != "name"}
    if model.name:
        meta = {"name": model.name, **meta}
    tables = ["# creepgroan model file (units: see creepgroan.io.model_file)\n"]
    if meta:
        tables.append(toml_table("[meta]", meta))
    structure = model.structure
    tables.append(toml_table("[model]", {"type": structure.kind, "friction": model.friction.name}))
    tables.extend(_structure_tables(structure))
    friction = model.friction.to_dict()  # the law's dataclass fields (no ClassVars)
    if friction:
        tables.append(toml_table("[friction]", friction))
    if model.pressure_area is not None:
        tables.append(toml_table("[brake]", {"pressure_area": float(model.pressure_area)}))
    op = model.operating
    body: dict[str, Any] = {"speed": op.speed.to_toml()}
    if op.pressure is not None:
        body["pressure"] = op.pressure.to_toml()
    if op.normal_force is not None:
        body["normal_force"] = op.normal_force.to_toml()
    tables.append(toml_table("[operating]", body))
    return "\n".join(tables)
