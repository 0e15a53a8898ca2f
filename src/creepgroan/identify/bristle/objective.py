"""The objective W(X) of Eq. 4.2 and the parallel evaluation of populations in worker
processes (seeded: the result does not depend on the number of workers).
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import pickle
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from creepgroan.friction import Bristle
from creepgroan.identify.bristle.parameters import SearchSpace
from creepgroan.identify.bristle.record import (
    Record,
    _record_mechanics,
    initial_values,
    record_initial_state,
)
from creepgroan.models import BrakeModel, Schedule
from creepgroan.solvers.smooth import CompiledSystem, integrate

# ---------------------------------------------------------------------------------------------
# the objective W(X) of Eq. 4.2


class BristleObjective:
    """``W(X)`` of Eq. 4.2 for one record and one structure (picklable, for workers).

    Parameters
    ----------
    model : BrakeModel
        The structure (and, if bristle, ``alpha`` and ``sigma2``, which stay fixed).
    record : Record
    rtol : float
        Relative tolerance of the integrator for each evaluation.
    initial_fit : int, optional
        See :func:`initial_values`.
    shaft_damping : bool
        See :func:`record_initial_state`.
    """

    def __init__(
        self,
        model: BrakeModel,
        record: Record,
        *,
        rtol: float = 1e-6,
        initial_fit: int | None = None,
        shaft_damping: bool = True,
    ) -> None:
        self.mechanics = _record_mechanics(model)
        law = model.friction
        self.exponent = float(law.stribeck_exponent) if isinstance(law, Bristle) else 1.0
        self.viscous = float(law.viscous_damping) if isinstance(law, Bristle) else 0.0
        self.record = record
        self.rtol = float(rtol)
        self.shaft_damping = bool(shaft_damping)
        shaft = model.structure.shaft
        #: ``omega0 = sqrt(k_theta / I)`` [rad/s], the angle weight of Eq. 4.2.
        self.omega0 = float(np.sqrt(shaft.stiffness / shaft.inertia))
        self.angle0, self.rate0 = initial_values(record, initial_fit)
        self._speed = Schedule.coerce(record.speed)
        self._force = Schedule.coerce(record.normal_force)
        self.max_steps = 40 * record.n_samples + 20_000
        # A failed simulation scores as badly as three times a model that does not move.
        const = np.concatenate(
            [self.omega0 * (record.angle - self.angle0), record.rate - self.rate0]
        )
        self.failure_residuals = 3.0 * const

    def law(self, x) -> Bristle:
        """The bristle law of ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)``."""
        mu_d, dmu, v_s, s0, s1 = (float(v) for v in x)
        return Bristle(
            mu_static=mu_d + max(dmu, 0.0),
            mu_dynamic=mu_d,
            stribeck_velocity=v_s,
            stribeck_exponent=self.exponent,
            bristle_stiffness=s0,
            bristle_damping=s1,
            viscous_damping=self.viscous,
        )

    def system(self, x) -> CompiledSystem:
        return CompiledSystem.from_parts(self.mechanics, self.law(x), self._speed, self._force)

    def initial_state(self, x, initial: tuple[float, float] | None = None) -> np.ndarray:
        """Eq. 4.3 for the law of ``X``; ``initial = (dtheta0, dtheta_dot0)`` overrides the
        record's denoised first samples."""
        a0, r0 = (self.angle0, self.rate0) if initial is None else initial
        return record_initial_state(
            self.mechanics,
            self.law(x),
            float(a0),
            float(r0),
            self.record.normal_force,
            shaft_damping=self.shaft_damping,
        )

    def simulate(
        self, x, rtol: float | None = None, initial: tuple[float, float] | None = None
    ) -> np.ndarray | None:
        """States at the record's times, or None if the integration failed.

        Parameters
        ----------
        x : array_like (5,)
            ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)``.
        rtol : float, optional
            Integrator tolerance (default the objective's).
        initial : (float, float), optional
            ``(dtheta0, dtheta_dot0)`` of Eq. 4.3 instead of the record's.
        """
        system = self.system(x)
        y0 = self.initial_state(x, initial)
        t = self.record.time
        seg = integrate(
            system,
            y0,
            t[0],
            t[-1],
            t,
            rtol=self.rtol if rtol is None else float(rtol),
            max_steps=self.max_steps,
        )
        if seg.status != 0 or seg.n_samples != t.size or not np.all(np.isfinite(seg.samples)):
            return None
        return seg.samples

    def residuals(
        self, x, rtol: float | None = None, initial: tuple[float, float] | None = None
    ) -> np.ndarray:
        """The residual vector ``e`` of Eq. 4.2 (its norm is ``W``).

        ``e = [omega0 (dtheta_exp - dtheta_sim), dtheta_dot_exp - dtheta_dot_sim]``;
        a failed integration returns :attr:`failure_residuals`.
        """
        states = self.simulate(x, rtol, initial)
        if states is None:
            return self.failure_residuals
        m = self.mechanics.n_positions
        return np.concatenate(
            [
                self.omega0 * (self.record.angle - states[:, 0]),
                self.record.rate - states[:, m],
            ]
        )

    def __call__(
        self, x, rtol: float | None = None, initial: tuple[float, float] | None = None
    ) -> float:
        """``W(X)`` of Eq. 4.2 [rad/s] (arguments as :meth:`simulate`)."""
        return float(np.sqrt(np.sum(self.residuals(x, rtol, initial) ** 2)))


# ---------------------------------------------------------------------------------------------
# parallel evaluation of populations


_WORKER: dict = {}


def _install(objective: BristleObjective, space: SearchSpace) -> None:
    _WORKER["objective"] = objective
    _WORKER["space"] = space


def _install_from_file(path: str) -> None:
    # The problem travels through a file, not the spawn pipe: a worker that dies while
    # starting must not leave the parent blocked writing a large pickle into that pipe.

    with open(path, "rb") as fh:
        objective, space = pickle.load(fh)
    _install(objective, space)


def _evaluate_chunk(u: np.ndarray) -> np.ndarray:
    objective, space = _WORKER["objective"], _WORKER["space"]
    return np.array([objective(space.to_physical(row)) for row in u])


class _Evaluator:
    """Evaluates batches of unit-cube points in ``workers`` processes (this one included).

    A batch is cut into ``workers`` chunks: ``workers - 1`` go to worker
    processes (started with ``spawn``, each importing creepgroan and loading
    the cached kernels once), the first is evaluated here meanwhile. Results
    do not depend on the number of workers: each point is evaluated alone and
    the batch is put back together in order.
    """

    def __init__(self, objective, space, workers: int, progress, budget: int, shared=None):
        self.objective = objective
        self.space = space
        self.workers = int(workers)
        self.progress = progress
        #: ``{"W": best so far}``, updated for whoever shows it (the progress bar).
        self.shared = {} if shared is None else shared
        self.budget = int(budget)
        self.n_evaluations = 0
        self.best = math.inf
        self.best_u: np.ndarray | None = None
        self._pool: ProcessPoolExecutor | None = None
        self._problem_file: str | None = None

    def __enter__(self) -> _Evaluator:
        _install(self.objective, self.space)
        if self.workers > 1:
            fd, self._problem_file = tempfile.mkstemp(prefix="creepgroan-identify-", suffix=".pkl")
            with os.fdopen(fd, "wb") as fh:
                pickle.dump((self.objective, self.space), fh)
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers - 1,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_install_from_file,
                initargs=(self._problem_file,),
            )
        return self

    def __exit__(self, *exc) -> None:
        self._close_pool()

    def _close_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        path = getattr(self, "_problem_file", None)
        if path is not None:
            with contextlib.suppress(OSError):
                os.unlink(path)
            self._problem_file = None

    def __call__(self, u) -> np.ndarray:
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if self._pool is None or len(u) < 2:
            f = _evaluate_chunk(u)
        else:
            chunks = np.array_split(u, min(self.workers, len(u)))
            try:
                futures = [self._pool.submit(_evaluate_chunk, c) for c in chunks[1:]]
                here = _evaluate_chunk(chunks[0])
                f = np.concatenate([here, *(fut.result() for fut in futures)])
            except BrokenProcessPool:
                # A worker died (killed, out of memory): finish in this process; every
                # point is evaluated alone, so the result is the same.
                warnings.warn(
                    "identify: a worker process died (killed, out of memory, or a script "
                    "without `if __name__ == '__main__':`); continuing in this process",
                    RuntimeWarning,
                    stacklevel=2,
                )
                self._close_pool()
                f = _evaluate_chunk(u)
        self.n_evaluations += len(u)
        i = int(np.argmin(f))
        if f[i] < self.best:
            self.best, self.best_u = float(f[i]), u[i].copy()
        self.shared["W"] = self.best
        if self.progress is not None:
            self.progress(self.n_evaluations, self.budget)
        return f
