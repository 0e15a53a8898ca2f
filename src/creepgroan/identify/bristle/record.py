"""Data preparation for the bristle identification: the measured record in SI, its initial
state (Eq. 4.3), the stick-start check, the simulation from a record and the default box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.friction import FrictionLaw
from creepgroan.identify.bristle.parameters import SearchSpace
from creepgroan.io.units import convert
from creepgroan.models import BrakeModel, LinearMechanics, Schedule
from creepgroan.models.brake import BAR
from creepgroan.solvers.smooth import CompiledSystem, integrate
from creepgroan.solvers.switch import solve_switch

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
    errata 6: the ``k_r`` of Eq. 4.3 is ``k_x``), and the friction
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
    return system.outputs(t, states)[0]


# ---------------------------------------------------------------------------------------------
# bounds


def default_bounds(record: Record, model: BrakeModel) -> SearchSpace:
    """A box for ``X`` that the record itself suggests.

    * ``mu_d``: ``[0.7, 1.1]`` times the record's mean friction coefficient
      ``mean(k_theta dtheta + d_theta dtheta_dot) / (r N)`` (the shaft balance
      averaged over whole cycles; the kinetic coefficient lies a little below it);
    * ``mu_s - mu_d``: ``[0, k_theta ptp(dtheta) / (r N)]``: twice the largest
      value the peak-to-peak torsion allows (the stick-slip amplitude in angle is
      at least ``N (mu_s - mu_d) r / k_theta``, Eq. 3.9 with errata 3);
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
