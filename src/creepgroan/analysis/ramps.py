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

import numpy as np
import scipy.ndimage
import xarray as xr

from creepgroan.analysis.ramp_inputs import (
    DISTURBANCE_STEP,
    QUANTITIES,
    WINDOW_PERIODS,
    _hopf_value,
    _shaft_frequency,
    disturbed_schedule,
    ramp_schedule,
    stick_slip_reference,
    torsion_equilibrium,
)
from creepgroan.analysis.ramp_result import RampResult, Transition, _critical, _leg
from creepgroan.errors import ParameterError
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress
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
    "WINDOW_PERIODS",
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

# ---------------------------------------------------------------------------------------------
# the experiment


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
    progress: Progress | None = None,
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
        ``progress(done, total)`` in simulated seconds (:mod:`creepgroan.progress`).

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

    ds = simulate(
        model,
        duration,
        speed=speed_sched,
        initial="equilibrium",
        sample_rate=sample_rate,
        rtol=rtol,
        progress=progress,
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
