"""The averaged friction of the slip oscillation: its power series (Eq. 3.33) and the full
integral, and the amplitude equation.

Part of :mod:`creepgroan.analysis.averaging` (the derivation: its docstring).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import i1, i1e

from creepgroan.analysis.averaging.oscillator import (
    _QUADRATURE_NODES,
    SlipOscillator,
    _order,
    nondimensional_form,
    stribeck_ratio,
)
from creepgroan.errors import ParameterError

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
