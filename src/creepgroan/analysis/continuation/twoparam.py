"""The I/II and II/III boundary curves over speed x load, traced point by point from branches.

At each speed of the curve:

* II/III (Hopf): the load where the largest real part of the eigenvalues of steady
  sliding crosses zero, bracketed around the previous speed's value (the first one
  from a scan of the load range) and found by Brent's method;
* I/II (fold): the branch of periodic orbits from that Hopf point, continued in the
  load until its first fold (the saddle-node of cycles where the unstable cycle meets
  the stable stick-slip cycle), the fold located on the parabola through the orbits
  around it.

So each point of the I/II curve is a fold of the one-parameter continuation, not a
bisection of simulations, and the curves need no grid. They are traced speed by speed
(a natural-parameter continuation of the two special points); a pseudo-arclength
continuation of the fold itself in both parameters is not done, so a curve that turns
back in speed is followed only as far as it is a function of the speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.analysis.continuation.driver import (
    ContinuationSettings,
    continue_orbits,
    hopf_mode,
    hopf_parameter,
)
from creepgroan.analysis.continuation.family import OPERATING_UNITS, Family
from creepgroan.errors import ParameterError, SolverError
from creepgroan.models import BrakeModel

BOUNDARIES = ("I/II", "II/III")


@dataclass(frozen=True)
class BoundaryCurve:
    """A boundary of the map of creep groan over the speed.

    Attributes
    ----------
    boundary : str
        ``I/II`` (fold of the periodic orbits) or ``II/III`` (Hopf point).
    speed : ndarray
        [rad/s].
    load : ndarray
        The boundary load at each speed (NaN where none was found).
    load_kind : str
        ``pressure`` [bar] or ``normal_force`` [N].
    hopf : ndarray
        The II/III load at each speed (the start of each branch).
    period : ndarray
        Period of the orbit at the fold (I/II) or ``2 pi / omega_H`` (II/III) [s].
    model_name : str
    """

    boundary: str
    speed: np.ndarray
    load: np.ndarray
    load_kind: str
    hopf: np.ndarray
    period: np.ndarray
    model_name: str = ""

    @property
    def unit(self) -> str:
        return OPERATING_UNITS[self.load_kind]

    def summary(self) -> str:
        ok = np.isfinite(self.load)
        lines = [
            f"{self.boundary} boundary by continuation: {int(ok.sum())} of {self.speed.size} "
            f"speeds from {self.speed[0]:g} to {self.speed[-1]:g} rad/s"
        ]
        for w, x, h in zip(self.speed, self.load, self.hopf, strict=True):
            extra = f" (Hopf {h:.6g} {self.unit})" if self.boundary == "I/II" else ""
            lines.append(f"  speed {w:.6g} rad/s: {self.load_kind} {x:.6g} {self.unit}{extra}")
        return "\n".join(lines)

    def to_dataset(self) -> xr.Dataset:
        name = "boundary_12" if self.boundary == "I/II" else "boundary_23"
        long = "I/II boundary (fold of periodic orbits)" if name == "boundary_12" else (
            "II/III boundary (Hopf point)"
        )  # fmt: skip
        return xr.Dataset(
            {
                name: ("speed", self.load, {"units": self.unit, "long_name": long}),
                "hopf": ("speed", self.hopf, {"units": self.unit, "long_name": "Hopf point"}),
                "period": ("speed", self.period, {"units": "s"}),
            },
            coords={"speed": ("speed", self.speed, {"units": "rad/s"})},
            attrs={
                "boundary": self.boundary,
                "load_kind": self.load_kind,
                "model_name": self.model_name,
                "method": "continuation",
            },
        )

    def plot(self):
        from creepgroan.plot.continuation import plot_boundary_curve

        return plot_boundary_curve(self)


def _load_range(model: BrakeModel, kind: str) -> tuple[float, float]:
    return (0.01, 200.0) if kind == "pressure" else (1.0, 1e5)


def boundary_curve(
    model: BrakeModel,
    boundary: str,
    speed_lo: float,
    speed_hi: float,
    *,
    points: int = 12,
    pressure: float | None = None,
    normal_force: float | None = None,
    load_range: tuple[float, float] | None = None,
    settings: ContinuationSettings | None = None,
    progress=None,
) -> BoundaryCurve:
    """The ``I/II`` or ``II/III`` boundary at ``points`` speeds in ``[speed_lo, speed_hi]``.

    Parameters
    ----------
    model : BrakeModel
        Smooth friction law; its load kind (pressure or normal force) is the curve's.
    boundary : {"I/II", "II/III"}
    speed_lo, speed_hi : float
        [rad/s], ``0 < speed_lo < speed_hi``.
    points : int
        Speeds, spaced evenly.
    pressure, normal_force : float, optional
        Not used (the load is the curve's unknown); accepted so that a held value is
        refused with a clear message.
    load_range : (float, float), optional
        Where the Hopf point is searched at the first speed (default 0.01-200 bar or
        1-1e5 N).
    """
    if boundary not in BOUNDARIES:
        raise ParameterError("--boundary", f"must be I/II or II/III, got {boundary!r}")
    if pressure is not None or normal_force is not None:
        raise ParameterError("--at", "the boundary's load is the unknown: hold nothing")
    if not 0 < speed_lo < speed_hi or not math.isfinite(speed_hi):
        raise ParameterError("--speed", f"needs 0 < A < B, got {speed_lo:g}:{speed_hi:g}")
    if points < 2:
        raise ParameterError("points", "needs at least two speeds")
    kind = "pressure" if model.operating.pressure is not None else "normal_force"
    base = settings or ContinuationSettings()
    settings = ContinuationSettings(**{**base.__dict__, "stop_at_fold": True})
    speeds = np.linspace(speed_lo, speed_hi, points)
    lo, hi = load_range or _load_range(model, kind)
    load = np.full(points, np.nan)
    hopf = np.full(points, np.nan)
    period = np.full(points, np.nan)
    prev_h = prev_f = None
    for i, w in enumerate(speeds):
        fam = Family.of(model, kind, speed=float(w))
        if prev_h is None:
            a, b = lo, hi
        else:
            a, b = max(lo, 0.7 * prev_h), min(hi, 1.4 * prev_h)
        try:
            p_h = hopf_parameter(fam, a, b, scan=24 if prev_h is not None else 96)
            if p_h is None and prev_h is not None:
                p_h = hopf_parameter(fam, lo, hi, scan=96)
        except (ParameterError, SolverError):
            p_h = None
        if p_h is None:
            prev_h = None
            continue
        hopf[i] = p_h
        prev_h = p_h
        if boundary == "II/III":
            lam, _ = hopf_mode(fam, p_h)
            load[i] = p_h
            period[i] = 2 * math.pi / abs(lam.imag)
        else:
            floor = lo if prev_f is None else max(lo, 0.5 * prev_f)
            try:
                _, _, events, _ = continue_orbits(fam, floor, min(hi, 2.0 * p_h), settings)
            except (ParameterError, SolverError):
                continue
            if events["fold"]:
                load[i] = events["fold"][0]["parameter"]
                period[i] = events["fold"][0]["period"]
                prev_f = load[i]
        if progress is not None:
            progress(i + 1, points)
    if not np.any(np.isfinite(load)):
        raise ParameterError(
            "--boundary", f"no {boundary} boundary found at any speed in {speed_lo:g}:{speed_hi:g}"
        )
    return BoundaryCurve(boundary, speeds, load, kind, hopf, period, model.name)


def continuation_boundaries(model: BrakeModel, ds: xr.Dataset, **kw) -> xr.Dataset:
    """A map Dataset with its ``boundary_12``/``boundary_23`` from continuation.

    The grid's own boundaries are kept as ``boundary_12_grid`` and ``boundary_23_grid``.
    """
    speeds = np.asarray(ds["speed"].values, dtype=float)
    if speeds.size < 2:
        raise ParameterError("--boundaries", "continuation boundaries need at least two speeds")
    load = "pressure" if "pressure" in ds.dims else "normal_force"
    loads = np.asarray(ds[load].values, dtype=float)
    span = (max(float(loads.min()), 1e-3), float(loads.max()) * 10.0)
    out = ds.copy()
    for name, which in (("boundary_23", "II/III"), ("boundary_12", "I/II")):
        curve = boundary_curve(
            model, which, float(speeds[0]), float(speeds[-1]), points=speeds.size,
            load_range=span, **kw,
        )  # fmt: skip
        out[f"{name}_grid"] = ds[name].copy()
        out[name] = ("speed", np.interp(speeds, curve.speed, curve.load), ds[name].attrs)
    out.attrs["boundaries"] = "continuation"
    return out
