"""Dahl's friction law (Table 1.2): hysteresis, no Stribeck effect."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan._validate import friction_coefficient, positive
from creepgroan.friction._base import KERNEL_DAHL, FrictionLaw


@dataclass(frozen=True)
class Dahl(FrictionLaw):
    """Dahl: ``dz/dt = v - sigma0 |v| z / F_c``, ``F_R = sigma0 z`` with ``F_c = mu_d N``.

    (Table 1.2 prints ``v z`` where the magnitude ``|v| z`` is meant: the
    deflection must relax towards ``F_c/sigma0`` for either sliding direction.)

    Parameters
    ----------
    mu_dynamic : float
        Coulomb level ``F_c / N`` [-], in (0, 2].
    bristle_stiffness : float
        ``sigma0`` [N/m], rest stiffness of the contact.
    """

    mu_dynamic: float
    bristle_stiffness: float

    name: ClassVar[str] = "dahl"
    kernel_id: ClassVar[int] = KERNEL_DAHL

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "mu_dynamic", friction_coefficient("friction.mu_dynamic", self.mu_dynamic))
        positive("friction.mu_dynamic", self.mu_dynamic)
        s(
            self,
            "bristle_stiffness",
            positive("friction.bristle_stiffness", self.bristle_stiffness, " N/m"),
        )

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("bristle_deflection",)

    @property
    def state_long_names(self) -> tuple[str, ...]:
        return ("mean bristle deflection z",)

    def state_scales(self, friction_force: float) -> np.ndarray:
        return np.array([friction_force / self.bristle_stiffness])

    def kernel_params(self) -> np.ndarray:
        return np.array([self.mu_dynamic, self.bristle_stiffness])

    def steady_friction(self, v, normal_force):
        v = np.asarray(v, dtype=float)
        return self.mu_dynamic * np.asarray(normal_force, dtype=float) * np.sign(v)

    def steady_states(self, v: float, normal_force: float) -> np.ndarray:
        return np.array([self.mu_dynamic * normal_force / self.bristle_stiffness * np.sign(v)])

    def stick_states(self, friction_force: float, normal_force: float) -> np.ndarray:
        return np.array([friction_force / self.bristle_stiffness])

    def break_away_force(self, normal_force: float) -> float:
        return self.mu_dynamic * float(normal_force)
