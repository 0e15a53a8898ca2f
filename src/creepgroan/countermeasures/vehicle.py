r"""Drive manoeuvres of a two-wheel vehicle through the map of creep groan (thesis 6.3).

The vehicle (Eq. 6.14-6.15, re-derived)
---------------------------------------
A vehicle of mass ``M`` rolls without wheel slip on wheels of radius ``r_w`` at the wheel
speed ``Omega`` (vehicle speed ``r_w Omega``). The drive torque ``T_0`` (the sum over the
driven wheels, at the wheels), the driving resistance ``F_r(Omega)`` (rolling resistance
and grade ``F_r0`` plus an aerodynamic ``c_2 (r_w Omega)^2``) and the brake torques
``T_b,i`` of the ``n`` braked wheels give, with ``J = M r_w^2 + n J_w`` (``J_w`` the
rotating inertia of one braked wheel)::

    J dOmega/dt = T_0 - r_w F_r(Omega) - sum_i T_b,i                              (6.14)
    Omega(t) = Omega_0 + int_0^t dOmega/dt dtau                                   (6.15)

Divided by ``r_w`` this is the thesis' ``M r dOmega/dt + F_r = T_0 r - sum A_p p mu R/r``
with two slips mended: the drive force is ``T_0 / r_w`` (a torque over the radius; the
printed ``T_0 r`` is not a force), and the brake torque ``mu A_p p R`` acts at the friction
radius ``R`` of the brake while the wheel radius ``r_w`` turns it into a force (guide
errata 10: two radii, two parameters). ``R`` is the brake model's ``shaft.radius``,
``A_p`` its ``pressure_area``, ``mu`` its friction law.

With a constant coefficient ``mu``, no aerodynamic term and the pedal pressure
``p(t) = p_0 - a_0 t`` the integral is the thesis' Eq. 6.16 (``a_0 -> -a_0``: Eq. 6.17)::

    Omega(t) = Omega_0 + (T_0 - r_w F_r0 - n kappa p_0)/J t + n kappa a_0/(2 J) t^2,
    kappa = mu A_p R [N m/bar]                                          (:func:`pedal_ramp_speed`)

(with ``n = 2`` and ``J = M r_w^2`` the ``t^2`` coefficient is the printed
``R mu A_p a_0 / (M r^2)``). The vehicle cannot roll backwards: at ``Omega = 0`` it stays
while the drive cannot overcome the resistance and the brakes' break-away torque
``n R F_s(N)``.

The time spent in creep groan, two ways
---------------------------------------
(a) **From the map, with region-II memory** (:func:`map_based_manoeuvre`): the vehicle is
integrated with the steady-sliding brake torque ``T_b = R F_ss(R Omega, A_p p)`` (the
friction curve, ``mu(v)`` of the law instead of a constant), the path
``(Omega(t), p(t))`` is located on a map of creep groan (:func:`path_regions`, the map's
boundary curves interpolated in speed) and the state follows its history
(:func:`groan_with_memory`): entering region III starts groan (the equilibrium is
unstable), entering region I ends it (no stick-slip cycle exists), region II keeps what it
had. At ``t = 0`` the brake is in groan if it starts from ``stick`` (the standing vehicle:
the brake holds, the start lies on the stick-slip cycle) in region II or III, or from
``equilibrium`` (rolling: steady sliding) in region III.

(b) **Fully coupled** (:func:`coupled_manoeuvre`): the wheel speed is the brake model's
``speed`` input ``Omega0`` (the wheel is the rig's motor, the brake's shaft compliance sits
between wheel and disk) and the shaft torque ``T_s = k_theta dtheta + d_theta dtheta_dot``
that the brake model transmits is ``T_b,i`` in Eq. 6.14 — the stick-slip torque, not a
mean. The two are integrated together in macro steps of ``step`` (the ECU's cycle with an
ABS): over each step the brake model runs with the wheel speed linear between its values at
the ends (a :class:`~creepgroan.Schedule`), the vehicle's end speed follows from the
trapezoidal integral of Eq. 6.14 over the brake's samples, and the step is repeated with
that end speed until it changes by less than ``tol`` (a fixed-point iteration: the brake's
torque depends on the end speed only through the disk inertia and the sliding speed, a
contraction by about ``n I / J``, 0.3 % for the examples, so one or two repeats settle
it). Why not one-way: the brake torque decides the acceleration, and during groan its mean
over a cycle is not the steady-sliding one; iterating inside the step is exact to the
tolerance and cheap. The groan of the coupled run is detected from the torsion signal as
in the ramp experiments (:func:`creepgroan.analysis.ramps.detect_groan`: stick phases
present and the torsion oscillation's envelope above 30 % of the stick-slip scale).

A small random ripple on the normal force (relative RMS ``disturbance``, as in
:func:`~creepgroan.analysis.ramps.ramp_experiment`) stands for the rig's and the road's
noise: without it a path into region III from steady sliding would stay on the unstable
equilibrium far too long (the delayed loss of stability of a slow passage through a Hopf
point).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan._validate import finite, nonnegative, positive
from creepgroan.analysis.limit_cycle import REGION_I, REGION_II, REGION_III, REGION_SLIP_CYCLE
from creepgroan.countermeasures.abs import AbsController, AbsSettings, detect_creep_groan
from creepgroan.errors import ParameterError, SolverError
from creepgroan.models import BAR, BrakeModel, Schedule

__all__ = [
    "GROAN_TIME_TOLERANCE",
    "INITIAL_BRAKE_STATES",
    "CouplingSettings",
    "Manoeuvre",
    "RegionLookup",
    "Vehicle",
    "coupled_manoeuvre",
    "default_map_grid",
    "groan_intervals",
    "groan_time",
    "groan_with_memory",
    "map_based_manoeuvre",
    "path_regions",
    "pedal_ramp_speed",
    "run_manoeuvre",
    "steady_brake_torque",
]

#: Brake states a manoeuvre may start from (those of :func:`creepgroan.simulate`).
INITIAL_BRAKE_STATES = ("stick", "equilibrium")

#: Agreement of the two groan times: ``|t_map - t_coupled| <= max(absolute, relative * t)``
#: with ``t`` the larger of the two (see ``docs/manoeuvres.md`` for why they differ).
GROAN_TIME_TOLERANCE = {"absolute": 0.3, "relative": 0.15}


# ---------------------------------------------------------------------------------------------
# the vehicle


@dataclass(frozen=True)
class Vehicle:
    """The two-wheel vehicle of Eq. 6.14 (re-derived, module docstring).

    Parameters
    ----------
    mass : float
        Vehicle mass ``M`` [kg].
    wheel_radius : float
        Rolling radius of the wheels ``r_w`` [m] (not the brake's friction radius ``R``).
    drive_torque : float or Schedule
        Drive torque ``T_0`` at the wheels, summed over the driven wheels [N m]; a constant
        or a schedule over time.
    resistance : float, default 0
        Driving resistance at rest and at creep speed ``F_r0`` [N] (rolling resistance,
        grade), opposing the motion.
    resistance_quadratic : float, default 0
        Aerodynamic coefficient ``c_2`` [N s^2/m^2]: ``F_r = F_r0 + c_2 (r_w Omega)^2``.
    wheel_inertia : float, default 0
        Rotating inertia of one braked wheel ``J_w`` [kg m^2] (wheel, hub; the brake
        disk is the brake model's own inertia).
    brakes : int, default 2
        Number ``n`` of braked wheels, each with the same brake and pressure (the sum of
        Eq. 6.14 over ``i = 1, 2``).
    """

    mass: float
    wheel_radius: float
    drive_torque: Schedule
    resistance: float = 0.0
    resistance_quadratic: float = 0.0
    wheel_inertia: float = 0.0
    brakes: int = 2

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "mass", positive("vehicle.mass", self.mass, " kg"))
        s(self, "wheel_radius", positive("vehicle.wheel_radius", self.wheel_radius, " m"))
        torque = self.drive_torque
        if not isinstance(torque, Schedule):
            torque = Schedule.constant(finite("vehicle.drive_torque", torque))
        if min(torque.values) < 0:
            raise ParameterError("vehicle.drive_torque", "must be >= 0 N m (no reverse gear)")
        s(self, "drive_torque", torque)
        s(self, "resistance", nonnegative("vehicle.resistance", self.resistance, " N"))
        s(
            self,
            "resistance_quadratic",
            nonnegative("vehicle.resistance_quadratic", self.resistance_quadratic, " N s^2/m^2"),
        )
        s(
            self,
            "wheel_inertia",
            nonnegative("vehicle.wheel_inertia", self.wheel_inertia, " kg m^2"),
        )
        if isinstance(self.brakes, bool) or not isinstance(self.brakes, int | np.integer):
            raise ParameterError(
                "vehicle.brakes", f"must be a whole number >= 1, got {self.brakes!r}"
            )
        if self.brakes < 1:
            raise ParameterError("vehicle.brakes", f"must be >= 1, got {self.brakes}")
        s(self, "brakes", int(self.brakes))

    def inertia(self, disk_inertia: float = 0.0) -> float:
        """``J = M r_w^2 + n (J_w + disk_inertia)`` [kg m^2], the vehicle seen at the wheel."""
        return self.mass * self.wheel_radius**2 + self.brakes * (self.wheel_inertia + disk_inertia)

    def resistance_force(self, speed):
        """Driving resistance ``F_r(Omega) = F_r0 + c_2 (r_w Omega)^2`` [N] at wheel speed(s)."""
        w = np.asarray(speed, dtype=float)
        return self.resistance + self.resistance_quadratic * (self.wheel_radius * w) ** 2

    def net_torque(self, t, speed, brake_torque):
        """``T_0(t) - r_w F_r(Omega) - n T_b`` [N m], ``T_b`` the torque of one brake."""
        return (
            self.drive_torque(t)
            - self.wheel_radius * self.resistance_force(speed)
            - self.brakes * np.asarray(brake_torque, dtype=float)
        )


def steady_brake_torque(model: BrakeModel, speed, pressure) -> np.ndarray:
    """Torque of one brake at steady sliding ``R F_ss(R Omega, A_p p)`` [N m].

    Parameters
    ----------
    model : BrakeModel
        Needs a pressure area; ``R`` is its friction radius.
    speed : array_like
        Wheel (disk) speed ``Omega`` [rad/s], >= 0.
    pressure : array_like
        Brake pressure [bar].
    """
    radius = float(model.structure.shaft.radius)
    w, p = np.broadcast_arrays(np.asarray(speed, float), np.asarray(pressure, float))
    force = model.pressure_to_force(p)
    return radius * np.asarray(model.friction.steady_friction(radius * w, force), dtype=float)


def _break_away_torque(model: BrakeModel, pressure: float) -> float:
    force = float(model.pressure_to_force(pressure))
    return float(model.structure.shaft.radius) * model.friction.break_away_force(force)


def pedal_ramp_speed(
    vehicle: Vehicle,
    torque_per_bar: float,
    initial_pressure: float,
    release_rate: float,
    initial_speed: float,
    time,
    disk_inertia: float = 0.0,
) -> np.ndarray:
    """Wheel speed under a linear pedal ramp with a constant friction coefficient (Eq. 6.16/6.17).

    ``Omega(t) = Omega_0 + (T_0 - r_w F_r0 - n kappa p_0)/J t + n kappa a_0/(2 J) t^2`` for
    ``p(t) = p_0 - a_0 t`` (``a_0 > 0``: the driver releases the pedal, Eq. 6.16;
    ``a_0 < 0``: presses it, Eq. 6.17), ``kappa = mu A_p R`` the torque of one brake per
    bar. Valid while ``p >= 0`` and the vehicle moves, with a constant drive torque and no
    aerodynamic term (``J`` from :meth:`Vehicle.inertia`).

    Parameters
    ----------
    vehicle : Vehicle
    torque_per_bar : float
        ``kappa`` [N m/bar].
    initial_pressure : float
        ``p_0`` [bar].
    release_rate : float
        ``a_0`` [bar/s].
    initial_speed : float
        ``Omega_0`` [rad/s].
    time : array_like
        [s].
    disk_inertia : float, default 0
        Inertia of one brake disk [kg m^2], added per brake to ``J``.

    Returns
    -------
    numpy.ndarray
        ``Omega(t)`` [rad/s].
    """
    if not vehicle.drive_torque.is_constant or vehicle.resistance_quadratic:
        raise ParameterError(
            "vehicle", "the closed form needs a constant drive torque and no aerodynamic term"
        )
    t = np.asarray(time, dtype=float)
    j = vehicle.inertia(disk_inertia)
    n = vehicle.brakes
    t0 = vehicle.drive_torque.values[0]
    a = (t0 - vehicle.wheel_radius * vehicle.resistance - n * torque_per_bar * initial_pressure) / j
    b = n * torque_per_bar * release_rate / (2.0 * j)
    return initial_speed + a * t + b * t**2


# ---------------------------------------------------------------------------------------------
# the manoeuvre


@dataclass(frozen=True)
class Manoeuvre:
    """A drive manoeuvre: vehicle, brake, the driver's pedal, the start.

    Parameters
    ----------
    vehicle : Vehicle
    model : BrakeModel
        The brake of each braked wheel (its operating point is ignored); needs a pressure
        area.
    pedal : Schedule
        The driver's pedal pressure ``p_d(t)`` [bar]: decreasing for a drive-off, increasing
        for a stop, released briefly and re-applied for cadence braking.
    duration : float
        [s].
    initial_speed : float
        Wheel speed ``Omega_0`` at ``t = 0`` [rad/s], > 0 (Eq. 6.15).
    initial : {"stick", "equilibrium"}
        The brake's state at ``t = 0``: ``stick`` for a vehicle creeping off with the brake
        holding (drive-off), ``equilibrium`` for steady sliding (a rolling vehicle, stopping).
    abs : AbsSettings or None
        The ABS control loop, or none.
    name : str
    """

    vehicle: Vehicle
    model: BrakeModel
    pedal: Schedule
    duration: float
    initial_speed: float
    initial: str = "stick"
    abs: AbsSettings | None = None
    name: str = ""

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "pedal", Schedule.coerce(self.pedal))
        if min(self.pedal.values) < 0:
            raise ParameterError("pressure", "the pedal pressure must be >= 0 bar")
        s(self, "duration", positive("manoeuvre.duration", self.duration, " s"))
        s(
            self,
            "initial_speed",
            positive("manoeuvre.initial_speed", self.initial_speed, " rad/s"),
        )
        if self.initial not in INITIAL_BRAKE_STATES:
            raise ParameterError(
                "manoeuvre.initial",
                f"unknown brake state {self.initial!r}; allowed: {', '.join(INITIAL_BRAKE_STATES)}",
            )
        if self.model.pressure_area is None:
            raise ParameterError(
                "brake.pressure_area", "a manoeuvre needs the brake's pressure area [m^2]"
            )

    def without_abs(self) -> Manoeuvre:
        return _replace(self, abs=None)


def _replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)


@dataclass(frozen=True)
class CouplingSettings:
    """Numerics of the coupled simulation and the map-based path.

    Attributes
    ----------
    sample_rate : float, default 4000
        Output samples of the coupled run [Hz]; also the high-resolution wheel-speed
        sensor's rate for the ABS.
    step : float, default 0.005
        Macro step of the coupling [s] (replaced by the ABS's control period when there
        is one); rounded to whole samples.
    tol : float, default 1e-6
        Iterate a macro step until its end speed changes by less than this [rad/s].
    max_iterations : int, default 8
    rtol : float, default 1e-8
        Relative tolerance of the stiff integrator.
    disturbance : float, default 1e-3
        Relative RMS of the normal-force ripple (module docstring); 0 for none.
    seed : int, default 0
    path_step : float, default 0.001
        Time step of the map-based path [s] (RK4).
    groan_threshold : float, default 0.3
        Coupled run: groan when the torsion envelope exceeds this fraction of the
        stick-slip scale (:func:`creepgroan.analysis.ramps.detect_groan`).
    groan_window : float or None
        Envelope window [s]; default 4 shaft periods.
    min_groan : float, default 0.0
        Bursts and pauses of coupled groan shorter than this are dropped/bridged [s]
        (0: keep every burst, as the ABS needs).
    """

    sample_rate: float = 4000.0
    step: float = 0.005
    tol: float = 1e-6
    max_iterations: int = 8
    rtol: float = 1e-8
    disturbance: float = 1e-3
    seed: int = 0
    path_step: float = 0.001
    groan_threshold: float = 0.3
    groan_window: float | None = None
    min_groan: float = 0.0

    def __post_init__(self) -> None:
        positive("simulation.sample_rate", self.sample_rate, " Hz")
        positive("simulation.step", self.step, " s")
        positive("simulation.tol", self.tol, " rad/s")
        positive("simulation.path_step", self.path_step, " s")
        if self.step * self.sample_rate < 1:
            raise ParameterError(
                "simulation.step", "must hold at least one sample (step * sample_rate >= 1)"
            )
        if not 0 < self.rtol < 1e-2:
            raise ParameterError("simulation.rtol", f"must lie in (0, 1e-2), got {self.rtol}")
        if not (math.isfinite(self.disturbance) and 0 <= self.disturbance < 0.1):
            raise ParameterError(
                "simulation.disturbance", f"must lie in [0, 0.1), got {self.disturbance!r}"
            )
        if int(self.max_iterations) < 1:
            raise ParameterError("simulation.max_iterations", "must be >= 1")
        if not 0 < self.groan_threshold <= 1:
            raise ParameterError("simulation.groan_threshold", "must lie in (0, 1]")
        if self.groan_window is not None:
            positive("simulation.groan_window", self.groan_window, " s")
        nonnegative("simulation.min_groan", self.min_groan, " s")


# ---------------------------------------------------------------------------------------------
# regions along a path and the memory of region II


class RegionLookup:
    """Regions of a map of creep groan at arbitrary (speed, load) points.

    On a speed line whose regions rise monotonically I -> II -> III with load (at most one
    Hopf crossing, no class 4, no failed cell), the region follows from the line's boundary
    curves ``boundary_12`` and ``boundary_23``, interpolated linearly in speed between the
    two neighbouring lines where both are finite (else the nearer line's value): ``III``
    at or above the II/III boundary, ``II`` at or above the I/II boundary, else ``I``. A
    missing boundary means the line has no such transition inside the map. Elsewhere the
    nearest cell decides. Points outside the map take the nearest edge and are reported.

    Parameters
    ----------
    groan_map : xarray.Dataset
        From :func:`creepgroan.analysis.maps.creep_groan_map` (or read back from NetCDF).
    """

    def __init__(self, groan_map: xr.Dataset) -> None:
        if "region" not in groan_map:
            raise ParameterError("map", "not a map of creep groan (no 'region' variable)")
        dims = groan_map["region"].dims
        if len(dims) != 2 or dims[0] != "speed":
            raise ParameterError("map", f"expected region over (speed, load), got dims {dims}")
        self.load_kind = dims[1]
        self.speeds = np.asarray(groan_map["speed"].values, dtype=float)
        self.loads = np.asarray(groan_map[self.load_kind].values, dtype=float)
        self.region = np.asarray(groan_map["region"].values, dtype=np.int8)
        ns = self.speeds.size
        self.b12 = np.asarray(groan_map.get("boundary_12", np.full(ns, np.nan)), dtype=float)
        self.b23 = np.asarray(groan_map.get("boundary_23", np.full(ns, np.nan)), dtype=float)
        n_hopf = np.asarray(groan_map.get("n_hopf", np.zeros(ns)), dtype=int)
        monotone = np.all(np.diff(self.region, axis=1) >= 0, axis=1)
        valid = np.all((self.region >= REGION_I) & (self.region <= REGION_III), axis=1)
        self.simple = monotone & valid & (n_hopf <= 1)

    def _nearest(self, grid: np.ndarray, x: np.ndarray) -> np.ndarray:
        if grid.size == 1:
            return np.zeros(x.shape, dtype=int)
        i = np.clip(np.searchsorted(grid, x), 1, grid.size - 1)
        left = grid[i - 1]
        right = grid[i]
        return np.where(np.abs(x - left) <= np.abs(right - x), i - 1, i)

    def _boundary(self, curve: np.ndarray, speed: np.ndarray, nearest: np.ndarray):
        s = self.speeds
        out = curve[nearest].copy()
        if s.size == 1:
            return out
        i = np.clip(np.searchsorted(s, speed), 1, s.size - 1)
        lo, hi = curve[i - 1], curve[i]
        inside = (speed >= s[0]) & (speed <= s[-1]) & np.isfinite(lo) & np.isfinite(hi)
        frac = np.clip((speed - s[i - 1]) / (s[i] - s[i - 1]), 0.0, 1.0)
        return np.where(inside, lo + frac * (hi - lo), out)

    def __call__(self, speed, load) -> tuple[np.ndarray, np.ndarray]:
        """Regions (int8, 1..4, 0 failed) and a flag "outside the map" at the points."""
        w, p = np.broadcast_arrays(np.asarray(speed, float), np.asarray(load, float))
        i = self._nearest(self.speeds, w)
        j = self._nearest(self.loads, p)
        cell = self.region[i, j]
        b12 = self._boundary(self.b12, w, i)
        b23 = self._boundary(self.b23, w, i)
        if self.speeds.size > 1:
            k = np.clip(np.searchsorted(self.speeds, w), 1, self.speeds.size - 1)
            use = self.simple[k - 1] & self.simple[k]
        else:
            use = np.broadcast_to(self.simple[0], w.shape)
        with np.errstate(invalid="ignore"):
            unstable = np.isfinite(b23) & (p >= b23)
            cycle = np.isfinite(b12) & (p >= b12)
        refined = np.where(unstable, REGION_III, np.where(cycle, REGION_II, REGION_I))
        out = np.where(use, refined, cell).astype(np.int8)
        outside = (
            (w < self.speeds[0])
            | (w > self.speeds[-1])
            | (p < self.loads[0])
            | (p > self.loads[-1])
        )
        return out, outside


def path_regions(groan_map: xr.Dataset, speed, load) -> np.ndarray:
    """Regions of the map of creep groan along a path (see :class:`RegionLookup`).

    Parameters
    ----------
    groan_map : xarray.Dataset
    speed : array_like
        Wheel (motor) speed [rad/s].
    load : array_like
        Pressure [bar] (or normal force [N], the map's load).

    Returns
    -------
    numpy.ndarray of int8
    """
    return RegionLookup(groan_map)(speed, load)[0]


def groan_with_memory(regions, initial_groan: bool) -> np.ndarray:
    """Creep groan along a path with the memory of region II.

    Region III sets groan (unstable equilibrium: the stick-slip cycle is all there is),
    region I and the pure-slip class 4 clear it (no stick-slip cycle), region II and failed
    cells keep the previous state.

    Parameters
    ----------
    regions : array_like of int
        Regions along the path, in time order.
    initial_groan : bool
        The state before the first sample.

    Returns
    -------
    numpy.ndarray of bool
    """
    r = np.asarray(regions)
    state = np.full(r.shape, -1, dtype=np.int8)
    state[r == REGION_III] = 1
    state[(r == REGION_I) | (r == REGION_SLIP_CYCLE)] = 0
    idx = np.where(state >= 0, np.arange(r.size), -1)
    last = np.maximum.accumulate(idx) if r.size else idx
    out = np.where(last >= 0, state[np.maximum(last, 0)] == 1, bool(initial_groan))
    return out.astype(bool)


def groan_time(time, flag) -> float:
    """Time spent in groan [s]: each flagged sample counts until the next sample."""
    t = np.asarray(time, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if t.size < 2:
        return 0.0
    dt = np.diff(t)
    return float(np.sum(dt[f[:-1]]))


def groan_intervals(time, flag) -> list[tuple[float, float]]:
    """The stretches of groan as ``(start, stop)`` [s] (stop: the first sample without)."""
    t = np.asarray(time, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if t.size == 0:
        return []
    edges = np.flatnonzero(f[1:] != f[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [f.size]))
    out = []
    for a, b in zip(starts, stops, strict=True):
        if f[a]:
            out.append((float(t[a]), float(t[b]) if b < t.size else float(t[-1])))
    return out


def _initial_groan(region: int, initial: str) -> bool:
    if initial == "stick":
        return region in (REGION_II, REGION_III)
    return region == REGION_III


# ---------------------------------------------------------------------------------------------
# (a) the map-based manoeuvre


def default_map_grid(manoeuvre: Manoeuvre, n_speed: int = 50, n_pressure: int = 41):
    """A map grid covering a manoeuvre: speed 0.02 .. max(1, 1.1 x top speed) rad/s, pressure
    0 .. 1.05 x the largest pedal pressure (at least 1 bar)."""
    from creepgroan.analysis.maps import MapGrid

    top = float(np.max(_vehicle_path(manoeuvre.without_abs(), 0.01)["speed"]))
    w_max = max(1.0, 1.1 * top)
    p_max = max(1.0, 1.05 * max(manoeuvre.pedal.values))
    return MapGrid.linspace((0.02, w_max, n_speed), (0.0, p_max, n_pressure), "pressure")


def _vehicle_path(
    manoeuvre: Manoeuvre,
    step: float,
    lookup: RegionLookup | None = None,
) -> dict[str, np.ndarray]:
    """RK4 of Eq. 6.14 with the steady-sliding brake torque; with an ABS the ECU acts on the
    map's groan state (needs ``lookup``)."""
    m = manoeuvre
    veh = m.vehicle
    model = m.model
    j = veh.inertia(float(model.structure.shaft.inertia))
    abs_ = m.abs
    n = max(1, math.ceil(m.duration / step - 1e-9))
    times = np.minimum(np.arange(n + 1) * step, m.duration)
    omega = np.empty(n + 1)
    press = np.empty(n + 1)
    release = np.zeros(n + 1, dtype=bool)
    omega[0] = m.initial_speed
    press[0] = float(m.pedal(0.0))
    ctrl = AbsController(abs_, press[0]) if abs_ is not None else None
    groan = np.zeros(n + 1, dtype=bool)
    region = np.zeros(n + 1, dtype=np.int8)
    if ctrl is not None:
        region[0] = lookup(omega[0], press[0])[0]
        groan[0] = _initial_groan(int(region[0]), m.initial)
        if groan[0]:
            ctrl.observe([0.0], [True])

    def rate(t, w, p):
        if w <= 0.0:
            # standing: the brakes hold up to their break-away torque
            free = float(veh.net_torque(t, 0.0, 0.0))
            return max(free - veh.brakes * _break_away_torque(model, p), 0.0) / j
        return float(veh.net_torque(t, w, steady_brake_torque(model, w, p))) / j

    valve = False
    period = -1
    for k in range(n):
        t0, t1 = times[k], times[k + 1]
        h = t1 - t0
        stages = np.array([t0, t0 + 0.5 * h, t1])
        if ctrl is not None:
            # the ECU switches the valves at multiples of its control period
            now = math.floor(t0 / abs_.control_period + 1e-9)
            if now != period:
                period = now
                valve = ctrl.groan(t0)
            rel, ps = ctrl.advance(t0, t1, m.pedal, stages, release=valve)
            release[k] = rel
        else:
            ps = m.pedal(stages)
        w = omega[k]
        k1 = rate(t0, w, ps[0])
        k2 = rate(t0 + 0.5 * h, w + 0.5 * h * k1, ps[1])
        k3 = rate(t0 + 0.5 * h, w + 0.5 * h * k2, ps[1])
        k4 = rate(t1, w + h * k3, ps[2])
        omega[k + 1] = max(w + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0, 0.0)
        press[k + 1] = ps[2]
        if ctrl is not None:
            region[k + 1] = lookup(omega[k + 1], press[k + 1])[0]
            r = int(region[k + 1])
            if omega[k] <= 0.0 < omega[k + 1]:
                g = _initial_groan(r, "stick")  # moving off: the standing brake stuck
            elif r == REGION_III:
                g = True
            elif r in (REGION_I, REGION_SLIP_CYCLE):
                g = False
            else:
                g = bool(groan[k])
            groan[k + 1] = g and omega[k + 1] > 0.0
            if groan[k + 1]:
                ctrl.observe([t1], [True])
    if ctrl is not None:
        release[n] = ctrl.groan(times[n])
    return {
        "time": times,
        "speed": omega,
        "pressure": press,
        "release": release,
        "region": region,
        "groan": groan,
    }


def map_based_manoeuvre(
    manoeuvre: Manoeuvre, groan_map: xr.Dataset, *, step: float = 1e-3
) -> xr.Dataset:
    """Way (a): the vehicle path on the map of creep groan, groan with region-II memory.

    Parameters
    ----------
    manoeuvre : Manoeuvre
    groan_map : xarray.Dataset
        A map over speed and pressure of the same brake.
    step : float, default 1e-3
        RK4 step of Eq. 6.14 [s]. With an ABS the ECU acts on the map's groan state: it
        switches the valves at the first step of each of its control periods.

    Returns
    -------
    xarray.Dataset
        dim ``path_time`` [s]: ``path_speed`` (wheel speed, rad/s), ``path_pressure`` and
        ``path_pedal_pressure`` [bar], ``path_brake_torque`` [N m] (one brake, steady
        sliding), ``path_vehicle_speed`` [m/s], ``path_region``, ``path_groan``,
        ``path_outside_map`` and, with an ABS, ``path_abs_release``; attribute
        ``groan_time_map`` [s].
    """
    lookup = RegionLookup(groan_map)
    if lookup.load_kind != "pressure":
        raise ParameterError("map", "a manoeuvre needs a map over speed and pressure [bar]")
    path = _vehicle_path(manoeuvre, step, lookup)
    t, w, p = path["time"], path["speed"], path["pressure"]
    region, outside = lookup(w, p)
    outside &= w > 0.0  # a standing vehicle (Omega = 0) is not on the map and does not groan
    if manoeuvre.abs is None:
        # a standing vehicle does not groan, and its brake sticks: a restart begins from stick
        groan = np.zeros(t.size, dtype=bool)
        moving = w > 0.0
        edges = np.flatnonzero(moving[1:] != moving[:-1]) + 1
        starts = np.concatenate(([0], edges))
        stops = np.concatenate((edges, [t.size]))
        for a, b in zip(starts, stops, strict=True):
            if moving[a]:
                initial = manoeuvre.initial if a == 0 else "stick"
                groan[a:b] = groan_with_memory(region[a:b], _initial_groan(int(region[a]), initial))
    else:
        groan = path["groan"]
    torque = steady_brake_torque(manoeuvre.model, w, p)
    veh = manoeuvre.vehicle
    dim = "path_time"
    ds = xr.Dataset(
        {
            "path_speed": (dim, w, {"units": "rad/s", "long_name": "wheel speed Omega"}),
            "path_pressure": (dim, p, {"units": "bar", "long_name": "brake pressure"}),
            "path_pedal_pressure": (
                dim,
                manoeuvre.pedal(t),
                {"units": "bar", "long_name": "pedal pressure p_d"},
            ),
            "path_brake_torque": (
                dim,
                torque,
                {"units": "N m", "long_name": "steady-sliding torque of one brake"},
            ),
            "path_vehicle_speed": (
                dim,
                veh.wheel_radius * w,
                {"units": "m/s", "long_name": "vehicle speed r_w Omega"},
            ),
            "path_region": (
                dim,
                region,
                {"long_name": "region of the map of creep groan on the path", "units": "1"},
            ),
            "path_groan": (dim, groan, {"long_name": "creep groan (map, region-II memory)"}),
            "path_outside_map": (dim, outside, {"long_name": "path point outside the map"}),
        },
        coords={dim: (dim, t, {"units": "s", "long_name": "time"})},
    )
    if manoeuvre.abs is not None:
        ds["path_abs_release"] = (
            dim,
            path["release"],
            {"long_name": "ABS release valve open (map-based ECU)"},
        )
    ds.attrs["groan_time_map"] = groan_time(t, groan)
    ds.attrs["path_outside_map_fraction"] = float(np.mean(outside))
    return ds


# ---------------------------------------------------------------------------------------------
# (b) the fully coupled simulation


def _ripple(duration: float, level: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    from creepgroan.analysis.ramps import DISTURBANCE_STEP

    grid = np.arange(0.0, duration + 2 * DISTURBANCE_STEP, DISTURBANCE_STEP)
    xi = np.random.default_rng(seed).standard_normal(grid.size)
    xi[0] = 0.0
    return grid, level * xi


def coupled_manoeuvre(
    manoeuvre: Manoeuvre,
    settings: CouplingSettings | None = None,
    *,
    progress: Callable[[float], None] | None = None,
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
        Called with the fraction done (0..1).

    Returns
    -------
    xarray.Dataset
        The simulation in the schema of :func:`creepgroan.simulate` (``speed`` is the wheel
        speed, ``pressure`` the brake pressure without the ripple) plus ``disk_speed``
        [rad/s], ``shaft_torque`` [N m], ``pedal_pressure`` [bar], ``vehicle_speed`` [m/s],
        ``groan`` (detected), ``groan_envelope`` [rad], with an ABS ``abs_release`` and
        ``abs_detection``; attributes ``groan_time_coupled`` [s] and the coupling statistics.
    """
    from creepgroan.analysis.ramps import (
        WINDOW_PERIODS,
        detect_groan,
        stick_slip_reference,
        torsion_equilibrium,
    )
    from creepgroan.io.model_file import dump_model
    from creepgroan.simulation import _dataset, compile_model, initial_state
    from creepgroan.solvers.smooth import CompiledSystem, integrate, raise_failure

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
            progress(t1 / duration)

    full = model.at(
        speed=Schedule(tuple(speed_t), tuple(speed_v)),
        normal_force=Schedule(tuple(load_t), tuple(load_v)),
    )
    ds = _dataset(full, compile_model(full), times, states, None, None, 0.01)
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
    progress: Callable[[float], None] | None = None,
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
        Fraction done (0..1).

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

        def part(f, i=i):
            if progress is not None:
                progress((i + f) / len(cases))

        path = map_based_manoeuvre(man, groan_map, step=settings.path_step)
        coupled = coupled_manoeuvre(man, settings, progress=part)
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
