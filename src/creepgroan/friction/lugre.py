"""The bristle (LuGre) friction law (thesis Eq. 3.21-3.23, Table 1.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan._validate import friction_coefficient, nonnegative, positive
from creepgroan.errors import ParameterError
from creepgroan.friction._base import KERNEL_BRISTLE, FrictionLaw, stribeck_curve, warn_if_swapped


@dataclass(frozen=True)
class Bristle(FrictionLaw):
    """LuGre bristle law: ``F_R = sigma0 z + sigma1 dz/dt + sigma2 v``.

    ``dz/dt = v - |v| z / g0(v)`` with ``g0 = N mu(v) / sigma0`` and ``mu`` the
    Stribeck curve (Eq. 3.22, 3.23). At steady sliding ``F_R = N mu(v) sgn(v)``;
    the bristle deflection stays within ``|z| <= N mu_s / sigma0``.

    Parameters
    ----------
    mu_static, mu_dynamic : float
        Static and kinetic friction coefficients [-].
    stribeck_velocity : float
        ``v_s`` [m/s].
    stribeck_exponent : float
        ``alpha`` [-].
    bristle_stiffness : float
        ``sigma0`` [N/m], contact (bristle) stiffness.
    bristle_damping : float
        ``sigma1`` [N s/m], bristle damping.
    viscous_damping : float
        ``sigma2`` [N s/m], viscous friction (0 in the thesis).
    """

    mu_static: float
    mu_dynamic: float
    stribeck_velocity: float
    stribeck_exponent: float
    bristle_stiffness: float
    bristle_damping: float
    viscous_damping: float = 0.0

    name: ClassVar[str] = "bristle"
    kernel_id: ClassVar[int] = KERNEL_BRISTLE

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "mu_static", friction_coefficient("friction.mu_static", self.mu_static))
        s(self, "mu_dynamic", friction_coefficient("friction.mu_dynamic", self.mu_dynamic))
        s(
            self,
            "stribeck_velocity",
            positive("friction.stribeck_velocity", self.stribeck_velocity, " m/s"),
        )
        s(
            self,
            "stribeck_exponent",
            positive("friction.stribeck_exponent", self.stribeck_exponent),
        )
        s(
            self,
            "bristle_stiffness",
            positive("friction.bristle_stiffness", self.bristle_stiffness, " N/m"),
        )
        s(
            self,
            "bristle_damping",
            nonnegative("friction.bristle_damping", self.bristle_damping, " N s/m"),
        )
        s(
            self,
            "viscous_damping",
            nonnegative("friction.viscous_damping", self.viscous_damping, " N s/m"),
        )
        if self.mu_static <= 0.0 and self.mu_dynamic <= 0.0:
            raise ParameterError(
                "friction", "the bristle law needs mu_static or mu_dynamic > 0 (g0 > 0)"
            )
        warn_if_swapped(self.mu_static, self.mu_dynamic)

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("bristle_deflection",)

    @property
    def state_long_names(self) -> tuple[str, ...]:
        return ("mean bristle deflection z",)

    def state_scales(self, friction_force: float) -> np.ndarray:
        return np.array([friction_force / self.bristle_stiffness])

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
                self.bristle_stiffness,
                self.bristle_damping,
                self.viscous_damping,
            ]
        )

    def steady_friction(self, v, normal_force):
        v = np.asarray(v, dtype=float)
        n = np.asarray(normal_force, dtype=float)
        return n * self.kinetic_coefficient(v) * np.sign(v) + self.viscous_damping * v

    def steady_states(self, v: float, normal_force: float) -> np.ndarray:
        g = normal_force * float(self.kinetic_coefficient(v)) / self.bristle_stiffness
        return np.array([g * np.sign(v)])

    def stick_states(self, friction_force: float, normal_force: float) -> np.ndarray:
        return np.array([friction_force / self.bristle_stiffness])

    def break_away_force(self, normal_force: float) -> float:
        return self.mu_static * float(normal_force)
