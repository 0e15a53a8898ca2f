"""The experimental map of creep groan: boundary points and their polynomial regressions.

Thesis 5.4 (Fig. 5.13): at a constant motor speed ``Omega_c0,i`` the brake pressure is raised
from 0 until creep groan starts (``p_c23,i``: the II/III boundary, steady sliding loses
stability) and lowered again until it stops (``p_c12,i``: the I/II boundary, the stick-slip
cycle ceases to exist); repeated at several speeds, the points ``(Omega_c0,i, p_c12,i)`` and
``(Omega_c0,i, p_c23,i)`` are fitted by polynomial regressions, which are the boundaries of the
regions I, II and III.

Boundary points come from a table (:func:`read_boundary_points`: CSV with the header
``speed [rad/s],p_c12 [bar],p_c23 [bar]``, units converted, empty cells for a value not
measured; or TOML ``[[point]]`` tables with ``speed``, ``p_c12``, ``p_c23``, numbers or strings
with units) or from ramp recordings (:func:`boundary_points_from_ramps`). A recording's
pressure goes up and comes back down at a constant speed; creep groan is flagged with the
detector of :mod:`creepgroan.analysis.ramps` (:func:`~creepgroan.analysis.ramps.detect_groan`:
stick samples nearby and a peak-to-peak envelope above a fraction of the stick-slip scale), fed
with the measured stick flag (:func:`creepgroan.signals.events.segment_stick_slip`), the torsion
minus its slow trend, and the stick-slip scale: ``2 sqrt((Omega0/omega0)^2 + (dF r/k_theta)^2)``
from a model, or without one its lower bound ``2 Omega0 / omega_g`` (any stick-slip cycle
brings the disk to rest, so the rate amplitude is at least ``Omega0``; ``omega_g`` the groan's
angular frequency). The first start on the way up gives ``p_c23``, the last stop on the way
down ``p_c12``.

Regression (:func:`fit_boundary`): least squares of a polynomial of degree ``D`` in the scaled
speed ``s = (2 Omega - (a + b)) / (b - a)`` on the points' range ``[a, b]`` (well conditioned);
the residual variance ``sigma^2 = RSS / (n - D - 1)``, the coefficient covariance
``sigma^2 (V^T V)^-1`` and a confidence band of the fitted curve ``p(Omega) +- t_{n-D-1}
sqrt(v^T C v)`` (Student's t at the chosen level). The curves in ``Omega`` itself are given as
power-series coefficients too.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import csv
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.stats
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
    "BoundaryPoints",
    "PolynomialFit",
    "RampBoundary",
    "boundary_curve",
    "boundary_points_from_ramps",
    "compare_with_map",
    "experimental_map",
    "experimental_regions",
    "fit_boundary",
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


# ---------------------------------------------------------------------------------------------
# regression


@dataclass(frozen=True)
class PolynomialFit:
    """A least-squares polynomial ``p(Omega)`` with its uncertainty.

    Attributes
    ----------
    degree : int
    coefficients : numpy.ndarray
        In the scaled speed ``s`` (module docstring), lowest power first.
    domain : tuple of float
        ``(a, b)``: the speed range mapped to ``s`` in [-1, 1] [rad/s].
    covariance : numpy.ndarray
        Of ``coefficients`` (NaN without residual degrees of freedom).
    residual_std : float
        ``sigma`` [bar] (NaN when ``n = D + 1``).
    dof : int
        ``n - D - 1``.
    n_points : int
    """

    degree: int
    coefficients: np.ndarray
    domain: tuple[float, float]
    covariance: np.ndarray
    residual_std: float
    dof: int
    n_points: int

    def _scaled(self, speed) -> np.ndarray:
        a, b = self.domain
        x = np.asarray(speed, dtype=float)
        return (2.0 * x - (a + b)) / (b - a) if b > a else x - a

    def _design(self, speed) -> np.ndarray:
        s = np.atleast_1d(self._scaled(speed))
        return np.vander(s, self.degree + 1, increasing=True)

    def __call__(self, speed) -> np.ndarray:
        """``p(Omega)`` [bar]."""
        return self._design(speed) @ self.coefficients

    def standard_error(self, speed) -> np.ndarray:
        """Standard error of the fitted curve at ``speed`` [bar]."""
        v = self._design(speed)
        return np.sqrt(np.einsum("ij,jk,ik->i", v, self.covariance, v))

    def band(self, speed, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Confidence band of the curve (Student's t with ``dof`` degrees of freedom)."""
        if not 0 < confidence < 1:
            raise ParameterError("confidence", f"must lie in (0, 1), got {confidence!r}")
        y = self(speed)
        if self.dof < 1:
            nan = np.full_like(y, np.nan)
            return nan, nan
        h = scipy.stats.t.ppf(0.5 + 0.5 * confidence, self.dof) * self.standard_error(speed)
        return y - h, y + h

    def power_coefficients(self) -> np.ndarray:
        """Coefficients in ``Omega`` itself, lowest power first: ``p = sum c_k Omega^k``."""
        a, b = self.domain
        if b > a:
            poly = np.polynomial.Polynomial(self.coefficients, domain=[a, b], window=[-1, 1])
            coef = poly.convert().coef
        else:  # one speed: s = Omega - a
            coef = np.polynomial.Polynomial(self.coefficients)(
                np.polynomial.Polynomial([-a, 1.0])
            ).coef
        out = np.zeros(self.degree + 1)
        out[: coef.size] = coef
        return out


def fit_boundary(speed, pressure, degree: int = 2) -> PolynomialFit:
    """Least-squares polynomial of one boundary (module docstring).

    Parameters
    ----------
    speed : array_like
        [rad/s].
    pressure : array_like
        Critical pressures [bar] (NaN entries are left out).
    degree : int, default 2
        ``D >= 0``; needs at least ``D + 1`` points (``D + 2`` for a confidence band) at
        ``D + 1`` distinct speeds.

    Returns
    -------
    PolynomialFit
    """
    if int(degree) != degree or degree < 0:
        raise ParameterError("degree", f"must be an integer >= 0, got {degree!r}")
    degree = int(degree)
    w = np.asarray(speed, dtype=float).ravel()
    p = np.asarray(pressure, dtype=float).ravel()
    if w.shape != p.shape:
        raise ParameterError("points", "speed and pressure must have equal length")
    keep = np.isfinite(w) & np.isfinite(p)
    w, p = w[keep], p[keep]
    n = w.size
    if np.unique(w).size < degree + 1:
        raise ParameterError(
            "degree",
            f"a degree-{degree} polynomial needs points at {degree + 1} or more distinct "
            f"speeds, got {np.unique(w).size}",
        )
    a, b = float(np.min(w)), float(np.max(w))
    s = (2.0 * w - (a + b)) / (b - a) if b > a else w - a
    v = np.vander(s, degree + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(v, p, rcond=None)
    dof = n - degree - 1
    resid = p - v @ coef
    if dof >= 1:
        sigma2 = float(resid @ resid) / dof
        cov = sigma2 * np.linalg.inv(v.T @ v)
        sigma = math.sqrt(sigma2)
    else:
        cov = np.full((degree + 1, degree + 1), np.nan)
        sigma = math.nan
    return PolynomialFit(degree, coef, (a, b), cov, sigma, dof, n)


def experimental_map(
    points: BoundaryPoints,
    degree: int = 2,
    *,
    confidence: float = 0.95,
    speed=None,
    n_speed: int = 200,
) -> xr.Dataset:
    """The experimental map: both boundaries fitted and evaluated on a speed grid.

    Parameters
    ----------
    points : BoundaryPoints
    degree : int, default 2
        Polynomial degree (the same for both boundaries; a boundary with too few points for
        it is fitted with the highest degree its points allow and the fact recorded).
    confidence : float, default 0.95
        Level of the confidence bands.
    speed : array_like, optional
        Evaluation speeds [rad/s]; default ``n_speed`` points over the measured range.
    n_speed : int, default 200

    Returns
    -------
    xarray.Dataset
        Dims ``speed`` (grid), ``point`` (the measured points), ``power`` (coefficients):
        ``p_c12_fit``, ``p_c12_lower``, ``p_c12_upper`` (and ``p_c23_...``) [bar] on ``speed``;
        ``point_speed``, ``point_p_c12``, ``point_p_c23`` [bar] on ``point``; ``p_c12_coef``
        (power series in ``Omega``, lowest first) on ``power``; attributes ``degree``,
        ``confidence``, per boundary ``<name>.residual_std`` [bar], ``<name>.dof``,
        ``<name>.n_points``, ``<name>.degree``.
    """
    if not 0 < confidence < 1:
        raise ParameterError("confidence", f"must lie in (0, 1), got {confidence!r}")
    fits = {}
    for name in BOUNDARIES:
        w, p = points.boundary(name)
        if w.size == 0:
            continue
        d = min(int(degree), np.unique(w).size - 1)
        fits[name] = fit_boundary(w, p, d)
    if not fits:
        raise ParameterError(points.source or "points", "no boundary point at all")
    if speed is None:
        lo, hi = float(np.min(points.speed)), float(np.max(points.speed))
        grid = np.linspace(lo, hi, int(n_speed)) if hi > lo else np.array([lo])
    else:
        grid = np.atleast_1d(np.asarray(speed, dtype=float))
    data = {
        "point_speed": ("point", points.speed, {"units": "rad/s", "long_name": "motor speed"}),
        "point_p_c12": ("point", points.p_c12, {"units": "bar", "long_name": BOUNDARIES["p_c12"]}),
        "point_p_c23": ("point", points.p_c23, {"units": "bar", "long_name": BOUNDARIES["p_c23"]}),
    }
    attrs = {
        "degree": int(degree),
        "confidence": float(confidence),
        "source": points.source,
        "creepgroan_kind": "experimental-map",
    }
    power = np.arange(int(degree) + 1)
    for name, fit in fits.items():
        lower, upper = fit.band(grid, confidence)
        data[f"{name}_fit"] = (
            "speed",
            fit(grid),
            {"units": "bar", "long_name": f"polynomial regression, {BOUNDARIES[name]}"},
        )
        data[f"{name}_lower"] = (
            "speed",
            lower,
            {"units": "bar", "long_name": f"{confidence:.0%} confidence band, lower"},
        )
        data[f"{name}_upper"] = (
            "speed",
            upper,
            {"units": "bar", "long_name": f"{confidence:.0%} confidence band, upper"},
        )
        coef = np.full(power.size, np.nan)
        coef[: fit.degree + 1] = fit.power_coefficients()
        data[f"{name}_coef"] = (
            "power",
            coef,
            {"long_name": "coefficients of p(Omega) = sum c_k Omega^k [bar (s/rad)^k]"},
        )
        attrs[f"{name}.residual_std"] = float(fit.residual_std)
        attrs[f"{name}.dof"] = int(fit.dof)
        attrs[f"{name}.n_points"] = int(fit.n_points)
        attrs[f"{name}.degree"] = int(fit.degree)
        attrs[f"{name}.domain"] = np.asarray(fit.domain, dtype=float)
    return xr.Dataset(
        data,
        coords={
            "speed": ("speed", grid, {"units": "rad/s", "long_name": "motor speed"}),
            "power": ("power", power),
        },
        attrs=attrs,
    )


def boundary_curve(exp: xr.Dataset, name: str, speed) -> np.ndarray:
    """A fitted boundary of an experimental map evaluated at ``speed`` [bar].

    The polynomial itself (``<name>_coef``), not an interpolation of the stored grid; NaN
    where the boundary was not fitted.
    """
    w = np.atleast_1d(np.asarray(speed, dtype=float))
    key = f"{name}_coef"
    if key not in exp:
        return np.full(w.size, np.nan)
    coef = np.asarray(exp[key].values, dtype=float)
    coef = coef[np.isfinite(coef)]
    return np.polynomial.polynomial.polyval(w, coef)


def experimental_regions(exp: xr.Dataset, speed, pressure) -> np.ndarray:
    """Regions I/II/III (1/2/3) the experimental boundaries imply on a speed x pressure grid.

    Below ``p_c12``: I; between: II; above ``p_c23``: III (a missing boundary leaves the
    region it would separate undecided as 0; speeds outside the fitted range are 0 too).

    Parameters
    ----------
    exp : xarray.Dataset
        From :func:`experimental_map`.
    speed, pressure : array_like
        Grid axes [rad/s], [bar].

    Returns
    -------
    numpy.ndarray of int8, shape (len(speed), len(pressure))
    """
    w = np.atleast_1d(np.asarray(speed, dtype=float))
    p = np.atleast_1d(np.asarray(pressure, dtype=float))
    grid = exp["speed"].values
    inside = (w >= grid.min() - 1e-12) & (w <= grid.max() + 1e-12)

    c12, c23 = boundary_curve(exp, "p_c12", w), boundary_curve(exp, "p_c23", w)
    out = np.zeros((w.size, p.size), dtype=np.int8)
    P = p[None, :]
    lo, hi = c12[:, None], c23[:, None]
    out[np.isfinite(lo) & (P < lo)] = 1
    out[np.isfinite(lo) & np.isfinite(hi) & (P >= lo) & (P < hi)] = 2
    out[np.isfinite(hi) & (P >= hi)] = 3
    out[~inside, :] = 0
    return out


def compare_with_map(exp: xr.Dataset, sim: xr.Dataset) -> dict[str, float]:
    """How well the experimental boundaries match a simulated map (Fig. 5.13 vs 5.10).

    Parameters
    ----------
    exp : xarray.Dataset
        From :func:`experimental_map`.
    sim : xarray.Dataset
        A map from :func:`creepgroan.analysis.maps.creep_groan_map` over speed x pressure.

    Returns
    -------
    dict
        ``rms_12``, ``rms_23``: RMS difference of the fitted curves and the map's
        ``boundary_12``/``boundary_23`` over the common speeds [bar] (NaN if none);
        ``agreement``: fraction of the map's cells in regions 1-3 inside the fitted speed range
        where the experimental regions agree; ``cells``: how many cells were compared.
    """
    if "pressure" not in sim.dims:
        raise ParameterError(
            "map", "the simulated map must be over speed x pressure to compare with p_c12/p_c23"
        )
    w = sim["speed"].values
    grid = exp["speed"].values
    inside = (w >= grid.min() - 1e-12) & (w <= grid.max() + 1e-12)
    out: dict[str, float] = {}
    for name, var in (("12", "boundary_12"), ("23", "boundary_23")):
        key = f"p_c{name}_fit"
        if key not in exp or var not in sim:
            out[f"rms_{name}"] = math.nan
            continue
        fit = boundary_curve(exp, key[: -len("_fit")], w[inside])
        ref = sim[var].values[inside]
        ok = np.isfinite(fit) & np.isfinite(ref)
        out[f"rms_{name}"] = (
            float(np.sqrt(np.mean((fit[ok] - ref[ok]) ** 2))) if ok.any() else math.nan
        )
    regions = experimental_regions(exp, w, sim["pressure"].values)
    sim_regions = np.asarray(sim["region"].transpose("speed", "pressure").values)
    sim_regions = np.where(sim_regions == 4, 3, sim_regions)  # unstable either way
    mask = (regions > 0) & np.isin(sim_regions, (1, 2, 3))
    out["cells"] = float(np.count_nonzero(mask))
    out["agreement"] = (
        float(np.mean(regions[mask] == sim_regions[mask])) if mask.any() else math.nan
    )
    return out
