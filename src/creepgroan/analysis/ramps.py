"""Ramp experiments: slow ramps of pressure, normal force or speed, up and back down.

The thesis locates the boundaries of the map of creep groan by slow ramps (3.2.2, Fig. 3.24/3.25
in simulation; 4.2, Fig. 4.10/4.12 and 5.4, Fig. 5.11 on the rigs): one operating quantity is
ramped from ``low`` to ``high`` and back while the other is held, and the torsion oscillation
``dtheta - dtheta_eq`` shows where creep groan starts and stops. Because region II holds both a
stable equilibrium and a stable stick-slip cycle, the two differ (hysteresis):

* pressure (or normal force) up from ``low`` (no groan, region I): groan STARTS where steady
  sliding loses stability, the II/III boundary ``p_c23``; down again, it STOPS where the
  stick-slip cycle ceases to exist, the I/II boundary ``p_c12 < p_c23``;
* speed up from ``low`` (groan, region III at low speed): groan STOPS at the I/II boundary
  ``Omega_c12``; down again from region I, it STARTS only at the II/III boundary
  ``Omega_c23 < Omega_c12`` (thesis 3.2.2 and 4.2: the reversed order).

The ramps run through the time-varying inputs of the core (:class:`~creepgroan.Schedule`
knots: ``low`` -> ``high`` over ``ramp_time``, an optional hold, ``high`` -> ``low`` over
``ramp_time``) and start from the steady-sliding equilibrium at ``low`` (the thesis' ramps
start without groan).

Disturbance. A simulation started on the equilibrium is noise-free to the integrator's
accuracy. Passing slowly through a Hopf point, its deviation from the moving equilibrium has
decayed by ``exp(int Re(lambda) dt)`` before the crossing and must regrow by as much after it
(delayed loss of stability, "slow passage through a Hopf bifurcation"): the start is then set
by where the ramp began, not by the Hopf point, and does not approach it as the ramp is
slowed. The rigs are never that quiet. By default the load therefore carries a small random
ripple, ``N(t) (1 + disturbance * xi(t))`` with ``xi`` standard normal at knots every
:data:`DISTURBANCE_STEP` (piecewise-linear between them, white up to about 250 Hz, so it
excites the 30-40 Hz torsion mode), reproducible by ``seed``. With it the start lies above the
Hopf point by the delay ``~ sqrt(2 L rate / a)`` (``a = d Re(lambda)/dp``, ``L`` = the log of
groan over disturbance amplitude), which shrinks as the ramp is slowed (see ``docs/ramps.md``).

Detection. The equilibrium ``dtheta_eq(t)`` is the static torsion under the steady friction
force at the nominal inputs; the envelope is the peak-to-peak value of ``dtheta - dtheta_eq``
over a centred sliding window of a few shaft periods. A sample is in groan when the window
holds stick samples (the ``stick`` flag) AND the envelope exceeds ``threshold`` times the
stick-slip peak-to-peak estimate ``2 sqrt((Omega0/omega0)^2 + (dF r/k_theta)^2)`` (errata
3; ``omega0 = sqrt(k_theta/I)``, ``dF`` = break-away minus kinetic friction force). The two
centred filters widen a groan interval by half a window on each side; a minimum filter over one
window takes that back (and drops groan or silence shorter than a window). Each transition
time is mapped to the nominal ramped input at that time.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.ndimage
import xarray as xr
from scipy.optimize import brentq

from creepgroan.analysis.stability import max_real_eigenvalue
from creepgroan.errors import ParameterError
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.signals.groan import (
    MIN_DURATION_WINDOWS,
    detect_groan,
    groan_envelope,
    transitions,
    window_samples,
)
from creepgroan.simulation import simulate

__all__ = [
    "DISTURBANCE_STEP",
    "MIN_DURATION_WINDOWS",
    "QUANTITIES",
    "RampResult",
    "Transition",
    "detect_groan",
    "disturbed_schedule",
    "groan_envelope",
    "ramp_experiment",
    "ramp_schedule",
    "stick_slip_reference",
    "torsion_equilibrium",
    "transitions",
    "window_samples",
]

#: Ramped quantities: unit, symbol of the critical values, long name.
QUANTITIES: dict[str, tuple[str, str, str]] = {
    "pressure": ("bar", "p", "brake pressure"),
    "speed": ("rad/s", "Omega", "motor speed"),
    "normal_force": ("N", "N", "normal force"),
}

#: Knot spacing of the random load ripple [s].
DISTURBANCE_STEP = 0.002

#: Default window of the envelope, in shaft periods ``2 pi / omega0``.
WINDOW_PERIODS = 4.0


# ---------------------------------------------------------------------------------------------
# model helpers


def ramp_schedule(low: float, high: float, ramp_time: float, hold: float = 0.0) -> Schedule:
    """Knots ``low -> high`` over ``ramp_time``, ``hold`` at ``high``, ``high -> low``."""
    if hold > 0:
        return Schedule(
            (0.0, ramp_time, ramp_time + hold, 2 * ramp_time + hold), (low, high, high, low)
        )
    return Schedule((0.0, ramp_time, 2 * ramp_time), (low, high, low))


def _shaft_frequency(model: BrakeModel) -> float:
    shaft = model.structure.shaft
    return math.sqrt(float(shaft.stiffness) / float(shaft.inertia))


def torsion_equilibrium(model: BrakeModel, speed, normal_force) -> np.ndarray:
    """Torsion angle of steady sliding ``dtheta_eq`` [rad] (Eq. 3.44) at given inputs.

    Parameters
    ----------
    model : BrakeModel
    speed, normal_force : array_like
        Motor speed [rad/s] and normal force [N] (broadcast together).
    """
    mech = model.structure.mechanics()
    per_newton = float(mech.static_positions(1.0, 0.0)[0])
    w, n = np.broadcast_arrays(np.asarray(speed, float), np.asarray(normal_force, float))
    return per_newton * np.asarray(model.friction.steady_friction(mech.radius * w, n), float)


def stick_slip_reference(model: BrakeModel, speed, normal_force) -> np.ndarray:
    """Scale of the stick-slip peak-to-peak torsion [rad] at given inputs.

    ``2 sqrt((Omega0/omega0)^2 + (dF r / k_theta)^2)``: the 1-DOF Coulomb amplitude (guide
    errata 3), ``omega0 = sqrt(k_theta / I)``, ``dF`` the break-away force minus the kinetic
    friction force at high sliding speed.
    """
    shaft = model.structure.shaft
    law = model.friction
    w, n = np.broadcast_arrays(np.asarray(speed, float), np.asarray(normal_force, float))
    fast = 1e3 * max(float(np.max(np.abs(shaft.radius * w), initial=0.0)), 1.0)
    f_static = np.array([law.break_away_force(float(v)) for v in n.ravel()]).reshape(n.shape)
    f_kinetic = np.asarray(law.steady_friction(fast, n), float)
    df = np.maximum(f_static - f_kinetic, 0.0)
    a = np.abs(w) / _shaft_frequency(model)
    b = df * float(shaft.radius) / float(shaft.stiffness)
    return 2.0 * np.hypot(a, b)


def _max_real(model: BrakeModel, speed: float, force: float) -> float:

    return max_real_eigenvalue(model, speed, force)


def _hopf_value(model, quantity, low, high, speed, force) -> float:
    """Where steady sliding loses stability along the ramped quantity inside [low, high]."""
    if model.friction.set_valued:
        return math.nan  # no Jacobian: Coulomb/Stribeck have no region III

    def g(x):
        if quantity == "speed":
            return _max_real(model, x, force)
        n = x * BAR * model.pressure_area if quantity == "pressure" else x
        return _max_real(model, speed, n)

    a, b = max(low, 1e-9), high
    try:
        ga, gb = g(a), g(b)
    except (ParameterError, np.linalg.LinAlgError):
        return math.nan
    if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
        return math.nan
    return float(brentq(g, a, b, xtol=1e-10 * max(1.0, abs(b)), rtol=1e-10))


# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class Transition:
    """One start or stop of creep groan.

    Attributes
    ----------
    time : float
        [s].
    kind : str
        ``"start"`` or ``"stop"``.
    leg : str
        ``"up"``, ``"hold"`` or ``"down"``.
    value : float
        The (nominal) ramped input at ``time``, in the quantity's unit.
    """

    time: float
    kind: str
    leg: str
    value: float


@dataclass(frozen=True)
class RampResult:
    """Outcome of :func:`ramp_experiment`.

    Attributes
    ----------
    quantity : str
        ``"pressure"``, ``"speed"`` or ``"normal_force"``.
    units : str
        Unit of the ramped quantity (bar, rad/s, N).
    low, high, ramp_time, hold : float
        The ramp: ``low -> high`` over ``ramp_time`` [s], ``hold`` [s], back to ``low``.
    fixed_quantity : str
        The quantity held (``"speed"`` for load ramps; ``"pressure"`` or ``"normal_force"``
        for speed ramps).
    fixed : float
        Its value (rad/s, bar or N).
    dataset : xarray.Dataset
        The simulation (``docs/dataset-schema.md``), decimated to ``store_rate``.
    time : numpy.ndarray
        Times of ``envelope`` and ``groan`` [s] (those of ``dataset``).
    envelope : numpy.ndarray
        Peak-to-peak of ``dtheta - dtheta_eq`` over the detection window [rad].
    groan : numpy.ndarray of bool
        Samples in creep groan.
    threshold : numpy.ndarray
        Envelope level of groan [rad] (``threshold`` times the stick-slip reference).
    transitions : tuple of Transition
        Every start and stop, in time order.
    critical : dict
        ``{"p_c23": .., "p_c12": ..}`` (``Omega_..`` for speed, ``N_..`` for normal force):
        the detected critical values, NaN where the ramp did not show them.
    critical_time : dict
        The times [s] of those transitions (NaN likewise).
    hopf : float
        II/III boundary from the eigenvalues at the held quantity, in ``[low, high]`` (NaN if
        stability does not change there).
    window : float
        Detection window [s].
    settings : dict
        Further settings (threshold, disturbance, seed, sample rates, rtol).
    """

    quantity: str
    units: str
    low: float
    high: float
    ramp_time: float
    hold: float
    fixed_quantity: str
    fixed: float
    dataset: xr.Dataset = field(repr=False)
    time: np.ndarray = field(repr=False)
    envelope: np.ndarray = field(repr=False)
    groan: np.ndarray = field(repr=False)
    threshold: np.ndarray = field(repr=False)
    transitions: tuple[Transition, ...]
    critical: dict[str, float]
    critical_time: dict[str, float]
    hopf: float
    window: float
    settings: dict = field(default_factory=dict)

    @property
    def symbol(self) -> str:
        return QUANTITIES[self.quantity][1]

    @property
    def c23(self) -> float:
        """The II/III boundary from the ramp (groan starts) [unit]."""
        return self.critical[f"{self.symbol}_c23"]

    @property
    def c12(self) -> float:
        """The I/II boundary from the ramp (groan stops) [unit]."""
        return self.critical[f"{self.symbol}_c12"]

    @property
    def hysteresis(self) -> float:
        """Width of region II along the ramp [unit]: ``c23 - c12`` for a load,
        ``c12 - c23`` for speed; > 0 confirms region II."""
        d = self.c23 - self.c12
        return -d if self.quantity == "speed" else d

    @property
    def duration(self) -> float:
        return 2.0 * self.ramp_time + self.hold

    def ramp_value(self, t):
        """The nominal ramped input at time(s) ``t`` [unit]."""
        return ramp_schedule(self.low, self.high, self.ramp_time, self.hold)(t)

    def summary(self) -> str:
        """What ``creepgroan ramp`` prints (:meth:`lines`)."""
        return "\n".join(self.lines())

    def lines(self) -> list[str]:
        """What ``creepgroan ramp`` prints: one line per critical value, then the width."""
        u = self.units
        out = []
        for key, what, kind in self._critical_meaning():
            v = self.critical[key]
            text = "not detected" if math.isnan(v) else f"{v:.4g} {u}"
            out.append(f"{key}: {text}  (groan {kind}s, {what})")
        h = self.hysteresis
        hopf = "n/a" if math.isnan(self.hopf) else f"{self.hopf:.4g} {u}"
        htext = "n/a" if math.isnan(h) else f"{h:.4g} {u}"
        out.append(f"hysteresis: {htext}  (Hopf point from eigenvalues: {hopf})")
        return out

    def _critical_meaning(self):
        s = self.symbol
        if self.quantity == "speed":
            return [
                (f"{s}_c12", "up leg, I/II boundary", "stop"),
                (f"{s}_c23", "down leg, II/III boundary", "start"),
            ]
        return [
            (f"{s}_c23", "up leg, II/III boundary", "start"),
            (f"{s}_c12", "down leg, I/II boundary", "stop"),
        ]

    def to_dataset(self) -> xr.Dataset:
        """The simulation plus the detection, ready for :func:`~creepgroan.write_netcdf`.

        Adds ``ramp_value`` (nominal ramped input), ``torsion_oscillation``
        (``dtheta - dtheta_eq``, rad), ``envelope`` and ``groan_threshold`` (rad), ``groan``
        (flag), the critical values and ``hysteresis`` and ``hopf_<quantity>`` as scalar
        variables with units, the transitions on a ``transition`` dimension, and ``ramp.*``
        attributes.
        """
        ds = self.dataset.copy()
        u = self.units
        qname = QUANTITIES[self.quantity][2]
        t = ds["time"].values
        ds["ramp_value"] = (
            "time",
            self.ramp_value(t),
            {"units": u, "long_name": f"nominal ramped {qname}"},
        )
        ds["torsion_oscillation"] = (
            "time",
            ds["torsion_angle"].values - ds["torsion_equilibrium"].values,
            {"units": "rad", "long_name": "torsion oscillation dtheta - dtheta_eq"},
        )
        ds["envelope"] = (
            "time",
            self.envelope,
            {
                "units": "rad",
                "long_name": "peak-to-peak of dtheta - dtheta_eq over the detection window",
                "window": self.window,
            },
        )
        ds["groan_threshold"] = (
            "time",
            self.threshold,
            {"units": "rad", "long_name": "envelope level of creep groan"},
        )
        ds["groan"] = ("time", self.groan.astype(bool), {"long_name": "creep groan detected"})
        for key, what, kind in self._critical_meaning():
            ds[key] = (
                (),
                float(self.critical[key]),
                {
                    "units": u,
                    "long_name": f"{qname} where groan {kind}s ({what})",
                    "time": float(self.critical_time[key]),
                    "time_units": "s",
                },
            )
        ds["hysteresis"] = (
            (),
            float(self.hysteresis),
            {"units": u, "long_name": "width of region II along the ramp"},
        )
        ds[f"hopf_{self.quantity}"] = (
            (),
            float(self.hopf),
            {"units": u, "long_name": "II/III boundary from the Jacobian's eigenvalues"},
        )
        ds["transition_time"] = (
            "transition",
            np.array([tr.time for tr in self.transitions], dtype=float),
            {"units": "s", "long_name": "time of a start or stop of groan"},
        )
        ds["transition_value"] = (
            "transition",
            np.array([tr.value for tr in self.transitions], dtype=float),
            {"units": u, "long_name": f"nominal {qname} at the transition"},
        )
        ds["transition_kind"] = (
            "transition",
            np.array([f"{tr.kind} {tr.leg}" for tr in self.transitions], dtype=str),
            {"long_name": "start/stop and leg (up, hold, down)"},
        )
        ds.attrs.update(
            {
                "ramp.quantity": self.quantity,
                "ramp.units": u,
                "ramp.low": float(self.low),
                "ramp.high": float(self.high),
                "ramp.ramp_time": float(self.ramp_time),
                "ramp.hold": float(self.hold),
                "ramp.fixed_quantity": self.fixed_quantity,
                "ramp.fixed": float(self.fixed),
                "ramp.fixed_units": QUANTITIES[self.fixed_quantity][0],
                "ramp.window": float(self.window),
            }
        )
        ds.attrs.update({f"ramp.{k}": v for k, v in self.settings.items()})
        return ds

    def plot(self, **kwargs):
        """The thesis' picture (Fig. 3.24/3.25): see :func:`creepgroan.plot.ramps.plot_ramp`."""
        from creepgroan.plot.ramps import plot_ramp

        return plot_ramp(self, **kwargs)


# ---------------------------------------------------------------------------------------------
# the experiment


def _leg(t: float, ramp_time: float, hold: float) -> str:
    if t < ramp_time:
        return "up"
    if t < ramp_time + hold:
        return "hold"
    return "down"


def _critical(quantity: str, events: list[Transition]) -> dict[str, Transition | None]:
    """The transitions that mark the critical values (None where the ramp shows none)."""
    s = QUANTITIES[quantity][1]
    if quantity == "speed":
        # up from low: groan (region III) stops at the I/II boundary; down: starts at II/III
        stops_up = [e for e in events if e.kind == "stop" and e.leg == "up"]
        starts_down = [e for e in events if e.kind == "start" and e.leg == "down"]
        c12 = stops_up[-1] if stops_up else None
        c23 = starts_down[0] if starts_down else None
    else:
        # up from low (region I): starts at the II/III boundary; down: stops at I/II
        starts_up = [e for e in events if e.kind == "start" and e.leg == "up"]
        stops_down = [e for e in events if e.kind == "stop" and e.leg == "down"]
        c23 = starts_up[0] if starts_up else None
        c12 = stops_down[-1] if stops_down else None
    return {f"{s}_c23": c23, f"{s}_c12": c12}


def disturbed_schedule(nominal: Schedule, duration: float, level: float, seed: int) -> Schedule:
    """``nominal(t) (1 + level xi(t))``, ``xi`` standard normal at knots every
    :data:`DISTURBANCE_STEP` (0 at t = 0, so the run starts on the equilibrium)."""
    if level == 0.0:
        return nominal
    grid = np.arange(0.0, duration + DISTURBANCE_STEP, DISTURBANCE_STEP)
    knots = np.union1d(grid, [t for t in nominal.times if t <= grid[-1]])
    xi = np.random.default_rng(seed).standard_normal(knots.size)
    xi[0] = 0.0
    values = np.maximum(nominal(knots) * (1.0 + level * xi), 0.0)
    return Schedule(tuple(knots), tuple(values))


def _decimate(ds: xr.Dataset, q: int) -> xr.Dataset:
    """Every ``q``-th sample; the stick flag keeps a stick anywhere in the block."""
    if q <= 1:
        return ds
    stick = ds["stick"].values.astype(np.uint8)
    # block [k q, (k + 1) q) -> sample k q
    any_stick = scipy.ndimage.maximum_filter1d(stick, q, origin=-(q // 2), mode="nearest") > 0
    out = ds.isel(time=slice(None, None, q))
    out["stick"] = ("time", any_stick[::q], dict(ds["stick"].attrs))
    if "sample_rate" in ds.attrs:
        # the rate of the samples stored, not of the simulation behind them
        out.attrs["simulation_sample_rate"] = float(ds.attrs["sample_rate"])
        out.attrs["sample_rate"] = float(ds.attrs["sample_rate"]) / q
    return out


def ramp_experiment(
    model: BrakeModel,
    quantity: str = "pressure",
    low: float | None = None,
    high: float | None = None,
    ramp_time: float = 60.0,
    *,
    hold: float = 0.0,
    fixed: float | None = None,
    disturbance: float = 1e-3,
    seed: int = 0,
    threshold: float = 0.3,
    window: float | None = None,
    min_duration: float | None = None,
    sample_rate: float = 2000.0,
    store_rate: float | None = 1000.0,
    rtol: float = 1e-8,
    progress: Callable[[float], None] | None = None,
) -> RampResult:
    """Ramp ``quantity`` slowly from ``low`` to ``high`` and back; detect where groan starts/stops.

    Parameters
    ----------
    model : BrakeModel
        A smooth-law model (bristle, Dahl, ...) or a set-valued one (Coulomb: no Hopf point).
    quantity : {"pressure", "speed", "normal_force"}
        The ramped input: pressure [bar] (needs the model's pressure area), motor speed
        [rad/s] or normal force [N].
    low, high : float
        Ends of the ramp, ``0 <= low < high`` (``low > 0`` for speed).
    ramp_time : float, default 60
        Duration of each leg [s].
    hold : float, default 0
        Time held at ``high`` between the legs [s].
    fixed : float, optional
        The other quantity, held: the speed [rad/s] for a load ramp; for a speed ramp the
        pressure [bar] (models with a pressure area, else the normal force [N]). Default: the
        model's operating value at t = 0.
    disturbance : float, default 1e-3
        Relative RMS of the random ripple on the load (module docstring); 0 for none.
    seed : int, default 0
        Seed of that ripple.
    threshold : float, default 0.3
        Groan when the envelope exceeds this fraction of the stick-slip reference
        (:func:`stick_slip_reference`), with stick samples present.
    window : float, optional
        Envelope window [s]; default :data:`WINDOW_PERIODS` shaft periods.
    min_duration : float, optional
        Shortest pause or burst of groan kept [s] (:func:`detect_groan`); default
        :data:`MIN_DURATION_WINDOWS` windows.
    sample_rate : float, default 2000
        Sample rate of the simulation and the detection [Hz] (stick phases last a few ms).
    store_rate : float or None, default 1000
        Keep the Dataset at about this rate (None: the full rate).
    rtol : float, default 1e-8
        Relative tolerance of the integrator.
    progress : callable, optional
        Called with the fraction done (0..1).

    Returns
    -------
    RampResult
    """
    if quantity not in QUANTITIES:
        raise ParameterError("quantity", f"unknown {quantity!r}; allowed: {', '.join(QUANTITIES)}")
    if low is None or high is None:
        raise ParameterError("ramp", "give both ends of the ramp, low and high")
    low, high = float(low), float(high)
    for name, v in (("low", low), ("high", high), ("ramp_time", ramp_time), ("hold", hold)):
        if not math.isfinite(v):
            raise ParameterError(name, f"must be finite, got {v!r}")
    if low < 0 or not high > low:
        raise ParameterError("ramp", f"needs 0 <= low < high, got {low:g} and {high:g}")
    if quantity == "speed" and low <= 0:
        raise ParameterError(
            "ramp", "a speed ramp needs low > 0 rad/s (stick is |v| < tol r Omega0)"
        )
    if ramp_time <= 0:
        raise ParameterError("ramp_time", f"must be > 0 s, got {ramp_time:g}")
    if hold < 0:
        raise ParameterError("hold", f"must be >= 0 s, got {hold:g}")
    if not (math.isfinite(disturbance) and 0.0 <= disturbance < 0.1):
        raise ParameterError("disturbance", f"must lie in [0, 0.1), got {disturbance!r}")
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ParameterError("sample_rate", f"must be > 0 Hz, got {sample_rate!r}")
    if store_rate is not None and not (math.isfinite(store_rate) and store_rate > 0):
        raise ParameterError("store_rate", f"must be > 0 Hz, got {store_rate!r}")
    if quantity == "pressure" and model.pressure_area is None:
        raise ParameterError(
            "brake.pressure_area", "a pressure ramp needs the model's pressure area"
        )
    if not 0.0 < threshold <= 1.0:
        raise ParameterError("threshold", f"must lie in (0, 1], got {threshold!r}")
    omega0 = _shaft_frequency(model)
    if window is None:
        window = WINDOW_PERIODS * 2.0 * math.pi / omega0
    window_samples(window, sample_rate)  # validates
    duration = 2.0 * ramp_time + hold
    if duration * sample_rate > 5e7:
        raise ParameterError("sample_rate", "more than 5e7 samples; lower the sample rate")

    op = model.operating
    nominal = ramp_schedule(low, high, ramp_time, hold)
    if quantity == "speed":
        fixed_quantity = "pressure" if op.pressure is not None else "normal_force"
        if fixed is None:
            fixed = float((op.pressure or op.normal_force)(0.0))
        fixed = float(fixed)
        if not (math.isfinite(fixed) and fixed >= 0):
            raise ParameterError("fixed", f"the load must be >= 0, got {fixed!r}")
        speed_sched = nominal
        load_nominal = Schedule.constant(fixed)
    else:
        fixed_quantity = "speed"
        fixed = float(op.speed(0.0)) if fixed is None else float(fixed)
        if not (math.isfinite(fixed) and fixed > 0):
            raise ParameterError("fixed", f"the speed must be > 0 rad/s, got {fixed!r}")
        speed_sched = Schedule.constant(fixed)
        load_nominal = nominal
    load_kind = quantity if quantity != "speed" else fixed_quantity
    nominal_model = model.at(speed=speed_sched, **{load_kind: load_nominal})
    load = disturbed_schedule(load_nominal, duration, float(disturbance), int(seed))

    # A progress callback also makes ``simulate`` integrate in chunks, each with its own
    # step budget, so long ramps with stick-slip do not exhaust a single budget.
    ds = simulate(
        model,
        duration,
        speed=speed_sched,
        initial="equilibrium",
        sample_rate=sample_rate,
        rtol=rtol,
        progress=progress if progress is not None else _no_progress,
        **{load_kind: load},
    )
    ds.attrs["model_toml"] = dump_model(nominal_model)  # the noise is rebuilt from the seed

    t = ds["time"].values
    w_nom = speed_sched(t)
    n_nom = nominal_model.normal_force_schedule()(t)
    eq = torsion_equilibrium(model, w_nom, n_nom)
    ref = stick_slip_reference(model, w_nom, n_nom)
    oscillation = ds["torsion_angle"].values - eq
    if min_duration is None:
        min_duration = MIN_DURATION_WINDOWS * window
    groan, envelope = detect_groan(
        oscillation, ds["stick"].values, ref, sample_rate, window, threshold, min_duration
    )
    events = [
        Transition(tt, kind, _leg(tt, ramp_time, hold), float(nominal(tt)))
        for tt, kind in transitions(t, groan)
    ]
    fixed_force = (
        fixed * BAR * model.pressure_area
        if fixed_quantity == "pressure"
        else fixed
        if quantity == "speed"
        else math.nan
    )
    hopf = _hopf_value(model, quantity, low, high, fixed, fixed_force)
    marks = _critical(quantity, events)

    ds["torsion_equilibrium"] = (
        "time",
        eq,
        {"units": "rad", "long_name": "torsion angle of steady sliding dtheta_eq"},
    )
    q = 1 if store_rate is None else max(1, round(sample_rate / store_rate))
    ds_store = _decimate(ds, q)
    keep = slice(None, None, q)
    return RampResult(
        quantity=quantity,
        units=QUANTITIES[quantity][0],
        low=low,
        high=high,
        ramp_time=float(ramp_time),
        hold=float(hold),
        fixed_quantity=fixed_quantity,
        fixed=fixed,
        dataset=ds_store,
        time=ds_store["time"].values,
        envelope=envelope[keep],
        groan=groan[keep],
        threshold=(threshold * ref)[keep],
        transitions=tuple(events),
        critical={k: math.nan if e is None else float(e.value) for k, e in marks.items()},
        critical_time={k: math.nan if e is None else float(e.time) for k, e in marks.items()},
        hopf=hopf,
        window=float(window),
        settings={
            "threshold": float(threshold),
            "min_duration": float(min_duration),
            "disturbance": float(disturbance),
            "disturbance_step": DISTURBANCE_STEP,
            "seed": int(seed),
            "sample_rate": float(sample_rate),
            "store_rate": float(sample_rate / q),
            "rtol": float(rtol),
        },
    )


def _no_progress(fraction: float) -> None:
    pass
