"""The inputs of a ramp experiment: the ramp and its ripple, and the scales its detection uses.

:func:`ramp_schedule` (up, hold, down), :func:`disturbed_schedule` (the random load ripple),
:func:`torsion_equilibrium` (Eq. 3.44) and :func:`stick_slip_reference` (the scale of the
stick-slip torsion), and where steady sliding loses stability along the ramp. Part of
:mod:`creepgroan.analysis.ramps`, which re-exports these names.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from creepgroan.analysis.stability import max_real_eigenvalue
from creepgroan.errors import ParameterError
from creepgroan.models import BAR, BrakeModel, Schedule

#: Ramped quantities: unit, symbol of the critical values, long name.
QUANTITIES: dict[str, tuple[str, str, str]] = {
    "pressure": ("bar", "p", "brake pressure"),
    "speed": ("rad/s", "Omega", "motor speed"),
    "normal_force": ("N", "N", "normal force"),
}

#: Knot spacing of the random load ripple [s].
DISTURBANCE_STEP = 0.002

#: Default window of the envelope, in shaft periods ``2 pi / omega0``.
WINDOW_PERIODS = 4.0


# ---------------------------------------------------------------------------------------------
# model helpers


def ramp_schedule(low: float, high: float, ramp_time: float, hold: float = 0.0) -> Schedule:
    """Knots ``low -> high`` over ``ramp_time``, ``hold`` at ``high``, ``high -> low``."""
    if hold > 0:
        return Schedule(
            (0.0, ramp_time, ramp_time + hold, 2 * ramp_time + hold), (low, high, high, low)
        )
    return Schedule((0.0, ramp_time, 2 * ramp_time), (low, high, low))


def _shaft_frequency(model: BrakeModel) -> float:
    shaft = model.structure.shaft
    return math.sqrt(float(shaft.stiffness) / float(shaft.inertia))


def torsion_equilibrium(model: BrakeModel, speed, normal_force) -> np.ndarray:
    """Torsion angle of steady sliding ``dtheta_eq`` [rad] (Eq. 3.44) at given inputs.

    Parameters
    ----------
    model : BrakeModel
    speed, normal_force : array_like
        Motor speed [rad/s] and normal force [N] (broadcast together).
    """
    mech = model.structure.mechanics()
    per_newton = float(mech.static_positions(1.0, 0.0)[0])
    w, n = np.broadcast_arrays(np.asarray(speed, float), np.asarray(normal_force, float))
    return per_newton * np.asarray(model.friction.steady_friction(mech.radius * w, n), float)


def stick_slip_reference(model: BrakeModel, speed, normal_force) -> np.ndarray:
    """Scale of the stick-slip peak-to-peak torsion [rad] at given inputs.

    ``2 sqrt((Omega0/omega0)^2 + (dF r / k_theta)^2)``: the 1-DOF Coulomb amplitude (guide
    errata 3), ``omega0 = sqrt(k_theta / I)``, ``dF`` the break-away force minus the kinetic
    friction force at high sliding speed.
    """
    shaft = model.structure.shaft
    law = model.friction
    w, n = np.broadcast_arrays(np.asarray(speed, float), np.asarray(normal_force, float))
    fast = 1e3 * max(float(np.max(np.abs(shaft.radius * w), initial=0.0)), 1.0)
    f_static = np.array([law.break_away_force(float(v)) for v in n.ravel()]).reshape(n.shape)
    f_kinetic = np.asarray(law.steady_friction(fast, n), float)
    df = np.maximum(f_static - f_kinetic, 0.0)
    a = np.abs(w) / _shaft_frequency(model)
    b = df * float(shaft.radius) / float(shaft.stiffness)
    return 2.0 * np.hypot(a, b)


def _max_real(model: BrakeModel, speed: float, force: float) -> float:

    return max_real_eigenvalue(model, speed, force)


def _hopf_value(model, quantity, low, high, speed, force) -> float:
    """Where steady sliding loses stability along the ramped quantity inside [low, high]."""
    if model.friction.set_valued:
        return math.nan  # no Jacobian: Coulomb/Stribeck have no region III

    def g(x):
        if quantity == "speed":
            return _max_real(model, x, force)
        n = x * BAR * model.pressure_area if quantity == "pressure" else x
        return _max_real(model, speed, n)

    a, b = max(low, 1e-9), high
    try:
        ga, gb = g(a), g(b)
    except (ParameterError, np.linalg.LinAlgError):
        return math.nan
    if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
        return math.nan
    return float(brentq(g, a, b, xtol=1e-10 * max(1.0, abs(b)), rtol=1e-10))


def disturbed_schedule(nominal: Schedule, duration: float, level: float, seed: int) -> Schedule:
    """``nominal(t) (1 + level xi(t))``, ``xi`` standard normal at knots every
    :data:`DISTURBANCE_STEP` (0 at t = 0, so the run starts on the equilibrium)."""
    if level == 0.0:
        return nominal
    grid = np.arange(0.0, duration + DISTURBANCE_STEP, DISTURBANCE_STEP)
    knots = np.union1d(grid, [t for t in nominal.times if t <= grid[-1]])
    xi = np.random.default_rng(seed).standard_normal(knots.size)
    xi[0] = 0.0
    values = np.maximum(nominal(knots) * (1.0 + level * xi), 0.0)
    return Schedule(tuple(knots), tuple(values))
