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

The matrix exponentials are evaluated by small compiled kernels
(:mod:`creepgroan.solvers._switch_kernels`: scaling and squaring of a degree-16
Taylor series on the balanced matrix, and its matrix-free form for ``expm(M ds)
z``), checked against :func:`scipy.linalg.expm` in the tests; the state machine
lives in :mod:`creepgroan.solvers._switch_engine`, loaded on the first call (it
brings scipy's root finder, which ``import creepgroan.simulation`` need not pay).

If the kinetic coefficient at the onset of sliding ``mu_k(0+)`` exceeds
``mu_s`` (``mu_s < mu_d``, flagged by the law) no consistent slip starts below
``mu_k(0+) N``; the stick bound used is then ``max(mu_s, mu_k(0+)) N``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan.errors import ParameterError
from creepgroan.friction import FrictionLaw
from creepgroan.models import LinearMechanics
from creepgroan.models.schedule import Schedule
from creepgroan.solvers._switch_kernels import _expm_table, _expmv  # noqa: F401 - checked by tests
from creepgroan.solvers.kernels import ensure_compiled

__all__ = ["REVERSAL", "SLIP", "STICK", "SwitchEvent", "SwitchResult", "solve_switch"]

STICK = "stick"  #: slip -> stick
SLIP = "slip"  #: stick -> slip (break-away)
REVERSAL = "reversal"  #: slip -> slip with the opposite sign, without sticking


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
    from creepgroan.solvers._switch_engine import _Engine

    engine = _Engine(
        mechanics, law, speed, normal_force, t0, t1, ts, spp, max_events, max_steps,
        float(rtol), atol,
    )  # fmt: skip
    return engine.run(x0, bool(stick0))
