"""The switch method's state machine (:func:`creepgroan.solvers.switch.solve_switch`).

The inputs on merged schedule knots, the closed-form phase data and the engine that
alternates stick and slip phases, locates their events on the closed form and samples
the output (see :mod:`creepgroan.solvers.switch` for the method). Loaded by
``solve_switch`` on its first call: it brings scipy's root finder and matrix balancing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import matrix_balance
from scipy.optimize import brentq

from creepgroan.errors import ParameterError, SolverError
from creepgroan.friction import FrictionLaw
from creepgroan.models import LinearMechanics
from creepgroan.models.schedule import Schedule
from creepgroan.solvers._switch_kernels import (
    _expm_table,
    _expmv,
    _rows,
    _sample_chain,
    _scan,
    _step_flags,
)
from creepgroan.solvers.smooth import CompiledSystem, integrate
from creepgroan.solvers.switch import REVERSAL, SLIP, STICK, SwitchEvent, SwitchResult

_STEP_CHUNK = 32  # bracketing steps per block of precomputed propagators
_SAMPLE_CHUNK = 64  # samples per block of precomputed propagators
_EPS = np.finfo(float).eps
_RADAU_STEP_UNDERFLOW = 1  # status of creepgroan.solvers.radau
_SURFACE_TOL = 1e-9  # |v| / velocity scale accepted as "on v = 0" after such an underflow
_MAX_SAME_TIME = 8  # consecutive events at one instant before giving up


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
