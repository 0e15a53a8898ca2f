"""Continuation of stick-slip orbits of set-valued friction laws (Coulomb, Stribeck).

The branch starts at a stick-slip cycle found by the switch method (a simulation from the
stick start of the cycle search, thesis Eq. 4.3), corrected by the shooting equations of
:mod:`.switch_orbit`, and is followed in both directions by pseudo-arclength
continuation in the scaled unknowns ``X = (x_0 / s, t_1 / T_0, t_2 / T_0, p / p_0)``.
An orbit is *admissible* where its slip phase keeps ``v > 0`` and its stick force stays
within ``mu_s N``. With Coulomb friction the stick-slip cycle ends where the slip phase
that follows break-away only just returns to ``v = 0``, tangentially (a grazing of the
slip phase with the stick surface): there the root ``t_1`` of ``v(x_1) = 0`` is double,
the branch of the shooting equations folds, and its other half (the second root, after
``v`` has dipped below zero) is not a motion. That fold is the I/II boundary of the map.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from creepgroan.analysis.continuation.driver import ContinuationSettings, null_tangent, predictor
from creepgroan.analysis.continuation.events import fold_of
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.result import Branch
from creepgroan.analysis.continuation.switch_orbit import StickSlipOrbit, SwitchSystem, make_orbit
from creepgroan.errors import ParameterError, SolverError
from creepgroan.solvers.switch import SLIP, STICK, solve_switch


@dataclass
class _Point:
    x: np.ndarray
    tangent: np.ndarray
    arclength: float
    orbit: StickSlipOrbit
    admissible: bool = True
    vanishing: bool = False  # the stick time is 0: the end of the stick-slip branch


@dataclass
class SwitchShooter:
    """The scaled shooting equations of a family with a set-valued law."""

    family: Family
    scale: np.ndarray
    time_ref: float
    p_ref: float
    rtol: float
    tau: np.ndarray | None = None
    _systems: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.scale.size

    def system(self, p: float) -> SwitchSystem:
        key = float(p)
        sysm = self._systems.get(key)
        if sysm is None:
            if len(self._systems) > 32:
                self._systems.clear()
            sysm = switch_system(self.family, p, self.rtol)
            self._systems[key] = sysm
        if sysm.nonlinear and self.tau is not None:
            sysm.tau = self.tau
        return sysm

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        n = self.n
        u = np.concatenate([x[:n] * self.scale, x[n : n + 2] * self.time_ref])
        return u, float(x[n + 2] * self.p_ref)

    def pack(self, u: np.ndarray, p: float) -> np.ndarray:
        n = self.n
        return np.concatenate([u[:n] / self.scale, u[n : n + 2] / self.time_ref,
                               [p / self.p_ref]])  # fmt: skip

    def _scaled(self, sysm: SwitchSystem, u: np.ndarray):
        g, jac, _ = sysm.residual(u)
        n = self.n
        rows = np.concatenate([[sysm.break_force, np.abs(sysm.phases.velocity_output)
                                @ self.scale], self.scale])  # fmt: skip
        cols = np.concatenate([self.scale, [self.time_ref, self.time_ref]])
        return g / rows, jac * cols[None, :] / rows[:, None], rows, n

    def equations(self, x: np.ndarray):
        """Scaled residual (n + 2) and its Jacobian (n + 2, n + 3)."""
        u, p = self.unpack(x)
        g, ju, rows, _ = self._scaled(self.system(p), u)
        dp = 1e-6 * max(abs(p), 1e-9)
        gp, _, _ = self.system(p + dp).residual(u, jacobian=False)
        gm, _, _ = self.system(p - dp).residual(u, jacobian=False)
        col = (gp - gm) / (2 * dp) / rows * self.p_ref
        return g, np.hstack([ju, col[:, None]])

    def orbit(self, x: np.ndarray) -> StickSlipOrbit:
        u, p = self.unpack(x)
        return make_orbit(self.system(p), u, p)

    def admissible(self, x: np.ndarray) -> bool:
        u, p = self.unpack(x)
        return self.system(p).admissible(u)


def switch_system(family: Family, p: float, rtol: float = 1e-9) -> SwitchSystem:
    """The set-valued system of ``family`` at ``p`` (constant speed and load)."""
    model = family.model_at(p)
    w, force = family.operating(p)
    if not (math.isfinite(w) and w > 0 and math.isfinite(force) and force > 0):
        raise ParameterError(
            "continuation", f"the branch left the admissible operating range ({w}, {force} N)"
        )
    return SwitchSystem(model.structure.mechanics(), model.friction, w, force, rtol)


def simulated_guess(sysm: SwitchSystem, max_windows: int = 30, tol: float = 1e-6):
    """``u = (x_0, t_1, t_2)`` of the stick-slip cycle reached from the stick start, or None.

    The switch method runs from the contact sticking at 90 % of the break-away force
    (``dtheta_dot = Omega0``, structure in static equilibrium) until two consecutive
    break-away states agree to ``tol`` of their size; None if the motion settles in
    steady sliding instead.
    """
    mech, ph = sysm.mechanics, sysm.phases
    m = mech.n_positions
    q = mech.static_positions(0.9 * sysm.break_force, sysm.speed)
    x = np.concatenate([q, np.zeros(mech.n_states - m)])
    x[m] = sysm.speed
    x = x - ph.velocity_output * (ph.velocity(x) / (ph.velocity_output @ ph.velocity_output))
    lam = np.linalg.eigvals(ph.a)
    omega = np.abs(lam.imag[np.abs(lam.imag) > 0])
    t_slow = 2 * math.pi / (omega.min() if omega.size else max(float(np.max(np.abs(lam))), 1e-12))
    rate = abs(float(ph.stick_force_row @ ph.stick_rate(x)))
    mu_d = float(sysm.law.kinetic_coefficient(1e6))
    gap = 2.0 * max(sysm.mu_hold - mu_d, 0.05 * sysm.mu_hold) * sysm.normal_force
    t_stick = gap / rate if rate > 0 else t_slow
    # a few cycles per window (slowest oscillation plus about the stick time), the
    # returns checked after each window
    window = 4.0 * t_slow + 3.0 * t_stick
    t, stick = 0.0, True
    breaks: list[tuple[float, np.ndarray]] = []
    sticks: list[float] = []
    for _ in range(max_windows):
        res = solve_switch(mech, sysm.law, sysm.speed, sysm.normal_force, x, stick, t,
                           t + window, [t + window], rtol=min(sysm.rtol, 1e-9))  # fmt: skip
        for e in res.events:
            if e.kind == SLIP:
                breaks.append((e.time, e.state))
            elif e.kind == STICK:
                sticks.append(e.time)
        x, stick, t = res.final_state, res.final_stick, res.final_time
        if not res.events and not stick:
            return None  # sliding on: no stick-slip cycle from this start
        if len(breaks) >= 3:
            (ta, xa), (tb, xb) = breaks[-2], breaks[-1]
            size = np.maximum(np.abs(xa) + np.abs(xb), 1e-300)
            if np.max(np.abs(xa - xb) / size) < tol:
                between = [s for s in sticks if ta < s < tb]
                if len(between) != 1:
                    return None  # reversals or several sticks per cycle: not this orbit type
                return np.concatenate([xa, [between[0] - ta, tb - between[0]]])
    return None


def _newton(fun, x0, max_iter: int = 12, tol: float = 1e-11):
    x = x0.copy()
    for it in range(1, max_iter + 1):
        try:
            g, jac = fun(x)
            dx = np.linalg.lstsq(jac, -g, rcond=None)[0] if jac.shape[0] != jac.shape[1] \
                else np.linalg.solve(jac, -g)  # fmt: skip
        except (np.linalg.LinAlgError, SolverError, ParameterError):
            return None
        if not np.all(np.isfinite(dx)):
            return None
        x = x + dx
        if float(np.max(np.abs(dx))) < tol:
            return x, jac, it
    return None


def _correct_fixed(sh: SwitchShooter, x0: np.ndarray):
    """Newton at the fixed parameter of ``x0`` (the start orbit), refining a Stribeck mesh."""
    n = sh.n
    p = x0[n + 2]

    def fun(xu):
        g, jac = sh.equations(np.append(xu, p))
        return g, jac[:, : n + 2]

    xu = x0[: n + 2]
    for _ in range(12):
        sol = _newton(fun, xu)
        if sol is None:
            return None
        xu = sol[0]
        u, pp = sh.unpack(np.append(xu, p))
        sysm = sh.system(pp)
        if not sysm.adapt(u):
            return np.append(xu, p)
        sh.tau = sysm.tau
    return None


def _step(sh: SwitchShooter, prev: _Point, ds: float, at: float | None = None):
    """Predictor along the tangent, corrector on the equations plus the arclength row."""
    x_pred, row = predictor(prev.x, prev.tangent, ds, sh.p_ref, at)

    def fun(x):
        g, jac = sh.equations(x)
        return np.append(g, row @ (x - x_pred)), np.vstack([jac, row])

    for _ in range(4):
        sol = _newton(fun, x_pred, max_iter=8)
        if sol is None:
            return None
        x, jac, iters = sol
        if at is None and float(np.linalg.norm(x - x_pred)) > 0.5 * ds:
            return None
        u, p = sh.unpack(x)
        sysm = sh.system(p)
        if not sysm.adapt(u):
            return x, jac[:-1], iters
        sh.tau = sysm.tau
    return x, jac[:-1], iters


def _continue(sh: SwitchShooter, start: _Point, direction: float, lo: float, hi: float,
              settings: ContinuationSettings, progress=None) -> list[_Point]:  # fmt: skip
    """Orbits from ``start`` in one direction until the range ends or the branch does."""
    first = _Point(start.x, direction * start.tangent, 0.0, start.orbit)
    points = [first]
    ds = settings.step
    n = sh.n
    while len(points) < settings.max_points // 2:
        prev = points[-1]
        if prev.x[n + 1] + ds * prev.tangent[n + 1] < 0:
            # the stick phase would vanish within this step: the end of the branch where
            # the cycle only touches v = 0 (stick time 0), then it slips throughout
            end = _stick_vanishes(sh, prev)
            if end is not None and lo <= end.orbit.parameter <= hi:
                end.admissible = False
                end.vanishing = True
                points.append(end)
                break
            ds *= 0.5
            if ds < settings.min_step:
                break
            continue
        nxt = _step(sh, prev, ds)
        if nxt is None:
            ds *= 0.5
            if ds < settings.min_step:
                break
            continue
        x, jac, iters = nxt
        _, p = sh.unpack(x)
        t = null_tangent(jac, prev.tangent)
        if not lo <= p <= hi:
            end = _step(sh, prev, ds, at=hi if p > hi else lo)
            if end is not None and sh.admissible(end[0]):
                x, jac, _ = end
                pt = _Point(
                    x,
                    null_tangent(jac, prev.tangent),
                    prev.arclength + float(np.linalg.norm(x - prev.x)),
                    sh.orbit(x),
                )
                points.append(pt)  # fmt: skip
            break
        admissible = sh.admissible(x)
        points.append(_Point(x, t, prev.arclength + ds, sh.orbit(x), admissible))
        if progress is not None:
            progress(len(points), settings.max_points)
        if not admissible:
            break  # past the end of the stick-slip branch: the slip phase crossed v = 0
        if points[-1].orbit.period > 50.0 * points[0].orbit.period:
            break
        ds = min(
            settings.stick_slip_max_step, ds * (1.5 if iters <= 3 else (1.0 if iters <= 5 else 0.5))
        )
    return points


def _stick_vanishes(sh: SwitchShooter, prev: _Point) -> _Point | None:
    """The orbit of the branch with stick time 0 (Newton with ``t_2 = 0`` as the extra row)."""
    n = sh.n
    row = np.zeros(prev.x.size)
    row[n + 1] = 1.0
    frac = -prev.x[n + 1] / prev.tangent[n + 1]
    x_pred = prev.x + frac * prev.tangent

    def fun(x):
        g, jac = sh.equations(x)
        return np.append(g, x[n + 1]), np.vstack([jac, row])

    sol = _newton(fun, x_pred, max_iter=10)
    if sol is None:
        return None
    x, jac, _ = sol
    return _Point(x, null_tangent(jac[:-1], prev.tangent),
                  prev.arclength + float(np.linalg.norm(x - prev.x)), sh.orbit(x))  # fmt: skip


def _refine_fold(sh: SwitchShooter, left: _Point, right: _Point, rounds: int = 12) -> dict:
    """The fold between two orbits by bisecting the arclength (as the smooth driver does)."""
    n1 = sh.n + 2
    sign = np.sign(left.tangent[n1])
    found = [left, right]
    ds = float(right.arclength - left.arclength)
    for _ in range(rounds):
        ds *= 0.5
        nxt = _step(sh, left, ds)
        if nxt is None:
            break
        x, jac, _ = nxt
        t = null_tangent(jac, left.tangent)
        pt = _Point(x, t, left.arclength + ds, sh.orbit(x))
        found.append(pt)
        if np.sign(t[n1]) == sign:
            left = pt
            ds = float(right.arclength - left.arclength)
        else:
            right = pt
            ds = float(right.arclength - left.arclength)
    rest = [q for q in found if q is not left and q is not right]
    if not rest:
        trio = [left, right]
        return {"parameter": right.orbit.parameter, "period": right.orbit.period,
                "amplitude": right.orbit.amplitude, "arclength": right.arclength}  # fmt: skip
    mid = 0.5 * (left.arclength + right.arclength)
    third = min(rest, key=lambda q: abs(q.arclength - mid))
    trio = sorted([left, right, third], key=lambda q: q.arclength)
    return fold_of(trio)


def _graze_rate(sh: SwitchShooter, x: np.ndarray) -> float:
    """``dv/dt`` at the end of the slip phase, over ``r Omega0 / T_0`` (0 at a grazing)."""
    u, p = sh.unpack(x)
    sysm = sh.system(p)
    x1 = sysm.slip(u[: sh.n], float(u[sh.n]), False)[0]
    rate = float(sysm.phases.velocity_output @ sysm.slip_rate(x1))
    return rate * sh.time_ref / max(sysm.phases.velocity_offset, 1e-300)


def _grazing_fold(sh: SwitchShooter, x_guess: np.ndarray) -> dict | None:
    """The fold that ends the branch, exactly: the orbit whose slip ends with ``dv/dt = 0``.

    Newton on the shooting equations plus that grazing condition (``n + 3`` equations in
    ``X``; the condition's row by central differences).
    """

    def fun(x):
        g, jac = sh.equations(x)
        row = np.empty(x.size)
        for j in range(x.size):
            h = 1e-7 * max(abs(x[j]), 1e-3)
            e = np.zeros(x.size)
            e[j] = h
            row[j] = (_graze_rate(sh, x + e) - _graze_rate(sh, x - e)) / (2 * h)
        return np.append(g, _graze_rate(sh, x)), np.vstack([jac, row])

    sol = _newton(fun, x_guess, max_iter=10, tol=1e-10)
    if sol is None:
        return None
    x = sol[0]
    u, p = sh.unpack(x)
    if not sh.system(p).admissible(u):
        return None
    # (no multipliers here: the saltation matrix of a tangential slip end is unbounded)
    slip, stick = sh.system(p).samples(u)
    amplitude = float(np.ptp(np.concatenate([slip[:, 0], stick[:, 0]])))
    return {"parameter": p, "period": float(u[sh.n] + u[sh.n + 1]), "amplitude": amplitude}


def _start(family: Family, lo: float, hi: float, rtol: float):
    """The first orbit: the model's value, then a grid over the range, until one sticks."""
    p_model = None
    if family.parameter == "speed":
        p_model = family.speed
    elif family.parameter == family.load_kind:
        p_model = family.load
    candidates = list(np.linspace(lo, hi, 7)[1:-1])
    if p_model is not None and lo < p_model < hi:
        candidates.insert(0, float(p_model))
    for p in candidates:
        sysm = switch_system(family, p, rtol)
        u = simulated_guess(sysm)
        if u is not None:
            return float(p), sysm, u
    raise ParameterError(
        "continuation",
        f"no stick-slip cycle from the stick start at {family.parameter} = "
        + ", ".join(f"{p:.4g}" for p in candidates)
        + "; widen or move the range",
    )


def _branch_start(family: Family, lo: float, hi: float, settings: ContinuationSettings):
    """The shooting equations of ``family`` and its first orbit, corrected (with tangent)."""
    rtol = min(settings.rtol, 1e-10)
    p0, sysm, u0 = _start(family, lo, hi, rtol)
    n = sysm.n
    slip, stick = sysm.samples(u0)
    ys = np.vstack([slip, stick])
    scale = np.maximum(np.ptp(ys, axis=0), np.max(np.abs(ys), axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    sh = SwitchShooter(family, scale, float(u0[n] + u0[n + 1]), p0 if p0 != 0 else 1.0, rtol,
                       sysm.tau)  # fmt: skip
    sh._systems[float(p0)] = sysm
    x0 = _correct_fixed(sh, sh.pack(u0, p0))
    if x0 is None or not sh.admissible(x0):
        raise SolverError("continuation", f"the stick-slip orbit at {family.parameter} = "
                          f"{p0:.6g} did not converge")  # fmt: skip
    _, jac = sh.equations(x0)
    return sh, _Point(x0, null_tangent(jac, None), 0.0, sh.orbit(x0))


def branch_end_toward_low_load(family: Family, lo: float, hi: float,
                               settings: ContinuationSettings | None = None):  # fmt: skip
    """Where the stick-slip branch of a load ``family`` ends as the load falls (I/II).

    The branch is followed from its first orbit toward lower loads only (the stick-slip
    region of the map lies above its I/II boundary) until it ends, through any
    saddle-node pairs inside it.

    Returns
    -------
    (shooter, orbits, kind) or None
        The scaled shooting equations, the orbits nearest the end (scaled unknowns
        ``X``, best guess first) and the kind of the end: ``"fold"`` (the grazing fold
        of a Coulomb branch, or a saddle-node where the branch turns back inadmissible)
        or ``"stick_vanishes"`` (the stick time reaches 0, a Stribeck branch). None if
        the branch leaves ``[lo, hi]`` first.

    Raises
    ------
    SolverError
        Where the branch leaves the orbit type (one slip, one stick per period) without
        ending, e.g. its slip phase touches ``v = 0`` inside: the orbits beyond have more
        stick phases per period and are not followed.
    """
    settings = settings or ContinuationSettings()
    sh, start = _branch_start(family, lo, hi, settings)
    n = sh.n
    direction = -1.0 if start.tangent[n + 2] > 0 else 1.0
    run = _continue(sh, start, direction, lo, hi, settings)
    if run[-1].vanishing:
        return sh, [run[-1].x], "stick_vanishes"
    if run[-1].admissible:
        return None
    folds = [
        k for k in range(len(run) - 1) if run[k].tangent[n + 2] * run[k + 1].tangent[n + 2] < 0
    ]  # fmt: skip
    if not folds or len(run) - 2 - folds[-1] > 3:
        u, p = sh.unpack(run[-1].x)
        why = sh.system(p).violation(u)
        raise SolverError(
            "continuation",
            f"the stick-slip branch at speed {family.speed:g} rad/s leaves the orbit type "
            f"followed (one slip, one stick per period) near {family.parameter} = "
            f"{run[-2].orbit.parameter:.6g} {family.unit} without ending: {why}",
        )
    k = folds[-1]
    return sh, [run[k].x, run[k + 1].x, run[max(k - 1, 0)].x], "fold"


def continue_stick_slip(family: Family, lo: float, hi: float,
                        settings: ContinuationSettings | None = None, progress=None):  # fmt: skip
    """The branch of stick-slip orbits of a set-valued family in ``[lo, hi]``.

    Returns
    -------
    (points, events)
        Admissible orbits in order of the parameter's arclength; ``fold`` and ``grazing``
        events (lists of dicts with ``parameter``, ``period``, ``amplitude``, ``index``).
    """
    settings = settings or ContinuationSettings()
    sh, start = _branch_start(family, lo, hi, settings)
    n = sh.n
    fwd = _continue(sh, start, 1.0, lo, hi, settings, progress)
    bwd = _continue(sh, start, -1.0, lo, hi, settings, progress)
    events: dict[str, list[dict]] = {"fold": [], "grazing": [], "period_doubling": [],
                                     "torus": []}  # fmt: skip
    for run in (fwd, bwd):
        if run[-1].vanishing:
            o = run[-1].orbit
            events["grazing"].append({"parameter": o.parameter, "period": o.period,
                                      "amplitude": o.amplitude})  # fmt: skip
            run[-1].admissible = True  # a motion: it touches v = 0 once per period
            continue
        ended = not run[-1].admissible
        folds = [
            k for k in range(len(run) - 1)
            if run[k].tangent[n + 2] * run[k + 1].tangent[n + 2] < 0
        ]  # fmt: skip
        bounded = False
        for k in folds:
            ev = _refine_fold(sh, run[k], run[k + 1])
            # the fold where the branch ends in a grazing of the slip phase bounds the
            # stick-slip region (I/II); the others are saddle-nodes inside it
            ev["boundary"] = bool(ended and k == folds[-1] and len(run) - 2 - k <= 3)
            if ev["boundary"]:
                exact = _grazing_fold(sh, run[k].x)
                if exact is not None and abs(exact["parameter"] - ev["parameter"]) < 1e-3 * abs(
                    ev["parameter"]
                ):
                    ev.update(exact)
            bounded = bounded or ev["boundary"]
            events["fold"].append(ev)
            if ev["boundary"]:
                events["grazing"].append(dict(ev))
        if ended and not bounded:
            a = run[-2]
            events["grazing"].append({"parameter": a.orbit.parameter, "period": a.orbit.period,
                                      "amplitude": a.orbit.amplitude})  # fmt: skip
    events["fold"].sort(key=lambda ev: not ev["boundary"])
    # the branch in order of the parameter's arclength, admissible orbits only
    pts = [q for q in bwd[::-1] if q.admissible] + [q for q in fwd[1:] if q.admissible]
    if pts and pts[0].orbit.parameter > pts[-1].orbit.parameter:
        pts = pts[::-1]
    _multiplier_crossings(pts, events)
    params = np.array([q.orbit.parameter for q in pts])
    for kind in events:
        for ev in events[kind]:
            ev["index"] = int(np.argmin(np.abs(params - ev["parameter"])))
    return pts, events, sh


def _multiplier_crossings(pts: list[_Point], events: dict) -> None:
    """Period doubling (a real multiplier through -1) and torus (a complex pair through the
    unit circle) between consecutive orbits, interpolated linearly in ``|mu| - 1``."""
    for a, b in itertools.pairwise(pts):
        ma, mb = a.orbit.nontrivial, b.orbit.nontrivial
        if not (np.all(np.isfinite(ma)) and np.all(np.isfinite(mb))):
            continue
        if a.orbit.unstable_count == b.orbit.unstable_count:
            continue
        ka = int(np.argmin(np.abs(np.abs(ma) - 1.0)))
        kb = int(np.argmin(np.abs(np.abs(mb) - 1.0)))
        fa, fb = abs(ma[ka]) - 1.0, abs(mb[kb]) - 1.0
        if fa * fb >= 0:
            continue
        kind = None
        if ma[ka].real < 0 and mb[kb].real < 0 and abs(ma[ka].imag) < 1e-9:
            kind = "period_doubling"
        elif abs(ma[ka].imag) > 1e-9 and abs(mb[kb].imag) > 1e-9:
            kind = "torus"
        if kind is None:
            continue  # a real multiplier through +1: the fold, located from the tangent
        w = fa / (fa - fb)
        oa, ob = a.orbit, b.orbit
        events[kind].append({
            name: float(getattr(oa, name) + w * (getattr(ob, name) - getattr(oa, name)))
            for name in ("parameter", "period", "amplitude")
        })  # fmt: skip


def switch_continuation(
    model,
    family: Family,
    lo: float,
    hi: float,
    settings: ContinuationSettings | None = None,
    progress=None,
) -> Branch:
    """:func:`creepgroan.analysis.continuation.continuation` for a set-valued law."""  # fmt: skip
    t_start = time.perf_counter()
    pts, events, sh = continue_stick_slip(family, lo, hi, settings, progress)
    orbits = [q.orbit for q in pts]
    fixed = {}
    if family.parameter != "speed":
        fixed["speed"] = family.speed
    if family.parameter not in ("pressure", "normal_force"):
        fixed[family.load_kind] = family.load
    nan = float("nan")
    return Branch(
        parameter_name=family.parameter, unit=family.unit,
        parameter=np.array([o.parameter for o in orbits]),
        period=np.array([o.period for o in orbits]),
        amplitude=np.array([o.amplitude for o in orbits]),
        min_speed=np.array([o.min_speed for o in orbits]),
        stable=np.array([o.stable for o in orbits]),
        multipliers=np.array([o.multipliers for o in orbits]).reshape(len(orbits), sh.n),
        trivial_error=np.array([abs(o.trivial - 1.0) for o in orbits]),
        hopf=nan, hopf_frequency=nan, events=events, fixed=fixed, model_name=model.name,
        bounds=(float(lo), float(hi)), seconds=time.perf_counter() - t_start,
    )  # fmt: skip
