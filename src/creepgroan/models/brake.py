"""The brake model: a structure, a friction law, the pressure area and the operating point."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from creepgroan._validate import positive, real_nonnegative
from creepgroan.errors import ParameterError
from creepgroan.friction import FrictionLaw
from creepgroan.models.schedule import Schedule
from creepgroan.models.structures import Structure

BAR = 1.0e5  # Pa


@dataclass(frozen=True)
class Operating:
    """Motor speed and brake load, each a constant or a schedule.

    Exactly one of ``pressure`` [bar] and ``normal_force`` [N] is given.

    Parameters
    ----------
    speed : Schedule
        Motor speed ``Omega0`` [rad/s].
    pressure : Schedule or None
        Brake pressure [bar] (normal force = pressure x pressure area).
    normal_force : Schedule or None
        Normal force ``N`` [N].
    """

    speed: Schedule
    pressure: Schedule | None = None
    normal_force: Schedule | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", Schedule.coerce(self.speed))
        if self.pressure is not None:
            object.__setattr__(self, "pressure", Schedule.coerce(self.pressure))
        if self.normal_force is not None:
            object.__setattr__(self, "normal_force", Schedule.coerce(self.normal_force))
        if (self.pressure is None) == (self.normal_force is None):
            raise ParameterError(
                "operating", "give exactly one of pressure [bar] and normal_force [N]"
            )
        for name, unit in (("speed", "rad/s"), ("pressure", "bar"), ("normal_force", "N")):
            sched = getattr(self, name)
            if sched is not None and min(sched.values) < 0:
                raise ParameterError(
                    f"operating.{name}", f"must be >= 0 {unit}, got {min(sched.values):g}"
                )


@dataclass(frozen=True)
class BrakeModel:
    """Everything a simulation needs.

    Parameters
    ----------
    structure : Structure
        One of :class:`~creepgroan.models.OneDof`, ``TwoDof``, ``Chain``, ``Modal``.
    friction : FrictionLaw
        The contact law.
    operating : Operating
        Speed and load.
    pressure_area : float or None
        Effective area [m^2] turning brake pressure into normal force; needed
        when the load is given as a pressure.
    name : str
        A label (the preset name or file stem).
    notes : dict
        Free text of the model file's ``[meta]`` table.
    calibration : dict or None
        The model file's ``[calibration]`` table (how the values were fitted), kept
        as read and written back; it does not enter the physics.
    """

    structure: Structure
    friction: FrictionLaw
    operating: Operating
    pressure_area: float | None = None
    name: str = ""
    notes: dict[str, str] = field(default_factory=dict, compare=False)
    calibration: dict | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.pressure_area is not None:
            object.__setattr__(
                self, "pressure_area", positive("brake.pressure_area", self.pressure_area, " m^2")
            )
        if self.operating.pressure is not None and self.pressure_area is None:
            raise ParameterError(
                "brake.pressure_area",
                "a load given as pressure needs [brake] pressure_area [m^2]; "
                "or give operating.normal_force [N]",
            )

    def normal_force_schedule(self) -> Schedule:
        """The normal force ``N(t)`` [N]."""
        op = self.operating
        if op.normal_force is not None:
            return op.normal_force
        return op.pressure.scaled(BAR * self.pressure_area)

    def pressure_to_force(self, pressure_bar):
        if self.pressure_area is None:
            raise ParameterError("brake.pressure_area", "needed to convert pressure to force")
        return np.asarray(pressure_bar, dtype=float) * BAR * self.pressure_area

    def replace(self, **changes) -> BrakeModel:
        return dataclasses.replace(self, **changes)

    def at(
        self,
        speed: float | Schedule | None = None,
        pressure: float | Schedule | None = None,
        normal_force: float | Schedule | None = None,
    ) -> BrakeModel:
        """The same brake at another operating point (pressure in bar, force in N)."""
        if pressure is not None and normal_force is not None:
            raise ParameterError("operating", "give pressure or normal_force, not both")
        speed = _level("speed", speed, "rad/s")
        pressure = _level("pressure", pressure, "bar")
        normal_force = _level("normal_force", normal_force, "N")
        op = self.operating
        new_speed = op.speed if speed is None else Schedule.coerce(speed)
        if pressure is not None:
            op = Operating(new_speed, pressure=Schedule.coerce(pressure))
        elif normal_force is not None:
            op = Operating(new_speed, normal_force=Schedule.coerce(normal_force))
        else:
            op = Operating(new_speed, op.pressure, op.normal_force)
        return self.replace(operating=op)


def _level(name: str, value, unit: str):
    """An operating value of the API: None, a Schedule, or a finite number >= 0."""
    if value is None or isinstance(value, Schedule):
        return value
    return real_nonnegative(name, value, f" {unit}", f"a number [{unit}] or a Schedule")
