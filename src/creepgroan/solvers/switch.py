"""Event-driven switch method for set-valued friction laws (Coulomb, Stribeck).

The structure is linear (:class:`~creepgroan.models.LinearMechanics`)::

    dx/dt = A x + b_F F_R + b_a dOmega0/dt,      v = r Omega0(t) + c . x

and the friction law is set-valued (thesis Eq. 3.3, with errata 2: the
bound is a force, ``mu_s N``)::

    slip  (v != 0):  F_R = N(t) mu_k(|v|) sgn(v)
    stick (v == 0):  F_R in [-mu_s N(t), mu_s N(t)]

so the motion is piecewise smooth and is integrated phase by phase with an
explicit mode (stick, or slip with a sign ``sigma``) and located switching
events (the "switch method" of thesis 3.1.2).

Slip (Eq. 3.4, 3.14)
    With a constant kinetic coefficient ``mu_d`` (Coulomb) the phase is the
    linear ODE ``dx/dt = A x + sigma mu_d N(t) b_F + b_a dOmega0/dt``. Inside
    one segment of the piecewise-linear schedules ``Omega0(t) = Omega_a +
    Omega_b s`` and ``N(t) = N_a + N_b s`` with ``s = t - t_anchor``, so the
    augmented state ``z = [x, 1, s]`` obeys ``dz/ds = M z`` with a constant
    matrix ``M`` and is propagated *exactly* by ``expm(M ds)``: the closed form
    of Eq. 3.6 / 3.17-3.18, for any structure. With a velocity-dependent branch
    (Stribeck, Eq. 3.23) the phase is nonlinear and is integrated by the
    compiled Radau IIA integrator of :mod:`creepgroan.solvers.smooth`.

Stick (Eq. 3.5, 3.7, 3.15, 3.19)
    The constraint ``v(t) = 0`` for all time gives ``dv/dt = r dOmega0/dt + c .
    dx/dt = 0``, i.e. the friction force needed to stick::

        F_stick = -(c . (A x + b_a dOmega0/dt) + r dOmega0/dt) / (c . b_F)

    and again a linear ODE ``dx/dt = (A + b_F f^T) x + ...`` solved in closed
    form. For the 1-DOF model this is ``dtheta_dot = Omega0``, ``F_stick =
    (k dtheta + d Omega0) / r`` (Eq. 3.7, errata 2); for the 2-DOF model it is
    ``(m + I/r^2) xdd + d_x xdot + k_x x = (k_theta dtheta + d_theta
    dtheta_dot)/r`` with ``F_stick = m xdd + d_x xdot + k_x x`` (errata 4,
    Eq. 3.15-3.16).

Events
    * slip -> stick: ``v`` reaches 0 and ``|F_stick| <= mu_s N`` (Eq. 3.16);
      otherwise the slip goes on with the opposite sign (a reversal);
    * stick -> slip: ``|F_stick|`` exceeds ``mu_s N(t)``; the slip starts in the
      direction of ``F_stick`` (the only consistent direction, because ``dv/dt
      = (c . b_F)(F_R - F_stick)`` with ``c . b_F < 0``).

    Every event is located by :func:`scipy.optimize.brentq` on the closed-form
    solution (to ~1e-15 relative in time): no time step enters the result and
    nothing chatters. Sign changes are bracketed by exact propagator steps of
    1/16 of the shortest period (``2 pi / max |lambda|``) of the phase matrix,
    with a check of the event function's rate at both ends of every step so a
    touch-and-return inside one step is not missed; steps end at the schedule
    knots, where ``M`` changes.

Output is sampled exactly at the requested times: within a phase the samples
of a uniform grid cost one product with a precomputed ``expm(M k/fs)``.

The matrix exponentials are evaluated by small compiled kernels (scaling and
squaring of a degree-16 Taylor series on the balanced matrix, and its
matrix-free form for ``expm(M ds) z``), checked against
:func:`scipy.linalg.expm` in the tests. They replace scipy's ``expm`` in the
hot loops because that one calls threaded LAPACK: on a loaded machine a
single 12x12 call was measured to take up to 8 ms instead of 20 us.

If the kinetic coefficient at the onset of sliding ``mu_k(0+)`` exceeds
``mu_s`` (``mu_s < mu_d``, flagged by the law) no consistent slip starts below
``mu_k(0+) N``; the stick bound used is then ``max(mu_s, mu_k(0+)) N``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import matrix_balance
from scipy.optimize import brentq

from creepgroan.errors import ParameterError, SolverError
from creepgroan.friction import FrictionLaw
from creepgroan.models import LinearMechanics
from creepgroan.models.schedule import Schedule
from creepgroan.solvers.kernels import ensure_compiled

__all__ = ["REVERSAL", "SLIP", "STICK", "SwitchEvent", "SwitchResult", "solve_switch"]

STICK = "stick"  #: slip -> stick
SLIP = "slip"  #: stick -> slip (break-away)
REVERSAL = "reversal"  #: slip -> slip with the opposite sign, without sticking

_STEP_CHUNK = 32  # bracketing steps per block of precomputed propagators
_SAMPLE_CHUNK = 64  # samples per block of precomputed propagators
_EPS = np.finfo(float).eps
_RADAU_STEP_UNDERFLOW = 1  # status of creepgroan.solvers.radau
_SURFACE_TOL = 1e-9  # |v| / velocity scale accepted as "on v = 0" after such an underflow
_MAX_SAME_TIME = 8  # consecutive events at one instant before giving up


@njit(cache=True)
def _expmv(mb: np.ndarray, dt: float, zb: np.ndarray) -> np.ndarray:
    """``expm(mb dt) @ zb`` by substeps of a degree-16 Taylor series (no BLAS/LAPACK).

    ``mb`` is the balanced phase matrix; the substeps keep ``||mb h||_1 <= 1/2``, where
    the truncation error ``0.5**17 / 17!`` is ~1e-20. This evaluates the closed form
    inside one bracketing step (root finding, event states) in a few microseconds,
    immune to BLAS threading on a loaded machine.
    """
    n = zb.shape[0]
    nrm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(mb[i, j])
        nrm = max(nrm, col)
    nrm *= abs(dt)
    ns = max(1, math.ceil(nrm / 0.5))
    h = dt / ns
    cur = zb.copy()
    term = np.empty(n)
    nxt = np.empty(n)
    for _ in range(ns):
        for i in range(n):
            term[i] = cur[i]
        for k in range(1, 17):
            f = h / k
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += mb[i, j] * term[j]
                nxt[i] = acc * f
            for i in range(n):
                term[i] = nxt[i]
                cur[i] += nxt[i]
    return cur


@njit(cache=True)
def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n, m, p = a.shape[0], a.shape[1], b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            aik = a[i, k]
            if aik != 0.0:
                for j in range(p):
                    out[i, j] += aik * b[k, j]
    return out


@njit(cache=True)
def _expm_table(mb: np.ndarray, scale: np.ndarray, dt: float, first: int, count: int):
    """``expm(M dt j)``, ``j = first .. first+count-1``, each by its own scaling and squaring.

    ``M = diag(scale) mb diag(1/scale)`` with ``mb`` balanced; degree-16 Taylor series
    after scaling to ``||mb dt j / 2^s||_1 <= 1/2`` (truncation ~1e-20), then ``s``
    squarings. No propagator is a power of another, so nothing drifts along a table.
    """
    n = mb.shape[0]
    out = np.empty((count, n, n))
    nrm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(mb[i, j])
        nrm = max(nrm, col)
    for c in range(count):
        tau = dt * (first + c)
        sq = 0
        x = nrm * abs(tau)
        while x > 0.5:
            x *= 0.5
            sq += 1
        a = mb * (tau / 2.0**sq)
        e = np.eye(n)
        for k in range(16, 0, -1):
            e = _matmul(a, e) / k
            for i in range(n):
                e[i, i] += 1.0
        for _ in range(sq):
            e = _matmul(e, e)
        for i in range(n):
            for j in range(n):
                out[c, i, j] = scale[i] * e[i, j] / scale[j]
    return out


@njit(cache=True)
def _step_flags(e_a, d_a, e_b, d_b, width, stick, first, flags) -> bool:
    """Classify one bracketing step per event function; True if any needs a look.

    ``flags[r]``: 1 the function crosses zero (``> 0`` in stick, ``>= 0`` in slip),
    2 it stays below zero at both ends but rises at the start and falls at the end
    and its cubic Hermite interpolant (end values and rates, 17 points) comes
    within 5 % of the local scale of zero: it may touch zero inside the step. Over a
    step of 1/16 of the shortest period the interpolation error is ~1e-4 of that
    scale, so no touch is dismissed. ``first``: the phase starts on the surface.
    """
    found = False
    for r in range(e_a.shape[0]):
        ep = -1.0 if first else e_a[r]
        dp = 0.0 if first else d_a[r]
        eb = e_b[r]
        db = d_b[r]
        f = 0
        if (eb > 0.0 and ep <= 0.0) if stick else (eb >= 0.0 and ep < 0.0):
            f = 1
        elif eb < 0.0 and ep < 0.0 and dp > 0.0 and db < 0.0:
            size = abs(ep) + abs(eb) + width * (abs(dp) + abs(db))
            pmax = -np.inf
            for q in range(17):
                th = q / 16.0
                th2 = th * th
                th3 = th2 * th
                p = (
                    (2.0 * th3 - 3.0 * th2 + 1.0) * ep
                    + (th3 - 2.0 * th2 + th) * width * dp
                    + (3.0 * th2 - 2.0 * th3) * eb
                    + (th3 - th2) * width * db
                )
                pmax = max(pmax, p)
            if pmax > -0.05 * size:
                f = 2
        flags[r] = f
        if f != 0:
            found = True
    return found


@njit(cache=True)
def _rows(g: np.ndarray, z: np.ndarray, out: np.ndarray) -> None:
    for r in range(g.shape[0]):
        acc = 0.0
        for i in range(z.shape[0]):
            acc += g[r, i] * z[i]
        out[r] = acc


@njit(cache=True)
def _scan(powers, z0, g, dg, a0, h, n_max, anchor, stick, first):
    """Exact propagator steps of size ``h`` from ``(a0, z0)`` until a step needs a look.

    ``powers[j] = expm(M h (j+1))``; within a block of ``len(powers)`` steps every
    state comes from the block's first state by one product. Returns ``(steps,
    found, z_start, z_end, flags)`` of the last step taken.
    """
    blk = powers.shape[0]
    na = z0.shape[0]
    n = na - 2
    k = g.shape[0]
    zc = z0.copy()
    za = z0.copy()
    zb = np.empty(na)
    e_a = np.empty(k)
    d_a = np.empty(k)
    e_b = np.empty(k)
    d_b = np.empty(k)
    flags = np.zeros(k, dtype=np.int64)
    _rows(g, za, e_a)
    _rows(dg, za, d_a)
    j = 0
    steps = 0
    while steps < n_max:
        pw = powers[j]
        for i in range(na):
            acc = 0.0
            for m in range(na):
                acc += pw[i, m] * zc[m]
            zb[i] = acc
        zb[n] = 1.0
        zb[n + 1] = a0 + h * (steps + 1) - anchor
        _rows(g, zb, e_b)
        _rows(dg, zb, d_b)
        found = _step_flags(e_a, d_a, e_b, d_b, h, stick, first and steps == 0, flags)
        steps += 1
        if found:
            return steps, True, za, zb, flags
        za[:] = zb
        e_a[:] = e_b
        d_a[:] = d_b
        j += 1
        if j == blk:
            zc[:] = zb
            j = 0
    return steps, False, za, zb, flags


@njit(cache=True)
def _sample_chain(powers, jump, z_first, s_rel, force_row, states, force):
    """Samples ``z_k = expm(M dt k) z_first`` of a uniform grid (``s_rel``: ``t_k - anchor``).

    ``powers[j] = expm(M dt j)`` for ``j < len(powers)``, ``jump = expm(M dt len(powers))``.
    """
    blk = powers.shape[0]
    na = z_first.shape[0]
    n = na - 2
    zc = z_first.copy()
    z = np.empty(na)
    j = 0
    for k in range(s_rel.shape[0]):
        if j == blk:
            for i in range(na):
                acc = 0.0
                for m in range(na):
                    acc += jump[i, m] * zc[m]
                z[i] = acc
            zc[:] = z
            zc[n] = 1.0
            zc[n + 1] = s_rel[k]
            j = 0
        pw = powers[j]
        for i in range(n):
            acc = 0.0
            for m in range(na):
                acc += pw[i, m] * zc[m]
            z[i] = acc
        z[n] = 1.0
        z[n + 1] = s_rel[k]
        acc = 0.0
        for i in range(na):
            acc += force_row[i] * z[i]
        force[k] = acc
        for i in range(n):
            states[k, i] = z[i]
        j += 1


@dataclass(frozen=True)
class SwitchEvent:
    """One switching event.

    Attributes
    ----------
    time : float
        Event time [s].
    kind : str
        ``"stick"`` (slip -> stick), ``"slip"`` (stick -> slip) or
        ``"reversal"`` (slip -> slip, sign of ``v`` reversed without sticking).
    state : ndarray (n,)
        Mechanical state at the event (``v = 0`` there).
    stick_force : float
        Friction force [N] the stick constraint needs at the event: ``+-mu_s N``
        at a break-away, within the bound at a slip -> stick event, beyond it
        at a reversal.
    normal_force : float
        Normal force ``N(t)`` [N] at the event.
    sign : int
        Sign of ``v`` in the phase that follows (0: stick).
    """

    time: float
    kind: str
    state: np.ndarray
    stick_force: float
    normal_force: float
    sign: int


@dataclass(frozen=True)
class SwitchResult:
    """Solution of the switch method, sampled at the requested times.

    Attributes
    ----------
    times : ndarray (k,)
        Sample times [s].
    states : ndarray (k, n)
        Mechanical states there (layout of the structure, e.g. ``[dtheta,
        dtheta_dot]`` [rad, rad/s] for 1-DOF).
    friction_force : ndarray (k,)
        Friction force ``F_R`` [N] (in stick: the constraint force).
    stick : ndarray (k,) of bool
        True where the contact sticks.
    sliding_velocity : ndarray (k,)
        ``v = r Omega0 + c . x`` [m/s] (0 to rounding in stick).
    events : tuple of SwitchEvent
        All events, in time order.
    n_stick_slip_transitions : int
        Number of stick -> slip events (break-aways).
    n_slip_stick_transitions : int
        Number of slip -> stick events.
    n_reversals : int
        Number of sign reversals of ``v`` without sticking.
    final_time : float
        ``t1`` [s].
    final_state : ndarray (n,)
        State at ``t1``.
    final_stick : bool
        Mode at ``t1``.
    final_sign : int
        Sign of ``v`` at ``t1`` (0 in stick); with ``final_state`` and
        ``final_stick`` enough to continue the run.
    """

    times: np.ndarray
    states: np.ndarray
    friction_force: np.ndarray
    stick: np.ndarray
    sliding_velocity: np.ndarray
    events: tuple[SwitchEvent, ...]
    n_stick_slip_transitions: int
    n_slip_stick_transitions: int
    n_reversals: int
    final_time: float
    final_state: np.ndarray
    final_stick: bool
    final_sign: int


class _Inputs:
    """Motor speed and normal force on the merged knots of both schedules.

    Segment ``i`` is ``[knots[i-1], knots[i])`` (``i = 0``: before the first
    knot, ``i = K``: after the last, both constant). In segment ``i``
    ``Omega0 = omega_a[i] + omega_b[i] s`` and ``N = force_a[i] + force_b[i] s``
    with ``s = t - anchor[i]``.
    """

    def __init__(self, speed: Schedule, normal_force: Schedule) -> None:
        knots = np.union1d(speed.arrays()[0], normal_force.arrays()[0])
        k = knots.size
        self.knots = knots
        self.anchor = np.concatenate([[knots[0]], knots])
        self.end = np.concatenate([knots, [np.inf]])
        self.omega_a = np.asarray(speed(self.anchor), dtype=float)
        self.force_a = np.asarray(normal_force(self.anchor), dtype=float)
        self.omega_b = np.zeros(k + 1)
        self.force_b = np.zeros(k + 1)
        for i in range(1, k):
            lo, hi = knots[i - 1], knots[i]
            self.omega_b[i] = (speed(hi) - speed(lo)) / (hi - lo)
            self.force_b[i] = (normal_force(hi) - normal_force(lo)) / (hi - lo)

    def segment(self, t: float) -> int:
        """Segment holding ``t`` (right-continuous: a knot opens the next segment)."""
        return int(np.searchsorted(self.knots, t, side="right"))

    def speed(self, t: float, seg: int) -> float:
        return float(self.omega_a[seg] + self.omega_b[seg] * (t - self.anchor[seg]))

    def force(self, t: float, seg: int) -> float:
        return float(self.force_a[seg] + self.force_b[seg] * (t - self.anchor[seg]))


@dataclass
class _Phase:
    """Closed-form data of one mode on one input segment (``z = [x, 1, s]``)."""

    stick: bool
    sign: int
    matrix: np.ndarray  # M (na, na): dz/ds = M z
    events: np.ndarray  # (k, na): the phase continues while events @ z < 0 (<= 0 in stick)
    event_rates: np.ndarray  # (k, na): events @ M, the time derivatives
    force_row: np.ndarray  # (na,): F_R = force_row @ z
    scale: np.ndarray  # balancing: matrix = diag(scale) balanced diag(1/scale)
    balanced: np.ndarray
    anchor: float
    end: float
    step: float  # bracketing step [s]
    step_powers: np.ndarray | None = None  # expm(M step j), j = 1.._STEP_CHUNK
    sample_powers: np.ndarray | None = None  # expm(M dt j), j = 0.._SAMPLE_CHUNK - 1
    sample_jump: np.ndarray | None = None  # expm(M dt _SAMPLE_CHUNK)


class _Engine:
    """The switch method's state machine; built and validated by :func:`solve_switch`."""

    def __init__(
        self,
        mech: LinearMechanics,
        law: FrictionLaw,
        speed: Schedule,
        normal_force: Schedule,
        t0: float,
        t1: float,
        times: np.ndarray,
        steps_per_period: int,
        max_events: int,
        max_steps: int,
        rtol: float,
        atol,
    ) -> None:
        self.mech = mech
        self.law = law
        self.speed_schedule = speed
        self.force_schedule = normal_force
        self.a = np.asarray(mech.state_matrix, dtype=float)
        self.b_f = np.asarray(mech.force_input, dtype=float)
        self.b_a = np.asarray(mech.acceleration_input, dtype=float)
        self.c = np.asarray(mech.velocity_output, dtype=float)
        self.r = float(mech.radius)
        self.n = self.a.shape[0]
        self.w = float(self.c @ self.b_f)
        self.c_a = self.c @ self.a
        self.c_ba_r = float(self.c @ self.b_a) + self.r
        self.inputs = _Inputs(speed, normal_force)
        self.t0, self.t1 = t0, t1
        self.times = times
        self.steps_per_period = steps_per_period
        self.max_events = max_events
        self.max_steps = max_steps
        self.rtol = rtol
        self.atol = atol
        self.mu_s = float(law.mu_static)
        self.nonlinear = bool(getattr(law, "velocity_dependent", False))
        self.mu_k0 = float(law.kinetic_coefficient(0.0))
        self.mu_kin = float(law.kinetic_coefficient(1.0))  # constant branch if not nonlinear
        self.mu_hold = max(self.mu_s, self.mu_k0)
        self.step_cap = (t1 - t0) / steps_per_period
        self._phases: dict[tuple, _Phase] = {}
        self._system = None
        self.steps = 0
        # output
        k = times.size
        self.out_states = np.empty((k, self.n))
        self.out_force = np.empty(k)
        self.out_stick = np.zeros(k, dtype=bool)
        self.ptr = 0
        dt = np.diff(times)
        self.sample_dt = 0.0
        if k >= 2 and dt.max() - dt.min() <= 1e-9 * dt.mean():
            self.sample_dt = (times[-1] - times[0]) / (k - 1)
        self.events: list[SwitchEvent] = []

    # ---- small helpers ---------------------------------------------------------------------

    def velocity(self, t: float, x: np.ndarray) -> float:
        seg = self.inputs.segment(t)
        return self.r * self.inputs.speed(t, seg) + float(self.c @ x)

    def velocity_scale(self, t: float, x: np.ndarray) -> float:
        seg = self.inputs.segment(t)
        return abs(self.r * self.inputs.speed(t, seg)) + float(np.abs(self.c) @ np.abs(x))

    def project(self, t: float, x: np.ndarray) -> np.ndarray:
        """Smallest correction of ``x`` that makes ``v = 0`` exactly (removes rounding)."""
        return x - self.c * (self.velocity(t, x) / float(self.c @ self.c))

    def stick_force(self, t: float, x: np.ndarray) -> tuple[float, float]:
        """``F_stick`` [N] holding ``v = 0`` at ``(t, x)`` and the normal force ``N(t)`` [N]."""
        seg = self.inputs.segment(t)
        accel = self.inputs.omega_b[seg]
        f = -(float(self.c_a @ x) + self.c_ba_r * accel) / self.w
        return f, self.inputs.force(t, seg)

    def state_text(self, x: np.ndarray) -> str:
        names = self.mech.state_names or tuple(f"x{i}" for i in range(self.n))
        return ", ".join(f"{nm}={v:.9g}" for nm, v in zip(names, x, strict=False))

    def fail(self, t: float, x: np.ndarray, what: str) -> SolverError:
        return SolverError("switch", f"{what} at t = {t:.15g} s; state: {self.state_text(x)}")

    def augment(self, x: np.ndarray, t: float, ph: _Phase) -> np.ndarray:
        z = np.empty(self.n + 2)
        z[: self.n] = x
        z[self.n] = 1.0
        z[self.n + 1] = t - ph.anchor
        return z

    # ---- phase matrices --------------------------------------------------------------------

    def phase(self, stick: bool, sign: int, seg: int, mu: float | None = None) -> _Phase:
        key = (stick, sign, seg, mu)
        ph = self._phases.get(key)
        if ph is None:
            ph = self._build_phase(stick, sign, seg, self.mu_kin if mu is None else mu)
            self._phases[key] = ph
        return ph

    def _build_phase(self, stick: bool, sign: int, seg: int, mu: float) -> _Phase:
        n, inp = self.n, self.inputs
        na = n + 2
        om_a, om_b = inp.omega_a[seg], inp.omega_b[seg]
        n_a, n_b = inp.force_a[seg], inp.force_b[seg]
        m = np.zeros((na, na))
        m[n + 1, n] = 1.0  # ds/ds = 1
        normal_row = np.zeros(na)
        normal_row[n], normal_row[n + 1] = n_a, n_b
        if stick:
            # F_stick = f_x . x + f_1 (Eq. 3.15 generalised), dz/ds with that force
            f_x = -self.c_a / self.w
            f_1 = -self.c_ba_r * om_b / self.w
            m_xx = self.a + np.outer(self.b_f, f_x)
            m_x1 = self.b_a * om_b + self.b_f * f_1
            # The constraint is invariant only if c . dx/dt = -r dOmega0/dt holds for the
            # matrix as stored; rounding (e.g. -k/I + (r/I)(k/r)) leaves a residual of
            # eps ||A|| that integrates into a drift of v over long sticks. One more
            # projection pass removes it to second order.
            m_xx -= np.outer(self.b_f, self.c @ m_xx) / self.w
            m_x1 -= self.b_f * ((self.c @ m_x1 + self.r * om_b) / self.w)
            m[:n, :n] = m_xx
            m[:n, n] = m_x1
            force_row = np.concatenate([f_x, [f_1, 0.0]])
            events = np.vstack(
                [force_row - self.mu_hold * normal_row, -force_row - self.mu_hold * normal_row]
            )
        else:
            # F_R = sign mu N(t) (Eq. 3.4, 3.14)
            m[:n, :n] = self.a
            m[:n, n] = self.b_a * om_b + sign * mu * n_a * self.b_f
            m[:n, n + 1] = sign * mu * n_b * self.b_f
            force_row = sign * mu * normal_row
            vel_row = np.concatenate([self.c, [self.r * om_a, self.r * om_b]])
            events = (-sign * vel_row)[None, :]
        lam = np.linalg.eigvals(m[:n, :n])
        rho = float(np.max(np.abs(lam))) if lam.size else 0.0
        step = self.step_cap
        if rho > 0.0:
            step = min(step, 2.0 * math.pi / (self.steps_per_period * rho))
        balanced, (scale, _) = matrix_balance(m, permute=False, separate=True)
        return _Phase(
            stick=stick,
            sign=sign,
            scale=np.ascontiguousarray(scale, dtype=float),
            balanced=np.ascontiguousarray(balanced, dtype=float),
            matrix=m,
            events=events,
            event_rates=events @ m,
            force_row=force_row,
            anchor=float(inp.anchor[seg]),
            end=float(inp.end[seg]),
            step=step,
        )

    @staticmethod
    def _table(ph: _Phase, dt: float, first: int, count: int) -> np.ndarray:
        """``expm(M dt j)`` for ``j = first .. first+count-1``."""
        return _expm_table(ph.balanced, ph.scale, float(dt), first, count)

    # ---- closed-form propagation and event search ------------------------------------------

    @staticmethod
    def _propagate(ph: _Phase, z: np.ndarray, ds: float) -> np.ndarray:
        """``expm(M ds) @ z`` (in the balanced coordinates of the phase)."""
        return ph.scale * _expmv(ph.balanced, ds, z / ph.scale)

    def _advance(self, ph: _Phase, z: np.ndarray, ds: float, t_new: float) -> np.ndarray:
        out = self._propagate(ph, z, ds)
        out[self.n] = 1.0
        out[self.n + 1] = t_new - ph.anchor
        return out

    @staticmethod
    def _bracket_root(f, lo: float, hi: float, scale: float) -> float:
        f_lo, f_hi = f(lo), f(hi)
        if f_lo == 0.0:
            return lo
        if f_hi == 0.0:
            return hi
        if (f_lo > 0.0) == (f_hi > 0.0):  # crossing at rounding level: the nearer end
            return lo if abs(f_lo) < abs(f_hi) else hi
        return float(brentq(f, lo, hi, xtol=4.0 * _EPS * scale, rtol=4.0 * _EPS, maxiter=200))

    def _root(
        self, ph: _Phase, row: int, za: np.ndarray, t_a: float, width: float, zero_first: bool,
        crossing: bool,
    ) -> float | None:  # fmt: skip
        """Offset of the first event of ``row`` in the step ``[t_a, t_a + width]``, or None."""
        g = ph.events[row]
        scale = max(abs(t_a), width)
        propagate = self._propagate

        def f(d: float) -> float:
            return float(g @ propagate(ph, za, d))

        if crossing and zero_first:
            # the phase starts on the switching surface: find where it is below it
            hi, d, lo = width, width, None
            for _ in range(64):
                d *= 0.5
                if f(d) < 0.0:
                    lo = d
                    break
                hi = d
            if lo is None:
                return 0.0
            return self._bracket_root(f, lo, hi, scale)
        dg = ph.event_rates[row]

        def fd(d: float) -> float:
            return float(dg @ propagate(ph, za, d))

        if fd(0.0) > 0.0 and fd(width) < 0.0:
            # a maximum inside the step: the first zero lies before it if the maximum
            # reaches zero, even where the function is back at or below zero at the end
            # (e.g. an undamped slip returning exactly to v = 0 after whole periods)
            t_m = self._bracket_root(fd, 0.0, width, scale)
            e_m = f(t_m)
            if e_m > 0.0 or (e_m == 0.0 and not ph.stick):
                return self._bracket_root(f, 0.0, t_m, scale)
            return self._bracket_root(f, t_m, width, scale) if crossing else None
        return self._bracket_root(f, 0.0, width, scale) if crossing else None

    def search(
        self, ph: _Phase, t: float, z: np.ndarray, t_end: float, zero_start: bool
    ) -> tuple[float, np.ndarray, bool]:
        """Advance in closed form from ``t`` to the first event or ``t_end``.

        Steps of ``ph.step`` are taken by the compiled :func:`_scan`; a step that
        :func:`_step_flags` marks is searched by :meth:`_root`; the last partial step
        before ``t_end`` is one direct propagation.
        """
        g, dg = ph.events, ph.event_rates
        h = ph.step
        a, za = t, z
        first = zero_start
        flags = np.zeros(g.shape[0], dtype=np.int64)
        while a < t_end:
            m_full = int((t_end - a) / h)
            if m_full >= 1:
                if ph.step_powers is None:
                    ph.step_powers = self._table(ph, h, 1, _STEP_CHUNK)
                n_max = min(m_full, self.max_steps - self.steps + 1)
                steps, found, z_s, z_e, flags = _scan(
                    ph.step_powers, za, g, dg, a, h, n_max, ph.anchor, ph.stick, first
                )
                t_s, t_e = a + h * (steps - 1), a + h * steps
                zero_first = first and steps == 1
            else:
                steps, z_s, t_s, t_e = 1, za, a, t_end
                z_e = self._advance(ph, za, t_end - a, t_end)
                found = _step_flags(g @ za, dg @ za, g @ z_e, dg @ z_e, t_e - t_s, ph.stick,
                                    first, flags)  # fmt: skip
                zero_first = first
            self.steps += steps
            if self.steps > self.max_steps:
                raise self.fail(
                    t_e,
                    z_e[: self.n],
                    f"step budget of {self.max_steps} bracketing steps exhausted",
                )
            if found:
                best = None
                for row in np.flatnonzero(flags):
                    off = self._root(ph, row, z_s, t_s, t_e - t_s, zero_first, flags[row] == 1)
                    if off is not None and (best is None or off < best):
                        best = off
                if best is not None:
                    t_ev = t_s + best
                    return t_ev, self._advance(ph, z_s, best, t_ev), True
            first = False
            a, za = t_e, z_e
        return t_end, za, False

    # ---- output ----------------------------------------------------------------------------

    def emit(self, ph: _Phase, t: float, z: np.ndarray, t_stop: float) -> None:
        """Write the samples in ``[t, t_stop)`` of the closed-form phase started at ``(t, z)``."""
        ts = self.times
        i0 = self.ptr
        i1 = int(np.searchsorted(ts, t_stop, side="left"))
        if i1 <= i0:
            return
        n = self.n
        first = self._advance(ph, z, ts[i0] - t, ts[i0])
        count = i1 - i0
        if self.sample_dt > 0.0 and count > 1:
            dt = self.sample_dt
            if ph.sample_powers is None:
                ph.sample_powers = self._table(ph, dt, 0, _SAMPLE_CHUNK)
                ph.sample_jump = self._table(ph, dt, _SAMPLE_CHUNK, 1)[0]
            _sample_chain(
                ph.sample_powers,
                ph.sample_jump,
                first,
                ts[i0:i1] - ph.anchor,
                ph.force_row,
                self.out_states[i0:i1],
                self.out_force[i0:i1],
            )
            self.out_stick[i0:i1] = ph.stick
        else:
            zs = np.empty((count, n + 2))
            zs[0] = first
            for k in range(1, count):
                zs[k] = self._propagate(ph, first, ts[i0 + k] - ts[i0])
            zs[:, n] = 1.0
            zs[:, n + 1] = ts[i0:i1] - ph.anchor
            self.out_states[i0:i1] = zs[:, :n]
            f = np.empty(count)
            _rows(zs, ph.force_row, f)
            self.out_force[i0:i1] = f
            self.out_stick[i0:i1] = ph.stick
        self.ptr = i1

    # ---- nonlinear kinetic branch (Stribeck) -----------------------------------------------

    def _starter(self, t: float, x: np.ndarray, sign: int) -> tuple[float, np.ndarray]:
        """Leave ``v = 0`` in closed form with ``mu_k(0+)`` for a tiny interval.

        The compiled integrator evaluates ``sgn(v)``; started exactly on ``v = 0``
        it would see no friction at all. Over ``delta <= 1e-3 / max|lambda|`` the
        kinetic coefficient differs from ``mu_k(0+)`` by ``O(|v|)`` with ``|v| =
        O(delta)``, so the starter's error is far below the integrator's tolerance.
        """
        seg = self.inputs.segment(t)
        ph = self.phase(False, sign, seg, self.mu_k0)
        z = self.augment(x, t, ph)
        t_lim = min(ph.end, self.t1)
        t_char = ph.step * self.steps_per_period / (2.0 * math.pi)
        v_min = 1e-10 * max(self.velocity_scale(t, x), 1e-300)
        delta = 1e-8 * t_char
        while True:
            delta = min(delta, t_lim - t)
            zd = self._advance(ph, z, delta, t + delta)
            v = self.velocity(t + delta, zd[: self.n])
            if sign * v > v_min or delta >= 1e-3 * t_char or t + delta >= t_lim:
                break
            delta *= 2.0
        if sign * v <= 0.0:
            raise self.fail(t, x, "the slip that starts here does not leave v = 0")
        self.emit(ph, t, z, t + delta)
        return t + delta, zd[: self.n]

    def _slip_nonlinear(
        self, t: float, x: np.ndarray, sign: int, zero_start: bool
    ) -> tuple[float, np.ndarray, bool]:
        from creepgroan.solvers.smooth import CompiledSystem, integrate

        if self._system is None:
            self._system = CompiledSystem.from_parts(
                self.mech, self.law, self.speed_schedule, self.force_schedule
            )
        if zero_start:
            t, x = self._starter(t, x, sign)
            if t >= self.t1:
                return t, x, False
        ts = self.times[self.ptr :]
        seg = integrate(
            self._system,
            x,
            t,
            self.t1,
            ts,
            rtol=self.rtol,
            atol=self.atol,
            stop_at_zero_velocity=True,
        )
        y_end = np.array(seg.y_end, dtype=float)
        event = bool(seg.event)
        if seg.status == _RADAU_STEP_UNDERFLOW and np.all(np.isfinite(y_end)):
            # Where the contact is about to stick, both sides of v = 0 flow towards it
            # (the sign of the friction force flips), the implicit stage equations of a step
            # across it have no solution and the steps shrink onto the surface until they
            # underflow. Arriving there with v = 0 to rounding *is* the event.
            v_end = self.velocity(seg.t_end, y_end)
            if abs(v_end) <= _SURFACE_TOL * max(self.velocity_scale(seg.t_end, y_end), 1e-300):
                event = True
        if seg.status != 0 and not event:
            raise self.fail(
                seg.t_end, y_end, f"Radau integration of the slip phase failed: {seg.message}"
            )
        k = min(seg.n_samples, int(np.searchsorted(ts, seg.t_end, side="left")))
        if k:
            i0 = self.ptr
            ys = seg.samples[:k]
            tk = ts[:k]
            self.out_states[i0 : i0 + k] = ys
            om = self.speed_schedule(tk)
            v = self.r * om + ys @ self.c
            nf = self.force_schedule(tk)
            self.out_force[i0 : i0 + k] = sign * nf * self.law.kinetic_coefficient(np.abs(v))
            self.out_stick[i0 : i0 + k] = False
            self.ptr += k
        return seg.t_end, y_end, event

    # ---- the state machine -----------------------------------------------------------------

    def record(self, t: float, kind: str, x: np.ndarray, force: float, nf: float, sign: int):
        ev = self.events
        if len(ev) >= self.max_events:
            raise self.fail(t, x, f"more than {self.max_events} stick/slip events (Zeno motion?)")
        ev.append(SwitchEvent(float(t), kind, x.copy(), float(force), float(nf), int(sign)))

    def at_rest(self, t: float, x: np.ndarray) -> tuple[bool, int, float, float]:
        """Mode chosen where ``v = 0``: stick if ``|F_stick| <= mu_s N`` (Eq. 3.16)."""
        f, nf = self.stick_force(t, x)
        if abs(f) <= self.mu_hold * nf:
            return True, 0, f, nf
        return False, (1 if f > 0.0 else -1), f, nf

    def run(self, y0: np.ndarray, stick0: bool) -> SwitchResult:
        t, x = self.t0, y0.copy()
        v0 = self.velocity(t, x)
        sign = 0
        zero = False
        if stick0:
            if abs(v0) > 1e-9 * self.velocity_scale(t, x):
                raise ParameterError(
                    "stick0",
                    f"a sticking start needs sliding velocity 0, got v = {v0:.6g} m/s "
                    f"at t0 = {t:.9g} s ({self.state_text(x)})",
                )
            x = self.project(t, x)
            stick, sign, f, nf = self.at_rest(t, x)
            if not stick:
                self.record(t, SLIP, x, f, nf, sign)
                zero = True
        elif v0 == 0.0:
            stick, sign, _, _ = self.at_rest(t, x)
            zero = not stick
        else:
            stick, sign = False, (1 if v0 > 0.0 else -1)

        t1 = self.t1
        same_instant = 0
        while t < t1:
            if stick or not self.nonlinear:
                seg = self.inputs.segment(t)
                ph = self.phase(stick, sign, seg)
                z = self.augment(x, t, ph)
                e0 = ph.events @ z
                if stick and np.any(e0 > 0.0):  # e.g. a jump of dOmega0/dt at a knot
                    hit, t_stop, z_stop = True, t, z
                elif not stick and not zero and e0[0] >= 0.0:
                    hit, t_stop, z_stop = True, t, z
                else:
                    t_stop, z_stop, hit = self.search(ph, t, z, min(ph.end, t1), zero)
                    self.emit(ph, t, z, t_stop)
                x_new = z_stop[: self.n]
            else:
                t_stop, x_new, hit = self._slip_nonlinear(t, x, sign, zero)
            if not np.all(np.isfinite(x_new)):
                raise self.fail(t_stop, x_new, "the state became non-finite")
            zero = zero and t_stop == t and not hit
            if hit:
                same_instant = same_instant + 1 if t_stop == t else 0
                if same_instant > _MAX_SAME_TIME:
                    raise self.fail(
                        t_stop,
                        x_new,
                        "no consistent stick or slip mode (switches repeat at one instant)",
                    )
            t, x = t_stop, x_new
            if not hit:
                continue
            x = self.project(t, x)
            if stick:  # break-away: slip starts in the direction of F_stick
                f, nf = self.stick_force(t, x)
                stick, sign, zero = False, (1 if f > 0.0 else -1), True
                self.record(t, SLIP, x, f, nf, sign)
            else:  # v reached 0
                old = sign
                stick, sign, f, nf = self.at_rest(t, x)
                if stick:
                    zero = False
                    self.record(t, STICK, x, f, nf, 0)
                else:
                    zero = True
                    if sign != old:
                        self.record(t, REVERSAL, x, f, nf, sign)
                    # same sign: v only touched 0 (rounding at a graze); slide on

        # samples at t1 itself
        if self.ptr < self.times.size:
            i0 = self.ptr
            self.out_states[i0:] = x
            if stick:
                f, _ = self.stick_force(t1, x)
            else:
                nf = self.inputs.force(t1, self.inputs.segment(t1))
                mu = self.law.kinetic_coefficient(abs(self.velocity(t1, x)))
                f = sign * nf * (float(mu) if self.nonlinear else self.mu_kin)
            self.out_force[i0:] = f
            self.out_stick[i0:] = stick
            self.ptr = self.times.size

        om = self.speed_schedule(self.times)
        vel = self.r * np.asarray(om, dtype=float) + self.out_states @ self.c
        kinds = [e.kind for e in self.events]
        return SwitchResult(
            times=self.times,
            states=self.out_states,
            friction_force=self.out_force,
            stick=self.out_stick,
            sliding_velocity=vel,
            events=tuple(self.events),
            n_stick_slip_transitions=kinds.count(SLIP),
            n_slip_stick_transitions=kinds.count(STICK),
            n_reversals=kinds.count(REVERSAL),
            final_time=float(t1),
            final_state=x.copy(),
            final_stick=bool(stick),
            final_sign=int(sign),
        )


def _check_positive_int(where: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(where, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


def solve_switch(
    mechanics,
    law: FrictionLaw,
    speed: float | Schedule,
    normal_force: float | Schedule,
    y0,
    stick0: bool,
    t0: float,
    t1: float,
    sample_times,
    *,
    rtol: float = 1e-8,
    atol=None,
    steps_per_period: int = 16,
    max_events: int = 1_000_000,
    max_steps: int = 50_000_000,
) -> SwitchResult:
    """Simulate a linear structure with set-valued friction by the switch method.

    Stick and slip phases alternate (thesis 3.1.1-3.1.2); each phase with a
    constant kinetic coefficient is solved in closed form (Eq. 3.6-3.7,
    3.17-3.19, generalised to any structure through the matrix exponential of
    the augmented phase matrix), every switching event is located by root
    finding on that closed form. A velocity-dependent kinetic branch (Stribeck,
    Eq. 3.23) is integrated by Radau IIA in the slip phases.

    Parameters
    ----------
    mechanics : LinearMechanics or Structure
        The structure in first-order form (a ``Structure`` is converted with
        ``.mechanics()``): ``dx/dt = A x + b_F F_R + b_a dOmega0/dt``.
    law : FrictionLaw
        A set-valued law (``law.set_valued``, no internal states): Coulomb
        (Eq. 3.3) or Stribeck.
    speed : float or Schedule
        Motor speed ``Omega0(t)`` [rad/s], piecewise linear.
    normal_force : float or Schedule
        Normal force ``N(t)`` [N], piecewise linear, >= 0.
    y0 : array_like (n,)
        Initial mechanical state at ``t0`` (layout of the structure).
    stick0 : bool
        Start sticking; needs ``v(t0) = 0`` (to 1e-9 relative; the state is
        projected onto ``v = 0``). If the stick force at ``t0`` exceeds ``mu_s
        N(t0)`` the run starts with a break-away event. With ``stick0=False``
        the slip direction is ``sgn(v(t0))`` (``v(t0) = 0`` exactly: the mode is
        chosen by the stick condition).
    t0, t1 : float
        Time interval [s], ``t1 > t0``.
    sample_times : array_like (k,)
        Strictly increasing output times [s] in ``[t0, t1]``; a uniform grid
        ``t0 + j/fs`` is sampled by precomputed propagators.
    rtol, atol : float, optional
        Tolerances of the Radau integration of nonlinear slip phases (Stribeck
        only; ``atol=None``: ``rtol`` times the system's typical scales).
    steps_per_period : int
        Bracketing steps per shortest period of a phase matrix (default 16).
    max_events : int
        Event budget; more events raise :class:`~creepgroan.errors.SolverError`.
    max_steps : int
        Budget of bracketing steps; exhausting it raises ``SolverError``.

    Returns
    -------
    SwitchResult

    Raises
    ------
    ParameterError
        Invalid inputs (checked once, before any work).
    SolverError
        Event or step budget exhausted, no consistent mode, non-finite state,
        a failed Radau phase; the message names the time and the state.
    """
    ensure_compiled(("switch",))
    if not isinstance(mechanics, LinearMechanics):
        if hasattr(mechanics, "mechanics"):
            mechanics = mechanics.mechanics()
        else:
            raise ParameterError(
                "mechanics", f"expected LinearMechanics or a Structure, got {type(mechanics)}"
            )
    if not isinstance(law, FrictionLaw) or not getattr(law, "set_valued", False):
        raise ParameterError(
            "friction",
            f"the switch method needs a set-valued law (coulomb, stribeck), got {law!r}",
        )
    if law.n_states != 0:
        raise ParameterError("friction", "the switch method handles laws without internal states")
    if not isinstance(speed, Schedule | int | float) or isinstance(speed, bool):
        raise ParameterError("speed", f"expected a number or a Schedule, got {speed!r}")
    if not isinstance(normal_force, Schedule | int | float) or isinstance(normal_force, bool):
        raise ParameterError(
            "normal_force", f"expected a number or a Schedule, got {normal_force!r}"
        )
    speed = Schedule.coerce(float(speed) if not isinstance(speed, Schedule) else speed)
    normal_force = Schedule.coerce(
        float(normal_force) if not isinstance(normal_force, Schedule) else normal_force
    )
    if min(normal_force.values) < 0.0:
        raise ParameterError("normal_force", f"must be >= 0 N, got {min(normal_force.values)}")
    n = mechanics.n_states
    a = np.asarray(mechanics.state_matrix, dtype=float)
    vecs = (mechanics.force_input, mechanics.acceleration_input, mechanics.velocity_output)
    if a.shape != (n, n) or any(np.shape(v) != (n,) for v in vecs):
        raise ParameterError("mechanics", "state matrix and input/output vectors do not match")
    if not (np.all(np.isfinite(a)) and all(np.all(np.isfinite(v)) for v in vecs)):
        raise ParameterError("mechanics", "matrices must be finite")
    w = float(np.asarray(mechanics.velocity_output) @ np.asarray(mechanics.force_input))
    if not w < 0.0:
        raise ParameterError(
            "mechanics",
            f"c . b_F = {w:.6g}: the friction force must decelerate the sliding (c . b_F < 0)",
        )
    try:
        x0 = np.asarray(y0, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("y0", f"expected {n} numbers, got {y0!r}") from None
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise ParameterError("y0", f"expected {n} finite numbers, got {y0!r}")
    try:
        t0, t1 = float(t0), float(t1)
    except (TypeError, ValueError):
        raise ParameterError("t0/t1", f"expected numbers, got {t0!r}, {t1!r}") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise ParameterError("t1", f"needs finite t0 < t1, got t0 = {t0}, t1 = {t1}")
    try:
        ts = np.array(sample_times, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError("sample_times", "expected an array of times") from None
    if not np.all(np.isfinite(ts)):
        raise ParameterError("sample_times", "must be finite")
    if ts.size and (ts[0] < t0 or ts[-1] > t1):
        raise ParameterError(
            "sample_times", f"must lie in [t0, t1] = [{t0}, {t1}], got [{ts[0]}, {ts[-1]}]"
        )
    if np.any(np.diff(ts) <= 0.0):
        raise ParameterError("sample_times", "must be strictly increasing")
    if not isinstance(stick0, bool | np.bool_):
        raise ParameterError("stick0", f"expected True or False, got {stick0!r}")
    spp = _check_positive_int("steps_per_period", steps_per_period, 2)
    max_events = _check_positive_int("max_events", max_events, 1)
    max_steps = _check_positive_int("max_steps", max_steps, 1)
    if not 0.0 < float(rtol) < 1.0:
        raise ParameterError("rtol", f"must lie in (0, 1), got {rtol}")
    engine = _Engine(
        mechanics, law, speed, normal_force, t0, t1, ts, spp, max_events, max_steps,
        float(rtol), atol,
    )  # fmt: skip
    return engine.run(x0, bool(stick0))
