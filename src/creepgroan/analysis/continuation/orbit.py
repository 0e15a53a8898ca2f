"""Periodic orbits by single shooting: the flow over a period mesh, Newton, Floquet multipliers.

An orbit of period ``T`` through ``y0`` solves ``y(T; y0) = y0`` with one phase
condition fixing where on the orbit ``y0`` lies. The flow comes from
:func:`creepgroan.solvers.orbits.flow_kernel` (Radau IIA on a mesh fixed in the
scaled time ``t/T``), which also returns the exact derivatives of the discrete
map: the monodromy matrix ``Phi = dy(T)/dy0``, whose eigenvalues are the Floquet
multipliers (one of them is 1, the shift along the orbit), and ``dy(T)/dT``.
The mesh is refined where the step's error estimate exceeds the tolerance and
coarsened where it lies far below it, then kept while Newton iterates, so that
the residual is a smooth function of the unknowns.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from creepgroan.errors import SolverError
from creepgroan.solvers.kernels import ensure_compiled
from creepgroan.solvers.orbits import RADAU_C, flow_kernel

#: Nodes of the collocation polynomial of one interval (its start and the three stages).
_NODES = np.concatenate([[0.0], RADAU_C])


@dataclass(frozen=True)
class Flow:
    """One integration over the mesh."""

    end: np.ndarray
    nodes: np.ndarray
    stages: np.ndarray
    sensitivity: np.ndarray | None
    errors: np.ndarray
    kinks: np.ndarray
    tau: np.ndarray
    crossings: np.ndarray
    state_errors: np.ndarray
    sensitivity_errors: np.ndarray | None

    def with_tolerances(self, rtol: float, sens_tol: float) -> Flow:
        """The flow with its ``errors`` combined for other tolerances."""
        if self.sensitivity_errors is None:
            return self
        errors = np.maximum(self.state_errors, self.sensitivity_errors * (rtol / sens_tol))
        return dataclasses.replace(self, errors=errors)


def flow(
    system, y0, period: float, tau, scale, sensitivities: bool = True, shifted=None, dp=1.0,
    rtol: float | None = None, sens_tol: float | None = None,
) -> Flow:  # fmt: skip
    """``y(T)`` from ``y0`` over the mesh ``tau`` (and ``[Phi | dy/dT | dy/dp]``).

    ``shifted``: the system at the parameter plus ``dp`` (default: ``system`` itself,
    so the last column is zero). ``rtol``: the mesh's tolerance; given, the errors are
    the larger of the states' estimate and the variational equation's, the latter
    measured in ``sens_tol`` (default ``SENSITIVITY_TOL``; so both compare with ``rtol``).
    """
    ensure_compiled(("orbits",))
    y0 = np.ascontiguousarray(y0, dtype=float)
    n = y0.size
    tau = np.ascontiguousarray(tau, dtype=float)
    m = tau.size - 1
    nodes = np.empty((m + 1, n))
    stages = np.empty((m, 3, n))
    sens = np.empty((n, n + 2))
    shifted = system if shifted is None else shifted
    if not np.array_equal(shifted.packed[1], system.packed[1]):
        raise SolverError("orbit", "the shifted system has another layout")
    err = np.empty(2 * m if sensitivities else m)
    status = flow_kernel(
        *system.packed, y0, float(period), tau, np.ascontiguousarray(scale, dtype=float),
        bool(sensitivities), shifted.packed[0], float(dp), nodes, stages, sens, err,
    )  # fmt: skip
    if status != 0:
        where = "a non-finite state" if status < 0 else f"no convergence in interval {status - 1}"
        raise SolverError("orbit", f"the flow over one period failed: {where}")
    # intervals where the sliding velocity changes sign: the Jacobian jumps there (|v|)
    v_nodes = sliding_velocities(system, nodes)
    v_st = sliding_velocities(system, stages.reshape(3 * m, n)).reshape(m, 3)
    allv = np.concatenate([v_nodes[:-1, None], v_st], axis=1)
    kinks = (allv.min(axis=1) < 0) & (allv.max(axis=1) > 0)
    crossings = np.full(m, np.nan)
    frac = np.concatenate([[0.0], RADAU_C])
    for k in np.flatnonzero(kinks):
        # the root of the cubic collocation polynomial of v in the bracketing sub-interval
        v = allv[k]
        j = int(np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0])
        at = frac[j] + (frac[j + 1] - frac[j]) * v[j] / (v[j] - v[j + 1])
        roots = np.roots(np.polyfit(frac, v, 3))
        real = roots[np.abs(roots.imag) < 1e-9].real
        inside = real[(real >= frac[j]) & (real <= frac[j + 1])]
        if inside.size:
            at = float(inside[np.argmin(np.abs(inside - at))])
        crossings[k] = tau[k] + at * (tau[k + 1] - tau[k])
    errors = err[:m]
    sens_errors = err[m:] if sensitivities else None
    if sensitivities and rtol is not None:
        # the monodromy matrix to sens_tol, whatever the states' tolerance
        tol = SENSITIVITY_TOL if sens_tol is None else sens_tol
        errors = np.maximum(errors, sens_errors * (rtol / tol))
    return Flow(
        nodes[-1].copy(), nodes, stages, sens if sensitivities else None, errors, kinks, tau,
        crossings, err[:m], sens_errors,
    )  # fmt: skip


#: Tolerance of the variational equation's local error estimate (scaled monodromy
#: columns) where none is given; the continuation adapts its own to the trivial multiplier.
SENSITIVITY_TOL = 1e-5


#: Longest interval (in t/T) a merge may make: the amplitude and the least sliding
#: velocity are read off the collocation polynomials, which need this resolution.
MAX_INTERVAL = 1.0 / 80.0

#: Longest interval (in t/T) allowed where the sliding velocity changes sign.
KINK_WIDTH = 1e-6


def adapt_mesh(tau: np.ndarray, fl: Flow, rtol: float) -> np.ndarray:
    """Split intervals whose error estimate exceeds ``rtol``, merge pairs far below it.

    The embedded estimate is of third order: its local error scales as ``h^4``. An
    interval where the sliding velocity changes sign (the Jacobian jumps with ``|v|``,
    which the estimate does not see) gets an interval of ``KINK_WIDTH`` around the sign
    change (interpolated from the nodes and stages).
    """
    errors, kinks = fl.errors, fl.kinks
    if tau.size != errors.size + 1:
        raise ValueError("adapt_mesh: the flow was computed on another mesh")
    dt = np.diff(tau)
    out = [0.0]
    k = 0
    m = errors.size
    while k < m:
        e = errors[k]
        if kinks[k] and dt[k] > KINK_WIDTH:
            # an interval of KINK_WIDTH around the estimated sign change
            # graded towards it (in case the estimate misses the interval)
            tc = float(np.clip(fl.crossings[k], tau[k], tau[k + 1]))
            offsets = 0.45 * KINK_WIDTH * 4.0 ** np.arange(4)
            pts = np.concatenate([tc - offsets[::-1], tc + offsets])
            pts = pts[(pts > tau[k] + 1e-3 * KINK_WIDTH) & (pts < tau[k + 1] - 1e-3 * KINK_WIDTH)]
            out.extend(pts)
            out.append(tau[k + 1])
            k += 1
        elif not np.isfinite(e) or e > rtol:
            pieces = 2 if not np.isfinite(e) else int(np.ceil(1.3 * (e / rtol) ** 0.25))
            pieces = max(2, min(pieces, 16))
            out.extend(np.linspace(tau[k], tau[k + 1], pieces + 1)[1:])
            k += 1
        elif (
            k + 1 < m
            and e < 2e-3 * rtol
            and errors[k + 1] < 2e-3 * rtol
            and not (kinks[k] or kinks[k + 1])
            and dt[k] + dt[k + 1] <= MAX_INTERVAL
        ):
            out.append(tau[k + 2])
            k += 2
        else:
            out.append(tau[k + 1])
            k += 1
    out[-1] = 1.0
    return graded(np.asarray(out))


#: Largest ratio of neighbouring intervals: features that move along the branch (the
#: stick-slip transitions) still find a fine mesh around them at the next orbit.
GRADING = 2.0


def graded(tau: np.ndarray) -> np.ndarray:
    """``tau`` with every interval split that is longer than ``GRADING`` times a
    neighbour."""
    for _ in range(64):
        dt = np.diff(tau)
        nb = np.minimum(np.append(dt[1:], np.inf), np.insert(dt[:-1], 0, np.inf))
        pieces = np.ceil(dt / (GRADING * nb)).astype(int)
        pieces = np.clip(pieces, 1, 8)
        if np.all(pieces == 1):
            return tau
        idx = np.repeat(np.arange(dt.size), pieces)
        first = np.repeat(np.cumsum(pieces) - pieces, pieces)
        j = np.arange(idx.size) - first + 1
        new = tau[idx] + dt[idx] * (j / pieces[idx])
        new[np.cumsum(pieces) - 1] = tau[1:]  # the old nodes exactly
        tau = np.concatenate([tau[:1], new])
    return tau


def too_coarse(tau: np.ndarray, fl: Flow, rtol: float) -> bool:
    """Whether some interval's error exceeds ``rtol`` (or a sign change of the sliding
    velocity lies in a long interval)."""
    errors = fl.errors
    if not np.all(np.isfinite(errors)) or errors.max() > rtol:
        return True
    return bool(np.any(fl.kinks & (np.diff(tau) > KINK_WIDTH)))


def needs_adapting(tau: np.ndarray, fl: Flow, rtol: float) -> bool:
    """Whether the mesh is too coarse somewhere or needlessly fine in many places."""
    errors = fl.errors
    if not np.all(np.isfinite(errors)) or errors.max() > rtol:
        return True
    if np.any(fl.kinks & (np.diff(tau) > KINK_WIDTH)):
        return True
    fine = errors < 2e-3 * rtol
    dt = np.diff(tau)
    pairs = fine[:-1] & fine[1:] & (dt[:-1] + dt[1:] <= MAX_INTERVAL)
    return bool(np.count_nonzero(pairs) > 0.25 * errors.size)


def dense_states(fl: Flow, tau: np.ndarray, points: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Scaled times and states at the nodes and stages (``points`` > 0: that many more
    per interval from the collocation polynomial)."""
    m = fl.stages.shape[0]
    dt = np.diff(tau)
    if points <= 0:
        t = (tau[:-1, None] + dt[:, None] * _NODES[None, :3]).ravel()
        y = np.concatenate([fl.nodes[:-1, None, :], fl.stages[:, :2, :]], axis=1)
        t = np.append(t, 1.0)
        return t, np.vstack([y.reshape(3 * m, -1), fl.nodes[-1:]])
    s = np.linspace(0.0, 1.0, points + 1)[:-1]
    basis = _lagrange(_NODES, s)  # (points, 4)
    pts = np.concatenate([fl.nodes[:-1, None, :], fl.stages], axis=1)  # (m, 4, n)
    y = np.einsum("pj,mjn->mpn", basis, pts)
    t = (tau[:-1, None] + dt[:, None] * s[None, :]).ravel()
    return np.append(t, 1.0), np.vstack([y.reshape(m * points, -1), fl.nodes[-1:]])


def _lagrange(nodes: np.ndarray, s: np.ndarray) -> np.ndarray:
    out = np.ones((s.size, nodes.size))
    for j, xj in enumerate(nodes):
        for i, xi in enumerate(nodes):
            if i != j:
                out[:, j] *= (s - xi) / (xj - xi)
    return out


def sliding_velocities(system, states: np.ndarray) -> np.ndarray:
    """Sliding velocity ``v = r Omega0 + c . x`` [m/s] of state rows (constant inputs)."""
    mech = system.mechanics
    nm = mech.n_states
    return mech.radius * float(system.speed(0.0)) + states[:, :nm] @ mech.velocity_output


class FloquetStability:
    """Stability from the Floquet multipliers ``multipliers`` of a periodic orbit (a mixin).

    The trivial multiplier (the one nearest 1, the perturbation along the orbit) is left out.
    """

    multipliers: np.ndarray

    @property
    def nontrivial(self) -> np.ndarray:
        """The multipliers without the trivial one."""
        k = int(np.argmin(np.abs(self.multipliers - 1.0)))
        return np.delete(self.multipliers, k)

    @property
    def stable(self) -> bool:
        """All nontrivial multipliers inside the unit circle."""
        return bool(np.all(np.abs(self.nontrivial) < 1.0))

    @property
    def unstable_count(self) -> int:
        return int(np.count_nonzero(np.abs(self.nontrivial) > 1.0))


@dataclass(frozen=True)
class Orbit(FloquetStability):
    """A periodic orbit of one system.

    Attributes
    ----------
    parameter : float
        The family's parameter value.
    period : float
        [s].
    state : ndarray (n,)
        The state at ``t = 0``.
    tau : ndarray (M + 1,)
        The mesh in ``t / T``.
    monodromy : ndarray (n, n)
    multipliers : ndarray (complex)
        Floquet multipliers, by decreasing modulus.
    trivial : complex
        The multiplier of the shift along the orbit (nearest to 1).
    amplitude : float
        Peak-to-peak torsion angle [rad].
    min_speed : float
        Least sliding velocity over the orbit [m/s].
    mean_angle : float
        Mean torsion angle [rad].
    error : float
        Largest scaled error estimate of the mesh intervals.
    """

    parameter: float
    period: float
    state: np.ndarray
    tau: np.ndarray
    monodromy: np.ndarray
    multipliers: np.ndarray
    trivial: complex
    amplitude: float
    min_speed: float
    error: float


def orbit_measures(system, fl: Flow, tau: np.ndarray) -> tuple[float, float]:
    """Peak-to-peak torsion angle [rad] and least sliding velocity [m/s] over the orbit."""
    _, y = dense_states(fl, tau, points=12)
    v = sliding_velocities(system, y)
    return float(np.ptp(y[:, 0])), float(v.min())


def make_orbit(p, period, y0, tau, fl: Flow, system) -> Orbit:
    phi = fl.sensitivity[:, : fl.sensitivity.shape[0]]
    mult = np.linalg.eigvals(phi)
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    trivial = mult[int(np.argmin(np.abs(mult - 1.0)))]
    amp, vmin = orbit_measures(system, fl, tau)
    return Orbit(
        parameter=float(p), period=float(period), state=np.asarray(y0, float).copy(),
        tau=tau.copy(), monodromy=phi.copy(), multipliers=mult, trivial=complex(trivial),
        amplitude=amp, min_speed=vmin, error=float(fl.errors.max()),
    )  # fmt: skip
