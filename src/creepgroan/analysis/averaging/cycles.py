"""Slip limit cycles of the averaged amplitude equation: their amplitudes and stability.

Part of :mod:`creepgroan.analysis.averaging` (the derivation: its docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from creepgroan.analysis.averaging.oscillator import (
    _SCAN_MAX,
    _SCAN_POINTS,
    SlipOscillator,
    _order,
    nondimensional_form,
)
from creepgroan.analysis.averaging.series import _q_full, series_coefficients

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
