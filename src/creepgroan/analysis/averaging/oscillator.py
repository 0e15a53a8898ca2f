"""The slip oscillator of the averaging (thesis 3.2.1): its parameters, the nondimensional form
and the Hopf point.

Part of :mod:`creepgroan.analysis.averaging` (the derivation: its docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan.errors import ParameterError
from creepgroan.models import OneDof

#: The truncation orders of the thesis' Fig. 3.17.
ORDERS = (3, 5, 7, 9, 11)

#: Stribeck exponents the averaging supports (series derived in closed form).
SUPPORTED_EXPONENTS = (1.0, 2.0)

#: Trapezoidal nodes for the full averaging integral with alpha = 2.
_QUADRATURE_NODES = 256

#: Grid of the nondimensional amplitude scanned for roots (alpha = 2 / full).
_SCAN_POINTS = 2400
_SCAN_MAX = 60.0


@dataclass(frozen=True)
class SlipOscillator:
    """The 1-DOF brake of thesis Eq. 3.20 in the ``sigma0 -> inf`` limit (Eq. 3.26).

    Parameters
    ----------
    inertia : float
        Disk inertia ``I`` [kg m^2].
    stiffness : float
        Shaft stiffness ``k_theta`` [N m/rad].
    damping : float
        Shaft damping ``d_theta`` [N m s/rad].
    radius : float
        Friction radius ``r`` [m].
    mu_static, mu_dynamic : float
        ``mu_s > mu_d`` [-] (velocity weakening; otherwise there is no Hopf point).
    stribeck_velocity : float
        ``v_s`` [m/s].
    stribeck_exponent : float
        ``alpha``: 1 (the thesis' expansion) or 2.
    """

    inertia: float
    stiffness: float
    damping: float
    radius: float
    mu_static: float
    mu_dynamic: float
    stribeck_velocity: float
    stribeck_exponent: float = 1.0

    def __post_init__(self) -> None:
        for name in ("inertia", "stiffness", "damping", "radius", "stribeck_velocity"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value <= 0.0:
                raise ParameterError(f"averaging.{name}", f"must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, value)
        ms, md = float(self.mu_static), float(self.mu_dynamic)
        if not (math.isfinite(ms) and math.isfinite(md)) or md < 0.0 or ms <= md:
            raise ParameterError(
                "averaging.mu_static",
                f"needs mu_static > mu_dynamic >= 0 (velocity weakening), got {ms!r}, {md!r}",
            )
        object.__setattr__(self, "mu_static", ms)
        object.__setattr__(self, "mu_dynamic", md)
        alpha = float(self.stribeck_exponent)
        if alpha not in SUPPORTED_EXPONENTS:
            raise ParameterError(
                "averaging.stribeck_exponent",
                f"the averaging series is derived for alpha = 1 or 2, got {alpha!r}",
            )
        object.__setattr__(self, "stribeck_exponent", alpha)

    @classmethod
    def from_model(cls, model) -> SlipOscillator:
        """The oscillator of a :class:`~creepgroan.models.BrakeModel` with a one-dof structure.

        The friction law must carry a Stribeck curve (``bristle``, ``stribeck``,
        ...): ``mu_static``, ``mu_dynamic``, ``stribeck_velocity``,
        ``stribeck_exponent``. The bristle stiffness and damping are dropped
        (``sigma0 -> inf``).
        """

        if not isinstance(model.structure, OneDof):
            raise ParameterError(
                "averaging", f"needs a one-dof structure, got {model.structure.kind!r}"
            )
        law = model.friction
        missing = [
            key
            for key in ("mu_static", "mu_dynamic", "stribeck_velocity", "stribeck_exponent")
            if not hasattr(law, key)
        ]
        if missing:
            raise ParameterError(
                "averaging", f"friction law {law.name!r} has no Stribeck curve ({missing})"
            )
        s = model.structure.shaft
        return cls(
            s.inertia,
            s.stiffness,
            s.damping,
            s.radius,
            law.mu_static,
            law.mu_dynamic,
            law.stribeck_velocity,
            law.stribeck_exponent,
        )

    @property
    def omega0(self) -> float:
        """``omega0 = sqrt(k_theta / I)`` [rad/s] (Eq. 3.28)."""
        return math.sqrt(self.stiffness / self.inertia)

    @property
    def damping_ratio(self) -> float:
        """``D = d_theta / (2 I omega0)`` [-] (Eq. 3.28)."""
        return self.damping / (2.0 * self.inertia * self.omega0)

    @property
    def beta(self) -> float:
        """``beta = r / v_s`` [s/rad] (Eq. 3.28)."""
        return self.radius / self.stribeck_velocity

    @property
    def delta_mu(self) -> float:
        """``mu_s - mu_d`` [-]."""
        return self.mu_static - self.mu_dynamic

    def friction_coefficient(self, v):
        """Stribeck curve ``mu(v)`` [-] at sliding velocity ``v`` [m/s] (Eq. 3.23)."""
        v = np.asarray(v, dtype=float)
        return self.mu_dynamic + self.delta_mu * np.exp(
            -(np.abs(v / self.stribeck_velocity) ** self.stribeck_exponent)
        )


@dataclass(frozen=True)
class NondimensionalForm:
    """The constants of Eq. 3.28 at an operating point, and the groups the averaging uses.

    Attributes
    ----------
    omega0 : float
        [rad/s].
    damping_ratio : float
        ``D`` [-].
    beta : float
        ``r/v_s`` [s/rad].
    gamma : ndarray
        ``r N (mu_s - mu_d) exp(-w^alpha) / I`` [rad/s^2].
    stribeck_ratio : ndarray
        ``w = r Omega0 / v_s`` [-]; the slip cycle touches the stick line at ``a = w``.
    load_ratio : ndarray
        ``kappa = N / N_hopf`` [-] (< 1: steady sliding stable).
    equilibrium_angle : ndarray
        ``dtheta_eq = r N mu(r Omega0) / k_theta`` [rad] (centre of Eq. 3.27).
    """

    omega0: float
    damping_ratio: float
    beta: float
    gamma: np.ndarray
    stribeck_ratio: np.ndarray
    load_ratio: np.ndarray
    equilibrium_angle: np.ndarray


# --------------------------------------------------------------------------- inputs


def _speed(speed) -> np.ndarray:
    s = np.asarray(speed, dtype=float)
    if not np.all(np.isfinite(s)) or np.any(s <= 0.0):
        raise ParameterError("speed", "must be finite and > 0 rad/s (the slip branch needs v > 0)")
    return s


def _force(normal_force) -> np.ndarray:
    n = np.asarray(normal_force, dtype=float)
    if not np.all(np.isfinite(n)) or np.any(n < 0.0):
        raise ParameterError("normal_force", "must be finite and >= 0 N")
    return n


def _order(order) -> int | None:
    if order is None:
        return None
    if isinstance(order, bool) or not isinstance(order, int | np.integer):
        raise ParameterError("order", f"must be an odd integer >= 3 or None, got {order!r}")
    order = int(order)
    if order < 3 or order % 2 == 0 or order > 61:
        raise ParameterError("order", f"must be an odd integer in 3..61 or None, got {order}")
    return order


# --------------------------------------------------------------------------- the form


def stribeck_ratio(osc: SlipOscillator, speed) -> np.ndarray:
    """``w = r Omega0 / v_s = beta Omega0`` [-] at motor speed ``speed`` [rad/s]."""
    return osc.beta * _speed(speed)


def hopf_normal_force(osc: SlipOscillator, speed) -> np.ndarray:
    """Normal force [N] where steady sliding loses stability (Hopf point, II/III boundary).

    Linearizing Eq. 3.26 at ``x' = 0``: the friction torque adds the damping
    ``-r^2 N dmu/dv = r^2 N (mu_s - mu_d) alpha w^(alpha-1) exp(-w^alpha)/v_s``;
    it cancels ``d_theta`` at

        N_hopf = d_theta v_s exp(w^alpha) / (alpha w^(alpha-1) r^2 (mu_s - mu_d)),

    i.e. ``gamma beta = 2 D omega0`` for alpha = 1 (``kappa = 1``). The slip
    limit cycle is born here with zero amplitude.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        Motor speed ``Omega0`` [rad/s], > 0.

    Returns
    -------
    ndarray
        ``N_hopf`` [N].
    """
    w = stribeck_ratio(osc, speed)
    alpha = osc.stribeck_exponent
    return (
        osc.damping
        * osc.stribeck_velocity
        * np.exp(w**alpha)
        / (alpha * w ** (alpha - 1.0) * osc.radius**2 * osc.delta_mu)
    )


def nondimensional_form(osc: SlipOscillator, speed, normal_force) -> NondimensionalForm:
    """Eq. 3.26-3.28: ``omega0``, ``D``, ``gamma``, ``beta`` and the groups ``w``, ``kappa``.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    normal_force : array_like
        ``N`` [N].
    """
    s, n = np.broadcast_arrays(_speed(speed), _force(normal_force))
    w = osc.beta * s
    alpha = osc.stribeck_exponent
    gamma = osc.radius * n * osc.delta_mu * np.exp(-(w**alpha)) / osc.inertia
    eq = osc.radius * n * osc.friction_coefficient(osc.radius * s) / osc.stiffness
    return NondimensionalForm(
        omega0=osc.omega0,
        damping_ratio=osc.damping_ratio,
        beta=osc.beta,
        gamma=gamma,
        stribeck_ratio=w,
        load_ratio=n / hopf_normal_force(osc, s),
        equilibrium_angle=eq,
    )
