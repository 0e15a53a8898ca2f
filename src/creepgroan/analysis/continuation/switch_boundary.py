"""The I/II boundary of a set-valued law over speed x load: the end of the stick-slip branch.

With Coulomb or Stribeck friction (the switch method) the stick-slip cycle of a given
speed disappears, as the load falls, where its branch of shooting solutions
(:mod:`.switch_family`) ends. The end is one of

* a **fold** of the shooting equations ``g(u; L, w) = 0`` in ``u = (x_0, t_1, t_2)``
  (break-away state, slip and stick durations). With Coulomb friction it is the
  *grazing* of the slip phase with the stick surface: where the slip after break-away
  only just returns to ``v = 0``, ``F_stick(x_1) = mu_d N``, so the slip and the stick
  rates agree at ``x_1`` and ``du = (0, 1, -1)`` (a little more slip, as much less
  stick) is a null vector of ``g_u``. The root ``t_1`` of ``v(x_1) = 0`` is double
  there and the branch turns back into orbits whose slip crosses ``v = 0`` (no motion);
* the **vanishing stick time** ``t_2 = 0`` (a Stribeck branch: the cycle only touches
  ``v = 0``, beyond it the orbit slips throughout).

Either end is continued as a curve in the plane of the speed ``w`` and the load ``L``
by pseudo-arclength continuation of an extended system in the scaled unknowns
``X = (x_0 / s, t_1 / T_0, t_2 / T_0, L / L_0, w / w_0)``: the ``n + 2`` shooting
equations plus the end condition,

* fold: ``G(X) = 0`` from the bordered system ``[g_u b; c^T 0] [v; G] = [0; 1]``
  (``b``, ``c`` the left and right singular vectors of ``g_u`` at the previous point;
  Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000,
  ch. 3), ``g_u`` the exact Jacobian of the phase flows (matrix exponentials, or the
  Radau flow's sensitivities), the gradient of ``G`` a central difference quotient;
* stick vanishes: ``t_2 = 0``.

The loads' and the speed's columns of the Jacobian are central difference quotients of
the shooting residual. The curve starts at the end of the one-parameter branch along the
load at the lowest speed, corrected onto the extended system there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from creepgroan.analysis.continuation.driver import (
    ContinuationSettings,
    chord_newton,
    null_tangent,
)
from creepgroan.analysis.continuation.family import Family
from creepgroan.analysis.continuation.switch_family import branch_end_toward_low_load
from creepgroan.analysis.continuation.switch_orbit import SwitchSystem
from creepgroan.errors import ParameterError, SolverError
from creepgroan.models import BrakeModel

#: The ends of a stick-slip branch the I/II curve may follow.
ENDS = ("fold", "stick_vanishes")


@dataclass
class SwitchPlane:
    """The set-valued systems over (speed, load) and their scaled shooting equations."""

    model: BrakeModel
    kind: str
    scale: np.ndarray
    time_ref: float
    load_ref: float
    speed_ref: float
    rtol: float = 1e-10
    tau: np.ndarray | None = None
    _systems: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.mechanics = self.model.structure.mechanics()

    @property
    def n(self) -> int:
        return self.scale.size

    def force(self, load: float) -> float:
        if self.kind == "pressure":
            return float(self.model.pressure_to_force(load))
        return float(load)

    def system(self, w: float, load: float) -> SwitchSystem:
        key = (float(w), float(load))
        sysm = self._systems.get(key)
        if sysm is None:
            force = self.force(load)
            if not (math.isfinite(w) and w > 0 and math.isfinite(force) and force > 0):
                raise ParameterError(
                    "--boundary", f"the curve left the admissible range ({w} rad/s, {force} N)"
                )
            if len(self._systems) > 64:
                self._systems.clear()
            sysm = SwitchSystem(self.mechanics, self.model.friction, float(w), force, self.rtol)
            self._systems[key] = sysm
        if sysm.nonlinear and self.tau is not None:
            sysm.tau = self.tau
        return sysm

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, float, float]:
        n = self.n
        u = np.concatenate([x[:n] * self.scale, x[n : n + 2] * self.time_ref])
        return u, float(x[n + 2] * self.load_ref), float(x[n + 3] * self.speed_ref)

    def pack(self, u: np.ndarray, load: float, w: float) -> np.ndarray:
        n = self.n
        return np.concatenate([u[:n] / self.scale, u[n : n + 2] / self.time_ref,
                               [load / self.load_ref, w / self.speed_ref]])  # fmt: skip

    def _rows(self, sysm: SwitchSystem) -> np.ndarray:
        c = np.abs(sysm.phases.velocity_output) @ self.scale
        return np.concatenate([[sysm.break_force, c], self.scale])

    def state_jacobian(self, x: np.ndarray):
        """Scaled residual (n + 2) and its Jacobian in the scaled ``u`` (n + 2, n + 2)."""
        u, load, w = self.unpack(x)
        sysm = self.system(w, load)
        g, ju, _ = sysm.residual(u)
        rows = self._rows(sysm)
        cols = np.concatenate([self.scale, [self.time_ref, self.time_ref]])
        return g / rows, ju * cols[None, :] / rows[:, None], rows, sysm

    def equations(self, x: np.ndarray):
        """Scaled residual (n + 2) and its Jacobian in ``X`` (n + 2, n + 4)."""
        g, a, rows, _ = self.state_jacobian(x)
        u, load, w = self.unpack(x)
        cols = []
        for value, ref, which in ((load, self.load_ref, 0), (w, self.speed_ref, 1)):
            h = 1e-6 * max(abs(value), 1e-12)
            plus = (w, load + h) if which == 0 else (w + h, load)
            minus = (w, load - h) if which == 0 else (w - h, load)
            gp = self.system(*plus).residual(u, jacobian=False)[0]
            gm = self.system(*minus).residual(u, jacobian=False)[0]
            cols.append((gp - gm) / (2 * h) / rows * ref)
        return g, np.hstack([a, np.array(cols).T])

    def adapt(self, x: np.ndarray) -> bool:
        """Refine the slip mesh of a Stribeck law at ``x`` (True if it changed)."""
        u, load, w = self.unpack(x)
        sysm = self.system(w, load)
        if not sysm.adapt(u):
            return False
        self.tau = sysm.tau
        return True

    def admissible(self, x: np.ndarray, stick_may_vanish: bool = False) -> bool:
        u, load, w = self.unpack(x)
        return self.system(w, load).admissible(u, stick_may_vanish)


def bordering(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left and right singular vectors of the smallest singular value of ``a``."""
    u, _, vt = np.linalg.svd(a)
    return u[:, -1], vt[-1]


def fold_value(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """``G`` of the bordered system ``[a b; c^T 0] [v; G] = [0; 1]`` (0 where ``a`` is singular)."""
    m = a.shape[0]
    big = np.zeros((m + 1, m + 1))
    big[:m, :m] = a
    big[:m, m] = b
    big[m, :m] = c
    rhs = np.zeros(m + 1)
    rhs[m] = 1.0
    return float(np.linalg.solve(big, rhs)[m])


class EndCondition:
    """The extra equation of the extended system: a fold of the branch or ``t_2 = 0``."""

    def __init__(self, plane: SwitchPlane, kind: str, x: np.ndarray):
        if kind not in ENDS:
            raise ParameterError("end", f"must be one of {', '.join(ENDS)}, got {kind!r}")
        self.plane, self.kind = plane, kind
        self.b, self.c = bordering(plane.state_jacobian(x)[1])

    def value(self, x: np.ndarray, a: np.ndarray) -> float:
        if self.kind == "stick_vanishes":
            return float(x[self.plane.n + 1])
        return fold_value(a, self.b, self.c)

    def gradient(self, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
        out = np.zeros(x.size)
        if self.kind == "stick_vanishes":
            out[self.plane.n + 1] = 1.0
            return out
        for j in range(x.size):
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            gp = fold_value(self.plane.state_jacobian(xp)[1], self.b, self.c)
            gm = fold_value(self.plane.state_jacobian(xm)[1], self.b, self.c)
            out[j] = (gp - gm) / (2 * h)
        return out

    def project(self, x: np.ndarray) -> np.ndarray:
        """``x`` on the condition where it is linear (``t_2 = 0`` exactly, not -1e-17)."""
        if self.kind == "stick_vanishes":
            x = x.copy()
            x[self.plane.n + 1] = 0.0
        return x

    def admissible(self, x: np.ndarray) -> bool:
        return self.plane.admissible(x, stick_may_vanish=self.kind == "stick_vanishes")

    def accept(self, x: np.ndarray) -> None:
        """New bordering vectors at an accepted point."""
        if self.kind == "fold":
            self.b, self.c = bordering(self.plane.state_jacobian(x)[1])


def correct(plane: SwitchPlane, cond: EndCondition, x_pred, row, target, max_iter: int = 16):
    """Newton (a chord iteration in the end condition's row) on the extended system plus
    ``row . X = target``; returns ``(X, tangent)`` or None."""
    n = plane.n

    def fun(x, grad):
        g, jac = plane.equations(x)
        res = np.concatenate([g, [cond.value(x, jac[:, : n + 2]), row @ x - target]])
        return res, np.vstack([jac, grad, row]), None

    try:
        for _ in range(4):  # mesh refinements of a Stribeck slip
            sol = chord_newton(fun, cond.project(x_pred), cond.gradient(x_pred), cond.gradient,
                               max_iter, 1e-11, cond.project)  # fmt: skip
            if sol is None:
                return None
            x = sol[0]
            if not plane.adapt(x):
                break
            x_pred = x
        _, jac = plane.equations(x)
        grad = cond.gradient(x)
    except (SolverError, ParameterError, np.linalg.LinAlgError):
        return None
    return x, null_tangent(np.vstack([jac, grad]), None)


def start_point(model: BrakeModel, kind: str, w0: float, load_range, settings):
    """The end of the stick-slip branch along the load at speed ``w0`` on the extended
    system: ``(plane, condition, X)``, or None where the branch does not end in range."""
    lo, hi = load_range
    fam = Family.of(model, kind, speed=w0, set_valued=True)
    end = branch_end_toward_low_load(fam, lo, hi, settings)
    if end is None:
        return None
    sh, guesses, end_kind = end
    u, load = sh.unpack(guesses[0])
    plane = SwitchPlane(model, kind, sh.scale.copy(), sh.time_ref, sh.p_ref, w0, sh.rtol,
                        None if sh.tau is None else sh.tau.copy())  # fmt: skip
    row = np.zeros(plane.n + 4)
    row[-1] = 1.0
    for guess in guesses:
        u, load = sh.unpack(guess)
        x = plane.pack(u, load, w0)
        cond = EndCondition(plane, end_kind, x)
        sol = correct(plane, cond, x, row, 1.0)
        if sol is not None and cond.admissible(sol[0]):
            cond.accept(sol[0])
            return plane, cond, sol[0], sol[1]
    raise SolverError(
        "continuation", f"the end of the stick-slip branch at speed {w0:g} rad/s did not converge"
    )


def stick_slip_end_curve(model: BrakeModel, kind: str, w0: float, speed_hi: float, load_range,
                         max_dw: float, settings: ContinuationSettings, arclength_curve,
                         max_points: int = 400, stations=()):  # fmt: skip
    """The I/II curve of a set-valued law from speed ``w0`` to ``speed_hi`` [rad/s].

    ``arclength_curve`` is the curve driver of :mod:`.twoparam`; the curve passes the
    speeds ``stations`` [rad/s] exactly. Returns speeds
    [rad/s], loads, periods [s], the end's kind and whether the curve ended early
    (its orbit turned inadmissible: the end changes its nature there); None where the
    branch at ``w0`` does not end inside ``load_range``.
    """
    lo, hi = load_range
    first = start_point(model, kind, w0, load_range, settings)
    if first is None:
        return None
    plane, cond, x, t = first
    n = plane.n
    if t[-1] < 0:
        t = -t
    state = {"stopped": False}

    def solve(x_pred, row, target, x_prev):
        sol = correct(plane, cond, x_pred, row, target)
        if sol is None:
            return None
        if not cond.admissible(sol[0]):
            state["stopped"] = True
            return None
        cond.accept(sol[0])
        return sol[0], sol[1], None

    pts = arclength_curve((x, t, None), t, solve, n + 3, 1.0 - 1e-12, speed_hi / w0,
                          max_dw / w0, max_points, [v / w0 for v in stations],
                          (n + 2, lo / plane.load_ref, hi / plane.load_ref))  # fmt: skip
    speed = np.array([plane.unpack(xx)[2] for xx, _ in pts])
    load = np.array([plane.unpack(xx)[1] for xx, _ in pts])
    period = np.array([float(np.sum(plane.unpack(xx)[0][n : n + 2])) for xx, _ in pts])
    return speed, load, period, cond.kind, state["stopped"]
