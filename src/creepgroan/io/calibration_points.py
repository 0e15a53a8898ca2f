"""Measured critical points for calibration: one boundary point of the map per row.

CSV format (``#`` comment lines allowed; units in brackets, converted with pint)::

    boundary,speed [rad/s],pressure [bar],ramp,weight,set,source
    II/III,0.2,2.9,pressure,1,,thesis 4.2 Fig. 4.12
    I/II,0.2,2.3,pressure,1,,thesis 4.2 Fig. 4.12
    II/III,0.42,8,speed,1,,thesis 4.2 Fig. 4.10
    II/III,0.35,8,speed,1,shaft.damping=2.5,thesis 6.2 Fig. 6.11 (b)

* ``boundary``: ``II/III`` (steady sliding loses stability: ``p_c23``, ``Omega_c23``) or
  ``I/II`` (the stick-slip cycle ceases to exist: ``p_c12``, ``Omega_c12``).
* ``speed`` and ``pressure`` (or ``normal_force [N]``): the point.
* ``ramp`` (optional, default ``pressure``/``normal_force``): the quantity that was ramped to
  find the point at the other one held constant. It is the coordinate the model predicts:
  ``pressure`` means "the critical pressure at this speed", ``speed`` "the critical speed
  at this load".
* ``weight`` (optional, default 1): the weight of the point's relative residual.
* ``set`` (optional): model-file overrides for this point only, ``key=value`` separated by
  ``;`` (e.g. the rig with damping material, ``shaft.damping=2.5``).
* ``source`` (optional): where the number comes from.

Tables of the experimental map (``speed [rad/s],p_c12 [bar],p_c23 [bar]``, as read by
``creepgroan map-experimental``) are accepted too: each measured cell is a point whose ramp
is the pressure.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

from creepgroan.errors import ParameterError
from creepgroan.identify.experimental_map import ramp_boundary, read_boundary_points
from creepgroan.io.measurements import read_measurement
from creepgroan.io.netcdf import read_netcdf
from creepgroan.io.units import convert

__all__ = ["BOUNDARY_12", "BOUNDARY_23", "CalibrationPoint", "read_calibration_points"]

BOUNDARY_23 = "II/III"
BOUNDARY_12 = "I/II"
_BOUNDARY_ALIASES = {
    "ii/iii": BOUNDARY_23,
    "23": BOUNDARY_23,
    "c23": BOUNDARY_23,
    "p_c23": BOUNDARY_23,
    "omega_c23": BOUNDARY_23,
    "i/ii": BOUNDARY_12,
    "12": BOUNDARY_12,
    "c12": BOUNDARY_12,
    "p_c12": BOUNDARY_12,
    "omega_c12": BOUNDARY_12,
}
_COLUMNS = ("boundary", "speed", "pressure", "normal_force", "ramp", "weight", "set", "source")


@dataclass(frozen=True)
class CalibrationPoint:
    """One measured point of a boundary of the map of creep groan.

    Attributes
    ----------
    boundary : {"II/III", "I/II"}
    speed : float
        Motor speed [rad/s].
    load : float
        Brake pressure [bar] or normal force [N] (``load_kind``).
    load_kind : {"pressure", "normal_force"}
    ramp : {"load", "speed"}
        The coordinate found by the ramp, which the model predicts (the other is held).
    weight : float
        Weight of the relative residual.
    overrides : tuple of str
        Model-file ``key=value`` items for this point only.
    source : str
    label : str
        Where the point is, for messages (``points.csv: row 3``).
    """

    boundary: str
    speed: float
    load: float
    load_kind: str = "pressure"
    ramp: str = "load"
    weight: float = 1.0
    overrides: tuple[str, ...] = ()
    source: str = ""
    label: str = ""

    def __post_init__(self) -> None:
        where = self.label or "point"
        if self.boundary not in (BOUNDARY_23, BOUNDARY_12):
            raise ParameterError(
                f"{where}: boundary",
                f"unknown boundary {self.boundary!r} (allowed: {BOUNDARY_23}, {BOUNDARY_12})",
            )
        if self.load_kind not in ("pressure", "normal_force"):
            raise ParameterError(f"{where}: load", "must be pressure [bar] or normal_force [N]")
        if self.ramp not in ("load", "speed"):
            raise ParameterError(f"{where}: ramp", "must be the load or the speed")
        unit = "bar" if self.load_kind == "pressure" else "N"
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ParameterError(
                f"{where}: speed",
                f"{self.speed:g} rad/s lies outside the map (speeds > 0 rad/s)",
            )
        if not (math.isfinite(self.load) and self.load > 0):
            raise ParameterError(
                f"{where}: {self.load_kind}",
                f"{self.load:g} {unit} lies outside the map (loads > 0 {unit})",
            )
        if not (math.isfinite(self.weight) and self.weight > 0):
            raise ParameterError(f"{where}: weight", f"must be > 0, got {self.weight:g}")

    @property
    def measured(self) -> float:
        """The measured value of the ramped coordinate [rad/s, bar or N]."""
        return self.speed if self.ramp == "speed" else self.load

    @property
    def unit(self) -> str:
        if self.ramp == "speed":
            return "rad/s"
        return "bar" if self.load_kind == "pressure" else "N"

    @property
    def quantity(self) -> str:
        """``p_c23``, ``Omega_c12``, ``N_c23`` ... of this point."""
        tail = "c23" if self.boundary == BOUNDARY_23 else "c12"
        head = {"speed": "Omega", "pressure": "p", "normal_force": "N"}[
            "speed" if self.ramp == "speed" else self.load_kind
        ]
        return f"{head}_{tail}"

    @property
    def condition(self) -> str:
        """The held coordinate, e.g. ``at 0.2 rad/s`` or ``at 8 bar``."""
        if self.ramp == "speed":
            unit = "bar" if self.load_kind == "pressure" else "N"
            text = f"at {self.load:g} {unit}"
        else:
            text = f"at {self.speed:g} rad/s"
        if self.overrides:
            text += " (" + ", ".join(self.overrides) + ")"
        return text

    @property
    def name(self) -> str:
        return f"{self.quantity} {self.condition}"


def _header(cell: str) -> tuple[str, str | None]:
    m = re.match(r"^\s*(.*?)\s*(?:\[(.*)\])?\s*$", cell)
    return m.group(1).strip().lower().replace(" ", "_"), (m.group(2) or None)


def _value(where: str, text: str, unit: str | None, target: str) -> float:

    try:
        x = float(text)
    except ValueError:
        raise ParameterError(where, f"{text!r} is not a number") from None
    if unit is None or unit == target:
        return x
    return convert(f"{x!r} {unit}", target, where)


def read_calibration_points(path: str | Path) -> list[CalibrationPoint]:
    """Read measured critical points from a CSV table (module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of CalibrationPoint

    Raises
    ------
    ParameterError
        Unreadable file, unknown column, a cell that is not a number, a point outside the map.
    """
    where = str(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            lines = [
                (i + 1, ln) for i, ln in enumerate(fh) if ln.strip() and not ln.startswith("#")
            ]
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(where, f"cannot read the points ({exc})") from None
    if len(lines) < 2:
        raise ParameterError(where, "needs a header row and at least one point")
    rows = list(csv.reader([ln for _, ln in lines]))
    header = [_header(c) for c in rows[0]]
    names = [h[0] for h in header]
    if "p_c12" in names or "p_c23" in names:
        return _from_map_table(path)
    for name in names:
        if name not in _COLUMNS:
            raise ParameterError(
                f"{where}: {name}", f"unknown column (allowed: {', '.join(_COLUMNS)})"
            )
    for need in ("boundary", "speed"):
        if need not in names:
            raise ParameterError(where, f"needs a {need} column")
    loads = [k for k in ("pressure", "normal_force") if k in names]
    if len(loads) != 1:
        raise ParameterError(where, "needs one of the columns pressure [bar] or normal_force [N]")
    load_kind = loads[0]
    col = {n: k for k, n in enumerate(names)}
    units = {n: u for n, u in header}
    out = []
    for (lineno, _), row in zip(lines[1:], rows[1:], strict=True):
        label = f"{where}: row {lineno}"
        if len(row) != len(names):
            raise ParameterError(label, f"has {len(row)} cells, the header {len(names)}")
        cell = {n: row[k].strip() for n, k in col.items()}
        b = _BOUNDARY_ALIASES.get(cell["boundary"].lower().replace(" ", ""))
        if b is None:
            raise ParameterError(
                f"{label}: boundary",
                f"{cell['boundary']!r} is not a boundary (allowed: {BOUNDARY_23}, {BOUNDARY_12})",
            )
        speed = _value(f"{label}: speed", cell["speed"], units["speed"], "rad/s")
        target = "bar" if load_kind == "pressure" else "N"
        load = _value(f"{label}: {load_kind}", cell[load_kind], units[load_kind], target)
        ramp = cell.get("ramp", "") or load_kind
        if ramp.lower() not in ("pressure", "normal_force", "load", "speed"):
            raise ParameterError(
                f"{label}: ramp", f"{ramp!r}: allowed are speed or {load_kind} (the ramped one)"
            )
        ramp = "speed" if ramp.lower() == "speed" else "load"
        weight = _value(f"{label}: weight", cell["weight"], None, "") if cell.get("weight") else 1.0
        overrides = tuple(s.strip() for s in cell.get("set", "").split(";") if s.strip())
        for item in overrides:
            if "=" not in item:
                raise ParameterError(f"{label}: set", f"{item!r}: expected key=value")
        out.append(
            CalibrationPoint(
                b,
                speed,
                load,
                load_kind,
                ramp,
                weight,
                overrides,
                cell.get("source", ""),
                label,
            )
        )
    return out


def _from_map_table(path) -> list[CalibrationPoint]:

    bp = read_boundary_points(path)
    return points_from_boundary_points(bp)


def points_from_boundary_points(bp, source: str | None = None) -> list[CalibrationPoint]:
    """Calibration points from the experimental map's boundary points (pressure ramps)."""
    out = []
    for i, w in enumerate(bp.speed):
        for name, values, b in (("p_c23", bp.p_c23, BOUNDARY_23), ("p_c12", bp.p_c12, BOUNDARY_12)):
            p = float(values[i])
            if math.isfinite(p):
                out.append(
                    CalibrationPoint(
                        b,
                        float(w),
                        p,
                        "pressure",
                        "load",
                        source=source or bp.source,
                        label=f"{bp.source}: point {i + 1} {name}",
                    )
                )
    return out


def points_from_ramps(paths, model=None, channels=None) -> list[CalibrationPoint]:
    """Calibration points from ramp files: ``creepgroan ramp --out`` results or recordings.

    A NetCDF written by ``creepgroan ramp`` carries its detected critical values
    (``p_c23``/``p_c12``, ``N_c23``/``N_c12`` or ``Omega_c23``/``Omega_c12``) and the held
    value; any other file is read as a measurement (``pressure`` up and down at constant
    ``speed``, ``torsion_angle``) and its critical pressures detected as
    ``creepgroan map-experimental`` does. Values not detected are skipped.

    Parameters
    ----------
    paths : sequence of str
    model : BrakeModel, optional
        Stick-slip scale and friction radius for the detection in recordings.
    channels : str, optional
        Channel map of the recordings.
    """

    out: list[CalibrationPoint] = []
    for path in paths:
        where = str(path)
        ds = None
        if str(path).lower().endswith(".nc"):
            ds = read_netcdf(path)
        if ds is not None and "ramp.quantity" in ds.attrs:
            quantity = str(ds.attrs["ramp.quantity"])
            fixed = float(ds.attrs["ramp.fixed"])
            fixed_quantity = str(ds.attrs["ramp.fixed_quantity"])
            found = 0
            for name in ds.data_vars:
                if not (name.endswith("_c23") or name.endswith("_c12")):
                    continue
                value = float(ds[name].values)
                if not math.isfinite(value):
                    continue
                b = BOUNDARY_23 if name.endswith("_c23") else BOUNDARY_12
                if quantity == "speed":
                    speed, load, kind, ramp = value, fixed, fixed_quantity, "speed"
                else:
                    speed, load, kind, ramp = fixed, value, quantity, "load"
                out.append(
                    CalibrationPoint(
                        b, speed, load, kind, ramp, source=where, label=f"{where}: {name}"
                    )
                )
                found += 1
            if not found:
                raise ParameterError(where, "the ramp detected no critical value")
            continue
        rec = ds if ds is not None and "pressure" in ds else None
        if rec is None:
            rec = read_measurement(path, channels, require=("pressure", "torsion_angle"))
        r = ramp_boundary(rec, model)
        pts = [
            CalibrationPoint(b, float(r.speed), float(p), "pressure", "load", source=where,
                             label=f"{where}: {name}")
            for b, p, name in ((BOUNDARY_23, r.p_c23, "p_c23"), (BOUNDARY_12, r.p_c12, "p_c12"))
            if math.isfinite(p)
        ]  # fmt: skip
        if not pts:
            raise ParameterError(where, "no critical pressure detected in the recording")
        out.extend(pts)
    return out
