"""Prandtl-Tomlinson friction (thesis Eq. 6.1-6.5, Table 1.2).

A contact "tip" is tied to the pad by a spring of stiffness ``k_t`` and scans
a corrugated surface potential of the disk, ``V = -E0/2 cos(2 pi w / a)`` with
``w`` the tip position on the disk surface and ``a`` the corrugation period.
Its corrugation gives the static friction ``F_s = pi E0 / a = mu_s N``
(Eq. 6.4, 6.5). The tip is overdamped (massless) with damping ``gamma``
relative to the surface. Internal states: the spring elongation ``e`` and the
slip distance ``s`` (integral of the sliding velocity); ``w = e - s``, so

    gamma (de/dt - v) = -k_t e - mu_s N sin(2 pi (e - s) / a),   ds/dt = v,

and the friction force on the pad is ``F_R = k_t e``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from creepgroan._validate import friction_coefficient, positive
from creepgroan.friction._base import KERNEL_TOMLINSON, FrictionLaw


@dataclass(frozen=True)
class Tomlinson(FrictionLaw):
    """Prandtl-Tomlinson law with an overdamped tip.

    Parameters
    ----------
    mu_static : float
        ``mu_s = pi E0 / (a N)`` [-] (Eq. 6.5): the corrugation's static friction.
    corrugation_length : float
        Period ``a`` [m] of the surface potential.
    contact_stiffness : float
        ``k_t`` [N/m], stiffness tying the tip to the pad.
    tip_damping : float
        ``gamma`` [N s/m], viscous damping of the tip on the surface.
    """

    mu_static: float
    corrugation_length: float
    contact_stiffness: float
    tip_damping: float

    name: ClassVar[str] = "tomlinson"
    kernel_id: ClassVar[int] = KERNEL_TOMLINSON

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "mu_static", friction_coefficient("friction.mu_static", self.mu_static))
        s(
            self,
            "corrugation_length",
            positive("friction.corrugation_length", self.corrugation_length, " m"),
        )
        s(
            self,
            "contact_stiffness",
            positive("friction.contact_stiffness", self.contact_stiffness, " N/m"),
        )
        s(self, "tip_damping", positive("friction.tip_damping", self.tip_damping, " N s/m"))

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("tip_elongation", "slip_distance")

    @property
    def state_long_names(self) -> tuple[str, ...]:
        return ("Prandtl-Tomlinson spring elongation", "Prandtl-Tomlinson slip distance")

    def state_scales(self, friction_force: float) -> np.ndarray:
        return np.array([friction_force / self.contact_stiffness, self.corrugation_length])

    def kernel_params(self) -> np.ndarray:
        return np.array(
            [self.mu_static, self.corrugation_length, self.contact_stiffness, self.tip_damping]
        )

    def steady_friction(self, v, normal_force):
        """Time-averaged friction at steady sliding, by integrating the tip over many periods."""
        v = np.atleast_1d(np.asarray(v, dtype=float))
        n = np.broadcast_to(np.asarray(normal_force, dtype=float), v.shape)
        out = np.empty_like(v)
        for i, (vi, ni) in enumerate(zip(v.ravel(), n.ravel(), strict=True)):
            out.flat[i] = self._mean_force(float(vi), float(ni))
        return out.reshape(np.shape(np.asarray(normal_force) * np.asarray(v)))

    def _mean_force(self, v: float, normal_force: float) -> float:
        if v == 0.0:
            return self.mu_static * normal_force
        # Call-time import: scipy.integrate is needed only for this law's friction curve,
        # and every command loads the friction package.
        from scipy.integrate import solve_ivp

        a, k, g = self.corrugation_length, self.contact_stiffness, self.tip_damping
        f0 = self.mu_static * normal_force
        period = a / abs(v)

        def rhs(t, e):
            return v - (k * e + f0 * np.sin(2 * np.pi * (e - v * t) / a)) / g

        # Settle for 20 corrugation periods, average over the next 20.
        sol = solve_ivp(
            rhs,
            (0.0, 40 * period),
            [0.0],
            method="LSODA",
            rtol=1e-8,
            atol=1e-12 * max(1.0, f0 / k),
            dense_output=True,
        )
        t = np.linspace(20 * period, 40 * period, 4001)
        return float(k * np.mean(sol.sol(t)[0]))

    def stick_states(self, friction_force: float, normal_force: float) -> np.ndarray:
        # Tip at rest in a well: k e = -f0 sin(2 pi w / a) with w = e - s; choose s so.
        a = self.corrugation_length
        e = friction_force / self.contact_stiffness
        f0 = self.mu_static * normal_force
        ratio = np.clip(-friction_force / f0, -1.0, 1.0) if f0 > 0 else 0.0
        w = a / (2 * np.pi) * np.arcsin(ratio)
        return np.array([e, e - w])

    def break_away_force(self, normal_force: float) -> float:
        return self.mu_static * float(normal_force)
