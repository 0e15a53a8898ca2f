"""The model's boundary at one measured point: the II/III (Hopf) or I/II (cycle) boundary.

Used by the calibration (:mod:`creepgroan.identify.calibration`), which evaluates the same
points many times for slightly different parameters, so every search takes a warm start:

* II/III: the largest real part of the Jacobian's eigenvalues at steady sliding (thesis
  Eq. 3.45, 5.25), batched over a coarse scan when there is no start, then Brent's method
  on a bracket around the start. Along the load the boundary is where steady sliding loses
  stability as the load rises; along the speed where it regains it as the speed rises.
* I/II: the existence of the stick-slip cycle from the stick start (the map's cycle search,
  :func:`creepgroan.analysis.limit_cycle.cycle_on_system`), bracketed by widening steps from
  the start and bisected to a relative tolerance. The cycle exists above the boundary
  load and below the boundary speed.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from creepgroan.analysis.limit_cycle import CycleSettings, cycle_on_system
from creepgroan.analysis.stability import max_real_eigenvalues
from creepgroan.errors import ParameterError
from creepgroan.io.calibration_points import BOUNDARY_23, CalibrationPoint
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.solvers.smooth import CompiledSystem

__all__ = ["LOAD_RANGE", "SPEED_RANGE", "model_boundary"]

#: Where the searches look [rad/s] and [bar] (normal forces: the same times 1e3 N/bar).
SPEED_RANGE = (1e-3, 20.0)
LOAD_RANGE = (1e-3, 500.0)


def _force(model: BrakeModel, point: CalibrationPoint, load: float) -> float:
    if point.load_kind == "normal_force":
        return float(load)
    if model.pressure_area is None:
        raise ParameterError(
            f"{point.label}: pressure",
            "the model has no [brake] pressure_area to turn pressure into normal force",
        )
    return float(load) * BAR * float(model.pressure_area)


def _range(point: CalibrationPoint) -> tuple[float, float]:
    if point.ramp == "speed":
        return SPEED_RANGE
    lo, hi = LOAD_RANGE
    return (lo, hi) if point.load_kind == "pressure" else (lo * 1e3, hi * 1e3)


def _max_real(model, mech, point: CalibrationPoint, xs) -> np.ndarray:
    xs = np.atleast_1d(np.asarray(xs, dtype=float))
    if point.ramp == "load":
        forces = np.array([_force(model, point, x) for x in xs])
        return max_real_eigenvalues(mech, model.friction, point.speed, forces)
    n = _force(model, point, point.load)
    return np.array(
        [max_real_eigenvalues(mech, model.friction, float(w), [n])[0] for w in xs], dtype=float
    )


def _hopf(model: BrakeModel, point: CalibrationPoint, guess: float | None, rel_tol: float):
    if model.friction.set_valued:
        raise ParameterError(
            point.label,
            f"the {model.friction.name} model has no II/III boundary (its steady sliding never "
            "loses stability); fit I/II points only, or use a smooth law",
        )
    mech = model.structure.mechanics()
    lo, hi = _range(point)
    # loss of stability along the ramp: stable below the load, stable above the speed
    sign = 1.0 if point.ramp == "load" else -1.0

    def f(x: float) -> float:
        return sign * float(_max_real(model, mech, point, [x])[0])

    if guess is not None and lo < guess < hi:
        a, b = guess / 1.01, guess * 1.01
        fa, fb = f(a), f(b)
        for _ in range(6):
            if fa < 0 < fb:
                return brentq(f, a, b, xtol=rel_tol * guess * 1e-3, rtol=4 * np.finfo(float).eps)
            if fa >= 0:
                a, fa = max(a / 1.5, lo), f(max(a / 1.5, lo))
            if fb <= 0:
                b, fb = min(b * 1.5, hi), f(min(b * 1.5, hi))
    xs = np.geomspace(lo, hi, 161)
    vals = sign * _max_real(model, mech, point, xs)
    idx = np.flatnonzero((vals[:-1] < 0) & (vals[1:] > 0))
    if idx.size == 0:
        state = "stable" if np.all(sign * vals < 0) else "unstable"
        unit = (
            "rad/s" if point.ramp == "speed" else ("bar" if point.load_kind == "pressure" else "N")
        )
        raise ParameterError(
            point.label,
            f"the model has no II/III boundary {point.condition}: steady sliding stays "
            f"{state} from {lo:g} to {hi:g} {unit}",
        )
    target = point.measured if guess is None else guess
    i = int(idx[np.argmin(np.abs(np.log(xs[idx] / target)))])
    return brentq(f, xs[i], xs[i + 1], xtol=rel_tol * xs[i] * 1e-3, rtol=4 * np.finfo(float).eps)


def _cycle_boundary(
    model: BrakeModel,
    point: CalibrationPoint,
    guess: float | None,
    rel_tol: float,
    settings: CycleSettings,
    spread: float | None = None,
) -> float:
    mech = model.structure.mechanics()
    shaft = model.structure.shaft
    lo_lim, hi_lim = _range(point)
    cache: dict[float, bool] = {}

    def exists(x: float) -> bool:
        if x not in cache:
            if point.ramp == "load":
                w, n = point.speed, _force(model, point, x)
            else:
                w, n = x, _force(model, point, point.load)
            system = CompiledSystem.from_parts(
                mech, model.friction, Schedule.constant(float(w)), Schedule.constant(float(n))
            )
            c = cycle_on_system(system, shaft, "stick", settings)
            if c.status != 0:
                raise ParameterError(
                    point.label, f"the cycle search failed at {x:g} (integrator status {c.status})"
                )
            # Along the speed the cycle exists below the boundary: flip to "exists above".
            cache[x] = c.exists if point.ramp == "load" else not c.exists
        return cache[x]

    x0 = point.measured if guess is None else guess
    if guess is None:
        step = 1.1
    elif spread is None:
        step = 1.004
    else:
        # a predicted start: a bracket of its expected error (never below the tolerance)
        step = 1.0 + min(max(float(spread), 1.5 * rel_tol), 0.1)
    a = b = x0
    if exists(x0):
        b = x0
        a = x0 / step
        while exists(a):
            b = a
            step *= step
            a = b / step
            if a < lo_lim:
                raise _no_cycle_boundary(point, "exists", lo_lim, hi_lim)
    else:
        a = x0
        b = x0 * step
        while not exists(b):
            a = b
            step *= step
            b = a * step
            if b > hi_lim:
                raise _no_cycle_boundary(point, "is absent", lo_lim, hi_lim)
    while b - a > rel_tol * b:
        mid = math.sqrt(a * b)
        if exists(mid):
            b = mid
        else:
            a = mid
    return math.sqrt(a * b)


def _no_cycle_boundary(point, state: str, lo: float, hi: float) -> ParameterError:
    unit = point.unit
    return ParameterError(
        point.label,
        f"the model has no I/II boundary {point.condition}: the stick-slip cycle {state} "
        f"everywhere between {lo:g} and {hi:g} {unit}",
    )


def model_boundary(
    model: BrakeModel,
    point: CalibrationPoint,
    guess: float | None = None,
    *,
    rel_tol: float = 1e-6,
    settings: CycleSettings | None = None,
    spread: float | None = None,
) -> float:
    """The model's value of the point's ramped coordinate on the point's boundary.

    Parameters
    ----------
    model : BrakeModel
        Its operating point is ignored.
    point : CalibrationPoint
        The boundary, the held coordinate, the ramped one (speed [rad/s] or load).
    guess : float, optional
        A start near the answer (the previous evaluation's): a narrow bracket around it.
    rel_tol : float
        Relative tolerance of the I/II bisection (the II/III root is found to round-off).
    settings : CycleSettings, optional
        Of the cycle search.
    spread : float, optional
        Expected relative error of ``guess`` (a prediction): the I/II search brackets
        ``guess (1 +- spread)`` first instead of +-0.4 %, so that a good prediction costs
        fewer cycle searches. The bracket widens (squaring its factor) until it holds the
        boundary, so a wrong spread costs searches, never accuracy.

    Returns
    -------
    float
        Critical speed [rad/s] or load [bar or N].

    Raises
    ------
    ParameterError
        The model has no such boundary in the searched range (located at the point's row).
    """
    if point.boundary == BOUNDARY_23:
        return float(_hopf(model, point, guess, rel_tol))
    return float(_cycle_boundary(model, point, guess, rel_tol, settings or CycleSettings(), spread))
