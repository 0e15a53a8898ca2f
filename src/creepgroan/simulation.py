"""Simulate a brake model in time: the Python API behind ``creepgroan simulate``.

Smooth friction laws (bristle, Dahl, Prandtl-Tomlinson, none) go through the
compiled Radau IIA integrator; set-valued laws (Coulomb, Stribeck) through the
event-driven switch method with closed-form phases.
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from creepgroan import _numba
from creepgroan._dataset import DatasetDescription, Variable
from creepgroan._validate import instance, real, real_positive, tolerance
from creepgroan._version import __version__
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress
from creepgroan.solvers.smooth import DEFAULT_SOLVER, CompiledSystem, integrate, raise_failure
from creepgroan.solvers.switch import solve_switch

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "INITIAL_STATES",
    "STICK_LOAD_FRACTION",
    "InitialState",
    "compile_model",
    "initial_state",
    "model_attributes",
    "run_system",
    "simulate",
    "simulate_description",
    "to_dataset",
    "to_description",
]

_numba.install()  # cached kernels load without the refresh of Numba's whole compiler

#: The initial states ``simulate`` knows (``--initial``).
INITIAL_STATES = ("stick", "equilibrium", "rest")

#: Fraction of the break-away force held by the ``stick`` initial state.
STICK_LOAD_FRACTION = 0.999

#: Units and long names of the Dataset variables the structure and the contact define; the
#: friction law's internal states bring their own (``FrictionLaw.state_units``).
_VARIABLES = {
    "torsion_angle": ("rad", "shaft torsion angle dtheta = Omega0 t - theta"),
    "torsion_rate": ("rad/s", "shaft torsion rate"),
    "pad_displacement": ("m", "pad displacement entering the contact"),
    "pad_velocity": ("m/s", "pad velocity entering the contact"),
    "pad_acceleration": ("m/s^2", "pad acceleration"),
    "friction_force": ("N", "friction force F_R"),
    "relative_velocity": ("m/s", "sliding velocity v = (Omega0 - dtheta_dot) r - xdot"),
    "speed": ("rad/s", "motor speed Omega0"),
    "normal_force": ("N", "normal force N"),
    "pressure": ("bar", "brake pressure"),
}


def _attributes(name: str, law) -> dict[str, str]:
    """Units and long name of a Dataset variable: the table above, else the law's own."""
    if name in _VARIABLES:
        unit, long_name = _VARIABLES[name]
    else:
        i = law.state_names.index(name)
        unit, long_name = law.state_units[i], law.state_long_names[i]
    return {"units": unit, "long_name": long_name}


@dataclass(frozen=True)
class InitialState:
    """A state vector and, for set-valued laws, whether the contact starts stuck."""

    state: np.ndarray
    stick: bool


def initial_state(system: CompiledSystem, kind: str, t0: float = 0.0) -> InitialState:
    """The initial state ``kind`` (one of :data:`INITIAL_STATES`) at time ``t0``.

    * ``stick``: the thesis' start just below break-away (Eq. 4.3 and its
      analogue for every structure): the contact holds
      ``STICK_LOAD_FRACTION`` of the break-away force ``F_s``, the disk turns
      with the motor (``dtheta_dot = Omega0``), the structure is in static
      equilibrium under that force (``k dtheta + d Omega0 = F r``, pads
      deflected by ``K^-1 B F``), the bristles carry it (``z = F/sigma0``).
    * ``equilibrium``: steady sliding at ``v = r Omega0`` (Eq. 3.44, 5.25).
    * ``rest``: no torsion, pads undeflected, the disk held (``theta_dot = 0``,
      so ``dtheta_dot = Omega0``) while the motor turns.
    """
    if kind not in INITIAL_STATES:
        raise ParameterError(
            "initial", f"unknown initial state {kind!r}; allowed: {', '.join(INITIAL_STATES)}"
        )
    mech, law = system.mechanics, system.law
    speed = float(system.speed(t0))
    force = float(system.normal_force(t0))
    m = mech.n_positions
    if kind == "stick":
        f0 = STICK_LOAD_FRACTION * law.break_away_force(force)
        q = mech.static_positions(f0, speed)
        qd = np.zeros(m)
        qd[0] = speed
        z = law.stick_states(f0, force)
        return InitialState(np.concatenate([q, qd, z]), stick=True)
    if kind == "equilibrium":
        v0 = mech.radius * speed
        f_eq = float(law.steady_friction(v0, force))
        q = mech.static_positions(f_eq, 0.0)
        z = law.steady_states(v0, force)
        return InitialState(np.concatenate([q, np.zeros(m), z]), stick=v0 == 0.0)
    qd = np.zeros(m)
    qd[0] = speed
    return InitialState(np.concatenate([np.zeros(m), qd, np.zeros(law.n_states)]), stick=True)


#: Most output samples of a simulation without ``force=True`` (``--force``).
MAX_SAMPLES = 10_000_000
#: Output samples per period of the shaft's torsional eigenfrequency, at least.
SAFE_SAMPLES_PER_PERIOD = 10
#: Bytes per output sample (state, derived variables and their copies).
BYTES_PER_SAMPLE = 400


def check_samples(
    duration: float, sample_rate: float, *, force: bool = False, where: str = "sample_rate"
) -> int:
    """Refuse more than :data:`MAX_SAMPLES` output samples unless ``force``; returns them.

    Also refused with ``force``: an output that would take more than half the memory.
    """
    n = duration * sample_rate + 1
    nbytes = n * BYTES_PER_SAMPLE
    estimate = (
        f"{duration:g} s at {sample_rate:g} Hz is {n:.4g} samples (about {nbytes / 1e9:.3g} GB)"
    )
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        total = 0
    if total and nbytes > 0.5 * total:
        raise ParameterError(
            where, f"{estimate}: more than half of this machine's memory; lower the sample rate"
        )
    if n > MAX_SAMPLES and not force:
        raise ParameterError(
            where,
            f"{estimate}: more than {MAX_SAMPLES:.0e} samples; lower the sample rate or the "
            "duration, or add --force (force=True)",
        )
    return int(n)


def check_aliasing(model: BrakeModel, sample_rate: float, *, force: bool = False) -> None:
    """Refuse a sample rate below ``SAFE_SAMPLES_PER_PERIOD`` x the torsional eigenfrequency.

    The stick-slip frequency lies below the shaft's torsional eigenfrequency
    ``sqrt(k / J) / (2 pi)`` and rises toward it with the speed (thesis 4.2.3); a
    coarser record aliases the oscillation and hides the stick phases.
    """
    shaft = model.structure.shaft
    f = float(np.sqrt(shaft.stiffness / shaft.inertia) / (2 * np.pi))
    need = SAFE_SAMPLES_PER_PERIOD * f
    if sample_rate < need and not force:
        raise ParameterError(
            "sample_rate",
            f"{sample_rate:g} Hz is below {SAFE_SAMPLES_PER_PERIOD} x the shaft's torsional "
            f"eigenfrequency ({f:.3g} Hz): the stick-slip would alias; use >= {need:.3g} Hz, "
            "or add --force (force=True)",
        )


def compile_model(model: BrakeModel) -> CompiledSystem:
    """The compiled system of ``model`` at its operating point."""
    return CompiledSystem.from_parts(
        model.structure.mechanics(),
        model.friction,
        model.operating.speed,
        model.normal_force_schedule(),
    )


def simulate(
    model: BrakeModel,
    duration: float = 1.0,
    *,
    speed: float | Schedule | None = None,
    pressure: float | Schedule | None = None,
    normal_force: float | Schedule | None = None,
    initial: str = "stick",
    sample_rate: float = 20_000.0,
    rtol: float = 1e-8,
    atol=None,
    stick_tolerance: float = 0.01,
    progress: Progress | None = None,
    solver=None,
    force: bool = False,
) -> xr.Dataset:
    """Simulate ``model`` for ``duration`` seconds.

    Parameters
    ----------
    model : BrakeModel
    duration : float
        Simulated time [s], > 0.
    speed : float or Schedule, optional
        Motor speed [rad/s]; default the model's.
    pressure : float or Schedule, optional
        Brake pressure [bar] (needs the model's pressure area).
    normal_force : float or Schedule, optional
        Normal force [N].
    initial : {"stick", "equilibrium", "rest"}
        Initial state (see :func:`initial_state`).
    sample_rate : float
        Output sample rate [Hz] (default 20 kHz, like the rig's DAQ).
    rtol : float
        Relative tolerance of the stiff integrator.
    atol : float or array_like, optional
        Absolute tolerance per state (default ``rtol`` times typical magnitudes).
    stick_tolerance : float
        Smooth laws: a sample sticks while ``|v| < stick_tolerance r |Omega0|``.
    progress : callable, optional
        ``progress(done, total)`` in simulated seconds as the integration advances
        (:mod:`creepgroan.progress`).
    solver : solver object, optional
        The stiff integrator for smooth laws: ``creepgroan.solvers.smooth.Radau5()``
        (default), ``Rodas4()`` or ``Rodas5P()`` (see ``docs/solvers.md``).
    force : bool
        Run beyond :data:`MAX_SAMPLES` samples, or at a sample rate below
        :data:`SAFE_SAMPLES_PER_PERIOD` samples per period of the shaft's torsional
        eigenfrequency (see :func:`check_aliasing`).

    Returns
    -------
    xarray.Dataset
        See ``docs/dataset-schema.md``.
    """
    return simulate_description(
        model,
        duration,
        speed=speed,
        pressure=pressure,
        normal_force=normal_force,
        initial=initial,
        sample_rate=sample_rate,
        rtol=rtol,
        atol=atol,
        stick_tolerance=stick_tolerance,
        progress=progress,
        solver=solver,
        force=force,
    ).to_xarray()


def simulate_description(
    model: BrakeModel,
    duration: float = 1.0,
    *,
    speed: float | Schedule | None = None,
    pressure: float | Schedule | None = None,
    normal_force: float | Schedule | None = None,
    initial: str = "stick",
    sample_rate: float = 20_000.0,
    rtol: float = 1e-8,
    atol=None,
    stick_tolerance: float = 0.01,
    progress: Progress | None = None,
    solver=None,
    force: bool = False,
) -> DatasetDescription:
    """:func:`simulate`, its result as the plain parts of the Dataset.

    The parameters are those of :func:`simulate`. The result is what
    :func:`creepgroan.io.netcdf.write_netcdf` writes without importing xarray, and what
    :meth:`~creepgroan._dataset.DatasetDescription.to_xarray` makes the Dataset of
    :func:`simulate` from.
    """
    instance("model", model, BrakeModel, "a BrakeModel (creepgroan.load_model or load_preset)")
    duration = real_positive("duration", duration, " s")
    sample_rate = real_positive("sample_rate", sample_rate, " Hz")
    rtol = real_positive("rtol", rtol)
    if atol is not None:
        atol = tolerance("atol", atol)
    stick_tolerance = real("stick_tolerance", stick_tolerance)
    check_samples(duration, sample_rate, force=force)
    if not 0 < stick_tolerance < 1:
        raise ParameterError("stick-tolerance", f"must lie in (0, 1), got {stick_tolerance}")
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    check_aliasing(model, sample_rate, force=force)
    system = compile_model(model)
    init = initial_state(system, initial)
    n_samples = int(np.floor(duration * sample_rate + 1e-9)) + 1
    times = np.arange(n_samples) / sample_rate
    if model.friction.set_valued:
        states, stick, friction = _run_switch(system, init, times, duration, rtol, progress)
        solver = "switch-closed-form"
    else:
        solver = solver or DEFAULT_SOLVER
        if atol is None:
            atol = rtol * system.typical_scales()  # the integrator's own default
        atol = np.broadcast_to(np.asarray(atol, dtype=float), (system.n_states,)).copy()
        states = run_system(system, init.state, times, rtol, atol, progress, solver)
        stick = friction = None
        solver = solver.name
    ds = to_description(model, system, times, states, stick, friction, stick_tolerance)
    ds.attrs.update(
        {
            "initial": initial,
            "solver": solver,
            "rtol": float(rtol),
            "sample_rate": float(sample_rate),
        }
    )
    if atol is not None:  # smooth laws: the absolute tolerance of each state
        ds.attrs["atol"] = atol
    return ds


def run_system(
    system: CompiledSystem,
    y0: np.ndarray,
    times: np.ndarray,
    rtol: float = 1e-8,
    atol=None,
    progress: Progress | None = None,
    solver=None,
    *,
    duration: float | None = None,
) -> np.ndarray:
    """Integrate a smooth compiled system from ``y0`` at ``times[0] = 0`` and sample it.

    Parameters
    ----------
    system : CompiledSystem
        A system with a smooth friction law.
    y0 : ndarray (n_states,)
        Initial state at t = 0.
    times : ndarray (k,)
        Increasing output times [s] starting at 0.
    rtol, atol, solver
        As :func:`simulate`.
    progress : callable, optional
        ``progress(done, duration)`` in simulated seconds after each chunk.
    duration : float, optional
        End of the integration [s] (default ``times[-1]``).

    Returns
    -------
    ndarray (k, n_states)
        The states at ``times``.

    Raises
    ------
    SolverError
        When the integrator fails (:func:`creepgroan.solvers.smooth.raise_failure`).

    Notes
    -----
    The run is cut into chunks of at most 1 s of simulated time: each kernel call's step
    budget stays independent of the duration. The chunking, hence the result, does not
    depend on whether ``progress`` is given; progress is reported once per chunk.
    """
    duration = float(times[-1]) if duration is None else float(duration)
    n_chunks = max(int(np.ceil(duration / 1.0)), 1)
    edges = np.linspace(0.0, duration, n_chunks + 1)
    states = np.empty((times.size, system.n_states))
    y = y0
    first = 0.0
    k = 0
    for a, b in itertools.pairwise(edges):
        stop = np.searchsorted(times, b, side="right") if b < duration else times.size
        seg = integrate(
            system,
            y,
            a,
            b,
            times[k:stop],
            rtol=rtol,
            atol=atol,
            first_step=first,
            solver=solver or DEFAULT_SOLVER,
        )
        if seg.status != 0:
            raise_failure(seg, system)
        states[k : k + seg.n_samples] = seg.samples[: seg.n_samples]
        k += seg.n_samples
        y = seg.y_end
        first = seg.stats["last_step"]
        if progress is not None:
            progress(b, duration)
    return states


def _run_switch(system, init, times, duration, rtol, progress):
    res = solve_switch(
        system.mechanics,
        system.law,
        system.speed,
        system.normal_force,
        init.state,
        init.stick,
        0.0,
        duration,
        times,
        rtol=rtol,
    )
    if progress is not None:
        progress(duration, duration)
    return res.states, np.asarray(res.stick, dtype=bool), np.asarray(res.friction_force)


def to_dataset(
    model: BrakeModel,
    system: CompiledSystem,
    times: np.ndarray,
    states: np.ndarray,
    stick: np.ndarray | None = None,
    friction: np.ndarray | None = None,
    stick_tolerance: float = 0.01,
) -> xr.Dataset:
    """The simulation Dataset (``docs/dataset-schema.md``) of sampled states.

    The parameters are those of :func:`to_description`, whose parts make the Dataset.
    """
    return to_description(
        model, system, times, states, stick, friction, stick_tolerance
    ).to_xarray()


def to_description(
    model: BrakeModel,
    system: CompiledSystem,
    times: np.ndarray,
    states: np.ndarray,
    stick: np.ndarray | None = None,
    friction: np.ndarray | None = None,
    stick_tolerance: float = 0.01,
) -> DatasetDescription:
    """The parts of the simulation Dataset (``docs/dataset-schema.md``) of sampled states.

    Parameters
    ----------
    model : BrakeModel
        The model (its attributes and TOML go into the Dataset's attributes).
    system : CompiledSystem
        The compiled system that produced ``states``.
    times : ndarray (k,)
        Sample times [s].
    states : ndarray (k, n_states)
    stick, friction : ndarray (k,), optional
        Set-valued laws: the switch method's stick flags and constraint forces; smooth
        laws leave them None (stick is then ``|v| < stick_tolerance r |Omega0|``).
    stick_tolerance : float
        See :func:`simulate`.
    """
    mech, law = system.mechanics, system.law
    fr, vel, spd, nf, dy = system.outputs(times, states)
    m = mech.n_positions
    data = {
        "torsion_angle": states[:, 0],
        "torsion_rate": states[:, m],
    }
    if mech.pad_row is not None:
        data["pad_displacement"] = states[:, :m] @ mech.pad_row
        data["pad_velocity"] = states[:, m : 2 * m] @ mech.pad_row
        data["pad_acceleration"] = dy[:, m : 2 * m] @ mech.pad_row
    if stick is None:
        stick = np.abs(vel) < stick_tolerance * mech.radius * np.abs(spd)
    else:
        # Switch method: while sticking the friction force is the constraint force,
        # which the kernel's kinetic-branch evaluation does not know.
        fr = friction
        speed_rate = system.speed.rate(times)
        xdot = states @ mech.state_matrix.T + np.outer(fr, mech.force_input)
        xdot += np.outer(speed_rate, mech.acceleration_input)
        if mech.pad_row is not None:
            data["pad_acceleration"] = xdot[:, m : 2 * m] @ mech.pad_row
    data["friction_force"] = fr
    data["relative_velocity"] = vel
    for i, name in enumerate(law.state_names):
        data[name] = states[:, 2 * m + i]
    data["stick"] = stick.astype(bool)
    data["speed"] = spd
    data["normal_force"] = nf
    if model.operating.pressure is not None:
        data["pressure"] = model.operating.pressure(times)
    flag = data.pop("stick")
    variables = {k: Variable("time", v, _attributes(k, law)) for k, v in data.items()}
    variables["time"] = Variable("time", times, {"units": "s", "long_name": "time"})
    variables["stick"] = Variable("time", flag, {"long_name": "contact sticks"})
    attrs = {**model_attributes(model), "creepgroan_version": __version__}
    return DatasetDescription(variables, {"time"}, attrs)


def model_attributes(model: BrakeModel) -> dict:
    """Flat ``section.key`` attributes of a model (scalar parameters), plus its TOML."""
    attrs = {
        "model_name": model.name,
        "structure": model.structure.kind,
        "friction_law": model.friction.name,
        "model_toml": dump_model(model),
    }
    shaft = model.structure.shaft
    for key in ("inertia", "stiffness", "damping", "radius"):
        attrs[f"shaft.{key}"] = float(getattr(shaft, key))
    pad = getattr(model.structure, "pad", None)
    if pad is not None:
        for key in ("mass", "stiffness", "damping"):
            attrs[f"pad.{key}"] = float(getattr(pad, key))
    for key, value in model.friction.to_dict().items():
        attrs[f"friction.{key}"] = value
    if model.pressure_area is not None:
        attrs["brake.pressure_area"] = float(model.pressure_area)
    return attrs
