"""Coulomb friction with set-valued stick (thesis Eq. 3.3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan._validate import friction_coefficient
from creepgroan.friction._base import KERNEL_KINETIC, FrictionLaw, warn_if_swapped


@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """Coulomb's law: ``F_R in [-mu_s N, mu_s N]`` while sticking, ``mu_d N sgn(v)`` sliding.

    Parameters
    ----------
    mu_static : float
        Static friction coefficient ``mu_s`` [-], in [0, 2].
    mu_dynamic : float
        Kinetic (dynamic) friction coefficient ``mu_d`` [-], in [0, 2].
    """

    mu_static: float
    mu_dynamic: float

    name: ClassVar[str] = "coulomb"
    kernel_id: ClassVar[int] = KERNEL_KINETIC
    set_valued: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "mu_static", friction_coefficient("friction.mu_static", self.mu_static)
        )
        object.__setattr__(
            self, "mu_dynamic", friction_coefficient("friction.mu_dynamic", self.mu_dynamic)
        )
        warn_if_swapped(self.mu_static, self.mu_dynamic)

    @property
    def velocity_dependent(self) -> bool:
        """Whether the kinetic branch depends on the sliding velocity (it does not)."""
        return False

    def kinetic_coefficient(self, v):
        """Kinetic friction coefficient on the sliding branch at velocity ``v``."""
        return np.full_like(np.asarray(v, dtype=float), self.mu_dynamic)

    def kernel_params(self) -> np.ndarray:
        # Same layout as the Stribeck kinetic branch with an infinitely fast decay.
        return np.array([self.mu_dynamic, self.mu_dynamic, 1.0, 1.0, self.mu_static])

    def steady_friction(self, v, normal_force):
        v = np.asarray(v, dtype=float)
        n = np.asarray(normal_force, dtype=float)
        return np.where(v == 0.0, self.mu_static * n, self.mu_dynamic * n * np.sign(v))

    def break_away_force(self, normal_force: float) -> float:
        return self.mu_static * float(normal_force)
