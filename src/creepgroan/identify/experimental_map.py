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

The boundary points (tables, ramp recordings) live in :mod:`creepgroan.identify.boundary_points`
(re-exported here). This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.stats
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.identify.boundary_points import (
    BOUNDARIES,
    BoundaryPoints,
    RampBoundary,
    boundary_points_from_ramps,
    ramp_boundary,
    read_boundary_points,
)
from creepgroan.io.measurements import read_measurement

__all__ = [
    "BOUNDARIES",
    "BoundaryPoints",
    "ExperimentalMap",
    "PolynomialFit",
    "RampBoundary",
    "boundary_curve",
    "boundary_points_from_ramps",
    "compare_with_map",
    "experimental_map",
    "experimental_regions",
    "fit_boundary",
    "is_points_table",
    "map_from_measurements",
    "ramp_boundary",
    "read_boundary_points",
]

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


# ---------------------------------------------------------------------------------------------
# the pipeline of ``creepgroan map-experimental``


def is_points_table(path: str | Path) -> bool:
    """Whether ``path`` is a table of boundary points (TOML, or CSV naming p_c12/p_c23)
    rather than a ramp recording."""
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        return True
    if suffix not in (".csv", ".txt"):
        return False
    try:
        with open(path, encoding="utf-8-sig") as fh:
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    return "p_c12" in line or "p_c23" in line
    except (OSError, UnicodeDecodeError):
        return False
    return False


def _poly_text(name: str, coef) -> str:
    terms = []
    for k, c in enumerate(coef):
        if not math.isfinite(c):
            continue
        power = "" if k == 0 else (" Omega" if k == 1 else f" Omega^{k}")
        terms.append(f"{c:+.4g}{power}")
    body = " ".join(terms).lstrip("+")
    return f"{name}(Omega) = {body} bar"


def _bar(x: float, digits: str = ".4g", missing: str = "n/a") -> str:
    return missing if not math.isfinite(x) else f"{x:{digits}} bar"


@dataclass(frozen=True)
class ExperimentalMap:
    """The experimental map with the points it was fitted to and, optionally, a simulated map.

    Attributes
    ----------
    dataset : xarray.Dataset
        :func:`experimental_map`'s output (with ``compare.*`` attributes when compared).
    ramps : tuple of (str, RampBoundary)
        The ramp recordings read and their boundary points (empty for a table).
    degree : int
        The degree asked for.
    over : xarray.Dataset or None
        The simulated map compared with.
    over_name : str
        Where it came from.
    """

    dataset: xr.Dataset
    ramps: tuple = ()
    degree: int = 2
    over: xr.Dataset | None = None
    over_name: str = ""

    def summary(self) -> str:
        """The recordings' points, each boundary's polynomial, the comparison."""
        exp = self.dataset
        lines = [
            f"{path}: Omega = {r.speed:.4g} rad/s  p_c23 = {_bar(r.p_c23, missing='not detected')}"
            f"  p_c12 = {_bar(r.p_c12, missing='not detected')}"
            for path, r in self.ramps
        ]
        for name in BOUNDARIES:
            if f"{name}_coef" not in exp:
                lines.append(f"{name}: no points")
                continue
            d = exp.attrs[f"{name}.degree"]
            note = "" if d == self.degree else f", degree lowered to {d} (too few speeds)"
            resid = _bar(exp.attrs[f"{name}.residual_std"], ".3g")
            lines.append(
                f"{_poly_text(name, exp[f'{name}_coef'].values)}  "
                f"({exp.attrs[f'{name}.n_points']} points, residual {resid}{note})"
            )
        if self.over is not None:
            agree = exp.attrs["compare.agreement"]
            atext = "n/a" if not math.isfinite(agree) else f"{100 * agree:.1f} %"
            lines.append(
                f"against {self.over_name}: RMS difference I/II "
                f"{_bar(exp.attrs['compare.rms_12'], '.3g')}, II/III "
                f"{_bar(exp.attrs['compare.rms_23'], '.3g')}; regions agree on {atext} of "
                f"{int(exp.attrs['compare.cells'])} cells"
            )
        return "\n".join(lines)

    def to_dataset(self) -> xr.Dataset:
        """The fitted boundaries (:func:`experimental_map`'s Dataset)."""
        return self.dataset

    def plot(self):
        """Thesis Fig. 5.13: the points, the boundaries and their bands (over the map)."""
        from creepgroan.plot.measurements import plot_experimental_map

        return plot_experimental_map(self.dataset, self.over)


def map_from_measurements(
    points,
    *,
    degree: int = 2,
    confidence: float = 0.95,
    channels=None,
    model=None,
    over: xr.Dataset | None = None,
    over_name: str = "the map",
) -> ExperimentalMap:
    """The experimental map from one table of boundary points or from ramp recordings.

    Parameters
    ----------
    points : sequence of str or Path
        One table (:func:`read_boundary_points`), or ramp recordings
        (:func:`~creepgroan.io.measurements.read_measurement` with ``channels``, each giving
        one point by :func:`ramp_boundary`).
    degree : int, default 2
        Polynomial degree, 0..10.
    confidence : float, default 0.95
        Level of the confidence bands, in (0, 1).
    channels : ChannelMap, str or Path, optional
        The recordings' channel map.
    model : BrakeModel, optional
        Stick-slip scale and friction radius for the recordings (:func:`ramp_boundary`).
    over : xarray.Dataset, optional
        A simulated map over speed x pressure to compare with (:func:`compare_with_map`).
    over_name : str
        What to call it in the summary.

    Returns
    -------
    ExperimentalMap
    """
    if isinstance(degree, bool) or degree != int(degree) or not 0 <= degree <= 10:
        raise ParameterError("degree", f"expected an integer 0..10, got {degree!r}")
    if not (math.isfinite(confidence) and 0 < confidence < 1):
        raise ParameterError("confidence", f"must lie in (0, 1), got {confidence!r}")
    if over is not None and ("region" not in over or "pressure" not in over.dims):
        raise ParameterError(
            over_name, "not a map of creep groan over speed x pressure (creepgroan map --out)"
        )
    points = [str(p) for p in points]
    tables = [p for p in points if is_points_table(p)]
    ramps = []
    if tables:
        if len(points) != 1:
            raise ParameterError(
                "POINTS", "give one table of boundary points, or only ramp recordings"
            )
        found = read_boundary_points(tables[0])
    else:
        for path in points:
            ds = read_measurement(path, channels, require=("pressure", "torsion_angle"))
            ramps.append((path, ramp_boundary(ds, model)))
        found = BoundaryPoints(
            [r.speed for _, r in ramps],
            [r.p_c12 for _, r in ramps],
            [r.p_c23 for _, r in ramps],
            ", ".join(points),
        )
    exp = experimental_map(found, int(degree), confidence=confidence)
    if over is not None:
        exp.attrs.update({f"compare.{k}": float(v) for k, v in compare_with_map(exp, over).items()})
    return ExperimentalMap(exp, tuple(ramps), int(degree), over, over_name)
