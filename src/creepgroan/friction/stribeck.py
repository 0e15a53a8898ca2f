"""Set-valued stick with a velocity-weakening kinetic branch: the Stribeck curve."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan._validate import friction_coefficient, positive
from creepgroan.friction._base import KERNEL_KINETIC, FrictionLaw, stribeck_curve, warn_if_swapped


@dataclass(frozen=True)
class Stribeck(FrictionLaw):
    """Static law ``F_R = N g(v) sgn(v)``, ``g`` the Stribeck curve (Eq. 3.23), set-valued stick.

    Parameters
    ----------
    mu_static : float
        Static friction coefficient ``mu_s`` [-]: ``g(0)``.
    mu_dynamic : float
        Kinetic friction coefficient ``mu_d`` [-]: ``g(v -> inf)``.
    stribeck_velocity : float
        Stribeck velocity ``v_s`` [m/s], > 0.
    stribeck_exponent : float
        Exponent ``alpha`` [-], > 0 (1 dry, 2 lubricated; thesis 3.2.1).
    """

    mu_static: float
    mu_dynamic: float
    stribeck_velocity: float
    stribeck_exponent: float = 1.0

    name: ClassVar[str] = "stribeck"
    kernel_id: ClassVar[int] = KERNEL_KINETIC
    set_valued: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "mu_static", friction_coefficient("friction.mu_static", self.mu_static)
        )
        object.__setattr__(
            self, "mu_dynamic", friction_coefficient("friction.mu_dynamic", self.mu_dynamic)
        )
        object.__setattr__(
            self,
            "stribeck_velocity",
            positive("friction.stribeck_velocity", self.stribeck_velocity, " m/s"),
        )
        object.__setattr__(
            self,
            "stribeck_exponent",
            positive("friction.stribeck_exponent", self.stribeck_exponent),
        )
        warn_if_swapped(self.mu_static, self.mu_dynamic)

    @property
    def velocity_dependent(self) -> bool:
        return self.mu_static != self.mu_dynamic

    def kinetic_coefficient(self, v):
        return stribeck_curve(
            v, self.mu_static, self.mu_dynamic, self.stribeck_velocity, self.stribeck_exponent
        )

    def kernel_params(self) -> np.ndarray:
        return np.array(
            [
                self.mu_static,
                self.mu_dynamic,
                self.stribeck_velocity,
                self.stribeck_exponent,
                self.mu_static,
            ]
        )

    def steady_friction(self, v, normal_force):
        v = np.asarray(v, dtype=float)
        n = np.asarray(normal_force, dtype=float)
        return np.where(v == 0.0, self.mu_static * n, n * self.kinetic_coefficient(v) * np.sign(v))

    def break_away_force(self, normal_force: float) -> float:
        return self.mu_static * float(normal_force)
