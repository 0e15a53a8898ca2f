"""The I/II and II/III boundary curves over speed x load by pseudo-arclength continuation.

Both curves are continued in the plane of the motor speed ``w`` and the load ``L``
(pressure or normal force) as solutions of extended systems, so that a curve may turn
back in either parameter:

* II/III (Hopf): steady sliding is explicit (thesis Eq. 3.44, 5.25); the defining
  function is the real part of the critical eigenvalue of its Jacobian over the
  imaginary part, ``h(w, L) = Re(lambda) / Im(lambda) = 0``, the eigenvalue followed
  by continuity from one point to the next.
* I/II (fold of periodic orbits): the unknowns are the orbit's initial state, its
  period, ``L`` and ``w``; the equations are the periodicity of the shooting problem
  (:mod:`creepgroan.analysis.continuation.driver`), its phase condition, and the fold
  condition ``G = 0`` of the bordered system

      [ A    b ] [ v ]   [ 0 ]
      [ c^T  0 ] [ G ] = [ 1 ],

  ``A`` the Jacobian of periodicity and phase in the state and the period (singular at
  a fold of the branch along ``L``), ``b`` and ``c`` its left and right singular
  vectors at the previous point (Govaerts, *Numerical Methods for Bifurcations of
  Dynamical Equilibria*, SIAM 2000, ch. 3). The periodicity's derivatives are the
  exact ones of the discrete flow (the speed's: a difference quotient); ``G``'s
  gradient is a difference quotient at each step's predicted point, kept through its
  corrector (a chord iteration) while that contracts fast, else computed anew.

For the set-valued laws (Coulomb, Stribeck) the II/III curve is the same Hopf curve of
steady sliding (none where the kinetic coefficient is constant) and the I/II curve the
end of the switch method's stick-slip branch (:mod:`.switch_boundary`), on the same
curve driver.

Each step predicts along the curve's unit tangent and corrects with the arclength
condition (Keller); the step is sized to advance the speed by the requested spacing
along the tangent and is halved after a failed correction. The first point, at the
lower speed, is the eigenvalue root (II/III) or the fold of the one-parameter branch
from the Hopf point corrected onto the extended system (I/II).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan.analysis.continuation.driver import (
    MESH_SLACK,
    ContinuationSettings,
    chord_newton,
    continue_orbits,
    hopf_parameter,
    null_tangent,
    scaled_periodicity,
)
from creepgroan.analysis.continuation.family import OPERATING_UNITS, Family
from creepgroan.analysis.continuation.orbit import adapt_mesh, flow, needs_adapting, too_coarse
from creepgroan.analysis.continuation.switch_boundary import (
    bordering,
    fold_value,
    stick_slip_end_curve,
)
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
    note : str
        What the curve is where that needs saying (a set-valued law's I/II end, or why
        there is no II/III boundary).
    """

    boundary: str
    speed: np.ndarray
    load: np.ndarray
    load_kind: str
    hopf: np.ndarray
    period: np.ndarray
    model_name: str = ""
    note: str = ""

    @property
    def unit(self) -> str:
        return OPERATING_UNITS[self.load_kind]

    def summary(self) -> str:
        ok = np.isfinite(self.load)
        if not ok.any():
            return f"{self.boundary} boundary by continuation: {self.note or 'none'}"
        lines = [
            f"{self.boundary} boundary by continuation: {int(ok.sum())} of {self.speed.size} "
            f"speeds from {self.speed[0]:g} to {self.speed[-1]:g} rad/s"
        ]
        if self.note:
            lines.append(f"  ({self.note})")
        for w, x, h in zip(self.speed, self.load, self.hopf, strict=True):
            extra = ""
            if self.boundary == "I/II" and math.isfinite(h):
                extra = f" (Hopf {h:.6g} {self.unit})"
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
                "note": self.note,
            },
        )

    def plot(self):
        from creepgroan.plot.continuation import plot_boundary_curve

        return plot_boundary_curve(self)


def _load_range(model: BrakeModel, kind: str) -> tuple[float, float]:
    return (0.01, 200.0) if kind == "pressure" else (1.0, 1e5)


@dataclass
class _Plane:
    """The brake systems over (speed, load), cached."""

    model: BrakeModel
    kind: str
    _families: dict = field(default_factory=dict)
    _systems: dict = field(default_factory=dict)

    def family(self, w: float) -> Family:
        fam = self._families.get(float(w))
        if fam is None:
            if len(self._families) > 64:
                self._families.clear()
            fam = self._families[float(w)] = Family.of(
                self.model, self.kind, speed=float(w), set_valued=self.model.friction.set_valued
            )
        return fam

    def system(self, w: float, load: float):
        key = (float(w), float(load))
        sysc = self._systems.get(key)
        if sysc is None:
            if len(self._systems) > 64:
                self._systems.clear()
            sysc = self._systems[key] = self.family(w).system(load)
        return sysc


def _arclength_curve(start, tangent0, solve, w_index, speed_lo, speed_hi, max_dw, max_points,
                     stations=(), load_bounds=None):  # fmt: skip
    """Pseudo-arclength continuation of a curve through ``start`` (scaled unknowns).

    ``solve(x_pred, row, target, x_prev)`` corrects a predicted point with the extra
    equation ``row . x = target`` and returns ``(x, tangent, data)`` or None;
    ``x[w_index]`` is the speed (scaled). The curve runs while the speed lies in
    ``[speed_lo, speed_hi]`` (scaled) and ends exactly on the bound it crosses. A step
    that crosses one of the speeds ``stations`` (scaled) is replaced by the point at that
    speed (solved with the speed held), so that the curve passes each exactly.
    ``load_bounds = (index, lo, hi)``: the curve also ends, exactly on the bound, where
    ``x[index]`` leaves ``[lo, hi]``.
    """
    x, t, data = start
    out = [(x, data)]
    ds = max_dw / max(abs(t[w_index]), 1e-3)
    ds = min(ds, 4 * max_dw)
    failures = 0
    e_w = np.zeros_like(x)
    e_w[w_index] = 1.0
    while len(out) < max_points and failures < 8:
        remaining, advance = speed_hi - x[w_index], ds * t[w_index]
        if 0 < remaining <= 1.25 * advance and not any(x[w_index] < v < speed_hi for v in stations):
            # the upper speed within reach: the last step lands on it (no stub step before)
            x_pred = x + remaining / advance * ds * t
            end = solve(x_pred, e_w, speed_hi, x)
            if (
                end is not None
                and float(np.linalg.norm(end[0] - x_pred)) <= 0.5 * ds
                and (
                    load_bounds is None
                    or load_bounds[1] <= end[0][load_bounds[0]] <= load_bounds[2]
                )
            ):
                out.append((end[0], end[2]))
                break
        x_pred = x + ds * t
        sol = solve(x_pred, t, float(t @ x_pred), x)
        if sol is None or float(np.linalg.norm(sol[0] - x_pred)) > 0.5 * ds:
            ds *= 0.5
            failures += 1
            continue
        failures = 0
        x_new, t_new, data_new = sol
        if t_new @ t < 0:
            t_new = -t_new
        w_new = x_new[w_index]
        if (
            load_bounds is not None
            and not load_bounds[1] <= x_new[load_bounds[0]] <= load_bounds[2]
        ):
            k, l_lo, l_hi = load_bounds
            bound = l_hi if x_new[k] > l_hi else l_lo
            frac = (bound - x[k]) / (x_new[k] - x[k])
            e_k = np.zeros_like(x)
            e_k[k] = 1.0
            end = solve(x + frac * (x_new - x), e_k, bound, x)
            if end is not None and speed_lo <= end[0][w_index] <= speed_hi:
                out.append((end[0], end[2]))
            break
        if not speed_lo <= w_new <= speed_hi:
            bound = speed_hi if w_new > speed_hi else speed_lo
            frac = (bound - x[w_index]) / (w_new - x[w_index])
            end = solve(x + frac * (x_new - x), e_w, bound, x)
            if end is not None:
                out.append((end[0], end[2]))
            break
        w_old = x[w_index]
        crossed = [st for st in stations if min(w_old, w_new) < st < max(w_old, w_new)]
        if crossed:
            st = min(crossed, key=lambda v: abs(v - w_old))
            hit = solve(x + (st - w_old) / (w_new - w_old) * (x_new - x), e_w, st, x)
            if hit is not None:
                x_new, t_new, data_new = hit
                if t_new @ t < 0:
                    t_new = -t_new
                w_new = x_new[w_index]
        x, t = x_new, t_new
        out.append((x, data_new))
        if abs(w_new - speed_hi) <= 1e-9 * abs(speed_hi):
            # on the upper bound to round-off: there exactly, and no second point there
            end = solve(x, e_w, speed_hi, x)
            if end is not None:
                out[-1] = (end[0], end[2])
            break
        # about max_dw in speed per step (along the tangent), at most 4 max_dw along the curve
        ds = min(1.5 * ds, max_dw / max(abs(t[w_index]), 1e-3), 4 * max_dw)
    return out


def _hopf_measure(plane: _Plane, w: float, load: float, near: complex | None):
    """The critical eigenvalue of steady sliding (the one nearest ``near``)."""
    lam = np.linalg.eigvals(plane.family(w).jacobian_at_equilibrium(load))
    lam = lam[lam.imag > 0]
    if lam.size == 0:
        raise SolverError("continuation", f"no oscillating mode at speed {w:g} rad/s")
    k = int(np.argmax(lam.real)) if near is None else int(np.argmin(np.abs(lam - near)))
    return complex(lam[k])


def hopf_curve(plane: _Plane, w0: float, load0: float, speed_hi: float, max_dw: float,
               max_points: int = 400, load_range=(0.0, math.inf), stations=()):  # fmt: skip
    """The II/III curve from the Hopf point ``(w0, load0)`` to ``speed_hi`` [rad/s], ending
    where it leaves ``load_range``, through the speeds ``stations`` [rad/s]."""
    ref = np.array([w0, load0])
    lam0 = _hopf_measure(plane, w0, load0, None)
    state = {"near": lam0}

    def h(u):
        lam = _hopf_measure(plane, u[0] * ref[0], u[1] * ref[1], state["near"])
        return lam.real / lam.imag, lam

    def grad(u):
        g = np.empty(2)
        for j in range(2):
            e = np.zeros(2)
            e[j] = 1e-6
            g[j] = (h(u + e)[0] - h(u - e)[0]) / 2e-6
        return g

    def solve(u_pred, row, target, u_prev):
        u = u_pred.copy()
        for _ in range(12):
            val, lam = h(u)
            g = grad(u)
            jac = np.vstack([g, row])
            try:
                du = np.linalg.solve(jac, -np.array([val, row @ u - target]))
            except np.linalg.LinAlgError:
                return None
            u = u + du
            if not np.all(np.isfinite(u)) or u[1] <= 0 or u[0] <= 0:
                return None
            if np.max(np.abs(du)) < 1e-13:
                val, lam = h(u)
                state["near"] = lam
                g = grad(u)
                t = np.array([-g[1], g[0]]) / np.linalg.norm(g)
                return u, t, lam
        return None

    g0 = grad(np.ones(2))
    t0 = np.array([-g0[1], g0[0]]) / np.linalg.norm(g0)
    if t0[0] < 0:
        t0 = -t0
    pts = _arclength_curve(
        (np.ones(2), t0, lam0), t0, solve, 0, 1.0 - 1e-12, speed_hi / w0, max_dw / w0,
        max_points, [v / w0 for v in stations],
        (1, load_range[0] / load0, load_range[1] / load0),
    )  # fmt: skip
    speed = np.array([u[0] * w0 for u, _ in pts])
    load = np.array([u[1] * load0 for u, _ in pts])
    period = np.array([2 * math.pi / abs(lam.imag) for _, lam in pts])
    return speed, load, period


class _FoldSystem:
    """Periodicity, phase and the bordered fold condition over (state, period, load, speed)."""

    def __init__(self, plane: _Plane, sh, w_ref: float):
        self.plane, self.sh, self.w_ref = plane, sh, w_ref
        self.n = sh.n

    def unpack(self, x):
        n = self.n
        return (x[:n] * self.sh.scale, x[n] * self.sh.period_ref, x[n + 1] * self.sh.p_ref,
                x[n + 2] * self.w_ref)  # fmt: skip

    def periodicity(self, x):
        """``g`` (n) and its Jacobian (n, n + 3), the flow."""
        sh, n = self.sh, self.n
        y0, period, load, w = self.unpack(x)
        sysc = self.plane.system(w, load)
        dl = 1e-7 * max(abs(load), 1e-12)
        fl = flow(sysc, y0, period, sh.tau, sh.scale, shifted=self.plane.system(w, load + dl),
                  dp=dl, rtol=sh.rtol)  # fmt: skip
        dw = 1e-7 * w
        up = flow(self.plane.system(w + dw, load), y0, period, sh.tau, sh.scale, False).end
        g, jac = scaled_periodicity(fl, y0, sh.scale, sh.period_ref, sh.p_ref, extra=1)
        jac[:, n + 2] = (up - fl.end) / dw * self.w_ref / sh.scale
        return g, jac, fl, sysc

    def fold_matrix(self, jac, phase):
        """``A``: periodicity and phase over the scaled state and period."""
        n = self.n
        return np.vstack([jac[:, : n + 1], phase[None, : n + 1]])

    bordering = staticmethod(bordering)
    fold_value = staticmethod(fold_value)

    def fold_gradient(self, x, phase, b, c, h=1e-6):
        out = np.empty(x.size)
        for j in range(x.size):
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            gp = self.fold_value(self.fold_matrix(self.periodicity(xp)[1], phase), b, c)
            gm = self.fold_value(self.fold_matrix(self.periodicity(xm)[1], phase), b, c)
            out[j] = (gp - gm) / (2 * h)
        return out

    def phase_row(self, x):
        y0, _, load, w = self.unpack(x)
        f = self.plane.system(w, load).rhs(0.0, y0) / self.sh.scale
        row = np.zeros(x.size)
        row[: self.n] = f / np.linalg.norm(f)
        return row

    def solve(self, x_pred, row, target, x_prev, b, c, max_iter: int = 14):
        """Newton (chord on the fold row) from ``x_pred``; None where it fails."""
        phase = self.phase_row(x_prev)

        def gradient(x):
            return self.fold_gradient(x, phase, b, c)

        def fun(x, grad_g):
            g, jac, fl, _ = self.periodicity(x)
            fval = self.fold_value(self.fold_matrix(jac, phase), b, c)
            res = np.concatenate([g, [phase @ (x - x_prev), fval, row @ x - target]])
            return res, np.vstack([jac, phase, grad_g, row]), (jac, fl)

        try:
            for _ in range(3):  # mesh refinements
                sol = chord_newton(fun, x_pred, gradient(x_pred), gradient, max_iter, 1e-10)
                if sol is None:
                    return None
                x, (jac, fl), grad_g = sol
                if not too_coarse(self.sh.tau, fl, MESH_SLACK * self.sh.rtol):
                    break
                self.sh.tau = adapt_mesh(self.sh.tau, fl, self.sh.rtol)
                x_pred = x
            if needs_adapting(self.sh.tau, fl, self.sh.rtol):
                self.sh.tau = adapt_mesh(self.sh.tau, fl, self.sh.rtol)
        except (SolverError, ParameterError, np.linalg.LinAlgError):
            return None
        tangent = null_tangent(np.vstack([jac, phase, grad_g]), None)
        b_new, c_new = self.bordering(self.fold_matrix(jac, self.phase_row(x)))
        return x, tangent, (self.unpack(x)[1], b_new, c_new)


def fold_curve(plane: _Plane, w0: float, speed_hi: float, load_range, max_dw: float,
               settings: ContinuationSettings, max_points: int = 400, stations=()):  # fmt: skip
    """The I/II curve from the fold of the branch at speed ``w0`` to ``speed_hi``, through
    the speeds ``stations``.

    Returns speeds [rad/s], loads and periods [s] along the curve (None where the
    one-parameter branch at ``w0`` has no fold).
    """
    lo, hi = load_range
    fam = plane.family(w0)
    p_h = hopf_parameter(fam, lo, hi, scan=96)
    if p_h is None:
        return None
    points, _, events, sh = continue_orbits(fam, lo, min(hi, 2.0 * p_h), settings)
    if not events["fold"]:
        return None
    ev = events["fold"][0]
    near = min(points, key=lambda q: abs(q.arclength - ev["arclength"]))
    fs = _FoldSystem(plane, sh, w0)
    x0 = np.append(near.x, 1.0)
    _, jac, _, _ = fs.periodicity(x0)
    b, c = fs.bordering(fs.fold_matrix(jac, fs.phase_row(x0)))
    row = np.zeros(x0.size)
    row[-1] = 1.0
    first = fs.solve(x0, row, 1.0, x0, b, c)
    if first is None:
        raise SolverError("continuation", f"the fold at speed {w0:g} rad/s did not converge")
    x, t, data = first
    if t[-1] < 0:
        t = -t
    bc = {"b": data[1], "c": data[2]}

    def solve(x_pred, row, target, x_prev):
        sol = fs.solve(x_pred, row, target, x_prev, bc["b"], bc["c"])
        if sol is None:
            return None
        bc["b"], bc["c"] = sol[2][1], sol[2][2]
        return sol

    pts = _arclength_curve(
        (x, t, data), t, solve, x.size - 1, 1.0 - 1e-12, speed_hi / w0, max_dw / w0, max_points,
        [v / w0 for v in stations], (x.size - 2, lo / sh.p_ref, hi / sh.p_ref),
    )  # fmt: skip
    speed = np.array([fs.unpack(xx)[3] for xx, _ in pts])
    load = np.array([fs.unpack(xx)[2] for xx, _ in pts])
    period = np.array([d[0] for _, d in pts])
    return speed, load, period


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
    stations=(),
) -> BoundaryCurve:
    """The ``I/II`` or ``II/III`` boundary over the speeds ``[speed_lo, speed_hi]``.

    Parameters
    ----------
    model : BrakeModel
        Its load kind (pressure or normal force) is the curve's. A smooth friction law
        (bristle, Dahl, ...): the fold of the periodic orbits born at the Hopf point. A
        set-valued law (Coulomb, Stribeck): the end of the stick-slip branch
        (:mod:`.switch_boundary`); the II/III curve of a law whose kinetic coefficient
        is constant is none (steady sliding never loses stability), returned as NaN with
        a note.
    boundary : {"I/II", "II/III"}
    speed_lo, speed_hi : float
        [rad/s], ``0 < speed_lo < speed_hi``.
    points : int
        Each step is sized to advance the speed by ``(speed_hi - speed_lo) /
        (points - 1)`` along the tangent (shorter where the curve bends): about that
        many points.
    pressure, normal_force : float, optional
        Not used (the load is the curve's unknown); accepted so that a held value is
        refused with a clear message.
    load_range : (float, float), optional
        Where the Hopf point is searched at the first speed (default 0.01-200 bar or
        1-1e5 N); the curve ends where it leaves this range.
    stations : sequence of float, optional
        Speeds [rad/s] the curve passes exactly (a map's), besides its own steps.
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
    lo, hi = load_range or _load_range(model, kind)
    plane = _Plane(model, kind)
    max_dw = (speed_hi - speed_lo) / (points - 1)
    if model.friction.set_valued:
        curve = _set_valued_curve(plane, boundary, speed_lo, speed_hi, points, (lo, hi), settings,
                                  stations)  # fmt: skip
        if progress is not None:
            progress(curve.speed.size, curve.speed.size)
        return curve
    first = plane.family(speed_lo)
    try:
        p_h = hopf_parameter(first, lo, hi, scan=96)
    except (ParameterError, SolverError):
        p_h = None
    none = ParameterError(
        "--boundary",
        f"no {boundary} boundary found at speed {speed_lo:g} rad/s in {kind} {lo:g}..{hi:g}",
    )
    if p_h is None:
        raise none
    try:
        if boundary == "II/III":
            speed, load, period = hopf_curve(plane, speed_lo, p_h, speed_hi, max_dw,
                                             stations=stations)  # fmt: skip
            hopf = load.copy()
        else:
            curve = fold_curve(plane, speed_lo, speed_hi, (lo, hi), max_dw, settings,
                               stations=stations)  # fmt: skip
            if curve is None:
                raise none
            speed, load, period = curve
            hopf = _hopf_loads(plane, speed, p_h, (lo, hi))
    except SolverError as exc:
        raise ParameterError("--boundary", f"the {boundary} curve failed: {exc}") from None
    if progress is not None:
        progress(speed.size, speed.size)
    return BoundaryCurve(boundary, speed, load, kind, hopf, period, model.name)


def _set_valued_curve(plane: _Plane, boundary: str, speed_lo: float, speed_hi: float,
                      points: int, load_range, settings: ContinuationSettings,
                      stations=()):  # fmt: skip
    """The boundary curve of a set-valued law (Coulomb, Stribeck; the switch method)."""
    model, kind = plane.model, plane.kind
    lo, hi = load_range
    max_dw = (speed_hi - speed_lo) / (points - 1)
    falling = bool(getattr(model.friction, "velocity_dependent", False))
    nan = np.full(points, np.nan)
    where = f"at speed {speed_lo:g} rad/s in {kind} {lo:g}..{hi:g}"
    p_h = None
    if falling:
        try:
            p_h = hopf_parameter(plane.family(speed_lo), lo, hi, scan=96)
        except (ParameterError, SolverError):
            p_h = None
    if boundary == "II/III":
        if not falling:
            return BoundaryCurve(
                boundary, np.linspace(speed_lo, speed_hi, points), nan, kind, nan.copy(),
                nan.copy(), model.name,
                note=f"no II/III boundary: {model.friction.name} friction with a constant "
                "kinetic coefficient never destabilises steady sliding",
            )  # fmt: skip
        if p_h is None:
            raise ParameterError("--boundary", f"no II/III boundary found {where}")
        try:
            speed, load, period = hopf_curve(plane, speed_lo, p_h, speed_hi, max_dw,
                                             load_range=(lo, hi), stations=stations)  # fmt: skip
        except SolverError as exc:
            raise ParameterError("--boundary", f"the II/III curve failed: {exc}") from None
        return BoundaryCurve(boundary, speed, load, kind, load.copy(), period, model.name)
    try:
        curve = stick_slip_end_curve(model, kind, speed_lo, speed_hi, (lo, hi), max_dw,
                                     settings, _arclength_curve, stations=stations)  # fmt: skip
    except SolverError as exc:
        raise ParameterError("--boundary", f"the I/II curve failed: {exc}") from None
    if curve is None:
        raise ParameterError(
            "--boundary", f"no I/II boundary found {where}: the stick-slip branch does not end"
        )
    speed, load, period, end, stopped = curve
    what = {
        "fold": "the fold (grazing) that ends the stick-slip branch: where stable stick-slip "
        "ceases to exist",
        "stick_vanishes": "where the stick time of the stick-slip cycle vanishes",
    }[end]
    note = f"I/II of a set-valued law: {what}"
    if stopped and speed[-1] < speed_hi * (1 - 1e-9):
        note += f"; the curve ends at {speed[-1]:.6g} rad/s, where its orbit turns inadmissible"
    hopf = _hopf_loads(plane, speed, p_h, (lo, hi)) if p_h is not None else np.full_like(
        speed, np.nan
    )  # fmt: skip
    return BoundaryCurve(boundary, speed, load, kind, hopf, period, model.name, note=note)


def _hopf_loads(plane: _Plane, speeds, p_h: float, load_range) -> np.ndarray:
    """The II/III load at each speed (eigenvalue root near the previous one)."""
    lo, hi = load_range
    out = np.full(speeds.size, np.nan)
    prev = p_h
    for i, w in enumerate(speeds):
        fam = plane.family(float(w))
        try:
            got = hopf_parameter(fam, max(lo, 0.7 * prev), min(hi, 1.4 * prev), scan=12)
            if got is None:
                got = hopf_parameter(fam, lo, hi, scan=96)
        except (ParameterError, SolverError):
            got = None
        if got is not None:
            out[i] = prev = got
    return out


def continuation_boundaries(model: BrakeModel, ds: xr.Dataset, **kw) -> xr.Dataset:
    """A map Dataset with its ``boundary_12``/``boundary_23`` from continuation.

    The grid's own boundaries are kept as ``boundary_12_grid`` and ``boundary_23_grid``.
    Each curve starts at the lowest of the map's speeds where its boundary lies in the
    map's load range (NaN below it), passes every map speed exactly and ends at the
    highest; a curve that can start at none of them is NaN, with the reason. The
    attribute ``boundaries_note`` holds what the curves say about themselves (a
    set-valued law's I/II end, why there is no II/III boundary, why a curve is missing).
    """
    speeds = np.asarray(ds["speed"].values, dtype=float)
    if speeds.size < 2:
        raise ParameterError("--boundaries", "continuation boundaries need at least two speeds")
    load = "pressure" if "pressure" in ds.dims else "normal_force"
    loads = np.asarray(ds[load].values, dtype=float)
    span = (max(float(loads.min()), 1e-3), float(loads.max()) * 10.0)
    out = ds.copy()
    notes = []
    for name, which in (("boundary_23", "II/III"), ("boundary_12", "I/II")):
        curve = first_error = None
        for k in range(speeds.size - 1):
            try:
                curve = boundary_curve(
                    model, which, float(speeds[k]), float(speeds[-1]),
                    points=speeds.size - k, load_range=span, stations=speeds[k + 1 : -1], **kw,
                )  # fmt: skip
                break
            except ParameterError as exc:
                first_error = first_error or exc
        out[f"{name}_grid"] = ds[name].copy()
        if curve is None:
            notes.append(f"no {which} curve: {first_error.what}")
            out[name] = ("speed", np.full(speeds.size, np.nan), ds[name].attrs)
            continue
        if curve.note:
            notes.append(curve.note)
        out[name] = ("speed", _load_at(curve, speeds), ds[name].attrs)
    out.attrs["boundaries"] = "continuation"
    out.attrs["boundaries_note"] = "; ".join(notes)
    return out


def _load_at(curve: BoundaryCurve, speeds: np.ndarray) -> np.ndarray:
    """The curve's load at each of ``speeds``: on the first segment (in arclength) that
    spans the speed, where the curve turns back in speed; NaN outside its speeds."""
    out = np.full(speeds.size, np.nan)
    w, load = curve.speed, curve.load
    for i, x in enumerate(speeds):
        for k in range(w.size - 1):
            a, b = w[k], w[k + 1]
            if min(a, b) - 1e-12 * abs(x) <= x <= max(a, b) + 1e-12 * abs(x):
                frac = 0.0 if a == b else float(np.clip((x - a) / (b - a), 0.0, 1.0))
                out[i] = load[k] + frac * (load[k + 1] - load[k])
                break
    return out
