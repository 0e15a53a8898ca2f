"""Drive manoeuvres of a two-wheel vehicle through the map of creep groan (thesis 6.3).

The vehicle (Eq. 6.14-6.15, re-derived)
---------------------------------------
A vehicle of mass ``M`` rolls without wheel slip on wheels of radius ``r_w`` at the wheel
speed ``Omega`` (vehicle speed ``r_w Omega``). The drive torque ``T_0`` (the sum over the
driven wheels, at the wheels), the driving resistance ``F_r(Omega)`` (rolling resistance
and grade ``F_r0`` plus an aerodynamic ``c_2 (r_w Omega)^2``) and the brake torques
``T_b,i`` of the ``n`` braked wheels give, with ``J = M r_w^2 + n J_w`` (``J_w`` the
rotating inertia of one braked wheel)::

    J dOmega/dt = T_0 - r_w F_r(Omega) - sum_i T_b,i                              (6.14)
    Omega(t) = Omega_0 + int_0^t dOmega/dt dtau                                   (6.15)

Divided by ``r_w`` this is the thesis' ``M r dOmega/dt + F_r = T_0 r - sum A_p p mu R/r``
with two slips mended: the drive force is ``T_0 / r_w`` (a torque over the radius; the
printed ``T_0 r`` is not a force), and the brake torque ``mu A_p p R`` acts at the friction
radius ``R`` of the brake while the wheel radius ``r_w`` turns it into a force (guide
errata 10: two radii, two parameters). ``R`` is the brake model's ``shaft.radius``,
``A_p`` its ``pressure_area``, ``mu`` its friction law.

With a constant coefficient ``mu``, no aerodynamic term and the pedal pressure
``p(t) = p_0 - a_0 t`` the integral is the thesis' Eq. 6.16 (``a_0 -> -a_0``: Eq. 6.17)::

    Omega(t) = Omega_0 + (T_0 - r_w F_r0 - n kappa p_0)/J t + n kappa a_0/(2 J) t^2,
    kappa = mu A_p R [N m/bar]                                          (:func:`pedal_ramp_speed`)

(with ``n = 2`` and ``J = M r_w^2`` the ``t^2`` coefficient is the printed
``R mu A_p a_0 / (M r^2)``). The vehicle cannot roll backwards: at ``Omega = 0`` it stays
while the drive cannot overcome the resistance and the brakes' break-away torque
``n R F_s(N)``.

The time spent in creep groan, two ways
---------------------------------------
(a) **From the map, with region-II memory** (:func:`map_based_manoeuvre`): the vehicle is
integrated with the steady-sliding brake torque ``T_b = R F_ss(R Omega, A_p p)`` (the
friction curve, ``mu(v)`` of the law instead of a constant), the path
``(Omega(t), p(t))`` is located on a map of creep groan (:func:`path_regions`, the map's
boundary curves interpolated in speed) and the state follows its history
(:func:`groan_with_memory`): entering region III starts groan (the equilibrium is
unstable), entering region I ends it (no stick-slip cycle exists), region II keeps what it
had. At ``t = 0`` the brake is in groan if it starts from ``stick`` (the standing vehicle:
the brake holds, the start lies on the stick-slip cycle) in region II or III, or from
``equilibrium`` (rolling: steady sliding) in region III.

(b) **Fully coupled** (:func:`coupled_manoeuvre`): the wheel speed is the brake model's
``speed`` input ``Omega0`` (the wheel is the rig's motor, the brake's shaft compliance sits
between wheel and disk) and the shaft torque ``T_s = k_theta dtheta + d_theta dtheta_dot``
that the brake model transmits is ``T_b,i`` in Eq. 6.14 — the stick-slip torque, not a
mean. The two are integrated together in macro steps of ``step`` (the ECU's cycle with an
ABS): over each step the brake model runs with the wheel speed linear between its values at
the ends (a :class:`~creepgroan.Schedule`), the vehicle's end speed follows from the
trapezoidal integral of Eq. 6.14 over the brake's samples, and the step is repeated with
that end speed until it changes by less than ``tol`` (a fixed-point iteration: the brake's
torque depends on the end speed only through the disk inertia and the sliding speed, a
contraction by about ``n I / J``, 0.3 % for the examples, so one or two repeats settle
it). Why not one-way: the brake torque decides the acceleration, and during groan its mean
over a cycle is not the steady-sliding one; iterating inside the step is exact to the
tolerance and cheap. The groan of the coupled run is detected from the torsion signal as
in the ramp experiments (:func:`creepgroan.analysis.ramps.detect_groan`: stick phases
present and the torsion oscillation's envelope above 30 % of the stick-slip scale).

A small random ripple on the normal force (relative RMS ``disturbance``, as in
:func:`~creepgroan.analysis.ramps.ramp_experiment`) stands for the rig's and the road's
noise: without it a path into region III from steady sliding would stay on the unstable
equilibrium far too long (the delayed loss of stability of a slow passage through a Hopf
point).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from creepgroan.countermeasures.vehicle.cosim import (
    coupled_manoeuvre,
    manoeuvre_summary,
    run_manoeuvre,
)
from creepgroan.countermeasures.vehicle.lookup import (
    RegionLookup,
    default_map_grid,
    groan_intervals,
    groan_time,
    groan_with_memory,
    map_based_manoeuvre,
    path_regions,
)
from creepgroan.countermeasures.vehicle.model import (
    GROAN_TIME_TOLERANCE,
    INITIAL_BRAKE_STATES,
    CouplingSettings,
    Manoeuvre,
    Vehicle,
    pedal_ramp_speed,
    steady_brake_torque,
)

__all__ = [
    "GROAN_TIME_TOLERANCE",
    "INITIAL_BRAKE_STATES",
    "CouplingSettings",
    "Manoeuvre",
    "RegionLookup",
    "Vehicle",
    "coupled_manoeuvre",
    "default_map_grid",
    "groan_intervals",
    "groan_time",
    "groan_with_memory",
    "manoeuvre_summary",
    "map_based_manoeuvre",
    "path_regions",
    "pedal_ramp_speed",
    "run_manoeuvre",
    "steady_brake_torque",
]
