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

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import brentq
from scipy.special import i1, i1e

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


# --------------------------------------------------------------------------- the averaged friction


def series_coefficients(osc: SlipOscillator, speed, order: int) -> np.ndarray:
    """Coefficients ``b_k`` of the truncated averaged friction ``j_n(a) = sum_k b_k a^(2k-1)``.

    ``k = 1 .. (order+1)/2``; ``b_1 = 1/2`` (normalized so that ``kappa = 1`` is
    the Hopf point). alpha = 1: ``b_k = 1/(2^(2k-1) (k-1)! k!)`` -- the Taylor
    coefficients of ``I_1``, equal to the thesis' ``(2k-1)!!/((2k)!! (2k-1)!)``
    (Eq. 3.33, 3.35 with ``<C^2k>/(2 pi)`` the mean of ``cos^2k``). alpha = 2:
    those times ``H_(2k-1)(w)/(2w)``.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    order : int
        Odd truncation order ``n >= 3`` of the exponential's Taylor series.

    Returns
    -------
    ndarray, shape ``speed.shape + ((order+1)//2,)``
    """
    order = _order(order)
    if order is None:
        raise ParameterError("order", "series coefficients need a finite order")
    w = stribeck_ratio(osc, speed)
    n_terms = (order + 1) // 2
    k = np.arange(1, n_terms + 1)
    base = np.array(
        [1.0 / (2.0 ** (2 * kk - 1) * math.factorial(kk - 1) * math.factorial(kk)) for kk in k]
    )
    if osc.stribeck_exponent == 1.0:
        return np.broadcast_to(base, (*w.shape, n_terms)).copy()
    herm = np.stack([_hermite(2 * kk - 1, w) for kk in k], axis=-1)
    return base * herm / (2.0 * w[..., None])


def _hermite(n: int, x: np.ndarray) -> np.ndarray:
    """Physicists' Hermite polynomial ``H_n(x)`` by the three-term recurrence."""
    h0 = np.ones_like(x)
    if n == 0:
        return h0
    h1 = 2.0 * x
    for m in range(1, n):
        h0, h1 = h1, 2.0 * x * h1 - 2.0 * m * h0
    return h1


def _j_full(a: np.ndarray, w: np.ndarray, alpha: float) -> np.ndarray:
    """``j(a)``: the averaging integral of the full exponential, normalized (``j ~ a/2``)."""
    a = np.asarray(a, dtype=float)
    if alpha == 1.0:
        return i1(a)
    phi = 2.0 * np.pi * np.arange(_QUADRATURE_NODES) / _QUADRATURE_NODES
    c = np.cos(phi)
    a_, w_ = np.broadcast_arrays(a, w)
    u = a_[..., None] * c
    val = np.mean(np.expm1(2.0 * w_[..., None] * u - u**2) * c, axis=-1)
    return val / (2.0 * w_)


def _q_full(a: np.ndarray, w: np.ndarray, alpha: float) -> np.ndarray:
    """``j(a)/a``, continuous at ``a = 0`` (value 1/2)."""
    a = np.asarray(a, dtype=float)
    small = a < 1e-8
    safe = np.where(small, 1.0, a)
    if alpha == 1.0:
        q = i1e(safe) * np.exp(safe) / safe
    else:
        q = _j_full(safe, w, alpha) / safe
    return np.where(small, 0.5, q)


def averaged_friction(osc: SlipOscillator, a, speed, order: int | None = None) -> np.ndarray:
    """The normalized averaged friction ``j(a)`` [-] of ``da/dtau = D (2 kappa j(a) - a)``.

    ``j(a) = (1/(2 pi f'(0))) int_0^{2 pi} f(a cos phi) cos phi dphi`` with
    ``f(u) = exp(-(w - u)^alpha) - exp(-w^alpha)`` the friction perturbation
    of Eq. 3.27 in the variable ``u = beta x'``. alpha = 1: ``j = I_1(a)``.

    Parameters
    ----------
    osc : SlipOscillator
    a : array_like
        Nondimensional amplitude ``a = beta omega0 A`` [-].
    speed : array_like
        ``Omega0`` [rad/s] (enters through ``w`` for alpha = 2 only).
    order : int or None
        Odd truncation order of the exponential (Eq. 3.35); None: full exponential.
    """
    order = _order(order)
    a = np.asarray(a, dtype=float)
    w = stribeck_ratio(osc, speed)
    if order is None:
        return _j_full(a, w, osc.stribeck_exponent)
    b = series_coefficients(osc, w / osc.beta, order)
    a_, b_ = np.broadcast_arrays(a[..., None], b)
    powers = a_ ** (2 * np.arange(b.shape[-1]) + 1)
    return np.sum(b_ * powers, axis=-1)


def amplitude_rate(
    osc: SlipOscillator, amplitude, speed, normal_force, order: int | None = None
) -> np.ndarray:
    """Averaged growth rate ``dA/dt`` [rad/s] of the slip oscillation (Eq. 3.32-3.33).

    ``dA/dt = (1/(2 pi omega0)) int f cos phi dphi = (D/beta) (2 kappa j(a) - a)``
    with ``a = beta omega0 A``. The thesis' ``A'`` (Eq. 3.32) is ``omega0 dA/dt``;
    both vanish on the same cycles. Valid in pure slip, ``A omega0 < Omega0``.

    Parameters
    ----------
    osc : SlipOscillator
    amplitude : array_like
        Amplitude ``A`` [rad] of the torsion angle about ``dtheta_eq``.
    speed : array_like
        ``Omega0`` [rad/s].
    normal_force : array_like
        ``N`` [N].
    order : int or None
        Truncation order; None: full exponential.
    """
    form = nondimensional_form(osc, speed, normal_force)
    a = osc.beta * osc.omega0 * np.asarray(amplitude, dtype=float)
    j = averaged_friction(osc, a, form.stribeck_ratio / osc.beta, order)
    return osc.damping_ratio / osc.beta * (2.0 * form.load_ratio * j - a)


# --------------------------------------------------------------------------- slip limit cycles


@dataclass(frozen=True)
class SlipCycles:
    """Slip limit cycles of the averaged equation at each operating point.

    Attributes
    ----------
    amplitude : ndarray, shape ``(..., n_branches)``
        Amplitudes ``A`` [rad] of the torsion angle about ``dtheta_eq``, ascending,
        NaN where a branch is absent. The first is the one born at the Hopf point.
    stable : ndarray of bool, same shape
        True for a stable cycle (``d(dA/dt)/dA < 0``); False where absent.
    pure_slip : ndarray of bool, same shape
        True where the cycle stays in slip, ``A omega0 <= Omega0`` (otherwise the
        root lies outside the validity of Eq. 3.26: the cycle would hit stick).
    """

    amplitude: np.ndarray
    stable: np.ndarray
    pure_slip: np.ndarray

    @property
    def count(self) -> np.ndarray:
        """Number of cycles found at each operating point."""
        return np.sum(np.isfinite(self.amplitude), axis=-1)


def _pack(rows: list[list[tuple[float, bool]]], shape: tuple[int, ...]):
    width = max(1, max((len(r) for r in rows), default=0))
    amp = np.full((len(rows), width), np.nan)
    stab = np.zeros((len(rows), width), dtype=bool)
    for i, r in enumerate(rows):
        for k, (x, st) in enumerate(sorted(r)):
            amp[i, k] = x
            stab[i, k] = st
    return amp.reshape((*shape, width)), stab.reshape((*shape, width))


def _horner(coef: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``sum_m coef[:, m] x^m`` row by row (``coef`` ascending, ``x`` of shape (n, r))."""
    out = np.zeros_like(x)
    for m in range(coef.shape[1] - 1, -1, -1):
        out = out * x + coef[:, m : m + 1]
    return out


def _roots_series(b: np.ndarray, kappa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positive roots ``a`` of ``2 kappa j_n(a) = a``: ``P(s) = 2 kappa sum b_k s^(k-1) - 1``.

    Returns amplitudes (n, width) ascending and NaN-padded, and their stability
    (``P'(s) < 0``: ``da/dtau = D a P(a^2)`` decreases through the root).
    """
    n_pts, n_terms = b.shape
    coef = 2.0 * kappa[:, None] * b  # ascending powers of s = a^2
    coef[:, 0] -= 1.0
    deg = n_terms - 1
    s_root = np.full((n_pts, deg), np.nan)
    lead = coef[:, -1]
    ok = np.abs(lead) > 1e-300
    if np.any(ok):
        comp = np.zeros((int(ok.sum()), deg, deg))
        if deg > 1:
            comp[:, np.arange(1, deg), np.arange(deg - 1)] = 1.0
        comp[:, :, -1] = -coef[ok, :deg] / lead[ok, None]
        roots = np.linalg.eigvals(comp)
        real = (np.abs(roots.imag) <= 1e-7 * np.maximum(1.0, np.abs(roots))) & (roots.real > 0)
        s_root[ok] = np.where(real, roots.real, np.nan)
    dcoef = coef[:, 1:] * np.arange(1, n_terms)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(2):  # Newton polish
            dp = _horner(dcoef, s_root)
            step = np.where(dp != 0.0, _horner(coef, s_root) / dp, 0.0)
            s_root = s_root - step
        s_root = np.where(s_root > 0.0, s_root, np.nan)
        stable = _horner(dcoef, s_root) < 0.0
    order = np.argsort(s_root, axis=1)  # NaN last
    s_root = np.take_along_axis(s_root, order, axis=1)
    stable = np.take_along_axis(stable, order, axis=1) & np.isfinite(s_root)
    width = max(1, int(np.max(np.sum(np.isfinite(s_root), axis=1), initial=0)))
    return np.sqrt(s_root[:, :width]), stable[:, :width]


def _bessel_cycle(kappa: np.ndarray) -> np.ndarray:
    """alpha = 1, full exponential: the unique root of ``I_1(a)/a = 1/(2 kappa)``; NaN if none.

    ``I_1(a)/a`` increases monotonically from 1/2 (``a = 0``), so a root exists
    exactly for ``0 < kappa < 1``. Bracketed on a grid, then bisected (vectorized).
    """
    kappa = np.asarray(kappa, dtype=float)
    out = np.full(kappa.shape, np.nan)
    ok = (kappa > 0.0) & (kappa < 1.0)
    target = 0.5 / kappa[ok]
    grid = np.linspace(0.0, _SCAN_MAX, _SCAN_POINTS)
    q = _q_full(grid, np.float64(0.0), 1.0)
    k = np.searchsorted(q, target)  # q[k-1] < target <= q[k]
    inside = k < grid.size
    lo = grid[np.clip(k - 1, 0, grid.size - 1)]
    hi = grid[np.clip(k, 0, grid.size - 1)]
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        up = _q_full(mid, np.float64(0.0), 1.0) >= target
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    res = np.where(inside, 0.5 * (lo + hi), np.nan)
    out[ok] = res
    return out


def _roots_full(w: float, alpha: float, kappas: np.ndarray) -> list[list[tuple[float, bool]]]:
    """Positive roots of ``2 kappa j(a)/a = 1`` for one ``w``: scan a grid, refine with brentq."""
    rows: list[list[tuple[float, bool]]] = [[] for _ in kappas]
    # |j| <= exp(w^2)/(pi w), so a root a = 2 kappa j needs a <= 2 kappa exp(w^2)/(pi w).
    bound = 2.0 * float(np.max(kappas, initial=0.0)) * math.exp(min(w * w, 700.0))
    a_max = min(_SCAN_MAX, bound / (math.pi * w) * 1.01 + 1e-9)
    grid = np.linspace(0.0, a_max, _SCAN_POINTS)
    w_arr = np.float64(w)
    q = _q_full(grid, w_arr, alpha)
    for i, kappa in enumerate(kappas):
        if kappa <= 0.0:
            continue
        h = 2.0 * kappa * q - 1.0
        sign = np.sign(h)
        for k in np.flatnonzero(sign[:-1] * sign[1:] < 0):

            def fun(x, kappa=kappa):
                return 2.0 * kappa * float(_q_full(np.float64(x), w_arr, alpha)) - 1.0

            root = brentq(fun, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
            rows[i].append((root, bool(h[k + 1] < h[k])))  # h decreasing through 0: stable
        for k in np.flatnonzero(h[1:] == 0.0):
            rows[i].append((float(grid[k + 1]), bool(h[min(k + 2, grid.size - 1)] < 0.0)))
    return rows


def slip_limit_cycles(
    osc: SlipOscillator, speed, normal_force, order: int | None = None
) -> SlipCycles:
    """All slip limit cycles of the averaged Eq. 3.34 (stable and unstable branches).

    Solves ``2 kappa j(a) = a`` for ``a > 0`` (Eq. 3.34/3.35 divided by ``A``):
    with a truncated series a polynomial in ``a^2`` (roots of its companion
    matrix); with the full exponential a scan of ``a in [0, 60]`` refined by
    Brent's method. alpha = 1: at most one cycle, unstable, for ``kappa < 1``.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s], > 0.
    normal_force : array_like
        ``N`` [N].
    order : int or None
        Odd truncation order 3, 5, ..., of the exponential (Eq. 3.35); None:
        the full exponential (``j = I_1`` for alpha = 1).

    Returns
    -------
    SlipCycles
        Amplitudes ``A`` [rad] with a trailing branch axis.
    """
    order = _order(order)
    form = nondimensional_form(osc, speed, normal_force)
    shape = form.load_ratio.shape
    w = form.stribeck_ratio.ravel()
    kappa = form.load_ratio.ravel()
    scale = osc.beta * osc.omega0
    if order is not None:
        b = series_coefficients(osc, w / osc.beta, order).reshape(w.size, -1)
        a, stable = _roots_series(b, kappa)
        a = a.reshape((*shape, a.shape[-1]))
        stable = stable.reshape(a.shape)
    elif osc.stribeck_exponent == 1.0:
        a = _bessel_cycle(kappa).reshape((*shape, 1))
        stable = np.zeros(a.shape, dtype=bool)  # I_1(a)/a increasing: always unstable
    else:
        rows = [[] for _ in range(w.size)]
        uw, inverse = np.unique(w, return_inverse=True)
        for iu, wu in enumerate(uw):
            sel = np.flatnonzero(inverse == iu)
            found = _roots_full(float(wu), osc.stribeck_exponent, kappa[sel])
            for i, row in zip(sel, found, strict=True):
                rows[i] = row
        a, stable = _pack(rows, shape)
    pure = np.isfinite(a) & (a <= form.stribeck_ratio[..., None])
    return SlipCycles(amplitude=a / scale, stable=stable, pure_slip=pure)


def slip_cycle_amplitude(
    osc: SlipOscillator, speed, normal_force, order: int | None = None
) -> np.ndarray:
    """Amplitude ``A`` [rad] of the slip limit cycle born at the Hopf point; NaN where none.

    For alpha = 1 the only slip cycle, unstable, existing for ``N < N_hopf``.
    Order 3 (closed form): ``A = sqrt(8 (1 - kappa)/kappa) / (beta omega0)``.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    normal_force : array_like
        ``N`` [N].
    order : int or None
        Truncation order (Eq. 3.35); None: full exponential.
    """
    return slip_limit_cycles(osc, speed, normal_force, order).amplitude[..., 0]


# --------------------------------------------------------------------------- stick-slip, I/II


def stick_boundary_amplitude(osc: SlipOscillator, speed) -> np.ndarray:
    """Amplitude ``Omega0/omega0`` [rad] where a slip oscillation about ``dtheta_eq`` touches stick.

    ``x' = A omega0 cos(phi)`` reaches ``Omega0`` (``v = 0``); in ``a``: ``a = w``.
    """
    return _speed(speed) / osc.omega0


def stick_slip_amplitude(
    osc: SlipOscillator, speed, normal_force, center: str = "kinetic"
) -> np.ndarray:
    """Amplitude [rad] of the stick-slip limit cycle for low damping (Eq. 3.36, corrected).

    The stick phase (``dtheta_dot = Omega0``) ends when the torque reaches
    ``N mu_s r`` (errata 2): ``k dtheta_s + d Omega0 = N mu_s r``. From there
    the slip phase is, for low damping, a circle in ``(dtheta, dtheta_dot/omega0)``
    around ``r N mu_c / k`` through ``(dtheta_s, Omega0/omega0)``:

        R_ss = sqrt((Omega0/omega0)^2 + ((N (mu_s - mu_c) r - d Omega0)/k)^2).

    The maximum of ``dtheta - r N mu_c/k`` in the cycle is ``R_ss``
    (``Delta theta~_max`` of Eq. 3.36). The printed Eq. 3.36 lacks the
    ``1/k_theta`` of the second term (errata 3); errata 3 also drops
    ``d Omega0``, its ``d -> 0`` limit.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    normal_force : array_like
        ``N`` [N].
    center : {"kinetic", "equilibrium"}
        ``mu_c = mu_d`` (the thesis: Coulomb-like slip with kinetic friction) or
        ``mu_c = mu(r Omega0)`` (about the steady-sliding angle, the centre of
        the slip limit cycle, used for the I/II boundary).

    Returns
    -------
    ndarray
        ``R_ss`` [rad].
    """
    s, n = np.broadcast_arrays(_speed(speed), _force(normal_force))
    if center == "kinetic":
        mu_c = np.full_like(s, osc.mu_dynamic)
    elif center == "equilibrium":
        mu_c = osc.friction_coefficient(osc.radius * s)
    else:
        raise ParameterError("center", f"must be 'kinetic' or 'equilibrium', got {center!r}")
    offset = (n * (osc.mu_static - mu_c) * osc.radius - osc.damping * s) / osc.stiffness
    return np.hypot(s / osc.omega0, offset)


def boundary_normal_force(
    osc: SlipOscillator,
    speed,
    order: int | None = None,
    criterion: str = "crossing",
    center: str = "equilibrium",
) -> np.ndarray:
    """Analytic I/II boundary of the map of creep groan: normal force [N] vs speed (Eq. 3.38).

    ``criterion="crossing"`` (Eq. 3.38, corrected): the slip cycle's amplitude
    equals the stick-slip amplitude, ``A_slip(Omega0, N) = R_ss(Omega0, N)``,
    i.e. ``2 (N/N_hopf) j(a_ss) = a_ss`` with ``a_ss = beta omega0 R_ss(N)``,
    solved for ``N`` by Brent's method. Above it (larger ``N``) a stick-slip
    cycle started from stick survives (region II), below it decays (region I).
    With ``order=5, center="kinetic"`` this is the thesis' Eq. 3.38 with the
    ``1/k_theta^2`` of errata 3 and the ``omega0^6`` of errata 5.

    ``criterion="grazing"``: the slip cycle touches the stick line,
    ``A_slip omega0 = Omega0`` (``a = w``): closed form ``N = N_hopf w / (2 j(w))``.
    Since ``R_ss >= Omega0/omega0`` it lies at a slightly larger ``N`` than the
    crossing (by 0.01-0.4 % for the thesis' idealized brake).

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    order : int or None
        Truncation order (Eq. 3.37 is order 5); None: full exponential.
    criterion : {"crossing", "grazing"}
    center : {"equilibrium", "kinetic"}
        Centre of ``R_ss`` (see :func:`stick_slip_amplitude`): ``"equilibrium"``
        (derived: the slip phase of the stick-slip cycle obeys Eq. 3.27 about
        ``dtheta_eq`` like the slip cycle) or ``"kinetic"`` (the thesis).

    Returns
    -------
    ndarray
        Normal force [N]; NaN where the equation has no root in ``(0, 4 N_hopf]``.
    """
    order = _order(order)
    s = _speed(speed)
    w = osc.beta * s
    n_hopf = hopf_normal_force(osc, s)
    if criterion == "grazing":
        j = averaged_friction(osc, w, s, order)
        kappa = np.where(j > 0.0, w / np.where(j > 0.0, 2.0 * j, 1.0), np.nan)
        return kappa * n_hopf
    if criterion != "crossing":
        raise ParameterError("criterion", f"must be 'crossing' or 'grazing', got {criterion!r}")
    if center not in ("equilibrium", "kinetic"):
        raise ParameterError("center", f"must be 'equilibrium' or 'kinetic', got {center!r}")
    scale = osc.beta * osc.omega0

    def residual(n, si, nh):
        a_ss = scale * stick_slip_amplitude(osc, si, n, center=center)
        return 2.0 * (n / nh) * averaged_friction(osc, a_ss, si, order) - a_ss

    result = []
    for si, nh in zip(s.ravel(), n_hopf.ravel(), strict=True):
        grid = nh * np.concatenate([[1e-9], np.linspace(0.02, 4.0, 200)])
        vals = residual(grid, si, nh)
        change = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
        if change.size == 0:
            result.append(np.nan)
            continue
        k = change[0]
        result.append(
            brentq(
                lambda n, si=si, nh=nh: float(residual(n, si, nh)),
                grid[k],
                grid[k + 1],
                xtol=1e-12,
                rtol=1e-13,
            )
        )
    return np.asarray(result, dtype=float).reshape(s.shape)


# --------------------------------------------------------------------------- sweep


def averaging_sweep(
    osc: SlipOscillator,
    speed,
    normal_force,
    orders: tuple[int, ...] = ORDERS,
) -> xr.Dataset:
    """Everything of Fig. 3.17/3.19 on a grid of speed and normal force.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like, 1-d
        ``Omega0`` [rad/s].
    normal_force : array_like, 1-d
        ``N`` [N].
    orders : tuple of int
        Truncation orders to evaluate (besides the full exponential).

    Returns
    -------
    xarray.Dataset
        Dims ``speed`` [rad/s], ``normal_force`` [N], ``order`` [-]; variables
        ``slip_amplitude`` (order, speed, normal_force) [rad] and
        ``slip_amplitude_exact`` (full exponential), ``slip_cycle_stable``,
        ``stick_slip_amplitude``, ``stick_boundary_amplitude``,
        ``load_ratio``, ``gamma``, ``hopf_normal_force``,
        ``boundary_normal_force`` (order, speed) and
        ``boundary_normal_force_exact`` [N]; the constants of Eq. 3.28 as
        attributes.
    """
    s = np.atleast_1d(_speed(speed)).astype(float)
    n = np.atleast_1d(_force(normal_force)).astype(float)
    if s.ndim != 1 or n.ndim != 1:
        raise ParameterError("averaging_sweep", "speed and normal_force must be 1-d")
    orders = tuple(_order(o) for o in orders)
    ss, nn = np.meshgrid(s, n, indexing="ij")
    form = nondimensional_form(osc, ss, nn)
    exact = slip_limit_cycles(osc, ss, nn, None)
    by_order = (
        np.stack([slip_cycle_amplitude(osc, ss, nn, o) for o in orders])
        if orders
        else np.empty((0, *ss.shape))
    )
    b_order = (
        np.stack([boundary_normal_force(osc, s, o) for o in orders])
        if orders
        else np.empty((0, s.size))
    )
    sn = ("speed", "normal_force")
    ds = xr.Dataset(
        {
            "slip_amplitude": (
                ("order", *sn),
                by_order,
                {"units": "rad", "long_name": "slip limit cycle amplitude, truncated series"},
            ),
            "slip_amplitude_exact": (
                sn,
                exact.amplitude[..., 0],
                {"units": "rad", "long_name": "slip limit cycle amplitude, full exponential"},
            ),
            "slip_cycle_stable": (
                sn,
                exact.stable[..., 0],
                {"long_name": "the Hopf-born slip cycle is stable (full exponential)"},
            ),
            "stick_slip_amplitude": (
                sn,
                stick_slip_amplitude(osc, ss, nn),
                {"units": "rad", "long_name": "stick-slip cycle amplitude (Eq. 3.36 corrected)"},
            ),
            "stick_boundary_amplitude": (
                ("speed",),
                stick_boundary_amplitude(osc, s),
                {"units": "rad", "long_name": "Omega0/omega0: slip cycle touches stick"},
            ),
            "load_ratio": (sn, form.load_ratio, {"units": "1", "long_name": "N / N_hopf"}),
            "gamma": (sn, form.gamma, {"units": "rad/s^2", "long_name": "gamma of Eq. 3.28"}),
            "hopf_normal_force": (
                ("speed",),
                hopf_normal_force(osc, s),
                {"units": "N", "long_name": "Hopf point, II/III boundary"},
            ),
            "boundary_normal_force": (
                ("order", "speed"),
                b_order,
                {"units": "N", "long_name": "analytic I/II boundary, truncated series"},
            ),
            "boundary_normal_force_exact": (
                ("speed",),
                boundary_normal_force(osc, s, None),
                {"units": "N", "long_name": "analytic I/II boundary, full exponential"},
            ),
        },
        coords={
            "speed": ("speed", s, {"units": "rad/s", "long_name": "motor speed Omega0"}),
            "normal_force": ("normal_force", n, {"units": "N", "long_name": "normal force N"}),
            "order": (
                "order",
                np.array(orders, dtype=int),
                {"units": "1", "long_name": "truncation order"},
            ),
        },
    )
    ds.attrs.update(
        {
            "omega0": osc.omega0,
            "damping_ratio": osc.damping_ratio,
            "beta": osc.beta,
            "stribeck_exponent": osc.stribeck_exponent,
            "inertia": osc.inertia,
            "stiffness": osc.stiffness,
            "damping": osc.damping,
            "radius": osc.radius,
            "mu_static": osc.mu_static,
            "mu_dynamic": osc.mu_dynamic,
            "stribeck_velocity": osc.stribeck_velocity,
        }
    )
    return ds
