"""Slip limit cycle by first-order averaging, stick-slip amplitude and the analytic I/II boundary.

Thesis 3.2.1, Eq. 3.26-3.38, for the 1-DOF brake (Eq. 3.20) in the limit
``sigma0 -> inf`` (``dz/dt -> 0``): while sliding, ``F_R = N mu(v)`` with the
Stribeck curve ``mu(v) = mu_d + (mu_s - mu_d) exp(-(v/v_s)**alpha)`` and
``v = (Omega0 - dtheta_dot) r > 0``; while sticking, ``dtheta_dot = Omega0``.
The derivation, step by step and with the places where the printed equations
differ, is in ``docs/averaging.md``; the short version:

* Shifted angle ``x = dtheta - dtheta_eq``, ``dtheta_eq = r N mu(r Omega0)/k``
  (Eq. 3.27), gives Eq. 3.28
  ``x'' + omega0^2 x = -2 D omega0 x' + gamma (exp(beta x') - 1)`` (alpha = 1)
  with ``omega0^2 = k/I``, ``D = d/(2 I omega0)``,
  ``gamma = r N (mu_s - mu_d) exp(-w)/I``, ``beta = r/v_s`` and
  ``w = r Omega0/v_s = beta Omega0``.
* With ``x = A sin(phi)``, ``x' = A omega0 cos(phi)`` first-order averaging
  gives ``dA/dt = (1/(2 pi omega0)) int_0^{2 pi} f cos(phi) dphi``, i.e. in
  the nondimensional amplitude ``a = beta omega0 A`` and time ``tau = omega0 t``

      da/dtau = D (2 kappa j(a) - a),        kappa = N / N_hopf(Omega0),

  where ``j(a) = I_1(a)`` (modified Bessel function) for alpha = 1: the
  averaging integral of the full exponential is ``2 pi I_1(a)``. Truncating
  the exponential at odd order ``n`` (Eq. 3.33-3.35) truncates
  ``I_1(a) = sum_k (a/2)^(2k-1) / ((k-1)! k!)`` after ``k = (n+1)/2``. In
  the thesis' notation the coefficient of ``A^(2k-1)`` is
  ``gamma (beta omega0)^(2k-1) / (2k-1)! * <C^2k>/(2 pi)``, with ``<C^2k>``
  the *integral* of ``cos^2k`` over one period, ``2 pi (2k-1)!!/(2k)!!``
  (errata 5): ``<C^2k>/(2 pi)`` is then the mean, which is what the
  averaging needs.
* The slip limit cycle is the nonzero root of ``2 kappa j(a) = a``; it is
  born at the Hopf point ``kappa = 1``:
  ``N_hopf = d v_s exp(w^alpha) / (alpha w^(alpha-1) r^2 (mu_s - mu_d))``.
  For alpha = 1 every coefficient of ``j`` is positive, so the root exists
  only for ``kappa < 1`` (steady sliding stable) and is unique and
  unstable: the Hopf bifurcation is subcritical and the slip cycle is the
  basin boundary of the equilibrium in region II.
* alpha = 2 is supported: ``exp(-(w - u)^2) = exp(-w^2) sum_j H_j(w) u^j/j!``
  (physicists' Hermite polynomials), so ``j(a)`` has the coefficients
  ``H_(2k-1)(w)/(2w)`` times those of ``I_1``; the cubic one changes sign at
  ``w^2 = 3/2``, where the Hopf bifurcation turns supercritical and a stable
  slip cycle appears on the unstable side. The full averaging integral is
  evaluated by the trapezoidal rule (spectrally accurate for a periodic
  analytic integrand).
* Stick-slip amplitude, Eq. 3.36 corrected (errata 2 and 3): the stick
  phase ends when ``k dtheta + d Omega0 = N mu_s r`` with ``dtheta_dot =
  Omega0``; the undamped slip arc around the centre ``r N mu_c/k`` then has
  the radius ``sqrt((Omega0/omega0)^2 + ((N (mu_s - mu_c) r - d Omega0)/k)^2)``.
  The printed Eq. 3.36 writes ``I Omega0^2/k_theta`` (that is
  ``(Omega0/omega0)^2``, correct) but adds ``(N (mu_s - mu_d) r - d Omega0)^2``
  without the ``1/k_theta^2``: dimensionally a torque squared. Errata 3 drops
  the ``d Omega0`` term, which is the ``d -> 0`` limit of the same formula.
* I/II boundary, Eq. 3.38: the stick-slip cycle leaves the stick line with
  the radius ``R_ss``; it survives while the averaged flow carries a circle of
  that radius outward, i.e. while ``R_ss`` lies outside the (unstable) slip
  cycle. The boundary is ``A_slip(Omega0, N) = R_ss(Omega0, N)`` with
  ``R_ss`` measured about the slip cycle's own centre ``dtheta_eq``
  (``mu_c = mu(r Omega0)``, not ``mu_d`` as in the thesis, which mixes the
  centres of the Coulomb and the Stribeck slip phases). The printed Eq. 3.38
  does carry the ``1/k_theta^2`` that Eq. 3.36 lacks (errata 3), but prints
  ``omega0^5`` where Eq. 3.37 has ``beta^6 omega0^6 gamma^2/256`` under the
  root (errata 5). Because ``R_ss >= Omega0/omega0``, this crossing always
  lies beyond the point where the slip cycle first touches the stick line
  ``A omega0 = Omega0`` (``criterion="grazing"``, closed form
  ``kappa = w/(2 j(w))``); for the idealized brake both agree to < 0.4 %.

All functions broadcast over ``speed`` [rad/s] and ``normal_force`` [N].
"""

from __future__ import annotations

from creepgroan.analysis.averaging.boundary import (
    averaging_sweep,
    boundary_normal_force,
    stick_boundary_amplitude,
    stick_slip_amplitude,
)
from creepgroan.analysis.averaging.cycles import (
    SlipCycles,
    slip_cycle_amplitude,
    slip_limit_cycles,
)
from creepgroan.analysis.averaging.oscillator import (
    ORDERS,
    SUPPORTED_EXPONENTS,
    NondimensionalForm,
    SlipOscillator,
    hopf_normal_force,
    nondimensional_form,
    stribeck_ratio,
)
from creepgroan.analysis.averaging.series import (
    amplitude_rate,
    averaged_friction,
    series_coefficients,
)

__all__ = [
    "ORDERS",
    "SUPPORTED_EXPONENTS",
    "NondimensionalForm",
    "SlipCycles",
    "SlipOscillator",
    "amplitude_rate",
    "averaged_friction",
    "averaging_sweep",
    "boundary_normal_force",
    "hopf_normal_force",
    "nondimensional_form",
    "series_coefficients",
    "slip_cycle_amplitude",
    "slip_limit_cycles",
    "stick_boundary_amplitude",
    "stick_slip_amplitude",
    "stribeck_ratio",
]
