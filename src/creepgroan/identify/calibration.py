"""Calibration of a brake model on measured critical points of its map of creep groan.

The thesis measures boundary points by slow ramps (5.4, Fig. 5.13; 4.2, Figs. 4.9-4.12): the
pressure (or speed) is raised until creep groan starts, ``p_c23`` / ``Omega_c23`` on the
II/III boundary where steady sliding loses stability, and lowered until it stops, ``p_c12`` /
``Omega_c12`` on the I/II boundary where the stick-slip cycle ceases to exist. This module
fits chosen model-file parameters so that the model's boundaries pass through such points.

Model: for the free parameters ``theta = log(p / p_start)`` (every free parameter is
positive) the residual of point ``i`` is its relative miss, weighted::

    r_i(theta) = w_i (y_i(theta) - y_i,measured) / y_i,measured

with ``y_i`` the critical value of the point's ramped coordinate at its held coordinate,
from :func:`creepgroan.identify.boundaries.model_boundary` (warm-started at the previous
evaluation). ``sum r_i^2`` is minimised inside bounds by Levenberg-Marquardt
(``method="lm"``) from the start model, or first by differential evolution over the bounds
(``method="de"``) and then the same local method. The Jacobian is a forward difference with
a relative step of ``FD_STEP`` (well above the bisection tolerance ``BOUNDARY_TOL`` of the
I/II boundary) at the start, updated by Broyden's rank-one formula after each step and
recomputed when the steps stall and once at the optimum, so that a fit costs few boundary
evaluations.

Uncertainty (Gauss-Newton, linearised at the optimum): with ``n`` points, ``k`` parameters,
``s^2 = sum r_i^2 / (n - k)`` and the Jacobian ``J``, ``Cov(theta) = s^2 (J^T J)^-1``; the 95 %
interval of a parameter is ``p exp(+-t_{0.975, n-k} sigma_theta)``; the correlation follows
from the covariance. A parameter is flagged weak when its interval spans more than a factor
``WEAK_FACTOR`` either way, when it correlates with another beyond ``WEAK_CORRELATION``, or
when the points hardly move the fit along it (a relative singular value of ``J`` below
``WEAK_SINGULAR``). With ``n == k`` there is no residual variance: no intervals, and the
flags rest on the Jacobian alone.

Leave-one-out: each point is left out in turn, the rest refitted from the optimum and the
left-out point predicted; its relative error is the honest measure of how well the
calibrated model predicts a point it was not fitted on. When no parameter is flagged weak
the refit is one Gauss-Newton step from the full fit, ``theta_(-i) = theta - J_(-i)^+
r_(-i)`` with the Jacobian of the optimum without row ``i`` (the linearised refit; the
left-out point itself is evaluated with the full model); with a weak parameter, or with
``loo_refit=True``, a full Levenberg-Marquardt refit.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.stats
import xarray as xr

import creepgroan
from creepgroan.errors import CreepgroanError, ParameterError
from creepgroan.identify.boundaries import model_boundary
from creepgroan.identify.calibration_space import (
    ParameterSpace,
    _Evaluator,
    _fd_jacobian,
    _key_value,
    default_bounds,
)
from creepgroan.io.calibration_points import BOUNDARY_12, BOUNDARY_23, CalibrationPoint
from creepgroan.io.model_file import apply_overrides, dump_model, parse_model
from creepgroan.models import BrakeModel

__all__ = [
    "DEFAULT_FREE",
    "Calibration",
    "ParameterSpace",
    "calibrate",
    "default_bounds",
    "predict_points",
]

#: Parameters fitted unless told otherwise (those the model has).
DEFAULT_FREE = ("brake.pressure_area", "friction.mu_static", "friction.stribeck_velocity")
#: Relative tolerance of the I/II bisection during the fit (a hundredth of ``FD_STEP``).
BOUNDARY_TOL = 1e-4
#: The fit stops when a step lowers ``sum r^2`` by less than this fraction: such a step
#: moves the parameters by about ``sqrt(CONVERGENCE (n - k))`` standard deviations.
CONVERGENCE = 1e-4
WEAK_FACTOR = 1.5
WEAK_CORRELATION = 0.95
WEAK_SINGULAR = 1e-3


def _fit(
    ev: _Evaluator,
    theta0: np.ndarray,
    indices: Sequence[int] | None,
    max_iterations: int,
    jac0: np.ndarray | None = None,
    final_jacobian: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Bounded Levenberg-Marquardt in theta with Broyden updates of the Jacobian.

    One finite-difference Jacobian at the start (or ``jac0``), rank-one (Broyden) updates
    after every step, a fresh one when the steps stall; a last one at the optimum for the
    intervals (``final_jacobian``). Returns theta, residuals, Jacobian, message.
    """
    space = ev.space
    lo, hi = space.theta_bounds
    theta = np.clip(np.asarray(theta0, dtype=float), lo, hi)

    def fun(t):
        return ev.residuals(space.values(t), indices)

    r = fun(theta)
    jac = _fd_jacobian(fun, theta, r, hi) if jac0 is None else np.array(jac0, dtype=float)
    ev.learn(jac, theta, indices)
    fresh = jac0 is None
    lam = 1e-3
    cost = float(r @ r)
    message = "maximum number of steps reached"
    for _ in range(max_iterations):
        if cost < 1e-16:
            message = "residuals vanish"
            break
        a = jac.T @ jac
        g = jac.T @ r
        d = np.linalg.lstsq(a + lam * np.diag(np.diag(a) + 1e-12), -g, rcond=None)[0]
        t_new = np.clip(theta + d, lo, hi)
        step = t_new - theta
        if np.max(np.abs(step)) < 1e-9:
            message = "step below 1e-9"
            break
        r_new = fun(t_new)
        c_new = float(r_new @ r_new)
        jac = jac + np.outer(r_new - r - jac @ step, step) / float(step @ step)
        ev.learn(jac, t_new, indices)
        fresh = False
        if c_new < cost:
            # smaller gains move the estimate by a small fraction of its uncertainty (and
            # the I/II boundaries are only bisected to BOUNDARY_TOL)
            converged = cost - c_new < CONVERGENCE * cost or np.max(np.abs(step)) < 1e-6
            theta, r, cost = t_new, r_new, c_new
            lam = max(lam / 5.0, 1e-9)
            if converged:
                message = f"relative reduction below {CONVERGENCE:g}"
                break
        else:
            lam *= 8.0
            if lam > 1e3:
                if fresh:
                    message = "no further reduction"
                    break
                jac = _fd_jacobian(fun, theta, r, hi)
                ev.learn(jac, theta, indices)
                fresh = True
                lam = 1e-3
    if final_jacobian and not fresh:
        jac = _fd_jacobian(fun, theta, r, hi)
    return theta, r, jac, message


def _global(ev: _Evaluator, seed: int | None, max_generations: int) -> np.ndarray:
    space = ev.space
    lo, hi = space.theta_bounds

    def cost(theta):
        try:
            return float(np.sum(ev.residuals(space.values(theta)) ** 2))
        except CreepgroanError:
            return 1e6  # a parameter set without the boundary: far from any fit

    res = scipy.optimize.differential_evolution(
        cost,
        list(zip(lo, hi, strict=True)),
        seed=seed,
        popsize=6,
        maxiter=max_generations,
        tol=1e-6,
        polish=False,
        init="sobol",
    )
    return res.x


@dataclass
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    model : BrakeModel
        The calibrated model (fitted values, a ``[calibration]`` record).
    start_model : BrakeModel
    points : list of CalibrationPoint
    keys : tuple of str
    start, estimate, lower, upper : ndarray
        Start values, estimates and 95 % interval ends (NaN without residual freedom).
    theta_std : ndarray
        Standard deviations of ``log(p)``.
    correlation : ndarray (k, k)
    weak : dict
        ``key -> reason`` of weak parameters.
    measured, predicted, residuals : ndarray
        Per point: measured value, model value, relative residual (weighted).
    loo_predicted, loo_error : ndarray
        Leave-one-out prediction and its relative error (NaN where it cannot be done).
    method, message : str
    seed : int or None
    evaluations : int
        Boundary evaluations.
    elapsed : float
        [s].
    """

    model: BrakeModel
    start_model: BrakeModel
    points: list
    keys: tuple
    start: np.ndarray
    estimate: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    theta_std: np.ndarray
    correlation: np.ndarray
    weak: dict
    measured: np.ndarray
    predicted: np.ndarray
    residuals: np.ndarray
    loo_predicted: np.ndarray
    loo_error: np.ndarray
    method: str
    message: str
    seed: int | None
    evaluations: int
    elapsed: float
    bounds: tuple = field(default=(), repr=False)

    @property
    def dof(self) -> int:
        return len(self.points) - len(self.keys)

    @property
    def rms_error(self) -> float:
        """Root mean square of the relative residuals (unweighted view: as fitted)."""
        return float(np.sqrt(np.mean(self.residuals**2)))

    def record(self) -> dict:
        """The ``[calibration]`` table of the calibrated model file."""

        def num(x):
            return float(x) if math.isfinite(x) else "nan"

        params = {}
        for i, key in enumerate(self.keys):
            params[key] = {
                "start": float(self.start[i]),
                "estimate": float(self.estimate[i]),
                "lower_95": num(self.lower[i]),
                "upper_95": num(self.upper[i]),
                "bounds": [float(self.bounds[0][i]), float(self.bounds[1][i])]
                if self.bounds
                else [],
                "weak": self.weak.get(key, ""),
            }
        pts = []
        for i, p in enumerate(self.points):
            pts.append(
                {
                    "boundary": p.boundary,
                    "quantity": p.quantity,
                    "speed": float(p.speed),
                    p.load_kind: float(p.load),
                    "ramp": "speed" if p.ramp == "speed" else p.load_kind,
                    "unit": p.unit,
                    "measured": float(self.measured[i]),
                    "model": float(self.predicted[i]),
                    "residual": float(self.residuals[i]),
                    "loo_model": num(self.loo_predicted[i]),
                    "loo_error": num(self.loo_error[i]),
                    "weight": float(p.weight),
                    "set": list(p.overrides),
                    "source": p.source,
                }
            )
        return {
            "method": self.method,
            "seed": -1 if self.seed is None else int(self.seed),
            "start_model": self.start_model.name,
            "creepgroan_version": creepgroan.__version__,
            "free": list(self.keys),
            "residual": "relative: (model - measured) / measured, times the weight",
            "rms_residual": float(self.rms_error),
            "degrees_of_freedom": int(self.dof),
            "correlation": [[num(c) for c in row] for row in self.correlation],
            "parameters": params,
            "points": pts,
        }

    def to_toml(self) -> str:
        """The calibrated model file (loads with :func:`~creepgroan.io.model_file.load_model`)."""

        return dump_model(self.model)

    def summary(self) -> str:
        """The tables ``creepgroan calibrate`` prints."""
        lines = [
            f"calibration of {self.start_model.name or 'the model'} on {len(self.points)} "
            f"points ({self.method}, {self.evaluations} boundary evaluations, "
            f"{self.elapsed:.1f} s)",
            "",
            f"{'point':<44} {'measured':>10} {'model':>10} {'residual':>9} {'leave-out':>10}",
        ]
        for i, p in enumerate(self.points):
            loo = "n/a" if not math.isfinite(self.loo_error[i]) else f"{self.loo_error[i]:+.1%}"
            lines.append(
                f"{p.name:<44} {self.measured[i]:>10.4g} {self.predicted[i]:>10.4g} "
                f"{self.residuals[i]:>+9.2%} {loo:>10}   [{p.unit}]"
            )
        lines.append(f"rms relative residual {self.rms_error:.2%}")
        lines += ["", f"{'parameter':<30} {'start':>11} {'estimate':>11}  95 % interval"]
        for i, key in enumerate(self.keys):
            if math.isfinite(self.lower[i]):
                ci = f"[{self.lower[i]:.5g}, {self.upper[i]:.5g}]"
            else:
                ci = "n/a (as many points as parameters)"
            flag = f"  weak: {self.weak[key]}" if key in self.weak else ""
            lines.append(f"{key:<30} {self.start[i]:>11.5g} {self.estimate[i]:>11.5g}  {ci}{flag}")
        if len(self.keys) > 1:
            lines += ["", "correlation:"]
            for i, key in enumerate(self.keys):
                row = " ".join(
                    f"{c:+.2f}" if math.isfinite(c) else "  n/a" for c in self.correlation[i]
                )
                lines.append(f"  {key:<30} {row}")
        finite = self.loo_error[np.isfinite(self.loo_error)]
        if finite.size:
            lines.append(
                f"\nleave-one-out: largest error {np.max(np.abs(finite)):.1%}, "
                f"rms {np.sqrt(np.mean(finite**2)):.1%} ({finite.size} points)"
            )
        else:
            lines.append("\nleave-one-out: not possible (needs more points than parameters)")
        return "\n".join(lines)

    def to_dataset(self):
        """The result as an :class:`xarray.Dataset` (dims ``point``, ``parameter``)."""

        p = self.points
        ds = xr.Dataset(
            {
                "measured": ("point", self.measured, {"long_name": "measured critical value"}),
                "model": ("point", self.predicted, {"long_name": "calibrated model's value"}),
                "residual": ("point", self.residuals, {"units": "1", "long_name": "relative"}),
                "loo_model": ("point", self.loo_predicted),
                "loo_error": ("point", self.loo_error, {"units": "1"}),
                "unit": ("point", np.array([q.unit for q in p])),
                "boundary": ("point", np.array([q.boundary for q in p])),
                "speed": ("point", np.array([q.speed for q in p]), {"units": "rad/s"}),
                "load": ("point", np.array([q.load for q in p])),
                "load_kind": ("point", np.array([q.load_kind for q in p])),
                "ramp": ("point", np.array([q.ramp for q in p])),
                "source": ("point", np.array([q.source for q in p])),
                "start": ("parameter", self.start),
                "estimate": ("parameter", self.estimate),
                "lower_95": ("parameter", self.lower),
                "upper_95": ("parameter", self.upper),
                "log_std": ("parameter", self.theta_std, {"units": "1"}),
                "weak": ("parameter", np.array([self.weak.get(k, "") for k in self.keys])),
                "correlation": (("parameter", "parameter_2"), self.correlation),
            },
            coords={
                "point": np.array([q.name for q in p]),
                "parameter": np.array(self.keys),
                "parameter_2": np.array(self.keys),
            },
            attrs={
                "title": "calibration on measured critical points",
                "method": self.method,
                "model": self.start_model.name,
                "rms_residual": self.rms_error,
                "degrees_of_freedom": self.dof,
            },
        )
        return ds

    def boundary_curves(self, speeds=None, *, cycle: bool = True) -> dict:
        """II/III and I/II pressure boundaries of the calibrated model over ``speeds``.

        For the picture only (the fit never computes curves). NaN where a speed has none.
        """

        kinds = {q.load_kind for q in self.points}
        load_kind = "pressure" if "pressure" in kinds else "normal_force"
        ws = [q.speed for q in self.points]
        if speeds is None:
            speeds = np.linspace(0.5 * min(ws), 1.4 * max(ws), 12)
        loads = [q.load for q in self.points if q.load_kind == load_kind]
        ref = float(np.median(loads)) if loads else 1.0
        out = {"speed": np.asarray(speeds, float), "load_kind": load_kind}
        for b, name in ((BOUNDARY_23, "II/III"), (BOUNDARY_12, "I/II")):
            vals: list[float] = []
            found: list[tuple[float, float]] = []  # (speed, boundary) of the last speeds
            for w in speeds:
                pt = CalibrationPoint(b, float(w), ref, load_kind, "load", label="curve")
                if b == BOUNDARY_12 and not cycle:
                    vals.append(np.nan)
                    continue
                guess = spread = None
                if found:
                    guess = found[-1][1]
                if len(found) >= 2:
                    # along the curve: extrapolate the last two (log-log), bracket a part
                    # of that move
                    (w1, y1), (w2, y2) = found[-2:]
                    slope = math.log(y2 / y1) / math.log(w2 / w1)
                    move = slope * math.log(w / w2)
                    guess, spread = y2 * math.exp(move), 0.3 * abs(move) + 2e-3
                try:
                    y = model_boundary(self.model, pt, guess, rel_tol=1e-3, spread=spread)
                    vals.append(y)
                    found.append((float(w), y))
                except CreepgroanError:
                    vals.append(np.nan)
                    found = []
            out[name] = np.array(vals)
        return out

    def plot(self, curves: dict | None = None):
        """Figure: the calibrated boundaries with the measured points, and the residuals."""
        from creepgroan.plot.calibration import plot_calibration

        return plot_calibration(self, curves if curves is not None else self.boundary_curves())


def _gauss_newton(j: np.ndarray, r: np.ndarray, keys, theta, space):
    n, k = j.shape
    dof = n - k
    _u, s, vt = np.linalg.svd(j, full_matrices=False)
    weak: dict[str, str] = {}
    smax = s[0] if s.size and s[0] > 0 else 1.0
    keep = s > WEAK_SINGULAR * smax
    inv_s2 = np.where(keep, 1.0 / np.where(keep, s, 1.0) ** 2, 0.0)
    jtj_inv = vt.T @ np.diag(inv_s2) @ vt
    unbounded = np.zeros(k, dtype=bool)
    for idx in np.flatnonzero(~keep):
        v = vt[idx]
        unbounded |= np.abs(v) > 0.3
        key = keys[int(np.argmax(np.abs(v)))]
        weak[key] = "the points hardly constrain it (near-singular Jacobian)"
    est = space.values(theta)
    if dof > 0:
        s2 = float(r @ r) / dof
        cov = s2 * jtj_inv
        std = np.where(unbounded, np.inf, np.sqrt(np.abs(np.diag(cov))))
        tq = float(scipy.stats.t.ppf(0.975, dof))
        lower = est * np.exp(-tq * std)
        upper = est * np.exp(tq * std)
    else:
        cov = jtj_inv
        std = np.full(k, np.nan)
        lower = np.full(k, np.nan)
        upper = np.full(k, np.nan)
    d = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(d, d)
    corr[~np.isfinite(corr)] = np.nan
    for i, key in enumerate(keys):
        if key in weak:
            continue
        if dof > 0 and math.isfinite(std[i]) and math.exp(tq * std[i]) > WEAK_FACTOR:
            weak[key] = f"95 % interval wider than a factor {WEAK_FACTOR:g}"
            continue
        others = [abs(corr[i, m]) for m in range(k) if m != i and math.isfinite(corr[i, m])]
        if others and max(others) > WEAK_CORRELATION:
            m = max((m for m in range(k) if m != i), key=lambda m: abs(np.nan_to_num(corr[i, m])))
            weak[key] = f"correlated {corr[i, m]:+.3f} with {keys[m]}"
    return lower, upper, std, corr, weak


def calibrate(
    model: BrakeModel,
    points: Sequence[CalibrationPoint],
    free: Sequence[str] | None = None,
    *,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    method: str = "lm",
    seed: int | None = None,
    leave_one_out: bool = True,
    loo_refit: bool | None = None,
    max_iterations: int = 15,
    max_generations: int = 15,
    log: Callable[[str], None] | None = None,
) -> Calibration:
    """Fit model-file parameters of ``model`` to measured critical points (module docstring).

    Parameters
    ----------
    model : BrakeModel
        The start model (a preset or model file).
    points : sequence of CalibrationPoint
        From :func:`creepgroan.io.calibration_points.read_calibration_points`.
    free : sequence of str, optional
        Model-file keys to fit; default the ones of :data:`DEFAULT_FREE` the model has.
    bounds : mapping, optional
        ``key -> (lo, hi)``; default :func:`default_bounds`.
    method : {"lm", "de"}
        Local bounded Levenberg-Marquardt from the start, or differential evolution over
        the bounds first (slow: hundreds of boundary evaluations).
    seed : int, optional
        Of differential evolution.
    leave_one_out : bool
        Predict each point from the fit without it.
    loo_refit : bool, optional
        Leave-one-out by a full refit without each point (``True``; slow: a fit per point)
        or by one Gauss-Newton step from the full fit (``False``). Default: the step when
        no parameter is flagged weak, else the refits (a weak parameter lies in a flat,
        curved valley where the linearised step is poor).
    max_iterations : int
        Steps of the local method.
    max_generations : int
        Of differential evolution.
    log : callable, optional
        Called with a line of text at each stage.

    Returns
    -------
    Calibration

    Raises
    ------
    ParameterError
        Unknown or non-numeric key, fewer points than free parameters, a point the model
        has no boundary for (located at its row), a bad method.
    """
    t0 = time.perf_counter()
    if method not in ("lm", "de"):
        raise ParameterError("--method", f"unknown method {method!r} (allowed: lm, de)")
    points = list(points)
    if not points:
        raise ParameterError("POINTS", "no measured points")
    if free is None:
        space0 = ParameterSpace.__new__(ParameterSpace)

        space0.tree = tomllib.loads(dump_model(model.replace(calibration=None)))
        free = [k for k in DEFAULT_FREE if _key_value(space0.tree, k) is not None]
    space = ParameterSpace(model, list(free), bounds)
    k = len(space.keys)
    if len(points) < k:
        raise ParameterError(
            "POINTS",
            f"{len(points)} point{'s' if len(points) != 1 else ''} for {k} free parameters "
            f"({', '.join(space.keys)}): give at least as many points as free parameters",
        )
    for p in points:
        if p.load_kind == "pressure" and model.pressure_area is None:
            raise ParameterError(
                f"{p.label}: pressure",
                "the model has no [brake] pressure_area; give normal_force [N] points",
            )
    ev = _Evaluator(space, points, BOUNDARY_TOL)
    say = log or (lambda _s: None)
    ev.residuals(space.start)  # locates every missing boundary at its row, at the start
    say(f"start: {len(points)} points, free {', '.join(space.keys)}")
    theta0 = np.zeros(k)
    if method == "de":
        say("differential evolution over the bounds")
        ev_de = _Evaluator(space, points, 1e-3)
        theta0 = _global(ev_de, seed, max_generations)
        ev.evaluations += ev_de.evaluations
    say("local least squares")
    theta, r, j, message = _fit(ev, theta0, None, max_iterations)
    say(f"fitted: {message}")
    est = space.values(theta)
    lower, upper, std, corr, weak = _gauss_newton(j, r, space.keys, theta, space)
    y = ev.predict(est)
    n = len(points)
    loo_pred = np.full(n, np.nan)
    if leave_one_out and n - 1 >= k:
        lo, hi = space.theta_bounds
        if loo_refit is None:
            loo_refit = bool(weak)
        for i in range(n):
            say(f"leave out {points[i].name}")
            keep = [m for m in range(n) if m != i]
            try:
                if loo_refit:
                    th_i, _, _, _ = _fit(
                        ev, theta, keep, max_iterations, jac0=j[keep], final_jacobian=False
                    )
                else:
                    # one Gauss-Newton step of the refit from the full fit (linearised)
                    d = np.linalg.lstsq(j[keep], -r[keep], rcond=None)[0]
                    th_i = np.clip(theta + d, lo, hi)
                loo_pred[i] = ev.predict(space.values(th_i), [i])[0]
            except CreepgroanError:
                loo_pred[i] = np.nan
    measured = np.array([p.measured for p in points])
    result = Calibration(
        model=model,
        start_model=model,
        points=points,
        keys=space.keys,
        start=space.start,
        estimate=est,
        lower=lower,
        upper=upper,
        theta_std=std,
        correlation=corr,
        weak=weak,
        measured=measured,
        predicted=y,
        residuals=r,
        loo_predicted=loo_pred,
        loo_error=(loo_pred - measured) / measured,
        method=method,
        message=message,
        seed=seed,
        evaluations=ev.evaluations,
        elapsed=time.perf_counter() - t0,
        bounds=(space.lower, space.upper),
    )
    fitted = space.model_at(est)
    result.model = fitted.replace(calibration=result.record(), notes=dict(model.notes))
    return result


def predict_points(model: BrakeModel, points: Sequence[CalibrationPoint]) -> np.ndarray:
    """The model's critical value at each point (NaN where it has no such boundary)."""

    out = []
    base = tomllib.loads(dump_model(model.replace(calibration=None)))
    for p in points:
        m = model
        if p.overrides:
            m = parse_model(apply_overrides(base, p.overrides), model.name)
        try:
            out.append(model_boundary(m, p, rel_tol=1e-5))
        except CreepgroanError:
            out.append(np.nan)
    return np.array(out)
