"""The vehicle of thesis 6.3 (Eq. 6.14-6.17) and the manoeuvre it drives: mass, wheels,
resistance, the pedal-ramp closed form, the manoeuvre and coupling settings.

See :mod:`creepgroan.countermeasures.vehicle` for the derivation.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from creepgroan._validate import finite, nonnegative, positive
from creepgroan.countermeasures.abs import AbsSettings
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, Schedule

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
