"""Python face of the compiled stiff integrators: build a system once, integrate segments.

Validation happens here, once; :func:`integrate` then hands plain arrays to the
compiled kernel of the solver object it is given: :class:`Radau5` (the
default, :func:`~creepgroan.solvers.radau.integrate_kernel`), :class:`Rodas4`
or :class:`Rodas5P` (:mod:`~creepgroan.solvers.rodas`). All kernels share one
signature, one ``stats`` layout and one set of status codes; :data:`SOLVERS`
maps names to the solver classes for the edges (CLI, model files).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from creepgroan.errors import SolverError
from creepgroan.friction import FrictionLaw
from creepgroan.models import LinearMechanics, Schedule
from creepgroan.solvers import _system, rodas
from creepgroan.solvers.kernels import ensure_compiled
from creepgroan.solvers.radau import STATUS_MESSAGES, integrate_kernel

# The kernels are Numba dispatchers, which bind like methods when read from a class:
# ``staticmethod`` keeps ``solver.kernel`` the plain function (init=False fields
# live on the class).


@dataclass(frozen=True)
class Radau5:
    """Radau IIA (order 5, 3 implicit stages, simplified Newton iterations)."""

    name: str = field(default="radau", init=False)
    label: str = field(default="Radau", init=False, repr=False)
    order: int = field(default=5, init=False, repr=False)
    kernel: Callable = field(
        default=staticmethod(integrate_kernel), init=False, repr=False, compare=False
    )
    #: The group of :mod:`creepgroan.solvers.kernels` the kernel belongs to.
    kernel_group: str = field(default="radau", init=False, repr=False, compare=False)


@dataclass(frozen=True)
class Rodas4:
    """Rodas4 (Hairer & Wanner): Rosenbrock, order 4 (embedded 3), 6 stages, one LU a step."""

    name: str = field(default="rodas4", init=False)
    label: str = field(default="Rodas4", init=False, repr=False)
    order: int = field(default=4, init=False, repr=False)
    kernel: Callable = field(
        default=staticmethod(rodas.rodas4_kernel), init=False, repr=False, compare=False
    )
    kernel_group: str = field(default="rodas", init=False, repr=False, compare=False)


@dataclass(frozen=True)
class Rodas5P:
    """Rodas5P (Steinebach 2023): Rosenbrock, order 5 (embedded 4), 8 stages, one LU a step."""

    name: str = field(default="rodas5p", init=False)
    label: str = field(default="Rodas5P", init=False, repr=False)
    order: int = field(default=5, init=False, repr=False)
    kernel: Callable = field(
        default=staticmethod(rodas.rodas5p_kernel), init=False, repr=False, compare=False
    )
    kernel_group: str = field(default="rodas", init=False, repr=False, compare=False)


#: The solver :func:`integrate` uses unless it is given another.
DEFAULT_SOLVER = Radau5()
#: Solver classes by name, for the edges that take a string.
SOLVERS = {"radau": Radau5, "rodas4": Rodas4, "rodas5p": Rodas5P}


@dataclass(frozen=True)
class CompiledSystem:
    """A brake model in the compiled kernels' layout.

    Attributes
    ----------
    mechanics : LinearMechanics
    law : FrictionLaw
    speed : Schedule
        Motor speed [rad/s].
    normal_force : Schedule
        Normal force [N].
    packed : tuple
        ``(sf, si)``: the flat data and layout arrays of :func:`creepgroan.solvers._system.pack`.
    """

    mechanics: LinearMechanics
    law: FrictionLaw
    speed: Schedule
    normal_force: Schedule
    packed: tuple

    @classmethod
    def from_parts(
        cls,
        mechanics: LinearMechanics,
        law: FrictionLaw,
        speed: Schedule,
        normal_force: Schedule,
        excitation=None,
    ) -> CompiledSystem:
        """Pack a structure's mechanics, a law and the load schedules for the kernels.

        ``excitation``: None, or ``[a_n, f_n, b_t, f_t]``, the high-frequency excitation
        block of :func:`creepgroan.solvers._system.pack` (the active pad or carrier).
        """
        st, sv = speed.arrays()
        ft, fv = normal_force.arrays()
        packed = _system.pack(
            np.asarray(mechanics.state_matrix, dtype=float),
            np.asarray(mechanics.force_input, dtype=float),
            np.asarray(mechanics.acceleration_input, dtype=float),
            np.asarray(mechanics.velocity_output, dtype=float),
            float(mechanics.radius),
            int(law.kernel_id),
            np.asarray(law.kernel_params(), dtype=float),
            st,
            sv,
            ft,
            fv,
            excitation=excitation,
        )
        return cls(mechanics, law, speed, normal_force, packed)

    @property
    def law_parameters(self) -> slice:
        """Where the law's ``kernel_params()`` sit in ``packed[0]`` (change them in place
        to switch the law's parameters between integrations, as the dither staircase does)."""
        start = int(self.packed[1][_system.OFF_P])
        return slice(start, start + self.law.kernel_params().size)

    def outputs(self, times, states) -> tuple[np.ndarray, ...]:
        """Friction force, sliding velocity, speed, normal force and ``dy/dt`` at samples.

        Parameters
        ----------
        times : ndarray (k,)
        states : ndarray (k, n_states)

        Returns
        -------
        (friction_force [N], relative_velocity [m/s], speed [rad/s], normal_force [N],
        state_rates (k, n_states))
        """
        times = np.ascontiguousarray(times, dtype=float)
        n = times.size
        fr, vel, spd, nf = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        dy = np.empty((n, self.n_states))
        _system.outputs(times, np.ascontiguousarray(states), *self.packed, fr, vel, spd, nf, dy)
        return fr, vel, spd, nf, dy

    def jacobians_at(self, speeds, normal_forces, states) -> np.ndarray:
        """Analytic Jacobians at a batch of (speed, normal force, state) points."""
        ensure_compiled(("stability",))
        speeds = np.ascontiguousarray(speeds, dtype=float)
        forces = np.ascontiguousarray(normal_forces, dtype=float)
        states = np.ascontiguousarray(states, dtype=float)
        n = states.shape[1]
        jac = np.empty((forces.size, n, n))
        _system.jacobians_at(*self.packed, speeds, forces, states, jac)
        return jac

    @property
    def n_states(self) -> int:
        return self.mechanics.n_states + self.law.n_states

    def breaks(self, t0: float, t1: float) -> np.ndarray:
        """Schedule knots strictly inside ``(t0, t1)``: the inputs have kinks there."""
        st, _, ft, _ = _system.unpack_schedules(*self.packed)
        knots = np.union1d(st, ft)
        return np.ascontiguousarray(knots[(knots > t0) & (knots < t1)])

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``f(t, y)`` (for checks and tests; the kernels call the compiled one)."""
        y = np.ascontiguousarray(y, dtype=float)
        dy = np.empty_like(y)
        ensure_compiled(("stability",))
        _system.rhs(float(t), y, *self.packed, dy)
        return dy

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Analytic ``df/dy`` at ``(t, y)``."""
        y = np.ascontiguousarray(y, dtype=float)
        jac = np.empty((y.size, y.size))
        ensure_compiled(("stability",))
        _system.jacobian(float(t), y, *self.packed, jac)
        return jac

    def sliding_velocity(self, t: float, y: np.ndarray) -> float:
        ensure_compiled(("stability",))
        return float(
            _system.sliding_velocity(float(t), np.ascontiguousarray(y, float), *self.packed)
        )

    def typical_scales(self) -> np.ndarray:
        """A magnitude per state, for absolute tolerances: statics under the largest force.

        Positions: deflection under the largest friction force; rates: the
        sliding speed mapped through the structure; friction states: their
        deflections under that force.
        """
        mech = self.mechanics
        n_max = max(max(self.normal_force.values), 1e-9)
        w_max = max(max(abs(v) for v in self.speed.values), 1e-6)
        f_c = max(self.law.break_away_force(n_max), 1e-9)
        q = np.abs(np.linalg.solve(mech.stiffness, mech.force_vector * f_c))
        q[0] = max(q[0], w_max * 1e-3)
        omega = np.sqrt(np.abs(np.diag(mech.stiffness) / np.diag(mech.mass)))
        qd = np.maximum(omega * q, 0.0)
        qd[0] = max(qd[0], w_max)
        qd[1:] = np.maximum(qd[1:], w_max * mech.radius * 1e-3)
        scales = [q, qd]
        law = self.law
        if law.n_states:
            scales.append(np.asarray(law.state_scales(f_c), dtype=float))
        return np.concatenate(scales)


@dataclass(frozen=True)
class Segment:
    """What one call of :func:`integrate` produced.

    Attributes
    ----------
    t_end : float
        Where the integration stopped [s] (``t1`` or the event time).
    y_end : ndarray (n,)
    samples : ndarray (k, n)
        States at the requested sample times (rows ``< n_samples`` filled).
    n_samples : int
    event : bool
        True if it stopped where the sliding velocity crossed zero.
    status : int
    message : str
    stats : dict
        ``steps``, ``rejected``, ``nfev``, ``njev``, ``nlu``, ``last_step``.
    error_estimate : ndarray (n,)
        Error estimate of the last accepted step.
    """

    t_end: float
    y_end: np.ndarray
    samples: np.ndarray
    n_samples: int
    event: bool
    status: int
    message: str
    stats: dict
    error_estimate: np.ndarray


def integrate(
    system: CompiledSystem,
    y0,
    t0: float,
    t1: float,
    sample_times=None,
    *,
    rtol: float = 1e-8,
    atol=None,
    stop_at_zero_velocity: bool = False,
    event_level: float | None = None,
    event_direction: int = 2,
    max_steps: int = 2_000_000,
    first_step: float = 0.0,
    fixed_step: float = 0.0,
    raise_on_failure: bool = False,
    solver: Radau5 | Rodas4 | Rodas5P = DEFAULT_SOLVER,
) -> Segment:
    """Integrate a compiled brake system from ``t0`` to ``t1`` (Radau IIA by default).

    Parameters
    ----------
    system : CompiledSystem
    y0 : array_like (n,)
        Initial state.
    t0, t1 : float
        Time interval [s].
    sample_times : array_like, optional
        Increasing output times in ``[t0, t1]``; states there come from the
        dense output.
    rtol : float
        Relative tolerance.
    atol : float or array_like, optional
        Absolute tolerance per state; default ``rtol * typical_scales()``.
    stop_at_zero_velocity : bool
        Stop at the first zero crossing of the sliding velocity.
    event_level : float, optional
        Stop where the sliding velocity crosses this level [m/s] instead
        (a Poincare section); ``event_direction`` 2 either way, -1 down, +1 up.
    event_direction : int
    max_steps : int
        Step budget; exhausting it is a failure, never a hang.
    first_step : float
        Initial step [s]; 0 chooses one.
    fixed_step : float
        > 0: constant steps without error control (convergence-order checks).
    raise_on_failure : bool
        Raise :class:`~creepgroan.errors.SolverError` instead of returning a
        failed segment.
    solver : Radau5, Rodas4 or Rodas5P
        The integrator (an object with a ``kernel``), :data:`DEFAULT_SOLVER`
        unless given.
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    n = system.n_states
    if y0.shape != (n,):
        raise SolverError("integrate", f"initial state needs {n} entries, got {y0.shape}")
    if not np.all(np.isfinite(y0)):
        raise SolverError("integrate", f"initial state is not finite: {y0}")
    if not t1 > t0:
        raise SolverError("integrate", f"needs t1 > t0, got t0 = {t0}, t1 = {t1}")
    if not 0 < rtol < 1:
        raise SolverError("integrate", f"rtol must lie in (0, 1), got {rtol}")
    if atol is None:
        atol_arr = rtol * system.typical_scales()
    else:
        atol_arr = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).copy()
    if sample_times is None:
        sample_times = np.empty(0)
    sample_times = np.ascontiguousarray(sample_times, dtype=float)
    samples = np.empty((sample_times.size, n))
    y_end = np.empty(n)
    err = np.zeros(n)
    stats = np.zeros(8)
    group = getattr(solver, "kernel_group", None)
    if group is not None:
        ensure_compiled((group,))
    status, k = solver.kernel(
        *system.packed,
        y0,
        float(t0),
        float(t1),
        system.breaks(t0, t1),
        sample_times,
        0,
        float(rtol),
        np.ascontiguousarray(atol_arr),
        float(first_step),
        int(max_steps),
        float(fixed_step),
        _event_mode(stop_at_zero_velocity, event_level, event_direction),
        0.0 if event_level is None else float(event_level),
        samples,
        y_end,
        err,
        stats,
    )
    message = STATUS_MESSAGES.get(int(status), f"status {status}")
    seg = Segment(
        t_end=float(stats[5]),
        y_end=y_end,
        samples=samples,
        n_samples=int(k),
        event=bool(stats[7] > 0),
        status=int(status),
        message=message,
        stats={
            "steps": int(stats[0]),
            "rejected": int(stats[1]),
            "nfev": int(stats[2]),
            "njev": int(stats[3]),
            "nlu": int(stats[4]),
            "last_step": float(stats[6]),
        },
        error_estimate=err,
    )
    if raise_on_failure and status != 0:
        raise_failure(seg, system, solver.label)
    return seg


def _event_mode(stop_at_zero: bool, level: float | None, direction: int) -> int:
    if level is None and not stop_at_zero:
        return 0
    if direction not in (2, -1, 1):
        raise SolverError("integrate", f"event_direction must be 2, -1 or +1, got {direction}")
    return direction


def raise_failure(seg: Segment, system: CompiledSystem, label: str = "Radau") -> None:
    names = system.mechanics.state_names + system.law.state_names
    state = ", ".join(f"{nm}={v:.6g}" for nm, v in zip(names, seg.y_end, strict=False))
    raise SolverError(
        "solver",
        f"{label} integration failed at t = {seg.t_end:.9g} s: {seg.message} "
        f"(after {seg.stats['steps']} steps); state: {state}",
    )
