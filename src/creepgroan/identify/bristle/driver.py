"""The bristle identification itself (:func:`identify_bristle`): global search, least-squares
polish with the initial state as nuisance, uncertainty, and its result object.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.optimize import least_squares

from creepgroan.errors import ParameterError
from creepgroan.friction import Bristle
from creepgroan.identify.bristle.objective import BristleObjective, _Evaluator
from creepgroan.identify.bristle.optimisers import _method
from creepgroan.identify.bristle.parameters import PARAMETERS, SearchSpace
from creepgroan.identify.bristle.record import (
    Record,
    check_stick_start,
    default_bounds,
    prepare_record,
)
from creepgroan.identify.bristle.uncertainty import ParameterEstimate, _jacobian, _uncertainty
from creepgroan.io.model_file import loads_model
from creepgroan.models import BrakeModel, Operating, Schedule
from creepgroan.models.brake import BAR
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress, ProgressBar

# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class BristleIdentification:
    """The identified bristle law with its fit and uncertainty.

    Attributes
    ----------
    x : ndarray (5,)
        ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)``.
    estimates : tuple of ParameterEstimate
        Per parameter, in the order of ``X``.
    objective : float
        ``W(X)`` at the result (after the polish) [rad/s].
    objective_global : float
        ``W`` at the global method's best point.
    correlation : ndarray (5, 5)
        Correlation matrix of the estimates (natural coordinates).
    residual_rms : tuple of float
        RMS of ``dtheta_exp - dtheta_sim`` [rad] and of the rates [rad/s].
    autocorrelation : float
        Integrated autocorrelation time of the residuals (covariance inflation).
    method : str
    seed : int
    n_evaluations : int
        Simulations, global search and polish together.
    elapsed : float
        Wall time [s].
    history : ndarray (k, 2)
        ``(evaluations, best W)`` per generation (Fig. 4.4 (b)).
    model : BrakeModel
        The template model (structure; its friction is replaced).
    record : Record
    space : SearchSpace
    simulated : ndarray (n, n_states)
        Simulated states at the record's times.
    initial_state : ndarray (n_states,)
        The initial state of Eq. 4.3 the fit started from (angle and rate as estimated).
    """

    x: np.ndarray
    estimates: tuple[ParameterEstimate, ...]
    objective: float
    objective_global: float
    correlation: np.ndarray
    residual_rms: tuple[float, float]
    autocorrelation: float
    method: str
    seed: int
    n_evaluations: int
    elapsed: float
    history: np.ndarray
    model: BrakeModel
    record: Record
    space: SearchSpace
    simulated: np.ndarray = field(repr=False)
    initial_state: np.ndarray = field(repr=False)

    @property
    def parameters(self) -> dict[str, float]:
        """The identified law's fields (``mu_static``, ``mu_dynamic``, ...)."""
        return self.friction().to_dict()

    @property
    def weakly_determined(self) -> dict[str, bool]:
        """Parameter name -> whether the record leaves it weakly determined."""
        return {e.name: e.weakly_determined for e in self.estimates}

    def friction(self) -> Bristle:
        """The identified :class:`~creepgroan.friction.Bristle` law."""
        mu_d, dmu, v_s, s0, s1 = (float(v) for v in self.x)
        law = self.model.friction
        return Bristle(
            mu_static=mu_d + dmu,
            mu_dynamic=mu_d,
            stribeck_velocity=v_s,
            stribeck_exponent=float(getattr(law, "stribeck_exponent", 1.0)),
            bristle_stiffness=s0,
            bristle_damping=s1,
            viscous_damping=float(getattr(law, "viscous_damping", 0.0)),
        )

    def to_model(self, name: str | None = None) -> BrakeModel:
        """A complete :class:`~creepgroan.models.BrakeModel`: the structure, the identified
        law and the record's operating point (pressure in bar where the record has it, with
        the pressure area that reproduces the record's normal force)."""
        rec = self.record
        area = self.model.pressure_area
        if rec.pressure is not None and rec.pressure > 0:
            area = rec.normal_force / (rec.pressure * BAR)
            operating = Operating(
                Schedule.coerce(rec.speed), pressure=Schedule.coerce(rec.pressure)
            )
        else:
            operating = Operating(
                Schedule.coerce(rec.speed), normal_force=Schedule.coerce(rec.normal_force)
            )
        notes = {
            "title": f"{self.model.name or 'model'} with the bristle law identified from a record",
            "source": (
                f"creepgroan identify friction: method {self.method}, seed {self.seed}, "
                f"W = {self.objective:.6g} rad/s over {rec.n_samples} samples "
                f"({rec.time[0]:.6g}..{rec.time[-1]:.6g} s)"
            ),
        }
        weak = [e.symbol for e in self.estimates if e.weakly_determined]
        if weak:
            notes["weakly_determined"] = ", ".join(weak)
        return BrakeModel(
            self.model.structure,
            self.friction(),
            operating,
            pressure_area=area,
            name=name or f"{self.model.name or 'model'}-identified",
            notes=notes,
        )

    def fit_dataset(self) -> xr.Dataset:
        """Measured and simulated angle and rate on the record's time (Fig. 4.5, 4.8)."""
        m = self.model.structure.mechanics().n_positions
        rec = self.record
        units = {"units": "rad"}
        return xr.Dataset(
            {
                "measured_torsion_angle": ("time", rec.angle, units),
                "simulated_torsion_angle": ("time", self.simulated[:, 0], units),
                "measured_torsion_rate": ("time", rec.rate, {"units": "rad/s"}),
                "simulated_torsion_rate": ("time", self.simulated[:, m], {"units": "rad/s"}),
            },
            coords={"time": ("time", rec.time, {"units": "s"})},
            attrs={"objective_W": self.objective, "method": self.method},
        )

    def model_text(self, name: str | None = None) -> str:
        """:meth:`to_model` as model-file text, checked to read back as it is."""
        identified = self.to_model(name)
        text = dump_model(identified)
        loads_model(text, identified.name)
        return text

    def summary(self) -> str:
        """The text ``creepgroan identify friction`` prints (:meth:`report`)."""
        return self.report()

    def to_dataset(self) -> xr.Dataset:
        """The fit as a Dataset (:meth:`fit_dataset`)."""
        return self.fit_dataset()

    def report(self) -> str:
        """A few lines: objective, each parameter with its 95 % interval and flag."""
        lines = [
            f"bristle identification ({self.method}, seed {self.seed}): "
            f"W = {self.objective:.6g} rad/s (global search {self.objective_global:.6g}), "
            f"{self.n_evaluations} simulations, {self.elapsed:.1f} s",
        ]
        for e in self.estimates:
            unit = f" {e.unit}" if e.unit else ""
            flag = "  weakly determined" if e.weakly_determined else ""
            if e.relative_halfwidth <= 10.0:
                band = f"95%: {e.lower:.4g}..{e.upper:.4g} (+-{100 * e.relative_halfwidth:.2g}%)"
            elif math.isfinite(e.relative_halfwidth):
                band = "95%: undetermined (wider than +-1000%)"
            else:
                band = "95%: undetermined"
            lines.append(f"  {e.symbol:<12} = {e.value:.5g}{unit}  {band}{flag}")
        return "\n".join(lines)

    def plot(self):
        """Fig. 4.5 / 4.8: measured against simulated angle and rate, and the phase portrait."""
        from creepgroan.plot.identify import plot_bristle_fit

        return plot_bristle_fit(self)


# ---------------------------------------------------------------------------------------------
# the identification


class _WithInitialState:
    """Residuals over ``v = (u, a, b)``: the unit-cube ``X`` and the initial state of Eq. 4.3.

    The record's first samples are noisy, and an initial state off by the
    noise biases the fit (the transient it starts differs); the polish
    therefore estimates ``dtheta0 = dtheta0_fit + a s_angle`` and
    ``dtheta_dot0 = dtheta_dot0_fit + b s_rate`` with the parameters
    (``s`` = 1 % of each channel's peak-to-peak, about the noise of a rig record).
    """

    def __init__(self, objective: BristleObjective, space: SearchSpace) -> None:
        rec = objective.record
        self.objective = objective
        self.space = space
        self.s_angle = max(1e-2 * float(np.ptp(rec.angle)), 1e-12)
        self.s_rate = max(1e-2 * float(np.ptp(rec.rate)), 1e-12)
        self.n_calls = 0

    def split(self, v) -> tuple[np.ndarray, tuple[float, float]]:
        v = np.asarray(v, dtype=float)
        p = len(PARAMETERS)
        u = np.clip(v[:p], 0.0, 1.0)
        init = (
            self.objective.angle0 + v[p] * self.s_angle,
            self.objective.rate0 + v[p + 1] * self.s_rate,
        )
        return u, init

    def residuals(self, v, rtol: float) -> np.ndarray:
        self.n_calls += 1
        u, init = self.split(v)
        return self.objective.residuals(self.space.to_physical(u), rtol, init)


def _polish(problem: _WithInitialState, v0, rtol: float, max_nfev: int):
    """Least squares on the residual vector from ``v0``, with central-difference Jacobians."""

    p = len(PARAMETERS)
    lower = np.concatenate([np.zeros(p), [-np.inf, -np.inf]])
    upper = np.concatenate([np.ones(p), [np.inf, np.inf]])
    cache: dict[bytes, np.ndarray] = {}

    def fun(v):
        key = np.asarray(v, dtype=float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residuals(v, rtol)
        return cache[key]

    def jac(v):
        return _jacobian(problem, v, rtol, fun(v), central=False)[1]

    return least_squares(
        fun,
        np.clip(v0, lower, upper),
        jac=jac,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        xtol=1e-8,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=max_nfev,
    )


def identify_bristle(
    data: xr.Dataset | Record,
    model: BrakeModel,
    *,
    method: str | object = "cma",
    seed: int = 0,
    window: tuple[float, float] | str | None = None,
    bounds: SearchSpace | Mapping[str, tuple[float, float]] | None = None,
    workers: int = 1,
    rtol: float = 1e-5,
    polish: bool = True,
    polish_rtol: float = 1e-7,
    polish_evaluations: int = 60,
    initial_fit: int | None = None,
    shaft_damping: bool = True,
    weak_threshold: float = 0.3,
    require_stick_start: bool = True,
    progress: bool | Progress | None = None,
) -> BristleIdentification:
    """Identify ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` from a record (thesis 4.2).

    Minimises ``W(X)`` of Eq. 4.2 by a global method, then polishes by least
    squares on the residual vector and estimates the uncertainty at the
    optimum (module docstring).

    Parameters
    ----------
    data : xarray.Dataset or Record
        The record (see :func:`prepare_record`); it must start in a stick phase (Eq. 4.3).
    model : BrakeModel
        Structure (any kind) and operating point where the record lacks one;
        a bristle law there supplies ``alpha`` and ``sigma2`` (else 1 and 0).
    method : {"cma", "ga-100", "de", "ga"} or a method object
        Global method (:data:`METHODS`; ``docs/identification.md`` compares them); an object such as
        ``GeneticAlgorithm(generations=50)`` sets its options.
    seed : int
        Seed of every random choice: same seed, same result.
    window : (t0, t1) or "T0:T1", optional
        Time window [s] of the record to fit.
    bounds : SearchSpace or mapping, optional
        The search box, or replacements ``{name: (lo, hi)}`` for some of
        :func:`default_bounds`' entries.
    workers : int
        Worker processes for the evaluations of a population (1: in process).
    rtol : float
        Integrator tolerance during the global search.
    polish : bool
        Polish the global optimum by least squares.
    polish_rtol : float
        Integrator tolerance of the polish and the uncertainty estimate.
    polish_evaluations : int
        Residual evaluations the polish may spend.
    initial_fit : int, optional
        Samples of the polynomial fit that denoises the initial state (:func:`initial_values`).
    shaft_damping : bool
        Initial friction force with the shaft damping torque (:func:`record_initial_state`).
    weak_threshold : float
        Relative 95 % half-width above which a parameter is weakly determined.
    require_stick_start : bool
        Refuse a record that does not start in a stick phase (:func:`check_stick_start`).
    progress : bool or callable, optional
        True: a :class:`creepgroan.progress.ProgressBar` on stderr; a callable is called
        ``progress(evaluations, budget)`` (:mod:`creepgroan.progress`).

    Returns
    -------
    BristleIdentification
    """
    t_start = _time.perf_counter()
    record = data if isinstance(data, Record) else prepare_record(data, model, window=window)
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool):
        raise ParameterError("seed", f"expected an integer, got {seed!r}")
    if not isinstance(workers, int | np.integer) or workers < 1:
        raise ParameterError("workers", f"expected an integer >= 1, got {workers!r}")
    for key, value in (("rtol", rtol), ("polish_rtol", polish_rtol)):
        if not 0 < value < 1:
            raise ParameterError(key, f"must lie in (0, 1), got {value}")
    if isinstance(bounds, SearchSpace):
        space = bounds
    else:
        space = default_bounds(record, model)
        if bounds:
            space = space.with_bounds(bounds)
    if require_stick_start:
        check_stick_start(record, initial_fit)
    algo = _method(method)
    objective = BristleObjective(
        model, record, rtol=rtol, initial_fit=initial_fit, shaft_damping=shaft_damping
    )
    dim = len(PARAMETERS)
    best = {"W": math.inf}
    bar = ProgressBar(f"identify ({algo.name})", "sim", lambda: f"W={best['W']:.4g}")
    if progress is True:
        progress = bar
    elif progress is False:
        progress = None
    rng = np.random.default_rng(int(seed))
    with bar, _Evaluator(objective, space, workers, progress, algo.budget(dim), best) as evaluate:
        found = algo.minimize(evaluate, dim, rng)
        n_global = evaluate.n_evaluations
        if evaluate.best_u is not None and evaluate.best < found.fun:
            found = dataclasses.replace(found, u=evaluate.best_u, fun=evaluate.best)
    problem = _WithInitialState(objective, space)
    v = np.concatenate([np.clip(found.u, 0.0, 1.0), [0.0, 0.0]])
    if polish:
        res = _polish(problem, v, polish_rtol, polish_evaluations)
        w_start = float(np.linalg.norm(problem.residuals(v, polish_rtol)))
        if np.sqrt(2.0 * res.cost) <= w_start:
            v = np.asarray(res.x, dtype=float)
    r0, jac = _jacobian(problem, v, polish_rtol)
    estimates, corr, _, tau = _uncertainty(
        space,
        np.clip(v[: len(PARAMETERS)], 0.0, 1.0),
        jac,
        r0,
        record.n_samples,
        float(weak_threshold),
    )
    u, initial = problem.split(v)
    x = space.to_physical(u)
    states = objective.simulate(x, polish_rtol, initial)
    if states is None:
        states = np.full((record.n_samples, objective.mechanics.n_states + 1), np.nan)
    n = record.n_samples
    rms = (
        float(np.sqrt(np.mean((r0[:n] / objective.omega0) ** 2))),
        float(np.sqrt(np.mean(r0[n:] ** 2))),
    )
    return BristleIdentification(
        x=x,
        estimates=estimates,
        objective=float(np.sqrt(r0 @ r0)),
        objective_global=float(found.fun),
        correlation=corr,
        residual_rms=rms,
        autocorrelation=float(tau),
        method=algo.name,
        seed=int(seed),
        n_evaluations=int(n_global + problem.n_calls),
        elapsed=_time.perf_counter() - t_start,
        history=found.history,
        model=model,
        record=record,
        space=space,
        simulated=states,
        initial_state=objective.initial_state(x, initial),
    )


def parse_bounds(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` items (the CLI's ``--bound``) as a mapping."""
    out = {}
    for item in items:
        key, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        if not sep or not sep2:
            raise ParameterError("--bound", f"expected NAME=LO:HI, got {item!r}")
        try:
            out[key.strip()] = (float(lo), float(hi))
        except ValueError:
            raise ParameterError("--bound", f"expected numbers in {item!r}") from None
    return out
