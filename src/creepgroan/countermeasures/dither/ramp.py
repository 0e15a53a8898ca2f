"""Voltage ramps of the averaged active pad or carrier (thesis Fig. 6.4, 6.8): the staircase
integration and the detection of U_c1 and U_c2.

See :mod:`creepgroan.countermeasures.dither` for the method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan.analysis.ramps import (
    WINDOW_PERIODS,
    Transition,
    disturbed_schedule,
    stick_slip_reference,
    torsion_equilibrium,
)
from creepgroan.countermeasures.dither.averaged import (
    ActivePad,
    CriticalAmplitudes,
    _amplitudes,
    critical_amplitudes,
    dithered_friction,
)
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress
from creepgroan.signals.groan import (
    MIN_DURATION_WINDOWS,
    detect_groan,
    transitions,
    window_samples,
)
from creepgroan.simulation import initial_state, to_dataset
from creepgroan.solvers.smooth import CompiledSystem, integrate, raise_failure

# ---------------------------------------------------------------------------------------------
# voltage ramps (Fig. 6.4, 6.8)


@dataclass(frozen=True)
class VoltageRampResult:
    """Outcome of :func:`voltage_ramp`.

    Attributes
    ----------
    pad : ActivePad
    u_max, ramp_time, hold, settle : float
        Voltage amplitude at the top [V]; time per leg, held at the top, and at 0 V before the
        ramp [s].
    speed : float
        [rad/s].
    normal_force : float
        [N].
    pressure : float or None
        [bar].
    steps : int
        Staircase intervals per leg.
    dataset : xarray.Dataset
        The simulation (``docs/dataset-schema.md``) plus ``voltage`` (applied, stepped),
        ``voltage_nominal``, ``mu_static``, ``torsion_equilibrium``,
        ``torsion_oscillation``, ``envelope``, ``groan_threshold``, ``groan``.
    transitions : tuple of creepgroan.analysis.ramps.Transition
        Starts and stops of groan; ``leg`` is ``settle``, ``up``, ``hold`` or ``down``;
        ``value`` is the applied voltage [V].
    u_c1 : float
        Groan stops on the way up [V] (last stop on the up leg); NaN if it did not.
    u_c2 : float
        Groan restarts on the way down [V] (first start on the down leg); NaN if it did not.
    predicted : CriticalAmplitudes or None
        The averaged model's boundaries at the operating point, without a ramp.
    settings : dict
    """

    pad: ActivePad
    u_max: float
    ramp_time: float
    hold: float
    settle: float
    speed: float
    normal_force: float
    pressure: float | None
    steps: int
    dataset: xr.Dataset = field(repr=False)
    transitions: tuple
    u_c1: float
    u_c2: float
    predicted: CriticalAmplitudes | None
    settings: dict = field(default_factory=dict)

    @property
    def hysteresis(self) -> float:
        """``U_c1 - U_c2`` [V]; > 0 confirms region II between them."""
        return self.u_c1 - self.u_c2

    def lines(self) -> list[str]:
        """What ``creepgroan countermeasure dither`` prints."""

        def fmt(x: float) -> str:
            return "not detected" if math.isnan(x) else f"{x:.4g} V"

        out = [
            f"U_c1: {fmt(self.u_c1)}  (groan stops on the way up, I/II boundary)",
            f"U_c2: {fmt(self.u_c2)}  (groan restarts on the way down, II/III boundary)",
        ]
        h = self.hysteresis
        out.append(f"hysteresis U_c1 - U_c2: {'n/a' if math.isnan(h) else f'{h:.4g} V'}")
        if self.predicted is not None:
            u1, u2 = self.predicted.voltages(self.pad)
            s = self.pad.symbol
            p = self.predicted
            out.append(
                f"averaged model without ramp: U_c1 = {fmt(u1)} ({s}_c12 = {p.amplitude_c12:.4g}),"
                f" U_c2 = {fmt(u2)} ({s}_c23 = {p.amplitude_c23:.4g})"
            )
        return out

    def summary(self) -> str:
        """The text ``creepgroan countermeasure dither`` prints (:meth:`lines`)."""
        return "\n".join(self.lines())

    def to_dataset(self) -> xr.Dataset:
        """The ramp with its detection and the critical voltages, for NetCDF."""
        ds = self.dataset.copy()
        for key, value, what in (
            ("U_c1", self.u_c1, "voltage where groan stops on the way up (I/II)"),
            ("U_c2", self.u_c2, "voltage where groan restarts on the way down (II/III)"),
            ("hysteresis", self.hysteresis, "U_c1 - U_c2"),
        ):
            ds[key] = ((), float(value), {"units": "V", "long_name": what})
        if self.predicted is not None:
            u1, u2 = self.predicted.voltages(self.pad)
            ds["U_c1_averaged"] = ((), float(u1), {"units": "V", "long_name": "I/II, no ramp"})
            ds["U_c2_averaged"] = ((), float(u2), {"units": "V", "long_name": "II/III, no ramp"})
        ds["transition_time"] = (
            "transition",
            np.array([tr.time for tr in self.transitions], dtype=float),
            {"units": "s"},
        )
        ds["transition_voltage"] = (
            "transition",
            np.array([tr.value for tr in self.transitions], dtype=float),
            {"units": "V"},
        )
        ds["transition_kind"] = (
            "transition",
            np.array([f"{tr.kind} {tr.leg}" for tr in self.transitions], dtype=str),
        )
        ds.attrs.update(
            {
                "dither.direction": self.pad.direction,
                "dither.gain": self.pad.gain,
                "dither.frequency": self.pad.frequency,
                "ramp.u_max": self.u_max,
                "ramp.ramp_time": self.ramp_time,
                "ramp.hold": self.hold,
                "ramp.settle": self.settle,
                "ramp.steps": self.steps,
            }
        )
        ds.attrs.update({f"ramp.{k}": v for k, v in self.settings.items()})
        return ds

    def plot(self, **kwargs):
        """Fig. 6.4: see :func:`creepgroan.plot.countermeasures.plot_voltage_ramp`."""
        from creepgroan.plot.countermeasures import plot_voltage_ramp

        return plot_voltage_ramp(self, **kwargs)


def _leg(t: float, settle: float, ramp_time: float, hold: float) -> str:
    if t < settle:
        return "settle"
    if t < settle + ramp_time:
        return "up"
    if t < settle + ramp_time + hold:
        return "hold"
    return "down"


def _check_positive(name: str, value: float, unit: str, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        op = ">=" if allow_zero else ">"
        raise ParameterError(name, f"must be {op} 0 {unit}, got {value!r}")
    return v


def voltage_ramp(
    model: BrakeModel,
    pad: ActivePad,
    u_max: float | None = None,
    ramp_time: float = 30.0,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    hold: float = 0.0,
    settle: float = 0.5,
    steps: int = 200,
    initial: str = "stick",
    disturbance: float = 1e-3,
    seed: int = 0,
    threshold: float = 0.3,
    window: float | None = None,
    min_duration: float | None = None,
    sample_rate: float = 2000.0,
    rtol: float = 1e-8,
    predict: bool = True,
    progress: Progress | None = None,
) -> VoltageRampResult:
    """Ramp the actuator voltage up and back down; detect ``U_c1`` and ``U_c2`` (Fig. 6.4).

    ``U_p``: 0 for ``settle`` seconds (the run starts in the ``initial`` state, the thesis'
    measurement starts in a settled stick-slip cycle), up to ``u_max`` over ``ramp_time``,
    held ``hold``, back to 0 over ``ramp_time``. The static coefficient follows as a staircase
    of ``steps`` intervals per leg (module docstring); speed and load are held.

    Parameters
    ----------
    model : BrakeModel
        A smooth law with a static coefficient: bristle or Prandtl-Tomlinson.
    pad : ActivePad
        Direction and gain [1/V].
    u_max : float, optional
        Top voltage amplitude [V]; out of plane ``gain u_max <= 1``. Default
        :func:`default_max_voltage`: 1.5 times the averaged model's ``U_c1`` at the operating
        point (past the I/II boundary with a margin), at most ``1/gain`` out of plane.
    ramp_time : float
        Time per leg [s].
    speed, pressure, normal_force : float, optional
        The held operating point (rad/s; bar or N); default the model's at t = 0.
    hold, settle : float
        [s].
    steps : int
        Staircase intervals per leg, >= 10.
    initial : {"stick", "equilibrium", "rest"}
    disturbance : float
        Relative RMS of the load ripple of :mod:`creepgroan.analysis.ramps` (it lets the
        groan restart near the II/III point instead of after a long delayed loss of
        stability); 0 for none.
    seed : int
    threshold, window, min_duration :
        Groan detection (:func:`creepgroan.analysis.ramps.detect_groan`).
    sample_rate : float
        [Hz].
    rtol : float
    predict : bool
        Also compute the averaged model's boundaries without a ramp
        (:func:`critical_amplitudes`).
    progress : callable, optional
        ``progress(done, total)`` in simulated seconds (:mod:`creepgroan.progress`).

    Returns
    -------
    VoltageRampResult
    """

    if not isinstance(pad, ActivePad):
        raise ParameterError("pad", "give an ActivePad (direction, gain)")
    if model.friction.set_valued:
        raise ParameterError(
            "friction",
            f"voltage ramps integrate a smooth law; {model.friction.name!r} is set-valued "
            "(use --set model.friction=bristle, or the averaged maps)",
        )
    dithered_friction(model.friction, 1.0)  # a law with mu_static, else a located error
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
        speed = pressure = normal_force = None
    predicted = None
    if u_max is None:
        predicted = critical_amplitudes(model, direction=pad.direction)
        u_max = default_max_voltage(predicted, pad)
    u_max = _check_positive("u_max", u_max, "V")
    _amplitudes("u_max", pad.amplitude(u_max), pad.direction)
    ramp_time = _check_positive("ramp_time", ramp_time, "s")
    hold = _check_positive("hold", hold, "s", allow_zero=True)
    settle = _check_positive("settle", settle, "s", allow_zero=True)
    if int(steps) != steps or steps < 10:
        raise ParameterError("steps", f"must be an integer >= 10, got {steps!r}")
    steps = int(steps)
    if not (math.isfinite(disturbance) and 0.0 <= disturbance < 0.1):
        raise ParameterError("disturbance", f"must lie in [0, 0.1), got {disturbance!r}")
    sample_rate = _check_positive("sample_rate", sample_rate, "Hz")
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    op = model.operating
    w = float(op.speed(0.0))
    if w <= 0:
        raise ParameterError("speed", f"the ramp needs a motor speed > 0 rad/s, got {w}")
    model = model.at(speed=w, **(
        {"pressure": float(op.pressure(0.0))}
        if op.pressure is not None
        else {"normal_force": float(op.normal_force(0.0))}
    ))  # fmt: skip
    shaft = model.structure.shaft
    omega0 = math.sqrt(shaft.stiffness / shaft.inertia)
    if window is None:
        window = WINDOW_PERIODS * 2.0 * math.pi / omega0
    window_samples(window, sample_rate)
    if min_duration is None:
        min_duration = MIN_DURATION_WINDOWS * window
    duration = settle + 2.0 * ramp_time + hold
    if duration * sample_rate > 5e7:
        raise ParameterError("sample_rate", "more than 5e7 samples; lower the sample rate")

    # Staircase intervals: [edges[k], edges[k+1]) at voltage levels[k].
    nominal = _nominal_voltage(settle, ramp_time, hold, u_max)
    edges, levels = _staircase(settle, ramp_time, hold, u_max, steps)

    force_nominal = model.normal_force_schedule()
    force = disturbed_schedule(force_nominal, duration, float(disturbance), int(seed))
    mech, law0 = model.structure.mechanics(), model.friction
    base = CompiledSystem.from_parts(mech, law0, op.speed, force)
    sf0, si = base.packed
    params = base.law_parameters

    y = initial_state(base, initial).state
    times = np.arange(int(np.floor(duration * sample_rate + 1e-9)) + 1) / sample_rate
    n_t = times.size
    states = np.empty((n_t, base.n_states))
    applied = np.empty(n_t)
    mu_applied = np.empty(n_t)
    friction_out = np.empty(n_t)
    rates_out = np.empty((n_t, base.n_states))
    eq = np.empty(n_t)
    ref = np.empty(n_t)
    n_nominal = force_nominal(times)
    k = 0
    first = 0.0
    system = None
    u_prev = math.nan
    for j in range(levels.size):
        a, b = float(edges[j]), float(edges[j + 1])
        u = float(levels[j])
        if u != u_prev:
            law = dithered_friction(law0, float(pad.factor(u)))
            sf = sf0.copy()
            sf[params] = law.kernel_params()
            system = CompiledSystem(mech, law, op.speed, force, (sf, si))
            dm = model.replace(friction=law)
            u_prev = u
        last = j == levels.size - 1
        stop = n_t if last else int(np.searchsorted(times, b, side="left"))
        seg = integrate(system, y, a, b, times[k:stop], rtol=rtol, first_step=first)
        if seg.status != 0:
            raise_failure(seg, system)
        sl = slice(k, stop)
        states[sl] = seg.samples[: seg.n_samples]
        friction_out[sl], _, _, _, rates_out[sl] = system.outputs(times[sl], states[sl])
        applied[sl] = u
        mu_applied[sl] = system.law.mu_static
        eq[sl] = torsion_equilibrium(dm, w, n_nominal[sl])
        ref[sl] = stick_slip_reference(dm, w, n_nominal[sl])
        k = stop
        y = seg.y_end
        first = seg.stats["last_step"]
        if progress is not None:
            progress(b, duration)
    ds = to_dataset(model, base, times, states, None, None, 0.01)
    # The friction force (and the pad acceleration it drives) of each interval's own law;
    # the sliding velocity, hence the stick flag, does not depend on the law.
    ds["friction_force"].values[:] = friction_out
    if "pad_acceleration" in ds and mech.pad_row is not None:
        m = mech.n_positions
        ds["pad_acceleration"].values[:] = rates_out[:, m : 2 * m] @ mech.pad_row
    ds.attrs["model_toml"] = dump_model(model)
    oscillation = ds["torsion_angle"].values - eq
    groan, envelope = detect_groan(
        oscillation, ds["stick"].values, ref, sample_rate, window, threshold, min_duration
    )
    events = [
        Transition(
            tt, kind, _leg(tt, settle, ramp_time, hold), float(np.interp(tt, times, applied))
        )
        for tt, kind in transitions(times, groan)
    ]
    stops_up = [e for e in events if e.kind == "stop" and e.leg == "up"]
    starts_down = [e for e in events if e.kind == "start" and e.leg == "down"]
    u_c1 = stops_up[-1].value if stops_up else math.nan
    u_c2 = starts_down[0].value if starts_down else math.nan
    ds["voltage"] = ("time", applied, {"units": "V", "long_name": "applied voltage amplitude U_p"})
    ds["voltage_nominal"] = (
        "time",
        nominal(times),
        {"units": "V", "long_name": "nominal (continuous) voltage ramp"},
    )
    ds["mu_static"] = ("time", mu_applied, {"units": "1", "long_name": "dithered mu_s"})
    ds["torsion_equilibrium"] = ("time", eq, {"units": "rad", "long_name": "dtheta_eq"})
    ds["torsion_oscillation"] = (
        "time",
        oscillation,
        {"units": "rad", "long_name": "torsion oscillation dtheta - dtheta_eq"},
    )
    ds["envelope"] = (
        "time",
        envelope,
        {"units": "rad", "long_name": "peak-to-peak over the detection window", "window": window},
    )
    ds["groan_threshold"] = ("time", threshold * ref, {"units": "rad"})
    ds["groan"] = ("time", groan.astype(bool), {"long_name": "creep groan detected"})
    if predict and predicted is None:
        predicted = critical_amplitudes(model, direction=pad.direction)
    pressure_bar = float(op.pressure(0.0)) if op.pressure is not None else None
    return VoltageRampResult(
        pad=pad,
        u_max=u_max,
        ramp_time=ramp_time,
        hold=hold,
        settle=settle,
        speed=w,
        normal_force=float(force_nominal(0.0)),
        pressure=pressure_bar,
        steps=steps,
        dataset=ds,
        transitions=tuple(events),
        u_c1=float(u_c1),
        u_c2=float(u_c2),
        predicted=predicted,
        settings={
            "initial": initial,
            "disturbance": float(disturbance),
            "seed": int(seed),
            "threshold": float(threshold),
            "window": float(window),
            "min_duration": float(min_duration),
            "sample_rate": float(sample_rate),
            "rtol": float(rtol),
        },
    )


def default_max_voltage(predicted: CriticalAmplitudes, pad: ActivePad) -> float:
    """The default top of a voltage ramp: ``1.5 U_c1`` of the averaged model (past the I/II
    boundary with a margin, so that the groan surely stops on the way up), at most ``1/gain``
    out of plane (``alpha <= 1``).

    Raises
    ------
    ParameterError
        The averaged model has no finite ``U_c1`` there (no groan without dither).
    """
    u1, _ = predicted.voltages(pad)
    if not math.isfinite(u1):
        raise ParameterError(
            "max-voltage",
            "the averaged model shows no critical voltage at this operating point (it does "
            "not groan without dither); give the top voltage",
        )
    u_max = 1.5 * u1
    if pad.direction == "out-of-plane":
        u_max = min(u_max, 1.0 / pad.gain)
    return float(u_max)


def _nominal_voltage(settle: float, ramp_time: float, hold: float, u_max: float) -> Schedule:
    """``0`` for ``settle``, up to ``u_max`` over ``ramp_time``, ``hold``, down to 0 [V]."""
    knots = [(0.0, 0.0)]
    if settle > 0:
        knots.append((settle, 0.0))
    knots.append((settle + ramp_time, u_max))
    if hold > 0:
        knots.append((settle + ramp_time + hold, u_max))
    knots.append((settle + 2 * ramp_time + hold, 0.0))
    t, u = zip(*knots, strict=True)
    return Schedule(t, u)


def _staircase(settle: float, ramp_time: float, hold: float, u_max: float, steps: int):
    """Interval edges [s] and voltage levels [V] of the stepped ramp (mid-interval values).

    The settle and hold phases are cut into intervals of at most 1 s (a step budget per
    integrator call that does not grow with the run).
    """
    edges = [0.0]
    levels: list[float] = []

    def flat(t0: float, length: float, u: float) -> None:
        n = max(1, math.ceil(length / 1.0))
        for i in range(1, n + 1):
            edges.append(t0 + length * i / n)
            levels.append(u)

    if settle > 0:
        flat(0.0, settle, 0.0)
    t_up = settle
    du = 1.0 / steps
    for i in range(steps):
        edges.append(t_up + ramp_time * (i + 1) / steps if i < steps - 1 else t_up + ramp_time)
        levels.append(u_max * (i + 0.5) * du)
    if hold > 0:
        flat(t_up + ramp_time, hold, u_max)
    t_down = settle + ramp_time + hold
    for i in range(steps):
        end = t_down + ramp_time
        edges.append(t_down + ramp_time * (i + 1) / steps if i < steps - 1 else end)
        levels.append(u_max * (1.0 - (i + 0.5) * du))
    return np.asarray(edges), np.asarray(levels)
