"""The one-parameter family of brake systems a branch of periodic orbits lives in.

The continuation parameter is the motor speed ``speed`` [rad/s], the brake
``pressure`` [bar], the ``normal_force`` [N], or any numeric key of the model
file written ``section.key`` (``friction.mu_static``, ``shaft.damping``,
``pad.mass``, ``brake.pressure_area``, ...; SI units as in the model file's
tables). The other operating values stay at the model's (or the ones given).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from creepgroan.analysis.stability import equilibrium_states
from creepgroan.errors import ParameterError
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.solvers.smooth import CompiledSystem

#: Units of the operating parameters (keys of the model file carry their SI unit).
OPERATING_UNITS = {"speed": "rad/s", "pressure": "bar", "normal_force": "N"}


def _replace_key(model: BrakeModel, key: str, value: float) -> BrakeModel:
    """``model`` with the model-file key ``section.key`` set to ``value`` (SI)."""
    section, _, name = key.partition(".")
    if not name:
        raise ParameterError("continuation.parameter", f"expected section.key, got {key!r}")
    try:
        if section == "friction":
            getattr(model.friction, name)
            return model.replace(friction=dataclasses.replace(model.friction, **{name: value}))
        structure = model.structure
        if section == "shaft":
            getattr(structure.shaft, name)
            shaft = dataclasses.replace(structure.shaft, **{name: value})
            return model.replace(structure=dataclasses.replace(structure, shaft=shaft))
        if section == "brake" and name == "pressure_area":
            return model.replace(pressure_area=value)
        tables = structure.to_tables()
        table = tables.get(section)
        if isinstance(table, dict) and name in table:
            new = {**tables, section: {**table, name: value}}
            return model.replace(structure=type(structure).from_tables(structure.shaft, new))
    except (AttributeError, TypeError):
        pass
    raise ParameterError(
        "continuation.parameter",
        f"{key!r} is not a numeric key of this model; allowed: speed, pressure, normal_force, "
        "friction.KEY, shaft.KEY, brake.pressure_area or a key of the structure's tables",
    )


@dataclasses.dataclass(frozen=True)
class Family:
    """A brake model whose systems depend on one parameter.

    Parameters
    ----------
    model : BrakeModel
        With a smooth friction law.
    parameter : str
        ``speed``, ``pressure``, ``normal_force`` or ``section.key``.
    speed : float
        Motor speed [rad/s] where it is not the parameter.
    load : float
        The load where it is not the parameter: ``normal_force`` [N], or pressure
        [bar] when ``load_kind`` is ``pressure``.
    load_kind : str
        ``pressure`` or ``normal_force``.
    """

    model: BrakeModel
    parameter: str
    speed: float
    load: float
    load_kind: str

    @classmethod
    def of(
        cls,
        model: BrakeModel,
        parameter: str,
        *,
        speed: float | None = None,
        pressure: float | None = None,
        normal_force: float | None = None,
        set_valued: bool = False,
    ) -> Family:
        if model.friction.set_valued and not set_valued:
            raise ParameterError(
                "continuation",
                f"needs a smooth friction law (bristle, Dahl, ...), got {model.friction.name!r}",
            )
        op = model.operating
        w = float(op.speed(0.0)) if speed is None else float(speed)
        if pressure is not None:
            kind, load = "pressure", float(pressure)
        elif normal_force is not None:
            kind, load = "normal_force", float(normal_force)
        elif parameter == "normal_force" or op.pressure is None:
            kind, load = "normal_force", float(model.normal_force_schedule()(0.0))
        else:
            kind, load = "pressure", float(op.pressure(0.0))
        if parameter == "pressure":
            kind = "pressure"
            if model.pressure_area is None:
                raise ParameterError("--pressure", "the model has no [brake] pressure_area")
        if parameter == "normal_force":
            kind = "normal_force"
        if parameter not in OPERATING_UNITS:
            _replace_key(model, parameter, 1.0 * _value_of_key(model, parameter))
        fam = cls(model, parameter, w, load, kind)
        return fam

    @property
    def unit(self) -> str:
        return OPERATING_UNITS.get(self.parameter, "SI")

    def model_at(self, p: float) -> BrakeModel:
        if self.parameter in OPERATING_UNITS:
            return self.model
        return _replace_key(self.model, self.parameter, float(p))

    def operating(self, p: float) -> tuple[float, float]:
        """Motor speed [rad/s] and normal force [N] at parameter value ``p``."""
        model = self.model_at(p)
        w = float(p) if self.parameter == "speed" else self.speed
        if self.parameter == "normal_force":
            return w, float(p)
        if self.parameter == "pressure":
            return w, float(p) * BAR * float(model.pressure_area)
        if self.load_kind == "pressure":
            return w, self.load * BAR * float(model.pressure_area)
        return w, self.load

    def system(self, p: float) -> CompiledSystem:
        """The compiled system (constant inputs) at ``p``."""
        model = self.model_at(p)
        w, force = self.operating(p)
        if not (math.isfinite(w) and w > 0 and math.isfinite(force) and force >= 0):
            raise ParameterError(
                "continuation", f"the branch left the admissible operating range ({w}, {force} N)"
            )
        return CompiledSystem.from_parts(
            model.structure.mechanics(), model.friction, Schedule.constant(w),
            Schedule.constant(force),
        )  # fmt: skip

    def equilibrium(self, p: float) -> np.ndarray:
        """Steady sliding at ``p`` (thesis Eq. 3.44, 5.25)."""
        model = self.model_at(p)
        w, force = self.operating(p)
        return equilibrium_states(model.structure.mechanics(), model.friction, w, [force])[0]

    def max_real_eigenvalue(self, p: float) -> float:
        """Largest real part of the Jacobian's eigenvalues at steady sliding [1/s]."""
        return float(np.linalg.eigvals(self.jacobian_at_equilibrium(p)).real.max())

    def jacobian_at_equilibrium(self, p: float) -> np.ndarray:
        return self.system(p).jacobian(0.0, self.equilibrium(p))


def _value_of_key(model: BrakeModel, key: str) -> float:
    section, _, name = key.partition(".")
    try:
        if section == "friction":
            return float(getattr(model.friction, name))
        if section == "shaft":
            return float(getattr(model.structure.shaft, name))
        if section == "brake" and name == "pressure_area":
            return float(model.pressure_area)
        return float(model.structure.to_tables()[section][name])
    except (AttributeError, KeyError, TypeError, ValueError):
        raise ParameterError(
            "continuation.parameter",
            f"{key!r} is not a numeric key of this model; allowed: speed, pressure, "
            "normal_force, friction.KEY, shaft.KEY, brake.pressure_area or a key of the "
            "structure's tables",
        ) from None
