"""Active pad and active carrier: high-frequency vibration against creep groan (thesis 6.1).

Averaged model (the thesis'). A vibration far above the stick-slip frequency lowers the
static friction coefficient and leaves the kinetic one alone (Prandtl-Tomlinson, Eq. 6.1-6.13):

* out of plane (active pad, normal vibration): ``mu_s = mu_s0 (1 - alpha)`` (Eq. 6.7), ``alpha``
  the relative modulation of the surface corrugation, ``0 <= alpha <= 1``;
* in plane (active carrier, tangential vibration): ``mu_s = |J0(beta)| mu_s0`` (Eq. 6.13), with
  ``beta = 2 pi b / a`` the vibration amplitude ``b`` as a phase of the corrugation period
  ``a``. Eq. 6.9 writes ``beta`` as a length inside ``(2 pi / a)(x_t + beta sin)``; Eq. 6.10
  then uses ``cos(beta sin)``, i.e. the phase: we take the phase. Past the first zero of
  ``J0`` (2.405) the largest mean force of Eq. 6.12 is ``|J0(beta)|``, hence the modulus.

The amplitude follows the actuator voltage through a gain the user sets (``alpha = g U`` or
``beta = g U``, :class:`ActivePad`). Everything else of the brake model stays: the dithered
model is the same :class:`~creepgroan.models.BrakeModel` with ``friction.mu_static`` scaled, so
the whole map machinery applies (:func:`dither_maps`, :func:`amplitude_map`,
:func:`critical_amplitudes`).

Voltage ramps (Fig. 6.4, 6.8). A :class:`~creepgroan.Schedule` modulates speed and load, not a
friction coefficient, so :func:`voltage_ramp` ramps the static coefficient as a staircase:
each leg is cut into ``steps`` equal intervals, and in each the compiled system is integrated
with ``mu_s`` at the interval's mid-voltage, the state carried over exactly (positions, rates
and the bristle deflection are continuous; only the law's parameter jumps by
``Delta mu_s = mu_s0 g U_max / steps``). The staircase converges to the continuous ramp as
``steps`` grows (``docs/countermeasures.md`` measures it). Groan is detected as in
:mod:`creepgroan.analysis.ramps`; on the way up it stops at ``U_c1`` (the I/II boundary: the
stick-slip cycle ceases to exist), on the way down it restarts only at ``U_c2 < U_c1`` (the
II/III boundary, where steady sliding loses stability) — the hysteresis of region II.

Time domain (beyond the thesis). :func:`simulate_excited` integrates the brake with the actual
kHz excitation through the stiff integrator (the excitation block of
:mod:`creepgroan.solvers._system`): ``N(t) = N (1 + a_n sin 2 pi f t)`` for the active pad, or
the in-plane displacement ``u = b sin 2 pi f t`` of the contact (relative velocity
``v - du/dt``) for the active carrier. :func:`critical_excitation` finds the amplitude above
which the groan dies out and :func:`excitation_study` sets it against the averaged model over
frequency. The bristle law has no corrugation: its response to dither is not Eq. 6.7 (see the
docs for where they agree and where not).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from creepgroan.countermeasures.dither.averaged import (
    DIRECTIONS,
    J0_FIRST_ZERO,
    ActivePad,
    CriticalAmplitudes,
    amplitude_for_factor,
    amplitude_map,
    amplitude_map_summary,
    critical_amplitudes,
    dither_maps,
    dither_maps_summary,
    dithered_friction,
    dithered_model,
    static_friction_factor,
)
from creepgroan.countermeasures.dither.excitation import (
    CriticalExcitation,
    Excitation,
    critical_excitation,
    excitation_study,
    excitation_summary,
    excited_system,
    groan_persists,
    simulate_excited,
)
from creepgroan.countermeasures.dither.ramp import (
    VoltageRampResult,
    default_max_voltage,
    voltage_ramp,
)

__all__ = [
    "DIRECTIONS",
    "J0_FIRST_ZERO",
    "ActivePad",
    "CriticalAmplitudes",
    "CriticalExcitation",
    "Excitation",
    "VoltageRampResult",
    "amplitude_for_factor",
    "amplitude_map",
    "amplitude_map_summary",
    "critical_amplitudes",
    "critical_excitation",
    "default_max_voltage",
    "dither_maps",
    "dither_maps_summary",
    "dithered_friction",
    "dithered_model",
    "excitation_study",
    "excitation_summary",
    "excited_system",
    "groan_persists",
    "simulate_excited",
    "static_friction_factor",
    "voltage_ramp",
]
