"""Periodic stick-slip orbits of set-valued friction laws: shooting through events.

A stick-slip cycle of a linear structure under Coulomb or Stribeck friction (the switch
method of thesis 3.1.2) at constant speed and load is one slip phase and one stick phase:

    break-away (F_stick = mu_s N, v = 0)  --slip, t_1-->  v = 0  --stick, t_2-->  break-away

The unknowns are the state ``x_0`` at break-away and the two durations ``(t_1, t_2)``;
the equations are the break-away condition ``f_x . x_0 = mu_s N`` (which fixes the phase:
the Poincare section is the stick -> slip transition), the end of the slip ``v(x_1) = 0``
and the periodicity ``x_2 = x_0``: ``n + 2`` equations in ``n + 2`` unknowns. The slip
phase is propagated in closed form for Coulomb friction (a matrix exponential, exact) and
by the compiled Radau IIA flow of :mod:`creepgroan.solvers.orbits` on a mesh fixed in
``t / t_1`` for a Stribeck branch; the stick phase is always linear and exact.

The monodromy matrix of the orbit (started just after break-away) is the product of the
phase Jacobians and the **saltation matrices** of the two transitions,

    Phi = S_ba Phi_stick S_ss Phi_slip,   S = I + (f_+ - f_-) n^T / (n^T f_-),

with ``n = c`` (the surface ``v = 0``) at slip -> stick and ``n = f_x`` (the surface
``F_stick = mu_s N``) at stick -> slip, ``f_-``/``f_+`` the rates before and after.
``c^T S_ss = 0``: the stick phase forgets the sliding velocity, so one Floquet multiplier
is exactly 0; the flow direction gives the trivial multiplier 1. The other ``n - 2``
decide stability (none for the one-dof model, whose cycle is superstable: the break-away
state is fixed by ``v = 0`` and ``F_stick = mu_s N``).

A Stribeck slip phase ends at ``v = 0``, where ``mu(|v|) sgn(v)`` is not smooth. The
Radau flow is therefore run on a system whose sliding speed is shifted by one Stribeck
velocity ``v_s`` and whose static coefficient is rescaled by ``e`` (``exponent = 1``
only): ``mu_d + (mu_s - mu_d) e^{-v/v_s} = mu_d + e (mu_s - mu_d) e^{-(v + v_s)/v_s}``,
the same law for ``v > 0`` and its analytic continuation below, so the Newton iterates
may overshoot ``v = 0`` without meeting the kink.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan.analysis.continuation.orbit import (
    FloquetStability,
    adapt_mesh,
    dense_states,
    flow,
    needs_adapting,
)
from creepgroan.errors import ParameterError, SolverError
from creepgroan.friction import FrictionLaw, Stribeck
from creepgroan.models import LinearMechanics, Schedule
from creepgroan.solvers.smooth import CompiledSystem
from creepgroan.solvers.switch_orbits import (
    PhaseMatrices,
    phase_matrices,
    propagator,
    propagators,
)

#: Samples per phase for the orbit's measures and the admissibility check.
SAMPLES = 96


@dataclass
class SwitchSystem:
    """One brake system with a set-valued law at constant speed and normal force."""

    mechanics: LinearMechanics
    law: FrictionLaw
    speed: float
    normal_force: float
    rtol: float = 1e-9

    def __post_init__(self) -> None:
        self.phases: PhaseMatrices = phase_matrices(self.mechanics, self.speed)
        self.n = self.phases.n
        law = self.law
        self.mu_k0 = float(law.kinetic_coefficient(0.0))
        self.mu_hold = max(float(law.mu_static), self.mu_k0)
        self.break_force = self.mu_hold * self.normal_force
        self.nonlinear = bool(getattr(law, "velocity_dependent", False))
        self.tau = None
        if self.nonlinear:
            if float(law.stribeck_exponent) != 1.0:
                raise ParameterError(
                    "continuation",
                    "stick-slip orbits of a Stribeck law need stribeck_exponent = 1 "
                    f"(got {law.stribeck_exponent:g}): the slip phase is continued "
                    "analytically through v = 0",
                )
            vs = float(law.stribeck_velocity)
            shifted = Stribeck(
                law.mu_dynamic + math.e * (law.mu_static - law.mu_dynamic),
                law.mu_dynamic, vs, 1.0,
            )  # fmt: skip
            self.smooth = CompiledSystem.from_parts(
                self.mechanics, shifted,
                Schedule.constant(self.speed + vs / float(self.mechanics.radius)),
                Schedule.constant(self.normal_force),
            )  # fmt: skip
            self.scale = self.smooth.typical_scales()[: self.n].copy()
            m = self.mechanics.n_positions
            vel = 2.0 * float(self.mechanics.radius) * self.speed + vs
            self.scale[m:] = np.minimum(self.scale[m:], max(vel, 1e-12))
            self.tau = np.linspace(0.0, 1.0, 41)
        else:
            self.slip_matrix = self.phases.slip_augmented(self.mu_k0 * self.normal_force)

    # ---- the phases ------------------------------------------------------------------------

    def slip(self, x0: np.ndarray, t1: float, sensitivities: bool = True):
        """``(x_1, Phi_slip, dx_1/dt_1)`` after ``t_1`` [s] of slip from ``x_0``."""
        n = self.n
        if not self.nonlinear:
            e = propagator(self.slip_matrix, t1)
            x1 = e[:n, :n] @ x0 + e[:n, n]
            return x1, e[:n, :n], self.slip_rate(x1)
        fl = flow(self.smooth, x0, t1, self.tau, self.scale, sensitivities)
        self._last_flow = fl
        if sensitivities:
            return fl.end, fl.sensitivity[:, :n], fl.sensitivity[:, n]
        return fl.end, None, None

    def stick(self, x1: np.ndarray, t2: float):
        """``(x_2, Phi_stick, dx_2/dt_2)`` after ``t_2`` [s] of stick from ``x_1``."""
        e = propagator(self.phases.stick_matrix, t2)
        x2 = e @ x1
        return x2, e, self.phases.stick_rate(x2)

    def slip_rate(self, x: np.ndarray) -> np.ndarray:
        v = float(self.phases.velocity(x))
        mu = float(self.law.kinetic_coefficient(max(v, 0.0)))
        return self.phases.slip_rate(x, mu * self.normal_force)

    # ---- the shooting equations ------------------------------------------------------------

    def residual(self, u: np.ndarray, jacobian: bool = True):
        """Equations and their Jacobian in the unknowns ``u = (x_0, t_1, t_2)``.

        ``jacobian=False``: the equations only (``jac`` is None), without the variational
        equations of a Stribeck slip.
        """
        n, ph = self.n, self.phases
        x0, t1, t2 = u[:n], float(u[n]), float(u[n + 1])
        if not (t1 > 0 and t2 >= 0 and math.isfinite(t1) and math.isfinite(t2)):
            raise SolverError("orbit", f"phase durations must stay positive, got {t1}, {t2}")
        x1, phi1, f1 = self.slip(x0, t1, jacobian or not self.nonlinear)
        x2, phi2, f2 = self.stick(x1, t2)
        g = np.concatenate([[ph.stick_force(x0) - self.break_force, ph.velocity(x1)], x2 - x0])
        if not jacobian:
            return g, None, (x1, phi1, phi2)
        jac = np.zeros((n + 2, n + 2))
        jac[0, :n] = ph.stick_force_row
        jac[1, :n] = ph.velocity_output @ phi1
        jac[1, n] = ph.velocity_output @ f1
        jac[2:, :n] = phi2 @ phi1 - np.eye(n)
        jac[2:, n] = phi2 @ f1
        jac[2:, n + 1] = f2
        return g, jac, (x1, phi1, phi2)

    def adapt(self, u: np.ndarray) -> bool:
        """Refine the slip mesh of a Stribeck law (True if it changed)."""
        if not self.nonlinear:
            return False
        n = self.n
        fl = flow(self.smooth, u[:n], float(u[n]), self.tau, self.scale, False)
        if not needs_adapting(self.tau, fl, self.rtol):
            return False
        self.tau = adapt_mesh(self.tau, fl, self.rtol)
        return True

    # ---- the orbit -------------------------------------------------------------------------

    def monodromy(self, u: np.ndarray) -> np.ndarray:
        """``S_ba Phi_stick S_ss Phi_slip`` from just after break-away (module docstring)."""
        n, ph = self.n, self.phases
        x0 = u[:n]
        _, _, (x1, phi1, phi2) = self.residual(u)
        eye = np.eye(n)
        f_sl1, f_st1 = self.slip_rate(x1), ph.stick_rate(x1)
        s_ss = eye + np.outer(f_st1 - f_sl1, ph.velocity_output) / (ph.velocity_output @ f_sl1)
        f_sl0, f_st0 = self.slip_rate(x0), ph.stick_rate(x0)
        s_ba = eye + np.outer(f_sl0 - f_st0, ph.stick_force_row) / (ph.stick_force_row @ f_st0)
        return s_ba @ phi2 @ s_ss @ phi1

    def samples(self, u: np.ndarray, count: int = SAMPLES):
        """States along slip (``count`` samples, ends included) and along stick."""
        key = (u.tobytes(), count, None if self.tau is None else self.tau.tobytes())
        cached = getattr(self, "_samples", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        out = self._sample(u, count)
        self._samples = (key, out)
        return out

    def _sample(self, u: np.ndarray, count: int):
        n = self.n
        x0, t1, t2 = u[:n], float(u[n]), float(u[n + 1])
        if self.nonlinear:
            fl = flow(self.smooth, x0, t1, self.tau, self.scale, False)
            _, slip = dense_states(fl, self.tau)
        else:
            z0 = np.append(x0, 1.0)
            table = propagators(self.slip_matrix, t1 / (count - 1), 0, count)
            slip = (table @ z0)[:, :n]
        x1 = slip[-1]
        stick = propagators(self.phases.stick_matrix, t2 / (count - 1), 0, count) @ x1
        return slip, stick

    def admissible(self, u: np.ndarray, stick_may_vanish: bool = False) -> bool:
        """Slip with ``v > 0`` inside, reaching ``v = 0`` from above (``dv/dt <= 0``; past
        a grazing fold the root is the second one, where ``v`` comes back from below), stick
        within the bound ``|F_stick| <= mu_s N``; ``stick_may_vanish``: a stick time of 0
        is admitted (the cycle only touches ``v = 0``)."""
        return not self.violation(u, stick_may_vanish)

    def violation(self, u: np.ndarray, stick_may_vanish: bool = False) -> str:
        """Why ``u`` is not a motion of this orbit type ("" where it is, see ``admissible``)."""
        n = self.n
        if not (u[n] > 0 and (u[n + 1] > 0 or (stick_may_vanish and u[n + 1] == 0))):
            return "a phase duration is not positive"
        slip, stick = self.samples(u)
        vel_scale = max(self.phases.velocity_offset, 1e-300)
        v = self.phases.velocity(slip[1:-1])
        force = self.phases.stick_force(stick)
        rate = float(self.phases.velocity_output @ self.slip_rate(slip[-1]))
        t1 = float(u[n])
        if not np.all(v > -1e-7 * vel_scale):
            return "the slip phase crosses v = 0 before its end (a second stick per period)"
        if not np.all(np.abs(force) <= self.break_force * (1.0 + 1e-7) + 1e-12):
            return "the stick force exceeds mu_s N inside the stick phase (an early break-away)"
        if not rate <= 1e-9 * vel_scale / t1:
            return "the slip phase ends with v rising through 0 (past a grazing)"
        return ""


@dataclass(frozen=True)
class StickSlipOrbit(FloquetStability):
    """A periodic stick-slip orbit of one system (the fields of :class:`.Orbit` it shares).

    Attributes
    ----------
    parameter : float
    period : float
        ``t_1 + t_2`` [s].
    slip_time, stick_time : float
        Durations of the phases [s].
    state : ndarray (n,)
        The state at break-away.
    monodromy : ndarray (n, n)
    multipliers : ndarray (complex)
        By decreasing modulus (one of them is 0, one is 1).
    trivial : complex
        The multiplier nearest to 1.
    amplitude : float
        Peak-to-peak torsion angle [rad].
    min_speed : float
        Least sliding velocity over the orbit [m/s] (0: it sticks).
    """

    parameter: float
    period: float
    slip_time: float
    stick_time: float
    state: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    trivial: complex
    amplitude: float
    min_speed: float


def make_orbit(system: SwitchSystem, u: np.ndarray, p: float) -> StickSlipOrbit:
    n = system.n
    mono = system.monodromy(u)
    if np.all(np.isfinite(mono)):
        mult = np.linalg.eigvals(mono)
    else:  # the slip ends tangentially to v = 0 (grazing): S_ss is unbounded
        mult = np.full(n, np.nan + 0j)
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    trivial = mult[int(np.argmin(np.abs(mult - 1.0)))]
    slip, stick = system.samples(u)
    ys = np.vstack([slip, stick])
    return StickSlipOrbit(
        parameter=float(p), period=float(u[n] + u[n + 1]), slip_time=float(u[n]),
        stick_time=float(u[n + 1]), state=u[:n].copy(), monodromy=mono, multipliers=mult,
        trivial=complex(trivial), amplitude=float(np.ptp(ys[:, 0])),
        min_speed=float(min(system.phases.velocity(ys).min(), 0.0)),
    )  # fmt: skip
