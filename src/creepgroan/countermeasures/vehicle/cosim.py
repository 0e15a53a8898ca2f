"""The vehicle and the brake model integrated together (way (b) of
:mod:`creepgroan.countermeasures.vehicle`), and both ways side by side with and without ABS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan.analysis.ramps import (
    DISTURBANCE_STEP,
    WINDOW_PERIODS,
    stick_slip_reference,
    torsion_equilibrium,
)
from creepgroan.countermeasures.abs import AbsController, detect_creep_groan
from creepgroan.countermeasures.vehicle.lookup import (
    groan_intervals,
    groan_time,
    map_based_manoeuvre,
)
from creepgroan.countermeasures.vehicle.model import (
    GROAN_TIME_TOLERANCE,
    CouplingSettings,
    Manoeuvre,
    _break_away_torque,
)
from creepgroan.errors import ParameterError, SolverError
from creepgroan.models import BAR, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress, part
from creepgroan.signals.groan import detect_groan
from creepgroan.simulation import compile_model, initial_state, to_dataset
from creepgroan.solvers.smooth import CompiledSystem, integrate, raise_failure

# ---------------------------------------------------------------------------------------------
# (b) the fully coupled simulation


def _ripple(duration: float, level: float, seed: int) -> tuple[np.ndarray, np.ndarray]:

    grid = np.arange(0.0, duration + 2 * DISTURBANCE_STEP, DISTURBANCE_STEP)
    xi = np.random.default_rng(seed).standard_normal(grid.size)
    xi[0] = 0.0
    return grid, level * xi


def coupled_manoeuvre(
    manoeuvre: Manoeuvre,
    settings: CouplingSettings | None = None,
    *,
    progress: Progress | None = None,
) -> xr.Dataset:
    """Way (b): vehicle dynamics and the brake model's stick-slip, integrated together.

    See the module docstring for the coupling. With an ABS the ECU reads the disk speed
    ``Omega - dtheta_dot`` at every sample (the high-resolution sensor), compares it with
    the wheel speed ``Omega`` (:func:`~creepgroan.countermeasures.abs.detect_creep_groan`)
    and switches the valves once per control period (Eq. 6.19 with errata 9).

    Parameters
    ----------
    manoeuvre : Manoeuvre
        Its brake model needs a smooth friction law (bristle, Dahl, ...).
    settings : CouplingSettings, optional
    progress : callable, optional
        ``progress(done, total)`` in simulated seconds (:mod:`creepgroan.progress`).

    Returns
    -------
    xarray.Dataset
        The simulation in the schema of :func:`creepgroan.simulate` (``speed`` is the wheel
        speed, ``pressure`` the brake pressure without the ripple) plus ``disk_speed``
        [rad/s], ``shaft_torque`` [N m], ``pedal_pressure`` [bar], ``vehicle_speed`` [m/s],
        ``groan`` (detected), ``groan_envelope`` [rad], with an ABS ``abs_release`` and
        ``abs_detection``; attributes ``groan_time_coupled`` [s] and the coupling statistics.
    """

    settings = settings or CouplingSettings()
    m = manoeuvre
    model, veh = m.model, m.vehicle
    if model.friction.set_valued:
        raise ParameterError(
            "brake.model",
            f"the coupled simulation needs a smooth friction law (bristle, dahl, tomlinson, "
            f"none), got {model.friction.name}",
        )
    mech = model.structure.mechanics()
    law = model.friction
    shaft = model.structure.shaft
    k_s, d_s = float(shaft.stiffness), float(shaft.damping)
    n_pos = mech.n_positions
    area = float(model.pressure_area) * BAR
    fs = float(settings.sample_rate)
    step = m.abs.control_period if m.abs is not None else settings.step
    per_step = max(1, round(step * fs))
    step = per_step / fs
    duration = m.duration
    n_samples = int(np.floor(duration * fs + 1e-9)) + 1
    times = np.arange(n_samples) / fs
    n_steps = max(1, math.ceil(duration / step - 1e-9))
    edges = np.minimum(np.arange(n_steps + 1) * step, duration)
    j = veh.inertia()
    ripple_t, ripple_v = _ripple(duration, settings.disturbance, settings.seed)
    pedal_knots = np.asarray(m.pedal.times)

    # one set of absolute tolerances for the whole run (states' typical magnitudes)
    ref_system = CompiledSystem.from_parts(
        mech,
        law,
        Schedule.constant(max(m.initial_speed, 0.05)),
        Schedule.constant(max(max(m.pedal.values), 1e-3) * area),
    )
    atol = settings.rtol * ref_system.typical_scales()

    ctrl = AbsController(m.abs, float(m.pedal(0.0))) if m.abs is not None else None
    states = np.empty((n_samples, ref_system.n_states))
    release = np.zeros(n_samples, dtype=bool)
    detection = np.zeros(n_samples, dtype=bool)
    speed_t, speed_v = [0.0], [m.initial_speed]
    load_t: list[float] = []
    load_v: list[float] = []
    press_t: list[float] = []
    press_v: list[float] = []
    omega = m.initial_speed  # the brake's speed input at the start of the step
    vehicle_w = m.initial_speed  # the vehicle's own speed state (differs by < tol)
    stopped = False
    y = None
    first = 0.0
    accel = None
    iterations = []
    k0 = 0
    for k in range(n_steps):
        t0, t1 = float(edges[k]), float(edges[k + 1])
        h = t1 - t0
        if h <= 0:
            break
        stop = n_samples if k == n_steps - 1 else int(np.searchsorted(times, t1 - 1e-12))
        ts = times[k0:stop]
        # inputs over the step: brake pressure (pedal or ABS) and the normal force with ripple
        inner = np.concatenate(
            [
                np.linspace(t0, t1, 5),
                ripple_t[(ripple_t > t0) & (ripple_t < t1)],
                pedal_knots[(pedal_knots > t0) & (pedal_knots < t1)],
            ]
        )
        kt = np.unique(inner)
        if ctrl is not None:
            rel, pk = ctrl.advance(t0, t1, m.pedal, kt)
            release[k0:stop] = rel
        else:
            pk = m.pedal(kt)
        nk = np.maximum(pk * area * (1.0 + np.interp(kt, ripple_t, ripple_v)), 0.0)
        load = Schedule(tuple(kt), tuple(nk))
        if stopped and float(veh.net_torque(t0, 0.0, 0.0)) > veh.brakes * _break_away_torque(
            model, float(pk[0])
        ):
            stopped = False  # the drive overcomes the holding brakes
        guess = 0.0 if stopped else max(vehicle_w + h * (accel or 0.0), 0.0)
        n_iter = 0
        for _ in range(int(settings.max_iterations)):
            n_iter += 1
            w1 = guess
            speed = Schedule((t0, t1, t1 + h), (omega, w1, 2 * w1 - omega))
            system = CompiledSystem.from_parts(mech, law, speed, load)
            if y is None:
                y = initial_state(system, m.initial, t0).state
            seg = integrate(system, y, t0, t1, ts, rtol=settings.rtol, atol=atol, first_step=first)
            if seg.status != 0:
                raise_failure(seg, system)
            tq_t = np.concatenate([ts, [t1]])
            ys = np.vstack([seg.samples[: seg.n_samples], seg.y_end[None, :]])
            torque = k_s * ys[:, 0] + d_s * ys[:, n_pos]
            w_lin = omega + (w1 - omega) * (tq_t - t0) / h
            net = veh.net_torque(tq_t, w_lin, torque)
            w_new = vehicle_w + float(np.trapezoid(net, tq_t)) / j
            if stopped:
                break
            if w_new <= 0.0:
                if w1 == 0.0:
                    stopped = True  # stands still from here on, the brakes hold
                    break
                guess = 0.0
                continue
            if abs(w_new - w1) <= settings.tol:
                break
            guess = w_new
        else:
            raise SolverError(
                "coupling",
                f"the vehicle speed did not settle in {settings.max_iterations} iterations at "
                f"t = {t0:.6g} s (last change {abs(w_new - w1):.3g} rad/s); "
                "lower simulation.step",
            )
        iterations.append(n_iter)
        states[k0:stop] = seg.samples[: seg.n_samples]
        w_end = 0.0 if stopped else w_new
        accel = (w_end - vehicle_w) / h
        vehicle_w = w_end
        if ctrl is not None:
            disk = w_lin[:-1] - ys[:-1, n_pos]
            flags = detect_creep_groan(
                disk,
                w_lin[:-1],
                threshold=m.abs.threshold,
                min_reference_speed=m.abs.min_reference_speed,
            )
            detection[k0:stop] = flags
            ctrl.observe(ts, flags)
        y = seg.y_end
        first = seg.stats["last_step"]
        omega = w1
        speed_t.append(t1)
        speed_v.append(w1)
        if not load_t:
            load_t.append(float(kt[0]))
            load_v.append(float(nk[0]))
            press_t.append(float(kt[0]))
            press_v.append(float(pk[0]))
        load_t.extend(kt[1:].tolist())
        load_v.extend(nk[1:].tolist())
        press_t.extend(kt[1:].tolist())
        press_v.extend(pk[1:].tolist())
        k0 = stop
        if progress is not None:
            progress(t1, duration)

    full = model.at(
        speed=Schedule(tuple(speed_t), tuple(speed_v)),
        normal_force=Schedule(tuple(load_t), tuple(load_v)),
    )
    ds = to_dataset(full, compile_model(full), times, states, None, None, 0.01)
    ds.attrs["model_toml"] = dump_model(model)
    w = ds["speed"].values
    pressure = np.interp(times, press_t, press_v)
    rate = ds["torsion_rate"].values
    ds["speed"].attrs["long_name"] = "wheel speed Omega (the brake model's motor speed)"
    ds["pressure"] = ("time", pressure, {"units": "bar", "long_name": "brake pressure"})
    ds["pedal_pressure"] = (
        "time",
        m.pedal(times),
        {"units": "bar", "long_name": "pedal pressure p_d"},
    )
    ds["disk_speed"] = (
        "time",
        w - rate,
        {"units": "rad/s", "long_name": "angular speed of the disk Omega - dtheta_dot"},
    )
    ds["shaft_torque"] = (
        "time",
        k_s * ds["torsion_angle"].values + d_s * rate,
        {"units": "N m", "long_name": "shaft torque k dtheta + d dtheta_dot (one brake)"},
    )
    ds["vehicle_speed"] = (
        "time",
        veh.wheel_radius * w,
        {"units": "m/s", "long_name": "vehicle speed r_w Omega"},
    )
    # creep groan from the torsion signal (as in the ramp experiments)
    nominal_force = pressure * area
    eq = torsion_equilibrium(model, w, nominal_force)
    ref = stick_slip_reference(model, w, nominal_force)
    window = settings.groan_window
    if window is None:
        window = WINDOW_PERIODS * 2.0 * math.pi / shaft.natural_frequency
    groan, envelope = detect_groan(
        ds["torsion_angle"].values - eq,
        ds["stick"].values,
        ref,
        fs,
        window,
        settings.groan_threshold,
        settings.min_groan,
    )
    ds["groan"] = ("time", groan, {"long_name": "creep groan (coupled simulation)"})
    ds["groan_envelope"] = (
        "time",
        envelope,
        {"units": "rad", "long_name": "peak-to-peak of dtheta - dtheta_eq over the window"},
    )
    if ctrl is not None:
        ds["abs_release"] = ("time", release, {"long_name": "ABS release valve open"})
        ds["abs_detection"] = (
            "time",
            detection,
            {"long_name": "ABS sensor: disk near standstill while the wheel turns"},
        )
    ds.attrs.update(
        {
            "groan_time_coupled": groan_time(times, groan),
            "coupling_step": float(step),
            "coupling_tol": float(settings.tol),
            "coupling_iterations_mean": float(np.mean(iterations)) if iterations else 0.0,
            "coupling_iterations_max": int(max(iterations)) if iterations else 0,
            "disturbance": float(settings.disturbance),
            "seed": int(settings.seed),
            "groan_window": float(window),
            "groan_threshold": float(settings.groan_threshold),
            "sample_rate": fs,
            "rtol": float(settings.rtol),
            "initial": m.initial,
        }
    )
    return ds


# ---------------------------------------------------------------------------------------------
# both ways, with and without ABS


@dataclass
class _Case:
    name: str
    manoeuvre: Manoeuvre
    path: xr.Dataset = field(repr=False)
    coupled: xr.Dataset = field(repr=False)


def _bursts(time: np.ndarray, flag: np.ndarray) -> np.ndarray:
    iv = groan_intervals(time, flag)
    return np.array([b - a for a, b in iv], dtype=float)


def run_manoeuvre(
    manoeuvre: Manoeuvre,
    groan_map: xr.Dataset,
    settings: CouplingSettings | None = None,
    *,
    compare_abs: bool = True,
    progress: Progress | None = None,
) -> xr.Dataset:
    """Both groan times of a manoeuvre (with an ABS: with and without it), in one Dataset.

    Parameters
    ----------
    manoeuvre : Manoeuvre
    groan_map : xarray.Dataset
        Map of creep groan of the same brake over speed and pressure.
    settings : CouplingSettings, optional
    compare_abs : bool, default True
        With an ABS, also run the manoeuvre without it (case ``without_abs``).
    progress : callable, optional
        ``progress(done, total)`` over the cases (a fraction of a case while it runs).

    Returns
    -------
    xarray.Dataset
        dim ``case`` (``manoeuvre``, or ``without_abs`` and ``with_abs``); the coupled run on
        ``time`` and the map-based path on ``path_time`` (variables of
        :func:`coupled_manoeuvre` and :func:`map_based_manoeuvre`); per case
        ``groan_time_map``, ``groan_time_coupled``, ``groan_time_difference``,
        ``groan_time_tolerance`` [s], ``groan_times_agree``, ``groan_bursts``,
        ``longest_burst`` [s], ``pad_acceleration_peak`` and ``pad_acceleration_rms`` [m/s^2];
        the map as ``map_region`` (``map_speed`` x ``map_pressure``), ``map_boundary_12`` and
        ``map_boundary_23``.
    """
    settings = settings or CouplingSettings()
    if manoeuvre.abs is not None and compare_abs:
        cases = [("without_abs", manoeuvre.without_abs()), ("with_abs", manoeuvre)]
    else:
        cases = [("with_abs" if manoeuvre.abs is not None else "manoeuvre", manoeuvre)]
    done = []
    for i, (name, man) in enumerate(cases):
        path = map_based_manoeuvre(man, groan_map, step=settings.path_step)
        coupled = coupled_manoeuvre(man, settings, progress=part(progress, i, i + 1, len(cases)))
        done.append(_Case(name, man, path, coupled))
    parts = []
    for c in done:
        ds = xr.merge(
            [c.coupled, c.path], compat="no_conflicts", join="outer", combine_attrs="drop"
        )
        t_map = float(c.path.attrs["groan_time_map"])
        t_sim = float(c.coupled.attrs["groan_time_coupled"])
        tol = max(
            GROAN_TIME_TOLERANCE["absolute"], GROAN_TIME_TOLERANCE["relative"] * max(t_map, t_sim)
        )
        bursts = _bursts(ds["time"].values, ds["groan"].values)
        acc = ds["pad_acceleration"].values if "pad_acceleration" in ds else np.zeros(1)
        scalars = {
            "groan_time_map": (t_map, "s", "time in creep groan: map with region-II memory"),
            "groan_time_coupled": (t_sim, "s", "time in creep groan: coupled simulation"),
            "groan_time_difference": (t_sim - t_map, "s", "coupled minus map-based"),
            "groan_time_tolerance": (tol, "s", "stated tolerance of the agreement"),
            "groan_bursts": (bursts.size, "1", "bursts of creep groan (coupled)"),
            "longest_burst": (
                float(bursts.max()) if bursts.size else 0.0,
                "s",
                "longest burst of creep groan (coupled)",
            ),
            "pad_acceleration_peak": (
                float(np.max(np.abs(acc))),
                "m/s^2",
                "largest pad acceleration (coupled)",
            ),
            "pad_acceleration_rms": (
                float(np.sqrt(np.mean(acc**2))),
                "m/s^2",
                "RMS pad acceleration (coupled)",
            ),
            "path_outside_map_fraction": (
                float(c.path.attrs["path_outside_map_fraction"]),
                "1",
                "fraction of the map-based path outside the map",
            ),
        }
        for key, (value, unit, what) in scalars.items():
            ds[key] = ((), value, {"units": unit, "long_name": what})
        ds["groan_times_agree"] = ((), bool(abs(t_sim - t_map) <= tol), {"long_name": "agree"})
        parts.append(ds.expand_dims(case=[c.name]))
    out = xr.concat(
        parts, dim="case", data_vars="all", coords="minimal", compat="override", join="outer"
    )
    flags = (
        "groan",
        "stick",
        "path_groan",
        "path_outside_map",
        "groan_times_agree",
        "abs_release",
        "abs_detection",
        "path_abs_release",
    )
    for name in flags:  # NaN where a case lacks the variable (no ABS there): false
        if name in out and out[name].dtype != bool:
            out[name] = out[name].fillna(0).astype(bool)
    lookup_map = groan_map
    out["map_region"] = (
        ("map_speed", "map_pressure"),
        np.asarray(lookup_map["region"].values, dtype=np.int8),
        dict(lookup_map["region"].attrs),
    )
    for key in ("boundary_12", "boundary_23"):
        out[f"map_{key}"] = (
            ("map_speed",),
            np.asarray(lookup_map[key].values, dtype=float),
            dict(lookup_map[key].attrs),
        )
    out = out.assign_coords(
        map_speed=("map_speed", lookup_map["speed"].values, {"units": "rad/s"}),
        map_pressure=("map_pressure", lookup_map["pressure"].values, {"units": "bar"}),
    )
    coupled0 = done[0].coupled
    out.attrs.update({k: v for k, v in coupled0.attrs.items() if not k.startswith("groan_time")})
    veh = manoeuvre.vehicle
    out.attrs.update(
        {
            "manoeuvre_name": manoeuvre.name,
            "manoeuvre_initial": manoeuvre.initial,
            "manoeuvre_duration": float(manoeuvre.duration),
            "manoeuvre_initial_speed": float(manoeuvre.initial_speed),
            "vehicle.mass": float(veh.mass),
            "vehicle.wheel_radius": float(veh.wheel_radius),
            "vehicle.resistance": float(veh.resistance),
            "vehicle.resistance_quadratic": float(veh.resistance_quadratic),
            "vehicle.wheel_inertia": float(veh.wheel_inertia),
            "vehicle.brakes": int(veh.brakes),
            "groan_time_tolerance_absolute": GROAN_TIME_TOLERANCE["absolute"],
            "groan_time_tolerance_relative": GROAN_TIME_TOLERANCE["relative"],
        }
    )
    if manoeuvre.abs is not None:
        a = manoeuvre.abs
        out.attrs.update(
            {
                "abs.b_de": a.b_de,
                "abs.b_in": a.b_in,
                "abs.threshold": a.threshold,
                "abs.hold_time": a.hold_time,
                "abs.control_period": a.control_period,
                "abs.min_reference_speed": a.min_reference_speed,
            }
        )
    return out


def manoeuvre_summary(ds: xr.Dataset) -> str:
    """What ``creepgroan manoeuvre`` prints for a :func:`run_manoeuvre` Dataset: one line per
    case with both groan times, their difference against the tolerance, the bursts."""
    out = []
    name = ds.attrs.get("manoeuvre_name", "") or "manoeuvre"
    for case in ds["case"].values:
        sel = ds.sel(case=case)
        t_map = float(sel["groan_time_map"])
        t_sim = float(sel["groan_time_coupled"])
        tol = float(sel["groan_time_tolerance"])
        verdict = "agree" if bool(sel["groan_times_agree"]) else "differ"
        label = name if str(case) == "manoeuvre" else f"{name} {str(case).replace('_', ' ')}"
        line = (
            f"{label}: groan {t_map:.2f} s (map, region-II memory), {t_sim:.2f} s (coupled); "
            f"difference {t_sim - t_map:+.2f} s, tolerance {tol:.2f} s: {verdict}; "
            f"bursts {int(sel['groan_bursts'])} (longest {float(sel['longest_burst']):.2f} s); "
            f"pad acceleration peak {float(sel['pad_acceleration_peak']):.3g} m/s^2"
        )
        frac = float(sel["path_outside_map_fraction"])
        if frac > 0:
            line += f"; {100 * frac:.0f} % of the path outside the map"
        out.append(line)
    return "\n".join(out)
