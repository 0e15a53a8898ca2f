"""Pseudo-arclength continuation of periodic orbits from the Hopf point of steady sliding.

The unknowns are ``X = (y0 / s, T / T_H, p / p_H)`` (states over their typical
magnitudes ``s``, the period over the Hopf period, the parameter over its Hopf value);
the equations are the periodicity ``(y(T) - y0) / s = 0`` and the phase condition
``<f(y_ref)/s, (y0 - y_ref)/s> = 0`` against the previous orbit (Doedel's
orthogonality condition for shooting). Each step predicts along the unit tangent
``t`` (the null vector of the equations' Jacobian, oriented like the previous one) by
``ds`` and corrects by Newton's method on the equations plus ``<t, X - X_pred> = 0``;
the step grows after easy corrections and halves after hard or failed ones. The first
orbit is the Hopf point's eigenvector ``Re(v)`` scaled to a small amplitude, the
parameter taken from the averaging result (thesis Eq. 3.34-3.35, the load ratio at
which the averaged slip cycle has that amplitude), both then corrected with the
amplitude held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from creepgroan.analysis.averaging import SlipOscillator, averaged_friction
from creepgroan.analysis.continuation.events import fold_of, locate_events
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.orbit import (
    Orbit,
    adapt_mesh,
    flow,
    make_orbit,
    needs_adapting,
    too_coarse,
)
from creepgroan.errors import ParameterError, SolverError


@dataclass(frozen=True)
class ContinuationSettings:
    """Numerical settings of the continuation.

    Attributes
    ----------
    rtol : float
        Error target of each mesh interval, relative to the states' typical magnitudes.
    start_amplitude : float
        Amplitude of the first orbit, as a fraction of the grazing amplitude
        ``Omega0 / omega_H`` (``omega_H`` the Hopf frequency).
    step, min_step, max_step : float
        Arclength steps in the scaled unknowns.
    stick_slip_max_step : float
        Largest step on the stick-slip branches of set-valued laws (switch method), whose
        fold is located from the orbits that bracket it: longer steps leave the fold's
        Newton solve too far from it.
    max_points : int
        Most orbits on a branch.
    max_period_ratio : float
        Stop where the period exceeds this multiple of the Hopf period.
    grazing_level : float
        Grazing: the least sliding velocity reaches this fraction of ``r Omega0``.
        (With the bristle law the "stick" phase creeps at a small positive speed.)
    initial_intervals : int
        Intervals of the first period mesh (then adapted).
    stop_at_fold : bool
        End the branch two orbits after its first fold (the boundary curves).
    """

    rtol: float = 1e-6
    start_amplitude: float = 0.05
    step: float = 0.05
    min_step: float = 1e-5
    max_step: float = 0.3
    stick_slip_max_step: float = 0.15
    max_points: int = 400
    max_period_ratio: float = 20.0
    grazing_level: float = 0.0
    initial_intervals: int = 160
    stop_at_fold: bool = False

    def __post_init__(self) -> None:
        if not 1e-13 <= self.rtol <= 1e-3:
            raise ParameterError("rtol", f"must lie in [1e-13, 1e-3], got {self.rtol}")
        if not 0 < self.start_amplitude < 1:
            raise ParameterError("start_amplitude", "must lie in (0, 1)")
        if not 0 < self.min_step <= self.step <= min(self.max_step, self.stick_slip_max_step):
            raise ParameterError(
                "step", "needs 0 < min_step <= step <= max_step and stick_slip_max_step"
            )


@dataclass
class Shooter:
    """The shooting equations of one family, in scaled unknowns."""

    family: Family
    scale: np.ndarray
    period_ref: float
    p_ref: float
    rtol: float
    tau: np.ndarray
    evaluations: int = 0
    sens_tol: float = 1e-3
    _systems: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.scale.size

    def system(self, p: float):
        key = float(p)
        sysc = self._systems.get(key)
        if sysc is None:
            if len(self._systems) > 64:
                self._systems.clear()
            sysc = self.family.system(p)
            self._systems[key] = sysc
        return sysc

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, float, float]:
        n = self.n
        return x[:n] * self.scale, x[n] * self.period_ref, x[n + 1] * self.p_ref

    def pack(self, y0, period, p) -> np.ndarray:
        return np.concatenate(
            [np.asarray(y0) / self.scale, [period / self.period_ref, p / self.p_ref]]
        )

    def periodicity(self, x: np.ndarray, tau=None):
        """``(y(T) - y0)/s`` and its Jacobian (n, n + 2) in the scaled unknowns."""
        tau = self.tau if tau is None else tau
        y0, period, p = self.unpack(x)
        sysc = self.system(p)
        dp = 1e-7 * max(abs(p), 1e-12)
        fl = flow(sysc, y0, period, tau, self.scale, shifted=self.system(p + dp), dp=dp,
                  rtol=self.rtol, sens_tol=self.sens_tol)  # fmt: skip
        self.evaluations += 1
        g, jac = scaled_periodicity(fl, y0, self.scale, self.period_ref, self.p_ref)
        return g, jac, fl, sysc

    def phase_row(self, x_ref: np.ndarray) -> np.ndarray:
        """The phase condition's row: the scaled flow direction at the reference orbit."""
        y0, _, p = self.unpack(x_ref)
        f = self.system(p).rhs(0.0, y0) / self.scale
        row = np.zeros(self.n + 2)
        row[: self.n] = f / np.linalg.norm(f)
        return row


def _newton(fun, x0: np.ndarray, max_iter: int = 10, tol: float = 1e-10):
    """Newton's method on a square system ``fun(x) -> (g, jac, extra)``."""
    x = x0.copy()
    last = None
    for it in range(1, max_iter + 1):
        g, jac, extra = fun(x)
        if not np.all(np.isfinite(g)):
            return None
        try:
            dx = np.linalg.solve(jac, -g)
        except np.linalg.LinAlgError:
            return None
        x = x + dx
        step = float(np.max(np.abs(dx)))
        if step < tol:
            # the Jacobian of this last evaluation is the one at the solution to ``tol``
            return x, jac, extra, it
        if last is not None and step > 2.0 * last and it > 2:
            return None
        last = step
    return None


def chord_newton(fun, x0: np.ndarray, row0: np.ndarray, chord, max_iter: int, tol: float,
                 project=None):  # fmt: skip
    """Newton's method with one row of the Jacobian held (a chord), for the extended systems
    of the boundary curves, whose condition row is costly (finite differences of a
    determinant-like function).

    ``fun(x, row) -> (g, jac, extra)`` places the held ``row`` in ``jac``; the row is
    ``chord(x)`` anew where a step contracts by less than a factor 4 (slow convergence).
    ``project`` maps each iterate back onto the unknowns' admissible set. Returns
    ``(x, extra, row)`` (``extra`` of the last evaluation) or None where ``max_iter``
    steps do not bring the step below ``tol`` or the iterate leaves the finite numbers.
    """
    x, row, last = x0, row0, np.inf
    for _ in range(max_iter):
        g, jac, extra = fun(x, row)
        dx = np.linalg.solve(jac, -g)
        x = x + dx if project is None else project(x + dx)
        if not np.all(np.isfinite(x)):
            return None
        step = float(np.max(np.abs(dx)))
        if step < tol:
            return x, extra, row
        if step > 0.25 * last:
            row = chord(x)
        last = step
    return None


def null_tangent(jac: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    """Unit null vector of the (m) x (m + 1) Jacobian, oriented like ``previous``."""
    _, _, vt = np.linalg.svd(jac)
    t = vt[-1]
    if previous is not None and float(t @ previous) < 0:
        t = -t
    return t / np.linalg.norm(t)


@dataclass
class Point:
    """One orbit on the branch with its place in the continuation."""

    x: np.ndarray
    tangent: np.ndarray
    arclength: float
    orbit: Orbit
    #: The periodicity's Jacobian at the orbit (the first correction of the next step).
    jacobian: np.ndarray | None = None


def hopf_parameter(family: Family, lo: float, hi: float, scan: int = 48) -> float | None:
    """The parameter value in ``[lo, hi]`` where steady sliding changes stability (Hopf)."""
    grid = np.linspace(lo, hi, scan)
    vals = np.array([family.max_real_eigenvalue(p) for p in grid])
    change = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    if change.size == 0:
        return None
    k = int(change[0])
    return float(
        brentq(family.max_real_eigenvalue, grid[k], grid[k + 1], xtol=1e-14 * max(hi, 1.0),
               rtol=1e-14)
    )  # fmt: skip


def hopf_mode(family: Family, p: float) -> tuple[complex, np.ndarray]:
    """The critical eigenvalue ``i omega`` and its eigenvector, torsion component 1."""
    lam, vec = np.linalg.eig(family.jacobian_at_equilibrium(p))
    k = int(np.argmax(lam.real + 1e-9 * np.sign(lam.imag)))
    if lam[k].imag < 0:
        k = int(np.argmin(np.abs(lam - lam[k].conjugate())))
    v = vec[:, k]
    return complex(lam[k]), v / v[0]


def _averaging_guess(family: Family, p_h: float, amplitude: float) -> float | None:
    """Parameter where the averaged slip cycle (Eq. 3.34, full exponential) has ``amplitude``."""
    model = family.model_at(p_h)
    law = model.friction
    shaft = model.structure.shaft
    try:
        osc = SlipOscillator(
            shaft.inertia, shaft.stiffness, shaft.damping, shaft.radius, law.mu_static,
            law.mu_dynamic, law.stribeck_velocity, law.stribeck_exponent,
        )  # fmt: skip
    except (AttributeError, ParameterError):
        return None
    w, _ = family.operating(p_h)
    a = osc.beta * osc.omega0 * amplitude
    j = float(averaged_friction(osc, a, w))
    if not j > 0:
        return None
    kappa = a / (2.0 * j)  # N / N_hopf on the averaged slip cycle of amplitude A
    if family.parameter in ("pressure", "normal_force"):
        return p_h * kappa
    return None


def orbit_scales(sysc, speed: float) -> np.ndarray:
    """Typical magnitudes of the states for the scaled unknowns and the mesh's errors.

    The integrators' ``typical_scales`` give each rate the size it would have if the whole
    static deflection oscillated, far more than the rates of a cycle at creep speed under
    a high load; here the rates are capped at twice the sliding speed (shaft: the motor
    speed), so that the orbit's rates weigh in the norms like its positions.
    """
    scale = sysc.typical_scales().copy()
    mech = sysc.mechanics
    m = mech.n_positions
    scale[m] = min(scale[m], 2.0 * speed)
    scale[m + 1 : 2 * m] = np.minimum(scale[m + 1 : 2 * m], 2.0 * speed * mech.radius)
    return scale


def hopf_start(family: Family, p_h: float, settings: ContinuationSettings):
    """The first orbits: the Hopf point itself and a corrected small orbit beside it."""
    lam, v = hopf_mode(family, p_h)
    omega = abs(lam.imag)
    if omega == 0:
        raise SolverError("continuation", "the critical eigenvalue at the Hopf point is real")
    sysc = family.system(p_h)
    period = 2 * math.pi / omega
    w, _ = family.operating(p_h)
    amp = settings.start_amplitude * w / omega
    y_eq = family.equilibrium(p_h)
    scale = orbit_scales(sysc, w)
    tau = np.linspace(0.0, 1.0, settings.initial_intervals + 1)
    sh = Shooter(family, scale, period, p_h if p_h != 0 else 1.0, settings.rtol, tau)
    q_re = np.real(v) / scale
    x = None
    for _ in range(4):
        guess = _averaging_guess(family, p_h, amp)
        p0 = guess if guess is not None else p_h
        x0 = sh.pack(y_eq + amp * np.real(v), period, p0)
        x = _solve_adapting(sh, _start_equations(sh, x0, q_re, amp), x0)
        if x is not None:
            break
        amp *= 0.5  # closer to the Hopf point, where the linear guess is better
        sh.tau = tau
    if x is None:
        raise SolverError("continuation", "the first orbit beside the Hopf point did not converge")
    return sh, x, lam, v


def _start_equations(sh: Shooter, x0: np.ndarray, q_re: np.ndarray, amp: float):
    """Periodicity, phase, and the amplitude ``amp`` along ``Re(v)`` about steady sliding."""
    phase = sh.phase_row(x0)
    n = sh.n

    def u_eq(x):
        return sh.family.equilibrium(x[n + 1] * sh.p_ref) / sh.scale

    def fun(x):
        g, jac, fl, sysc = sh.periodicity(x)
        dx = 1e-7 * max(abs(x[n + 1]), 1e-12)
        shifted = x.copy()
        shifted[n + 1] += dx
        ueq = u_eq(x)
        du = (u_eq(shifted) - ueq) / dx
        row = np.zeros(n + 2)
        row[:n] = q_re / (q_re @ q_re) / amp
        row[n + 1] = -(row[:n] @ du)
        extra = np.array([phase @ (x - x0), row[:n] @ (x[:n] - ueq) - 1.0])
        return np.concatenate([g, extra]), np.vstack([jac, phase, row]), (fl, sysc, jac)

    return fun


def _solve_adapting(sh: Shooter, fun, x0, max_adapt: int = 8):
    """Newton on ``fun``, then refine the mesh and solve again until it meets ``rtol``.

    A mesh that is only needlessly fine somewhere, or too coarse by less than
    ``MESH_SLACK``, keeps the solution; it is adapted for the next orbit.
    """
    x = x0
    for attempt in range(max_adapt):
        sol = _newton(fun, x)
        if sol is None:
            return None
        x, _, (fl, sysc, pjac), _ = sol
        if not too_coarse(sh.tau, fl, MESH_SLACK * sh.rtol) or attempt == max_adapt - 1:
            break
        sh.tau = adapt_mesh(sh.tau, fl, sh.rtol)
    if needs_adapting(sh.tau, fl, sh.rtol):
        sh.tau = adapt_mesh(sh.tau, fl, sh.rtol)
    return x, pjac, fl, sysc


#: An orbit is accepted on a mesh whose largest error estimate is below this many ``rtol``.
MESH_SLACK = 10.0


def continue_orbits(
    family: Family,
    lo: float,
    hi: float,
    settings: ContinuationSettings | None = None,
    progress=None,
):
    """The branch of periodic orbits born at the Hopf point of ``family`` in ``[lo, hi]``.

    Returns
    -------
    (points, hopf, shooter)
        The orbits in order of arclength, the Hopf point ``(p_H, lambda)`` and the
        shooting equations (mesh, scales).
    """
    settings = settings or ContinuationSettings()
    p_h = hopf_parameter(family, lo, hi)
    if p_h is None:
        raise ParameterError(
            "continuation",
            f"steady sliding changes stability nowhere in {family.parameter} = {lo:g}..{hi:g}: "
            "no Hopf point to start from; widen the range",
        )
    sh, start, lam, v = hopf_start(family, p_h, settings)
    x, pjac, fl, sysc = start
    y0, period, p = sh.unpack(x)
    t = null_tangent(np.vstack([pjac, sh.phase_row(x)]), None)
    # away from the Hopf point: the amplitude along Re(v) about steady sliding grows
    q_re = np.real(v) / sh.scale

    def amplitude(xx):
        return q_re @ (xx[: sh.n] - family.equilibrium(xx[-1] * sh.p_ref) / sh.scale)

    eps = 1e-3 * settings.step
    if amplitude(x + eps * t) < amplitude(x - eps * t):
        t = -t
    points = [Point(x, t, 0.0, make_orbit(p, period, y0, fl.tau, fl, sysc), pjac)]
    ds = settings.step
    s = 0.0
    while len(points) < settings.max_points:
        prev = points[-1]
        nxt = _step(sh, prev, ds, settings)
        if nxt is None:
            ds *= 0.5
            if ds < settings.min_step:
                break
            continue
        x, pjac, fl, sysc, iters = nxt
        y0, period, p = sh.unpack(x)
        t = null_tangent(np.vstack([pjac, sh.phase_row(x)]), prev.tangent)
        s += ds
        orbit = make_orbit(p, period, y0, fl.tau, fl, sysc)
        points.append(Point(x, t, s, orbit, pjac))
        if progress is not None:
            progress(len(points), settings.max_points)
        if not lo <= p <= hi:
            end = _step(sh, prev, ds, settings, at=hi if p > hi else lo)
            points.pop()
            if end is not None:
                x, pjac, fl, sysc, _ = end
                y0, period, p = sh.unpack(x)
                t = null_tangent(np.vstack([pjac, sh.phase_row(x)]), prev.tangent)
                s = prev.arclength + float(np.linalg.norm(x - prev.x))
                orbit = make_orbit(p, period, y0, fl.tau, fl, sysc)
                points.append(Point(x, t, s, orbit, pjac))
            break
        if period > settings.max_period_ratio * sh.period_ref:
            break
        if settings.stop_at_fold and len(points) > 3:
            n = sh.n
            signs = [q.tangent[n + 1] for q in points[-3:]]
            if signs[0] * signs[-1] < 0 and signs[1] * signs[-1] > 0:
                break
        if orbit.amplitude < 0.5 * points[0].orbit.amplitude and len(points) > 3:
            break  # back at a Hopf point
        ds = min(settings.max_step, ds * (1.5 if iters <= 3 else (1.0 if iters <= 5 else 0.5)))
    events = locate_events(sh, points, settings)
    events["fold"] = [_refine_fold(sh, points, ev, settings) for ev in events["fold"]]
    return points, (p_h, lam), events, sh


def _refine_fold(sh: Shooter, points: list[Point], ev: dict, settings, rounds: int = 6) -> dict:
    """The fold between orbits ``k`` and ``k + 1`` by bisecting the step from orbit ``k``.

    Each round corrects the orbit at half the remaining arclength from the last orbit
    before the fold; the sign of the tangent's parameter component says on which side
    it lies. The fold is then the extremum of the parabola through the three orbits
    closest to it.
    """
    k = int(ev["index"])
    n = sh.n
    left, right = points[k], points[k + 1]
    ds = float(np.linalg.norm(right.x - left.x))
    sign = np.sign(left.tangent[n + 1])
    found = [left, right]
    for _ in range(rounds):
        ds *= 0.5
        nxt = _step(sh, left, ds, settings)
        if nxt is None:
            break
        x, pjac, fl, sysc, _ = nxt
        y0, period, p = sh.unpack(x)
        t = null_tangent(np.vstack([pjac, sh.phase_row(x)]), left.tangent)
        orbit = make_orbit(p, period, y0, fl.tau, fl, sysc)
        pt = Point(x, t, left.arclength + ds, orbit, pjac)
        found.append(pt)
        if np.sign(t[n + 1]) == sign:
            left = pt
        else:
            right = pt
            ds = float(right.arclength - left.arclength)
    if len(found) < 3:
        return ev
    # the bracketing pair and the orbit nearest to it
    rest = [q for q in found if q is not left and q is not right]
    mid = 0.5 * (left.arclength + right.arclength)
    third = min(rest, key=lambda q: abs(q.arclength - mid))
    trio = sorted([left, right, third], key=lambda q: q.arclength)
    return {**fold_of(trio), "index": k}


def predictor(x, tangent, ds: float, p_ref: float, at: float | None = None):
    """The predicted unknowns and the row that closes the corrector.

    Along the tangent by ``ds`` with the arclength row (the tangent); with ``at`` (a
    parameter value) to where the tangent reaches it, with the row that holds the scaled
    parameter (the last unknown) there.
    """
    if at is None:
        return x + ds * tangent, tangent
    frac = (at / p_ref - x[-1]) / (ds * tangent[-1])
    row = np.zeros_like(x)
    row[-1] = 1.0
    return x + frac * ds * tangent, row


def scaled_periodicity(fl, y0, scale, period_ref: float, p_ref: float, extra: int = 0):
    """``(y(T) - y0)/s`` and its Jacobian over the scaled state, period and parameter.

    ``fl`` is the flow with its sensitivities; ``extra`` more columns are left for the
    caller to fill (the speed of the two-parameter fold system).
    """
    n = y0.size
    g = (fl.end - y0) / scale
    jac = np.empty((n, n + 2 + extra))
    jac[:, :n] = fl.sensitivity[:, :n] * (scale[None, :] / scale[:, None]) - np.eye(n)
    jac[:, n] = fl.sensitivity[:, n] * period_ref / scale
    jac[:, n + 1] = fl.sensitivity[:, n + 1] * p_ref / scale
    return g, jac


def _step(sh: Shooter, prev: Point, ds: float, settings: ContinuationSettings, at=None):
    """One predictor-corrector step (``at``: instead, the orbit at that parameter value)."""
    x_pred, t_prev = predictor(prev.x, prev.tangent, ds, sh.p_ref, at)
    phase = sh.phase_row(prev.x)

    def fun(x):
        g, jac, fl, sysc = sh.periodicity(x)
        extra = np.array([phase @ (x - prev.x), t_prev @ (x - x_pred)])
        return np.concatenate([g, extra]), np.vstack([jac, phase, t_prev]), (fl, sysc, jac)

    try:
        sol = _newton(fun, _chord_start(sh, prev, x_pred, phase, t_prev, ds), max_iter=8)
        if sol is None:
            return None
        x, _, (fl, sysc, pjac), iters = sol
        if at is None and float(np.linalg.norm(x - x_pred)) > 0.5 * ds:
            return None  # the corrector ran off to another part of the branch
        if not too_coarse(sh.tau, fl, MESH_SLACK * sh.rtol):
            if needs_adapting(sh.tau, fl, sh.rtol):
                sh.tau = adapt_mesh(sh.tau, fl, sh.rtol)  # for the next orbit
        else:
            sh.tau = adapt_mesh(sh.tau, fl, sh.rtol)
            sol = _solve_adapting(sh, fun, x)
            if sol is None:
                return None
            x, pjac, fl, sysc = sol
            if at is None and float(np.linalg.norm(x - x_pred)) > 0.5 * ds:
                return None
        for _ in range(4):
            err = trivial_error(fl)
            if err > 0.1 * TRIVIAL_TARGET or sh.sens_tol >= SENS_TOL_MAX:
                break
            sh.sens_tol = min(SENS_TOL_MAX, 3.0 * sh.sens_tol)  # for the next orbits
        for _ in range(4):
            if trivial_error(fl) <= TRIVIAL_TARGET or sh.sens_tol <= SENS_TOL_MIN:
                break
            # the monodromy is not accurate enough: refine where the variational error is
            sh.sens_tol = max(SENS_TOL_MIN, 0.1 * sh.sens_tol)
            sh.tau = adapt_mesh(fl.tau, fl.with_tolerances(sh.rtol, sh.sens_tol), sh.rtol)
            sol = _solve_adapting(sh, fun, x)
            if sol is None:
                return None
            x, pjac, fl, sysc = sol
    except (SolverError, ParameterError):  # no convergence, or outside the admissible inputs
        return None
    return x, pjac, fl, sysc, iters


def _chord_start(sh: Shooter, prev: Point, x_pred, phase, row, ds: float) -> np.ndarray:
    """The predicted unknowns after one chord correction: the periodicity without its
    sensitivities (a third of a flow with them) and the previous orbit's Jacobian.

    Kept where it moves the prediction by less than a tenth of the step (else Newton
    starts from the prediction itself).
    """
    if prev.jacobian is None:
        return x_pred
    y0, period, p = sh.unpack(x_pred)
    try:
        fl = flow(sh.system(p), y0, period, sh.tau, sh.scale, sensitivities=False)
    except (SolverError, ParameterError):
        return x_pred
    g = np.concatenate([(fl.end - y0) / sh.scale, [phase @ (x_pred - prev.x), 0.0]])
    try:
        dx = np.linalg.solve(np.vstack([prev.jacobian, phase, row]), -g)
    except np.linalg.LinAlgError:
        return x_pred
    if not (np.all(np.isfinite(dx)) and np.linalg.norm(dx) < 0.1 * ds):
        return x_pred
    return x_pred + dx


#: Largest ``|mu_trivial - 1|`` accepted: beyond it the mesh is refined with a tighter
#: variational tolerance and the orbit solved again; far below it the tolerance is relaxed.
TRIVIAL_TARGET = 3e-7
SENS_TOL_MIN, SENS_TOL_MAX = 1e-8, 1e-3


def trivial_error(fl) -> float:
    """``|mu - 1|`` of the monodromy's multiplier nearest to 1."""
    n = fl.sensitivity.shape[0]
    mu = np.linalg.eigvals(fl.sensitivity[:, :n])
    return float(np.min(np.abs(mu - 1.0)))
