"""No friction: the free structure (linear limit, checks, modal studies)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan.friction._base import KERNEL_NONE, FrictionLaw


@dataclass(frozen=True)
class Frictionless(FrictionLaw):
    """``F_R = 0``: pad and disk decoupled, each a damped linear oscillator."""

    name: ClassVar[str] = "none"
    kernel_id: ClassVar[int] = KERNEL_NONE

    def kernel_params(self) -> np.ndarray:
        return np.zeros(1)

    def steady_friction(self, v, normal_force):
        return np.zeros(np.broadcast(np.asarray(v), np.asarray(normal_force)).shape)

    def break_away_force(self, normal_force: float) -> float:
        return 0.0
