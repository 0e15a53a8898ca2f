"""Bristle-law identification from a measured stick-slip record (thesis 4.2, Eq. 4.2-4.3).

The five parameters of the bristle (LuGre) law,
``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` (Table 4.3), are found by
minimising the objective of Eq. 4.2,

    W(X) = sqrt( sum_i  omega0^2 (dtheta_exp,i - dtheta_sim,i)^2
                      + (dtheta_dot_exp,i - dtheta_dot_sim,i)^2 ),   omega0^2 = k_theta / I,

over a measured record of the shaft torsion angle and its rate. The weight
``omega0`` turns an angle error into a rate error of the same size for a
harmonic motion at the shaft's natural frequency, so both channels count alike.
Each evaluation simulates the structure of the given model (any of one-dof,
two-dof, chain, modal) with the candidate law by the compiled Radau IIA
integrator (:func:`creepgroan.solvers.smooth.integrate`), sampled at the
record's own times, from the initial state of Eq. 4.3 built from the record's
first samples (:func:`record_initial_state`).

Search
------
The parameters live in a box (:func:`default_bounds`); ``v_s``, ``sigma0`` and
``sigma1`` are searched on a log scale, ``mu_d`` and ``mu_s - mu_d`` on a
linear one. Every global method works in the unit cube of that box and is an
object of the :data:`METHODS` registry:

* ``"ga"``: the thesis' binary genetic algorithm (Table 4.2: 200 generations,
  10 individuals, generation gap 0.8, mutation probability 0.7), written after
  the MATLAB (Sheffield) genetic algorithm toolbox it names;
* ``"de"`` (default): differential evolution (:func:`scipy.optimize.differential_evolution`);
* ``"cma"``: CMA-ES (the ``cma`` package).

All are followed by a local polish: :func:`scipy.optimize.least_squares` on the
residual vector ``e`` of Eq. 4.2 at a tighter integrator tolerance, which also
estimates the initial angle and rate of Eq. 4.3 (the record's first samples
are noisy, and a start off by the noise biases the fit). Everything
is seeded (same seed, same result, whatever the number of worker processes);
evaluations of a population run in parallel worker processes.

Uncertainty
-----------
At the optimum the Gauss-Newton covariance ``s^2 (J^T J)^-1`` (``J`` the
Jacobian of the residuals, ``s^2`` the residual variance) is inflated by the
integrated autocorrelation time of the residuals (model error makes residuals
correlated; white measurement noise leaves the factor at 1) and turned into
95 % intervals. A parameter whose relative 95 % half-width exceeds 30 %, whose
estimate sits on a bound of the box, or whose Jacobian column the others
explain (singular ``J^T J``) is marked ``weakly_determined``: the record does
not fix it, and another value would fit as well.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import multiprocessing
import os
import time as _time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.friction import Bristle, FrictionLaw
from creepgroan.models import BrakeModel, LinearMechanics, Operating, Schedule
from creepgroan.models.brake import BAR
from creepgroan.solvers.smooth import CompiledSystem, integrate

__all__ = [
    "CMAES",
    "METHODS",
    "PARAMETERS",
    "BristleIdentification",
    "BristleObjective",
    "DifferentialEvolution",
    "GeneticAlgorithm",
    "GlobalResult",
    "ParameterEstimate",
    "ParameterSpec",
    "Record",
    "SearchSpace",
    "autocorrelation_time",
    "check_stick_start",
    "default_bounds",
    "identify_bristle",
    "initial_values",
    "prepare_record",
    "record_initial_state",
    "simulate_from_record",
    "with_budget",
]


# ---------------------------------------------------------------------------------------------
# the parameters X of Eq. 4.2


@dataclass(frozen=True)
class ParameterSpec:
    """One entry of the parameter vector ``X``.

    Attributes
    ----------
    name : str
        Key (the :class:`~creepgroan.friction.Bristle` field, or ``mu_difference``).
    symbol : str
        The thesis' symbol.
    unit : str
    log : bool
        Searched on a log scale.
    """

    name: str
    symbol: str
    unit: str
    log: bool


#: ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` in the order of Table 4.3 / Fig. 4.4.
PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("mu_dynamic", "mu_d", "", False),
    ParameterSpec("mu_difference", "mu_s - mu_d", "", False),
    ParameterSpec("stribeck_velocity", "v_s", "m/s", True),
    ParameterSpec("bristle_stiffness", "sigma0", "N/m", True),
    ParameterSpec("bristle_damping", "sigma1", "N s/m", True),
)
_NAMES = tuple(p.name for p in PARAMETERS)


@dataclass(frozen=True)
class SearchSpace:
    """The box of ``X`` and its map to the unit cube the global methods search.

    ``u = (X - lo) / (hi - lo)`` on a linear scale, ``(log X - log lo) / (log hi
    - log lo)`` on a log scale.

    Parameters
    ----------
    lower, upper : tuple of float
        Bounds of ``X`` (physical units), ``lower < upper``; ``> 0`` where log.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower, dtype=float)
        hi = np.asarray(self.upper, dtype=float)
        if lo.shape != (len(PARAMETERS),) or hi.shape != lo.shape:
            raise ParameterError("bounds", f"need {len(PARAMETERS)} lower and upper bounds")
        for spec, a, b in zip(PARAMETERS, lo, hi, strict=True):
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ParameterError(
                    f"bounds.{spec.name}", f"needs finite lower < upper, got {a:g}:{b:g}"
                )
            if spec.log and a <= 0:
                raise ParameterError(
                    f"bounds.{spec.name}", f"is searched on a log scale: needs lower > 0, got {a:g}"
                )
            if spec.name == "mu_difference" and a < 0:
                raise ParameterError(
                    f"bounds.{spec.name}", f"mu_s - mu_d must stay >= 0, got lower {a:g}"
                )
            if spec.name == "mu_dynamic" and (a < 0 or b > 2):
                raise ParameterError(f"bounds.{spec.name}", "must lie within [0, 2]")
        object.__setattr__(self, "lower", tuple(float(x) for x in lo))
        object.__setattr__(self, "upper", tuple(float(x) for x in hi))

    @property
    def _log(self) -> np.ndarray:
        return np.array([p.log for p in PARAMETERS])

    def _ends(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.array(self.lower), np.array(self.upper)
        log = self._log
        lo = np.where(log, np.log10(np.where(log, lo, 1.0)), lo)
        hi = np.where(log, np.log10(np.where(log, hi, 1.0)), hi)
        return lo, hi

    def natural(self, x) -> np.ndarray:
        """``X`` in natural coordinates: ``log10 X`` where searched on a log scale."""
        x = np.asarray(x, dtype=float)
        return np.where(self._log, np.log10(np.abs(x) + (x == 0)), x)

    def natural_span(self) -> np.ndarray:
        """``d(natural)/du``: the box's width in natural coordinates."""
        lo, hi = self._ends()
        return hi - lo

    def to_physical(self, u) -> np.ndarray:
        """Unit-cube point(s) ``u`` (last axis: parameters) to ``X``."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        lo, hi = self._ends()
        w = lo + u * (hi - lo)
        return np.where(self._log, 10.0**w, w)

    def to_unit(self, x) -> np.ndarray:
        """``X`` to the unit cube (not clipped)."""
        lo, hi = self._ends()
        return (self.natural(x) - lo) / (hi - lo)

    def with_bounds(self, changes: Mapping[str, tuple[float, float]]) -> SearchSpace:
        """The same box with some parameters' bounds replaced (keys of :data:`PARAMETERS`)."""
        lo, hi = list(self.lower), list(self.upper)
        for key, (a, b) in changes.items():
            if key not in _NAMES:
                raise ParameterError(
                    "bounds", f"unknown parameter {key!r}; allowed: {', '.join(_NAMES)}"
                )
            i = _NAMES.index(key)
            lo[i], hi[i] = float(a), float(b)
        return SearchSpace(tuple(lo), tuple(hi))


# ---------------------------------------------------------------------------------------------
# the measured record


@dataclass(frozen=True)
class Record:
    """A measured record, validated, in SI, cut to the identification window.

    Attributes
    ----------
    time : ndarray (n,)
        Sample times [s], strictly increasing.
    angle : ndarray (n,)
        Torsion angle ``dtheta`` [rad].
    rate : ndarray (n,)
        Torsion rate ``dtheta_dot`` [rad/s].
    speed : float
        Motor speed ``Omega0`` [rad/s] (mean of the ``speed`` channel, else the model's).
    normal_force : float
        Normal force ``N`` [N] (the ``normal_force`` channel, else ``pressure``
        times the model's pressure area, else the model's).
    pressure : float or None
        Brake pressure [bar], where known.
    """

    time: np.ndarray
    angle: np.ndarray
    rate: np.ndarray
    speed: float
    normal_force: float
    pressure: float | None = None

    @property
    def n_samples(self) -> int:
        return int(self.time.size)

    @property
    def sample_rate(self) -> float:
        """Mean sample rate [Hz]."""
        return float((self.time.size - 1) / (self.time[-1] - self.time[0]))


_CHANNEL_UNITS = {
    "torsion_angle": "rad",
    "torsion_rate": "rad/s",
    "speed": "rad/s",
    "normal_force": "N",
    "pressure": "bar",
}


def _unit_factor(units: str, target: str, where: str) -> float:
    units = str(units).strip()
    if units in ("", target):
        return 1.0
    from creepgroan.io.units import convert

    return convert(f"1 {units}", target, where, f"a channel in {target}")


def _channel(data: xr.Dataset, name: str, where: str) -> np.ndarray:
    var = data[name]
    if var.ndim != 1 or var.dims[0] != "time":
        raise ParameterError(f"{where}.{name}", f"expected a 1-d channel on 'time', got {var.dims}")
    factor = _unit_factor(var.attrs.get("units", ""), _CHANNEL_UNITS[name], f"{where}.{name}")
    return np.asarray(var.values, dtype=float) * factor


def _window(text_or_pair, where: str = "window") -> tuple[float, float] | None:
    if text_or_pair is None:
        return None
    if isinstance(text_or_pair, str):
        parts = text_or_pair.split(":")
        if len(parts) != 2:
            raise ParameterError(where, f"expected T0:T1 [s], got {text_or_pair!r}")
        try:
            pair = (
                float(parts[0]) if parts[0] else -np.inf,
                float(parts[1]) if parts[1] else np.inf,
            )
        except ValueError:
            raise ParameterError(where, f"expected T0:T1 [s], got {text_or_pair!r}") from None
    else:
        pair = tuple(float(x) for x in text_or_pair)
    if len(pair) != 2 or not pair[0] < pair[1] or np.isnan(pair).any():
        raise ParameterError(where, f"needs T0 < T1 [s], got {text_or_pair!r}")
    return pair


def _constant(values: np.ndarray, where: str, unit: str) -> float:
    """Mean of a channel that must be constant over the window (block means within 5 %)."""
    if not np.all(np.isfinite(values)):
        raise ParameterError(where, "contains NaN or inf")
    mean = float(f"{np.mean(values):.12g}")  # a constant channel's mean, not its round-off
    blocks = np.array([b.mean() for b in np.array_split(values, min(4, values.size))])
    scale = max(abs(mean), 1e-12)
    if np.ptp(blocks) > 0.05 * scale:
        raise ParameterError(
            where,
            f"varies from {blocks.min():.4g} to {blocks.max():.4g} {unit} over the window; "
            "identification needs a constant operating point (choose a window)",
        )
    return mean


def prepare_record(
    data: xr.Dataset,
    model: BrakeModel | None = None,
    *,
    window: tuple[float, float] | str | None = None,
    min_samples: int = 20,
    where: str = "record",
) -> Record:
    """Validate a measured record and cut it to ``window``.

    Parameters
    ----------
    data : xarray.Dataset
        Dimension ``time`` [s] with ``torsion_angle`` [rad] and
        ``torsion_rate`` [rad/s] (``units`` attributes, if present, are
        converted); optionally ``speed`` [rad/s], ``normal_force`` [N],
        ``pressure`` [bar] (the simulation schema, ``docs/dataset-schema.md``).
    model : BrakeModel, optional
        Supplies the operating point the record lacks (and the pressure area).
    window : (t0, t1) or "T0:T1", optional
        Time window [s]; default the whole record.
    min_samples : int
        Fewest samples the window may hold.
    where : str
        Prefix of error locations.

    Returns
    -------
    Record

    Raises
    ------
    ParameterError
        Missing channels or time axis, units that do not convert, NaNs,
        non-monotonic time, an empty window, a varying operating point.
    """
    if not isinstance(data, xr.Dataset):
        raise ParameterError(where, f"expected an xarray Dataset, got {type(data).__name__}")
    for name in ("torsion_angle", "torsion_rate"):
        if name not in data:
            have = ", ".join(map(str, data.data_vars)) or "none"
            raise ParameterError(where, f"missing channel {name!r} (channels: {have})")
    if "time" not in data.coords and "time" not in data:
        raise ParameterError(where, "missing the 'time' axis [s]")
    t = np.asarray(data["time"].values, dtype=float)
    t = t * _unit_factor(data["time"].attrs.get("units", ""), "s", f"{where}.time")
    if t.ndim != 1 or t.size < 2:
        raise ParameterError(f"{where}.time", "needs a 1-d time axis with >= 2 samples")
    if not np.all(np.isfinite(t)):
        raise ParameterError(f"{where}.time", "contains NaN or inf")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ParameterError(
            f"{where}.time", f"must increase strictly; sample {i + 1} at t = {t[i + 1]:.9g} s"
        )
    win = _window(window)
    keep = np.ones(t.size, dtype=bool) if win is None else (t >= win[0]) & (t <= win[1])
    if keep.sum() < min_samples:
        raise ParameterError(
            "window",
            f"holds {int(keep.sum())} samples (needs >= {min_samples}); the record spans "
            f"{t[0]:.6g}..{t[-1]:.6g} s",
        )
    t = t[keep]
    angle = _channel(data, "torsion_angle", where)[keep]
    rate = _channel(data, "torsion_rate", where)[keep]
    for name, values in (("torsion_angle", angle), ("torsion_rate", rate)):
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ParameterError(
                f"{where}.{name}", f"{int(bad.sum())} NaN/inf samples, first at t = {t[i]:.9g} s"
            )
    if "speed" in data:
        speed = _constant(_channel(data, "speed", where)[keep], f"{where}.speed", "rad/s")
    elif model is not None:
        speed = _constant(np.asarray(model.operating.speed(t)), "operating.speed", "rad/s")
    else:
        raise ParameterError(where, "no 'speed' channel and no model to take the speed from")
    pressure = None
    if "pressure" in data:
        pressure = _constant(_channel(data, "pressure", where)[keep], f"{where}.pressure", "bar")
    elif model is not None and model.operating.pressure is not None and "normal_force" not in data:
        pressure = _constant(np.asarray(model.operating.pressure(t)), "operating.pressure", "bar")
    if "normal_force" in data:
        force = _constant(_channel(data, "normal_force", where)[keep], f"{where}.normal_force", "N")
    elif pressure is not None:
        if model is None or model.pressure_area is None:
            raise ParameterError(
                f"{where}.pressure",
                "turning pressure into normal force needs the model's [brake] pressure_area",
            )
        force = pressure * BAR * model.pressure_area
    elif model is not None:
        force = _constant(np.asarray(model.normal_force_schedule()(t)), "operating", "N")
    else:
        raise ParameterError(where, "no normal_force/pressure channel and no model to take it from")
    if force <= 0:
        raise ParameterError(f"{where}.normal_force", f"must be > 0 N, got {force:.6g}")
    return Record(
        time=np.ascontiguousarray(t),
        angle=np.ascontiguousarray(angle),
        rate=np.ascontiguousarray(rate),
        speed=float(speed),
        normal_force=float(force),
        pressure=None if pressure is None else float(pressure),
    )


def initial_values(record: Record, fit_samples: int | None = None) -> tuple[float, float]:
    """``(dtheta_exp,0, dtheta_dot_exp,0)`` of Eq. 4.3, denoised.

    A quadratic polynomial is fitted by least squares to the first
    ``fit_samples`` samples of each channel and evaluated at the first time
    (``fit_samples = 1``: the raw first samples, as printed in Eq. 4.3).

    Parameters
    ----------
    record : Record
    fit_samples : int, optional
        Default: the samples of the first 0.5 ms (at least 1, at most 1 % of the record
        or 3, whichever is larger).
    """
    n = record.n_samples
    if fit_samples is None:
        fit_samples = round(5e-4 * record.sample_rate) + 1
        fit_samples = max(1, min(fit_samples, max(3, n // 100)))
    fit_samples = int(fit_samples)
    if fit_samples < 1:
        raise ParameterError("initial_fit", f"needs >= 1 sample, got {fit_samples}")
    if fit_samples < 4:
        return float(record.angle[0]), float(record.rate[0])
    k = min(fit_samples, n)
    tau = record.time[:k] - record.time[0]
    out = []
    for y in (record.angle[:k], record.rate[:k]):
        coef = np.polynomial.polynomial.polyfit(tau, y, 2)
        out.append(float(coef[0]))
    return out[0], out[1]


def record_initial_state(
    mechanics: LinearMechanics,
    law: FrictionLaw,
    angle0: float,
    rate0: float,
    normal_force: float,
    *,
    shaft_damping: bool = True,
) -> np.ndarray:
    """The initial state of Eq. 4.3 and its analogue for every structure.

    The record starts in a stick phase: the contact holds the friction force
    that balances the shaft, ``F0 = (k_theta dtheta0 + d_theta dtheta_dot0) / r``
    (Eq. 4.3 prints ``F0 = k_theta dtheta0 / r``, i.e. ``shaft_damping=False``;
    with the damping torque the start is the shaft's quasi-static balance
    ``I dtheta_dd = 0`` and the simulator's own ``stick`` state), the pads
    stand still, deflected statically by it (two-dof: ``x0 = F0 / k_x``,
    guide errata 6: the ``k_r`` of Eq. 4.3 is ``k_x``), and the friction
    law's states hold it (bristle: ``z0 = F0 / sigma0``).

    Parameters
    ----------
    mechanics : LinearMechanics
    law : FrictionLaw
    angle0, rate0 : float
        Measured ``dtheta_exp,0`` [rad] and ``dtheta_dot_exp,0`` [rad/s].
    normal_force : float
        [N].
    shaft_damping : bool
        Include ``d_theta dtheta_dot0`` in ``F0`` (default) or not (Eq. 4.3 as printed).

    Returns
    -------
    ndarray
        ``[q, q_dot, z]`` in the model's state layout.
    """
    k = float(mechanics.stiffness[0, 0])
    d = float(mechanics.damping[0, 0])
    r = float(mechanics.radius)
    f0 = (k * angle0 + (d * rate0 if shaft_damping else 0.0)) / r
    q = mechanics.static_positions(f0, rate0 if shaft_damping else 0.0)
    q[0] = angle0
    qd = np.zeros(mechanics.n_positions)
    qd[0] = rate0
    z = law.stick_states(f0, normal_force)
    return np.concatenate([q, qd, np.asarray(z, dtype=float)])


def check_stick_start(record: Record, fit_samples: int | None = None, tolerance: float = 0.25):
    """Raise unless the record starts in a stick phase (the premise of Eq. 4.3).

    In stick the disk is held, ``dtheta_dot = Omega0`` up to the creep of the
    pads' carrier (a few per cent); the record's denoised first rate
    (:func:`initial_values`) must lie within ``tolerance |Omega0|`` of the
    speed. The message names the first later stick phase, a window start that works.
    """
    _, rate0 = initial_values(record, fit_samples)
    w = abs(record.speed)
    if abs(rate0 - record.speed) <= tolerance * w:
        return
    k = max(round(5e-4 * record.sample_rate), 1)
    smooth = np.convolve(record.rate - record.speed, np.ones(k) / k, mode="same")
    near = np.abs(smooth) < 0.1 * w
    edges = np.flatnonzero(np.diff(near.astype(np.int8))) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [near.size]))
    runs = [(a, b) for a, b in zip(starts, stops, strict=True) if near[a] and b - a >= 2 * k]
    hint = (
        f"; the first stick phase holds t = {record.time[runs[0][0] + k // 2]:.6g} s"
        if runs
        else "; no stick phase found in the record"
    )
    raise ParameterError(
        "window",
        f"the record starts sliding (dtheta_dot = {rate0:.4g} rad/s against Omega0 = "
        f"{record.speed:.4g} rad/s), but Eq. 4.3 starts the simulation in stick: choose a "
        f"window that starts in a stick phase{hint}",
    )


def _record_mechanics(model: BrakeModel) -> LinearMechanics:
    return model.structure.mechanics()


def simulate_from_record(
    model: BrakeModel,
    record: Record,
    *,
    rtol: float = 1e-8,
    initial_fit: int | None = None,
    shaft_damping: bool = True,
) -> xr.Dataset:
    """Simulate ``model`` over the record's times from the record's initial state (Eq. 4.3).

    Smooth laws go through the compiled Radau IIA integrator, set-valued laws
    (Coulomb, Stribeck) through the switch method (starting in stick).

    Parameters
    ----------
    model : BrakeModel
        Structure and friction law; the operating point is the record's.
    record : Record
    rtol : float
    initial_fit : int, optional
        See :func:`initial_values`.
    shaft_damping : bool
        See :func:`record_initial_state`.

    Returns
    -------
    xarray.Dataset
        ``torsion_angle``, ``torsion_rate``, ``friction_force`` and
        ``relative_velocity`` on the record's ``time``.
    """
    mech = _record_mechanics(model)
    law = model.friction
    speed = Schedule.coerce(record.speed)
    force = Schedule.coerce(record.normal_force)
    a0, r0 = initial_values(record, initial_fit)
    y0 = record_initial_state(mech, law, a0, r0, record.normal_force, shaft_damping=shaft_damping)
    t = record.time
    if law.set_valued:
        from creepgroan.solvers.switch import solve_switch

        y0 = y0[: mech.n_states]
        # The switch method starts sticking on v = 0: pads at rest, the disk held.
        y0[mech.n_positions] = record.speed
        res = solve_switch(mech, law, speed, force, y0, True, t[0], t[-1], t, rtol=rtol)
        states = np.asarray(res.states)
        friction = np.asarray(res.friction_force)
    else:
        system = CompiledSystem.from_parts(mech, law, speed, force)
        seg = integrate(system, y0, t[0], t[-1], t, rtol=rtol, raise_on_failure=True)
        states = seg.samples
        friction = _friction_force(system, t, states)
    m = mech.n_positions
    vel = record.speed * mech.radius + states[:, : mech.n_states] @ mech.velocity_output
    ds = xr.Dataset(
        {
            "torsion_angle": ("time", states[:, 0], {"units": "rad"}),
            "torsion_rate": ("time", states[:, m], {"units": "rad/s"}),
            "friction_force": ("time", friction, {"units": "N"}),
            "relative_velocity": ("time", vel, {"units": "m/s"}),
        },
        coords={"time": ("time", t, {"units": "s"})},
    )
    ds.attrs["friction_law"] = law.name
    return ds


def _friction_force(system: CompiledSystem, t: np.ndarray, states: np.ndarray) -> np.ndarray:
    from creepgroan.solvers import _system

    n = t.size
    fr, vel, spd, nf = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    dy = np.empty((n, system.n_states))
    _system.outputs(t, np.ascontiguousarray(states), *system.packed, fr, vel, spd, nf, dy)
    return fr


# ---------------------------------------------------------------------------------------------
# bounds


def default_bounds(record: Record, model: BrakeModel) -> SearchSpace:
    """A box for ``X`` that the record itself suggests.

    * ``mu_d``: ``[0.7, 1.1]`` times the record's mean friction coefficient
      ``mean(k_theta dtheta + d_theta dtheta_dot) / (r N)`` (the shaft balance
      averaged over whole cycles; the kinetic coefficient lies a little below it);
    * ``mu_s - mu_d``: ``[0, k_theta ptp(dtheta) / (r N)]``: twice the largest
      value the peak-to-peak torsion allows (the stick-slip amplitude in angle is
      at least ``N (mu_s - mu_d) r / k_theta``, Eq. 3.9 with guide errata 3);
    * ``v_s``: ``[1/30, 30]`` times the mean sliding speed ``r |Omega0|`` (log);
    * ``sigma0``: ``[1e6, 1e10]`` N/m, ``sigma1``: ``[1e2, 1e7]`` N s/m (log).

    Parameters
    ----------
    record : Record
    model : BrakeModel

    Returns
    -------
    SearchSpace
    """
    shaft = model.structure.shaft
    k, d, r = shaft.stiffness, shaft.damping, shaft.radius
    n = record.normal_force
    mu_bar = float(np.mean(k * record.angle + d * record.rate) / (r * n))
    if not 0 < mu_bar < 2:
        raise ParameterError(
            "record",
            f"the shaft balance gives a mean friction coefficient {mu_bar:.4g} outside (0, 2): "
            "check the channels' units, the normal force and the model's shaft",
        )
    dmu_hi = max(float(k * np.ptp(record.angle) / (r * n)), 1e-4)
    v_ref = max(abs(record.speed) * r, 1e-6)
    return SearchSpace(
        (0.7 * mu_bar, 0.0, v_ref / 30.0, 1e6, 1e2),
        (min(1.1 * mu_bar, 2.0), dmu_hi, 30.0 * v_ref, 1e10, 1e7),
    )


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
    import pickle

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

    def __init__(self, objective, space, workers: int, progress, budget: int) -> None:
        self.objective = objective
        self.space = space
        self.workers = int(workers)
        self.progress = progress
        self.budget = int(budget)
        self.n_evaluations = 0
        self.best = math.inf
        self.best_u: np.ndarray | None = None
        self._pool: ProcessPoolExecutor | None = None
        self._problem_file: str | None = None

    def __enter__(self) -> _Evaluator:
        _install(self.objective, self.space)
        if self.workers > 1:
            import pickle
            import tempfile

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
        if self.progress is not None:
            self.progress(self.n_evaluations, self.budget, self.best)
        return f


# ---------------------------------------------------------------------------------------------
# global methods


@dataclass(frozen=True)
class GlobalResult:
    """What a global method found in the unit cube.

    Attributes
    ----------
    u : ndarray (d,)
        Best point.
    fun : float
        ``W`` there.
    n_evaluations : int
    history : ndarray (k, 2)
        ``(evaluations so far, best W so far)`` after each generation.
    message : str
    """

    u: np.ndarray
    fun: float
    n_evaluations: int
    history: np.ndarray
    message: str = ""


@dataclass(frozen=True)
class GeneticAlgorithm:
    """The thesis' binary genetic algorithm (section 4.2, Table 4.2).

    Written after the MATLAB genetic algorithm toolbox (Chipperfield et al.,
    University of Sheffield) that the thesis names, with its standard loop:

    1. ``individuals`` random binary chromosomes, ``bits`` bits per parameter,
       decoded to the box linearly or logarithmically (``v_s``, ``sigma0``,
       ``sigma1``), as the toolbox's field descriptor does;
    2. fitness by linear ranking (selective pressure 2);
    3. selection of ``round(generation_gap * individuals)`` parents by
       stochastic universal sampling;
    4. single-point crossover of consecutive pairs with probability ``crossover``;
    5. bit-flip mutation, each bit with probability ``mutation_probability /
       (bits per chromosome)``: Table 4.2's mutation probability 0.7 is the
       toolbox default ``0.7/Lind``; read as a per-bit rate it would scramble
       every chromosome each generation;
    6. fitness-based reinsertion: the offspring replace the worst parents (so
       the best ``individuals - offspring`` survive: elitism);

    for ``generations`` generations: ``individuals + generations * offspring``
    evaluations (10 + 200 * 8 = 1610 with the thesis' settings).
    """

    generations: int = 200
    individuals: int = 10
    generation_gap: float = 0.8
    mutation_probability: float = 0.7
    crossover: float = 0.7
    bits: int = 20
    name: ClassVar[str] = "ga"

    def __post_init__(self) -> None:
        if self.generations < 1 or self.individuals < 2 or self.bits < 2:
            raise ParameterError("ga", "needs generations >= 1, individuals >= 2, bits >= 2")
        if not 0 < self.generation_gap <= 1 or not 0 <= self.crossover <= 1:
            raise ParameterError("ga", "generation_gap in (0, 1], crossover in [0, 1]")

    @property
    def offspring(self) -> int:
        return max(math.floor(self.individuals * self.generation_gap + 0.5), 2)

    def budget(self, dim: int) -> int:
        return self.individuals + self.generations * self.offspring

    def _decode(self, chrom: np.ndarray, dim: int) -> np.ndarray:
        weights = 2.0 ** -np.arange(1, self.bits + 1)
        bits = chrom.reshape(chrom.shape[0], dim, self.bits)
        scale = 1.0 / (1.0 - 2.0**-self.bits)  # all ones decodes to the upper bound
        return (bits @ weights) * scale

    @staticmethod
    def _ranking(objective: np.ndarray, pressure: float = 2.0) -> np.ndarray:
        n = objective.size
        order = np.argsort(-objective, kind="stable")  # worst first
        fit = np.empty(n)
        fit[order] = 2.0 - pressure + 2.0 * (pressure - 1.0) * np.arange(n) / (n - 1)
        return fit

    @staticmethod
    def _sus(fitness: np.ndarray, n_select: int, rng: np.random.Generator) -> np.ndarray:
        cum = np.cumsum(fitness)
        step = cum[-1] / n_select
        pointers = rng.random() * step + step * np.arange(n_select)
        chosen = np.searchsorted(cum, pointers, side="right")
        return rng.permutation(np.minimum(chosen, fitness.size - 1))

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:
        length = dim * self.bits
        chrom = rng.integers(0, 2, size=(self.individuals, length), dtype=np.int8)
        obj = evaluate(self._decode(chrom, dim))
        history = [(self.individuals, float(obj.min()))]
        p_bit = self.mutation_probability / length
        for _ in range(self.generations):
            parents = chrom[self._sus(self._ranking(obj), self.offspring, rng)]
            kids = parents.copy()
            for i in range(0, self.offspring - 1, 2):
                if rng.random() < self.crossover:
                    cut = int(rng.integers(1, length))
                    kids[i, cut:], kids[i + 1, cut:] = parents[i + 1, cut:], parents[i, cut:]
            flips = rng.random(kids.shape) < p_bit
            kids = np.where(flips, 1 - kids, kids).astype(np.int8)
            kid_obj = evaluate(self._decode(kids, dim))
            worst = np.argsort(-obj, kind="stable")[: self.offspring]
            chrom[worst], obj[worst] = kids, kid_obj
            history.append((history[-1][0] + self.offspring, float(obj.min())))
        best = int(np.argmin(obj))
        return GlobalResult(
            u=self._decode(chrom[best : best + 1], dim)[0],
            fun=float(obj[best]),
            n_evaluations=self.budget(dim),
            history=np.array(history),
            message=f"{self.generations} generations",
        )


@dataclass(frozen=True)
class DifferentialEvolution:
    """Differential evolution (:func:`scipy.optimize.differential_evolution`).

    ``popsize * dim`` individuals (Latin hypercube start), strategy
    ``best1bin`` with dithered mutation, at most ``maxiter`` generations, stopped
    when the population's spread of ``W`` falls below ``tol`` times its mean.
    scipy's own polish is off (the identification polishes with
    least squares on the residual vector instead).
    """

    popsize: int = 10
    maxiter: int = 60
    tol: float = 0.003
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    strategy: str = "best1bin"
    name: ClassVar[str] = "de"

    def budget(self, dim: int) -> int:
        return (self.maxiter + 1) * self.popsize * dim

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:
        from scipy.optimize import differential_evolution

        history: list[tuple[int, float]] = []

        def batch(x):  # scipy's vectorized layout: x is (dim, S)
            return evaluate(np.asarray(x).T)

        def callback(intermediate_result):
            done = getattr(evaluate, "n_evaluations", intermediate_result.nfev)
            history.append((int(done), float(intermediate_result.fun)))

        res = differential_evolution(
            batch,
            [(0.0, 1.0)] * dim,
            strategy=self.strategy,
            maxiter=self.maxiter,
            popsize=self.popsize,
            tol=self.tol,
            mutation=self.mutation,
            recombination=self.recombination,
            rng=rng,
            callback=callback,
            polish=False,
            init="latinhypercube",
            updating="deferred",
            vectorized=True,
        )
        return GlobalResult(
            u=np.asarray(res.x, dtype=float),
            fun=float(res.fun),
            n_evaluations=int(getattr(evaluate, "n_evaluations", res.nfev)),
            history=np.array(history) if history else np.empty((0, 2)),
            message=str(res.message),
        )


@dataclass(frozen=True)
class CMAES:
    """CMA-ES (Hansen's ``cma`` package) in the unit cube, with bound handling.

    Starts from the cube's centre with step ``sigma``; population ``popsize``
    (default ``4 + 3 ln(dim)``, rounded up to an even number for the workers);
    stops after ``max_evaluations`` or when ``W`` changes by less than ``tolfun``.
    """

    sigma: float = 0.3
    popsize: int | None = None
    max_evaluations: int = 3000
    tolfun: float = 1e-6
    name: ClassVar[str] = "cma"

    def budget(self, dim: int) -> int:
        return self.max_evaluations

    def minimize(self, evaluate, dim: int, rng: np.random.Generator) -> GlobalResult:
        import cma

        popsize = self.popsize or 2 * math.ceil((4 + 3 * math.log(dim)) / 2)
        seed = int(rng.integers(1, 2**31 - 1))  # cma reads 0 as "seed from the clock"
        options = {
            "bounds": [0.0, 1.0],
            "seed": seed,
            "popsize": popsize,
            "maxfevals": self.max_evaluations,
            "tolfun": self.tolfun,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        state = np.random.get_state()  # noqa: NPY002 - cma seeds numpy's global generator: restore it after
        history: list[tuple[int, float]] = []
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", module="cma")
                es = cma.CMAEvolutionStrategy(np.full(dim, 0.5), self.sigma, options)
                n = 0
                best_u, best_f = np.full(dim, 0.5), math.inf
                while not es.stop():
                    pop = np.array(es.ask())
                    f = evaluate(np.clip(pop, 0.0, 1.0))
                    es.tell(list(pop), list(f))
                    n += len(pop)
                    i = int(np.argmin(f))
                    if f[i] < best_f:
                        best_f, best_u = float(f[i]), np.clip(pop[i], 0.0, 1.0)
                    history.append((n, best_f))
                message = ", ".join(f"{k}={v}" for k, v in es.stop().items())
        finally:
            np.random.set_state(state)  # noqa: NPY002
        return GlobalResult(best_u, best_f, n, np.array(history), message)


#: The global methods by name (``--method``).
METHODS: dict[str, type] = {
    "de": DifferentialEvolution,
    "cma": CMAES,
    "ga": GeneticAlgorithm,
}


def with_budget(method, evaluations: int, dim: int = len(PARAMETERS)):
    """The same method with its global search capped at about ``evaluations`` simulations.

    Differential evolution: ``maxiter``; CMA-ES: ``max_evaluations``; the GA: ``generations``.
    """
    algo = _method(method)
    n = int(evaluations)
    if n < 1:
        raise ParameterError("max-evaluations", f"must be >= 1, got {evaluations}")
    if isinstance(algo, DifferentialEvolution):
        return dataclasses.replace(algo, maxiter=max(1, n // (algo.popsize * dim) - 1))
    if isinstance(algo, CMAES):
        return dataclasses.replace(algo, max_evaluations=n)
    if isinstance(algo, GeneticAlgorithm):
        return dataclasses.replace(
            algo, generations=max(1, (n - algo.individuals) // algo.offspring)
        )
    raise ParameterError("method", f"cannot cap the budget of {algo!r}")


def _method(method) -> GeneticAlgorithm | DifferentialEvolution | CMAES:
    if isinstance(method, str):
        if method not in METHODS:
            raise ParameterError(
                "method", f"unknown method {method!r}; allowed: {', '.join(METHODS)}"
            )
        return METHODS[method]()
    if not hasattr(method, "minimize") or not hasattr(method, "budget"):
        raise ParameterError("method", f"expected a name or a method object, got {method!r}")
    return method


# ---------------------------------------------------------------------------------------------
# uncertainty


@dataclass(frozen=True)
class ParameterEstimate:
    """One identified parameter with its 95 % interval.

    Attributes
    ----------
    name, symbol, unit : str
    value : float
    lower, upper : float
        95 % interval (Gauss-Newton, inflated for correlated residuals; on a
        log scale for ``v_s``, ``sigma0``, ``sigma1``).
    relative_halfwidth : float
        Half the interval's width over the value (inf if undetermined).
    at_bound : bool
        The estimate sits on a bound of the search box.
    weakly_determined : bool
        ``relative_halfwidth > threshold`` or ``at_bound`` or no curvature.
    """

    name: str
    symbol: str
    unit: str
    value: float
    lower: float
    upper: float
    relative_halfwidth: float
    at_bound: bool
    weakly_determined: bool


def autocorrelation_time(residuals: np.ndarray) -> float:
    """Integrated autocorrelation time ``1 + 2 sum rho_k`` of a residual series (>= 1).

    The sum runs over lags until the first non-positive autocorrelation
    (initial positive sequence); white noise gives 1. Used to inflate the
    Gauss-Newton covariance when residuals are correlated (model error).
    """
    r = np.asarray(residuals, dtype=float)
    r = r - r.mean()
    n = r.size
    if n < 4 or not np.any(r):
        return 1.0
    size = 1 << (2 * n - 1).bit_length()
    spec = np.fft.rfft(r, size)
    acf = np.fft.irfft(spec * np.conj(spec), size)[:n]
    acf = acf / acf[0]
    tau = 1.0
    for k in range(1, n // 2):
        if acf[k] <= 0:
            break
        tau += 2.0 * acf[k]
    return max(tau, 1.0)


def _uncertainty(
    space: SearchSpace,
    u: np.ndarray,
    jac_v: np.ndarray,
    residuals: np.ndarray,
    n_channel: int,
    threshold: float,
) -> tuple[tuple[ParameterEstimate, ...], np.ndarray, float, float]:
    """Estimates with 95 % intervals from the Jacobian at the optimum.

    ``jac_v`` holds the residuals' derivatives by the unit-cube coordinates of
    ``X`` and, after them, by any nuisance parameters (the initial state); the
    covariance is computed for all and its ``X`` block reported, so the
    intervals include what the nuisances take.
    """
    n_res, q = jac_v.shape
    p = len(PARAMETERS)
    dof = max(n_res - q, 1)
    s2 = float(residuals @ residuals) / dof
    tau = max(
        autocorrelation_time(residuals[:n_channel]),
        autocorrelation_time(residuals[n_channel:]),
    )
    # Natural coordinates (linear X, or log10 X): J_nat = J_u / span.
    span = np.concatenate([space.natural_span(), np.ones(q - p)])
    jac = jac_v / span
    jtj = jac.T @ jac
    scale = np.sqrt(np.diag(jtj))
    safe = np.where(scale > 0, scale, 1.0)
    norm = jtj / np.outer(safe, safe)
    w, vec = np.linalg.eigh(norm)
    tiny = w < 1e-12 * max(float(w.max()), 1e-300)
    singular = (scale == 0) | np.any(np.abs(vec[:, tiny]) > 0.1, axis=1)
    inv = np.linalg.pinv(norm) if tiny.any() else np.linalg.inv(norm)
    cov_all = inv / np.outer(safe, safe) * s2 * tau
    cov = cov_all[:p, :p]
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    x = space.to_physical(u)
    estimates = []
    for i, spec in enumerate(PARAMETERS):
        at_bound = bool(u[i] <= 1e-4 or u[i] >= 1 - 1e-4)
        if singular[i] or (spec.log and 1.96 * sd[i] > 50.0):  # beyond 50 decades: no bound
            lo, hi, rel = (0.0 if spec.log else -math.inf), math.inf, math.inf
        elif spec.log:
            f = 10.0 ** (1.96 * sd[i])
            lo, hi, rel = x[i] / f, x[i] * f, (f - 1.0 / f) / 2.0
        else:
            lo, hi = x[i] - 1.96 * sd[i], x[i] + 1.96 * sd[i]
            rel = 1.96 * sd[i] / abs(x[i]) if x[i] != 0 else math.inf
        weak = bool(singular[i] or at_bound or not rel <= threshold)
        estimates.append(
            ParameterEstimate(
                spec.name,
                spec.symbol,
                spec.unit,
                float(x[i]),
                float(lo),
                float(hi),
                float(rel),
                at_bound,
                weak,
            )
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    return tuple(estimates), corr, s2, tau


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
    from scipy.optimize import least_squares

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


def _jacobian(
    problem: _WithInitialState,
    v,
    rtol: float,
    r0: np.ndarray | None = None,
    *,
    central: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Finite-difference Jacobian of the residuals by ``v``.

    Central differences (one-sided on a bound of the box) for the uncertainty,
    forward differences (half the simulations) for the polish's steps. Steps:
    1e-5 of the box for ``X`` (in the unit cube), 1e-2 of the nuisance unit for
    the initial state; both far above the integrator's noise at ``rtol``, far
    below the curvature scales.
    """
    p = len(PARAMETERS)
    v = np.asarray(v, dtype=float)
    if r0 is None:
        r0 = problem.residuals(v, rtol)
    jac = np.empty((r0.size, v.size))
    for j in range(v.size):
        h = 1e-5 if j < p else 1e-2
        vp, vm = v.copy(), v.copy()
        if j < p and v[j] + h > 1.0:
            h = -h  # step into the box
        vp[j] = v[j] + h
        rp = problem.residuals(vp, rtol)
        if not central:
            jac[:, j] = (rp - r0) / h
            continue
        vm[j] = v[j] - h if j >= p else min(max(v[j] - h, 0.0), 1.0)
        rm = problem.residuals(vm, rtol) if vm[j] != v[j] else r0
        jac[:, j] = (rp - rm) / (vp[j] - vm[j])
    return r0, jac


def _tqdm_progress(desc: str):
    from tqdm import tqdm

    bar = {"bar": None}

    def progress(done: int, total: int, best: float) -> None:
        if bar["bar"] is None:
            bar["bar"] = tqdm(total=total, desc=desc, unit="sim", leave=False)
        b = bar["bar"]
        b.total = max(b.total, done)
        b.update(done - b.n)
        b.set_postfix_str(f"W={best:.4g}", refresh=False)
        if done >= b.total:
            b.close()

    return progress


def identify_bristle(
    data: xr.Dataset | Record,
    model: BrakeModel,
    *,
    method: str | object = "de",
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
    progress: bool | Callable[[int, int, float], None] | None = None,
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
    method : {"de", "cma", "ga"} or a method object
        Global method (:data:`METHODS`); an object such as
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
        True: a tqdm bar on stderr; a callable gets ``(evaluations, budget, best W)``.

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
    if progress is True:
        progress = _tqdm_progress(f"identify ({algo.name})")
    elif progress is False:
        progress = None
    rng = np.random.default_rng(int(seed))
    with _Evaluator(objective, space, workers, progress, algo.budget(dim)) as evaluate:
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


def _parse_bounds(items: Sequence[str]) -> dict[str, tuple[float, float]]:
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
