"""Boundary points of the experimental map: from a table or from ramp recordings (thesis 5.4).

A point is a motor speed with the pressures where creep groan starts on the way up
(``p_c23``, the II/III boundary) and stops on the way down (``p_c12``, the I/II boundary).
:func:`read_boundary_points` reads them from a CSV table (header ``speed [rad/s],p_c12
[bar],p_c23 [bar]``, units converted, empty cells for a value not measured) or TOML
``[[point]]`` tables; :func:`ramp_boundary` finds them in one pressure-ramp recording with the
groan detector of the ramps, and :func:`boundary_points_from_ramps` in several. The
regression and the map: :mod:`creepgroan.identify.experimental_map`.
"""

from __future__ import annotations

import csv
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.analysis.ramps import stick_slip_reference
from creepgroan.errors import ParameterError
from creepgroan.io.measurements import convert_values
from creepgroan.io.units import convert
from creepgroan.signals.derivative import DEFAULT_CUTOFF, lowpass
from creepgroan.signals.events import find_events, segment_stick_slip
from creepgroan.signals.groan import detect_groan, transitions

__all__ = [
    "BOUNDARIES",
    "TREND_CUTOFF",
    "BoundaryPoints",
    "RampBoundary",
    "boundary_points_from_ramps",
    "ramp_boundary",
    "read_boundary_points",
]

#: The two boundaries: name -> (meaning, region below, region above).
BOUNDARIES = {
    "p_c12": "I/II boundary: groan stops on the way down (the stick-slip cycle ceases to exist)",
    "p_c23": "II/III boundary: groan starts on the way up (steady sliding loses stability)",
}

#: Slow trend removed from the torsion angle before the envelope [Hz].
TREND_CUTOFF = 2.0


@dataclass(frozen=True)
class BoundaryPoints:
    """Measured boundary points of the map.

    Attributes
    ----------
    speed : numpy.ndarray
        Motor speed of each point [rad/s].
    p_c12, p_c23 : numpy.ndarray
        Critical pressures at that speed [bar]; NaN where not measured.
    source : str
        Where they came from.
    """

    speed: np.ndarray
    p_c12: np.ndarray
    p_c23: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        w = np.atleast_1d(np.asarray(self.speed, dtype=float))
        a = np.atleast_1d(np.asarray(self.p_c12, dtype=float))
        b = np.atleast_1d(np.asarray(self.p_c23, dtype=float))
        if not (w.shape == a.shape == b.shape) or w.ndim != 1:
            raise ParameterError(
                self.source or "points", "speed, p_c12 and p_c23 must be 1-d of equal length"
            )
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError(self.source or "points", "speeds must be finite and >= 0")
        for name, x in (("p_c12", a), ("p_c23", b)):
            if np.any(np.isinf(x)) or np.any(x[np.isfinite(x)] < 0):
                raise ParameterError(
                    self.source or "points", f"{name} must be >= 0 bar (empty: not measured)"
                )
        object.__setattr__(self, "speed", w)
        object.__setattr__(self, "p_c12", a)
        object.__setattr__(self, "p_c23", b)

    def boundary(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``(speed, pressure)`` of the measured points of one boundary (``"p_c12"``...)."""
        p = getattr(self, name)
        keep = np.isfinite(p)
        return self.speed[keep], p[keep]


def _table_value(where: str, value, unit: str) -> float:

    if value is None or (isinstance(value, str) and not value.strip()):
        return math.nan
    return convert(value, unit, where)


def read_boundary_points(path: str | Path) -> BoundaryPoints:
    """Boundary points from a CSV or TOML table (module docstring).

    Parameters
    ----------
    path : str or Path
        ``.csv`` with the columns ``speed``, ``p_c12``, ``p_c23`` (headers ``name [unit]``;
        ``rpm``, ``MPa`` etc. converted) or ``.toml`` with ``[[point]]`` tables.

    Returns
    -------
    BoundaryPoints
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise ParameterError(where, "no such file")
    suffix = path.suffix.lower()
    rows: list[tuple[float, float, float]] = []
    if suffix == ".toml":
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ParameterError(where, f"not valid TOML ({exc})") from None
        points = doc.get("point")
        if not isinstance(points, list) or not points:
            raise ParameterError(where, "needs [[point]] tables with speed, p_c12, p_c23")
        for k, pt in enumerate(points):
            w = f"{where}: point[{k}]"
            if not isinstance(pt, dict) or "speed" not in pt:
                raise ParameterError(w, "needs speed (rad/s) and p_c12 and/or p_c23 (bar)")
            for key in pt:
                if key not in ("speed", "p_c12", "p_c23"):
                    raise ParameterError(f"{w}.{key}", "unknown key; allowed: speed, p_c12, p_c23")
            rows.append(
                (
                    _table_value(f"{w}.speed", pt["speed"], "rad/s"),
                    _table_value(f"{w}.p_c12", pt.get("p_c12"), "bar"),
                    _table_value(f"{w}.p_c23", pt.get("p_c23"), "bar"),
                )
            )
    elif suffix in (".csv", ".txt"):
        header, data = _read_table_csv(where)
        cols = {}
        for key, unit in (("speed", "rad/s"), ("p_c12", "bar"), ("p_c23", "bar")):
            if key not in header:
                if key == "speed":
                    raise ParameterError(where, "needs a speed column (speed [rad/s])")
                continue
            k, u = header[key]
            cols[key] = convert_values(data[:, k], u or unit, unit, f"{where}: {key}")
        n = data.shape[0]
        for key in ("p_c12", "p_c23"):
            cols.setdefault(key, np.full(n, np.nan))
        if "p_c12" not in header and "p_c23" not in header:
            raise ParameterError(where, "needs a p_c12 and/or p_c23 column [bar]")
        rows = list(zip(cols["speed"], cols["p_c12"], cols["p_c23"], strict=True))
    else:
        raise ParameterError(where, f"expected a .csv or .toml table, got {suffix!r}")
    r = np.asarray(rows, dtype=float).reshape(-1, 3)
    return BoundaryPoints(r[:, 0], r[:, 1], r[:, 2], where)


def _read_table_csv(where: str):

    try:
        with open(where, encoding="utf-8-sig", newline="") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(where, f"cannot read the file ({exc})") from None
    if len(lines) < 2:
        raise ParameterError(where, "needs a header row and at least one row of points")
    delim = "," if "," in lines[0] else (";" if ";" in lines[0] else "\t")
    reader = list(csv.reader([ln.rstrip("\r\n") for ln in lines], delimiter=delim))
    header = {}
    for k, cell in enumerate(reader[0]):
        m = re.match(r"^\s*(.*?)\s*(?:\[(.*)\])?\s*$", cell)
        name, unit = m.group(1), (m.group(2) or None)
        header[name] = (k, unit)
    data = np.full((len(reader) - 1, len(reader[0])), np.nan)
    for i, row in enumerate(reader[1:]):
        if len(row) != len(reader[0]):
            raise ParameterError(
                where, f"row {i + 2} has {len(row)} cells, the header {len(reader[0])}"
            )
        for k, cell in enumerate(row):
            cell = cell.strip()
            if not cell:
                continue
            try:
                data[i, k] = float(cell)
            except ValueError:
                raise ParameterError(where, f"row {i + 2}: {cell!r} is not a number") from None
    return header, data


# ---------------------------------------------------------------------------------------------
# from ramp recordings


@dataclass(frozen=True)
class RampBoundary:
    """Critical pressures read off one ramp recording.

    Attributes
    ----------
    speed : float
        Median motor speed [rad/s].
    p_c23, p_c12 : float
        Pressure where groan starts on the way up / stops on the way down [bar] (NaN: not
        seen).
    t_c23, t_c12 : float
        Their times [s].
    groan : numpy.ndarray of bool
        Samples in groan.
    envelope : numpy.ndarray
        Peak-to-peak torsion over the window [rad].
    reference : float
        Stick-slip scale used [rad].
    source : str
    """

    speed: float
    p_c23: float
    p_c12: float
    t_c23: float
    t_c12: float
    groan: np.ndarray = field(repr=False)
    envelope: np.ndarray = field(repr=False)
    reference: float = math.nan
    source: str = ""


def ramp_boundary(
    ds: xr.Dataset,
    model=None,
    *,
    threshold: float = 0.3,
    window: float | None = None,
    min_duration: float | None = None,
    radius: float | None = None,
) -> RampBoundary:
    """``p_c23`` and ``p_c12`` of one pressure ramp recording (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        A measurement with ``pressure`` [bar], ``speed`` [rad/s] and ``torsion_angle`` [rad]
        (optionally ``pad_acceleration``): the pressure up and back down at constant speed.
    model : BrakeModel, optional
        For the stick-slip scale of :func:`creepgroan.analysis.ramps.stick_slip_reference`
        and the friction radius; without one the model-free lower bound is used.
    threshold : float, default 0.3
        Groan where the envelope exceeds this fraction of the scale.
    window : float, optional
        Envelope window [s]; default 4 periods of the groan (or the shaft) frequency.
    min_duration : float, optional
        Shortest groan or pause kept [s] (:func:`~creepgroan.analysis.ramps.detect_groan`).
    radius : float, optional
        Friction radius [m] for the sliding-velocity segmentation (default the model's).

    Returns
    -------
    RampBoundary
    """

    source = str(ds.attrs.get("source", "recording"))
    for name in ("pressure", "speed", "torsion_angle"):
        if name not in ds:
            raise ParameterError(source, f"a ramp recording needs a {name} channel")
    t = np.asarray(ds["time"].values, dtype=float)
    fs = (t.size - 1) / (t[-1] - t[0])
    w_raw = np.asarray(ds["speed"].values, dtype=float)
    speed = float(np.median(w_raw))
    if not speed > 0:
        raise ParameterError(source, f"the motor speed must be > 0 rad/s, got {speed:g}")
    if np.ptp(lowpass(w_raw, fs, min(1.0, 0.2 * fs))) > 0.05 * speed:
        raise ParameterError(source, "the motor speed varies by more than 5 %: not a pressure ramp")
    p = lowpass(np.asarray(ds["pressure"].values, dtype=float), fs, min(TREND_CUTOFF, 0.2 * fs))
    if radius is None and model is not None:
        radius = float(model.structure.shaft.radius)
    seg = segment_stick_slip(ds, radius=radius, cutoff=min(DEFAULT_CUTOFF, 0.25 * fs))
    angle = np.asarray(ds["torsion_angle"].values, dtype=float)
    oscillation = angle - lowpass(angle, fs, min(TREND_CUTOFF, 0.2 * fs))
    events = find_events(ds, seg)
    freqs = [e.cycle_frequency for e in events if math.isfinite(e.cycle_frequency)]
    if model is not None:
        sh = model.structure.shaft
        omega = math.sqrt(sh.stiffness / sh.inertia)
        n_force = model.pressure_to_force(p) if model.pressure_area is not None else None
        if n_force is not None:
            reference = stick_slip_reference(model, np.full(t.size, speed), n_force)
        else:
            reference = np.full(t.size, 2.0 * speed / omega)
    else:
        f_g = float(np.median(freqs)) if freqs else math.nan
        omega = 2.0 * math.pi * f_g if math.isfinite(f_g) else math.nan
        reference = np.full(t.size, 2.0 * speed / omega if math.isfinite(omega) else np.inf)
    if window is None:
        window = 4.0 * 2.0 * math.pi / omega if math.isfinite(omega) else 0.1
    top = int(np.argmax(p))
    if not np.all(np.isfinite(reference)):
        groan = np.zeros(t.size, dtype=bool)
        envelope = np.zeros(t.size)
    else:
        groan, envelope = detect_groan(
            oscillation, seg.stick, reference, fs, window, threshold, min_duration
        )
    events_g = transitions(t, groan)
    starts_up = [tt for tt, kind in events_g if kind == "start" and tt < t[top]]
    stops_down = [tt for tt, kind in events_g if kind == "stop" and tt >= t[top]]
    t23 = starts_up[0] if starts_up else math.nan
    t12 = stops_down[-1] if stops_down else math.nan

    def at(tt):
        return float(np.interp(tt, t, p)) if math.isfinite(tt) else math.nan

    return RampBoundary(
        speed=speed,
        p_c23=at(t23),
        p_c12=at(t12),
        t_c23=float(t23),
        t_c12=float(t12),
        groan=groan,
        envelope=envelope,
        reference=float(np.median(reference)),
        source=source,
    )


def boundary_points_from_ramps(recordings, model=None, **kwargs) -> BoundaryPoints:
    """Boundary points from several ramp recordings (one per speed).

    Parameters
    ----------
    recordings : iterable of xarray.Dataset
        Measurements (:func:`creepgroan.io.measurements.read_measurement`).
    model : BrakeModel, optional
        See :func:`ramp_boundary`.
    **kwargs
        Passed to :func:`ramp_boundary`.

    Returns
    -------
    BoundaryPoints
    """
    res = [ramp_boundary(ds, model, **kwargs) for ds in recordings]
    if not res:
        raise ParameterError("recordings", "no ramp recording given")
    return BoundaryPoints(
        np.array([r.speed for r in res]),
        np.array([r.p_c12 for r in res]),
        np.array([r.p_c23 for r in res]),
        ", ".join(r.source for r in res),
    )
