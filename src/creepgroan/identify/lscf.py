"""Least-squares complex frequency-domain estimator (LSCF), stabilization chart, pole selection.

The modern counterpart of the thesis' rational fraction polynomials (5.3): the single-output
LSCF (Guillaume et al. 2003; PolyMAX is its poly-reference form) fits a common-denominator
model in the discrete-time frequency variable ``z_k = exp(j omega_k dt)``, ``dt = 1/(2 f_max)``::

    H(omega_k) ~ B(z_k) / A(z_k),   A(z) = sum_{r=0}^{n} a_r z^r,  B(z) = sum_{r=0}^{n} b_r z^r

with real coefficients, by the linearised error ``w_k (B(z_k) - h_k A(z_k))``. On the unit
circle the basis ``z^r`` is a Fourier basis, so the normal equations stay well-conditioned up
to high orders (no orthogonalisation needed). The numerator is eliminated (reduced normal
equations ``M = 2 (T - S^T R^-1 S)``), the denominator follows with ``a_n = 1`` and the poles
are ``lambda = ln(z_r) / dt``. The normal matrices are built once for the highest order; each
lower order is a leading sub-block, so a stabilization chart over orders ``1..n_max`` costs
little more than one fit.

Stabilization chart: a physical pole (``Im lambda > 0``, ``Re lambda < 0``, damping ratio
below ``max_damping_ratio``, natural frequency inside the band) at order ``n`` is
*frequency-stable* if the previous order has a physical pole within ``frequency_tol``
(relative) in natural frequency, and *stable* if its damping ratio also agrees within
``damping_tol`` (relative). Automatic selection (no GUI): the stable poles of all orders are
clustered by natural frequency (average linkage on ``ln f / frequency_tol``, cut at distance
1, so modes closer than ``frequency_tol`` merge); a cluster holding stable poles from at least
``min_fraction`` of the orders is a physical mode, represented by the median natural frequency
and damping ratio of its members. Noise and computational poles wander from order to order and
never gather such clusters.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.cluster.hierarchy

from creepgroan.errors import ParameterError, SuspiciousParameterWarning

__all__ = [
    "FREQUENCY_STABLE",
    "NEW",
    "STABLE",
    "PoleCluster",
    "StabilizationChart",
    "lscf_poles",
    "poles_from_natural",
    "select_poles",
    "stabilization_chart",
    "sweep",
]

#: Status codes of a pole in the chart.
NEW, FREQUENCY_STABLE, STABLE = 0, 1, 2
STATUS_NAMES = {NEW: "new", FREQUENCY_STABLE: "frequency stable", STABLE: "stable"}


def poles_from_natural(natural_frequency_hz, damping_ratio) -> np.ndarray:
    """Poles ``lambda = -zeta omega_n + j omega_n sqrt(1 - zeta^2)`` [rad/s] (upper half-plane).

    Parameters
    ----------
    natural_frequency_hz : array_like
        ``omega_n / (2 pi)`` [Hz].
    damping_ratio : array_like
        ``zeta`` [-], below 1.
    """
    wn = 2.0 * np.pi * np.asarray(natural_frequency_hz, dtype=float)
    z = np.asarray(damping_ratio, dtype=float)
    return -z * wn + 1j * wn * np.sqrt(1.0 - z**2)


def natural_frequency_hz(poles) -> np.ndarray:
    """``|lambda| / (2 pi)`` [Hz]."""
    return np.abs(np.asarray(poles)) / (2.0 * np.pi)


def damping_ratio(poles) -> np.ndarray:
    """``-Re(lambda) / |lambda|`` [-]."""
    p = np.asarray(poles)
    return -p.real / np.abs(p)


def _check(frequency, frf) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(frf, dtype=complex)
    if f.ndim != 1 or h.shape != f.shape:
        raise ParameterError(
            "lscf", f"frequency and FRF must be 1-d of equal length, got {f.shape}, {h.shape}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ParameterError("lscf", "frequencies and FRF values must be finite")
    if np.any(f < 0) or np.any(np.diff(f) <= 0):
        raise ParameterError("lscf", "frequencies must be >= 0 and strictly increasing")
    if not np.any(h != 0):
        raise ParameterError("lscf", "the FRF is zero everywhere")
    return f, h


def lscf_poles(
    frequency, frf, orders: Sequence[int], *, weighting="uniform"
) -> dict[int, np.ndarray]:
    """All poles of the LSCF model at each model order (the raw material of the chart).

    Parameters
    ----------
    frequency : array_like
        Frequencies [Hz], increasing; the top one sets ``dt = 1 / (2 f_max)``.
    frf : array_like
        Complex FRF there.
    orders : sequence of int
        Model orders ``n`` (denominator degree; ``2 x`` the number of modes), each >= 1 and
        below the number of frequencies.
    weighting : {"uniform", "relative"} or array_like
        ``w_k``: ones (the usual LSCF), ``1 / |h_k|``, or given.

    Returns
    -------
    dict
        Order -> complex poles ``lambda`` [rad/s] (all of them, physical or not).
    """
    f, h = _check(frequency, frf)
    orders = sorted({int(n) for n in orders})
    if not orders or orders[0] < 1 or orders[-1] >= f.size:
        raise ParameterError("lscf", f"model orders must lie in [1, {f.size - 1}], got {orders}")
    if isinstance(weighting, str):
        if weighting == "uniform":
            w = np.ones(f.size)
        elif weighting == "relative":
            if np.any(h == 0):
                raise ParameterError("lscf", "relative weighting needs an FRF without zeros")
            w = 1.0 / np.abs(h)
        else:
            raise ParameterError(
                "weighting", f"expected 'uniform', 'relative' or an array, got {weighting!r}"
            )
    else:
        w = np.asarray(weighting, dtype=float)
        if w.shape != f.shape or np.any(~np.isfinite(w)) or np.any(w <= 0):
            raise ParameterError("weighting", f"weights must be {f.size} finite numbers > 0")
    nmax = orders[-1]
    dt = 1.0 / (2.0 * f[-1])
    z = np.exp(1j * 2.0 * np.pi * f * dt)
    basis = z[:, None] ** np.arange(nmax + 1)
    hs = h / np.max(np.abs(h))  # pole estimates do not depend on the FRF's scale
    x = w[:, None] * basis
    y = -(w * hs)[:, None] * basis
    r = np.real(x.conj().T @ x)
    s = np.real(x.conj().T @ y)
    t = np.real(y.conj().T @ y)
    out: dict[int, np.ndarray] = {}
    for n in orders:
        rn, sn, tn = r[: n + 1, : n + 1], s[: n + 1, : n + 1], t[: n + 1, : n + 1]
        try:
            m = tn - sn.T @ np.linalg.solve(rn, sn)
            a = np.linalg.solve(m[:n, :n], -m[:n, n])
        except np.linalg.LinAlgError:
            out[n] = np.zeros(0, dtype=complex)
            continue
        if not np.all(np.isfinite(a)):
            out[n] = np.zeros(0, dtype=complex)
            continue
        roots = np.roots(np.concatenate([[1.0], a[::-1]]))
        roots = roots[np.abs(roots) > 0]
        out[n] = np.log(roots.astype(complex)) / dt
    return out


@dataclass(frozen=True)
class StabilizationChart:
    """Physical poles per model order with their stability status.

    Parameters
    ----------
    orders : numpy.ndarray
        Model order of each pole, shape ``(P,)``.
    poles : numpy.ndarray
        Complex poles [rad/s], upper half-plane, shape ``(P,)``.
    status : numpy.ndarray
        :data:`NEW`, :data:`FREQUENCY_STABLE` or :data:`STABLE` per pole.
    band : tuple of float
        ``(f_min, f_max)`` [Hz] of the fit.
    all_orders : tuple of int
        Every order computed (some may have no physical pole).
    frequency_tol, damping_tol, max_damping_ratio : float
        The criteria used.
    """

    orders: np.ndarray
    poles: np.ndarray
    status: np.ndarray
    band: tuple[float, float]
    all_orders: tuple[int, ...]
    frequency_tol: float
    damping_tol: float
    max_damping_ratio: float

    @property
    def natural_frequency_hz(self) -> np.ndarray:
        return natural_frequency_hz(self.poles)

    @property
    def damping_ratio(self) -> np.ndarray:
        return damping_ratio(self.poles)


def stabilization_chart(
    poles_by_order: Mapping[int, np.ndarray],
    band: tuple[float, float],
    *,
    frequency_tol: float = 0.01,
    damping_tol: float = 0.05,
    max_damping_ratio: float = 0.3,
) -> StabilizationChart:
    """Classify the physical poles of each order against the previous order.

    Parameters
    ----------
    poles_by_order : mapping
        Order -> complex poles [rad/s] (from :func:`lscf_poles` or an RFP sweep).
    band : (float, float)
        Frequency band [Hz]; poles with natural frequencies outside it are dropped.
    frequency_tol : float
        Relative natural-frequency change allowed between orders (default 1 %).
    damping_tol : float
        Relative damping-ratio change allowed between orders (default 5 %).
    max_damping_ratio : float
        Poles more damped than this are not physical modes of a brake (default 0.3).

    Returns
    -------
    StabilizationChart
    """
    lo, hi = float(band[0]), float(band[1])
    orders_out, poles_out, status_out = [], [], []
    prev: np.ndarray | None = None
    all_orders = tuple(sorted(poles_by_order))
    for n in all_orders:
        p = np.asarray(poles_by_order[n], dtype=complex)
        p = p[(p.imag > 0) & (p.real < 0)]
        fn, zeta = natural_frequency_hz(p), damping_ratio(p)
        keep = (fn >= lo) & (fn <= hi) & (zeta <= max_damping_ratio)
        p, fn, zeta = p[keep], fn[keep], zeta[keep]
        order = np.argsort(fn)
        p, fn, zeta = p[order], fn[order], zeta[order]
        st = np.full(p.size, NEW, dtype=np.int8)
        if prev is not None and prev.size and p.size:
            pf, pz = natural_frequency_hz(prev), damping_ratio(prev)
            for i in range(p.size):
                j = int(np.argmin(np.abs(pf - fn[i])))
                if abs(pf[j] - fn[i]) <= frequency_tol * fn[i]:
                    st[i] = FREQUENCY_STABLE
                    if abs(pz[j] - zeta[i]) <= damping_tol * zeta[i]:
                        st[i] = STABLE
        orders_out.append(np.full(p.size, n, dtype=int))
        poles_out.append(p)
        status_out.append(st)
        prev = p
    cat = np.concatenate
    return StabilizationChart(
        orders=cat(orders_out) if orders_out else np.zeros(0, int),
        poles=cat(poles_out) if poles_out else np.zeros(0, complex),
        status=cat(status_out) if status_out else np.zeros(0, np.int8),
        band=(lo, hi),
        all_orders=all_orders,
        frequency_tol=float(frequency_tol),
        damping_tol=float(damping_tol),
        max_damping_ratio=float(max_damping_ratio),
    )


@dataclass(frozen=True)
class PoleCluster:
    """Stable poles of several orders gathered as one physical mode.

    Parameters
    ----------
    pole : complex
        Representative pole [rad/s]: median natural frequency and damping ratio.
    members : numpy.ndarray
        The member poles.
    orders : numpy.ndarray
        Their orders.
    support : float
        Fraction of the chart's orders that hold a member.
    """

    pole: complex
    members: np.ndarray
    orders: np.ndarray
    support: float

    @property
    def natural_frequency_hz(self) -> float:
        return float(natural_frequency_hz(self.pole))

    @property
    def damping_ratio(self) -> float:
        return float(damping_ratio(self.pole))


def _clusters(chart: StabilizationChart) -> list[PoleCluster]:
    sel = chart.status == STABLE
    p, o = chart.poles[sel], chart.orders[sel]
    if p.size == 0:
        return []
    fn, zeta = natural_frequency_hz(p), damping_ratio(p)
    if p.size == 1:
        labels = np.array([1])
    else:
        # Natural frequency alone: the damping of weak modes scatters more between orders
        # than the stability test allows, and would split one mode into several clusters.
        features = (np.log(fn) / chart.frequency_tol)[:, None]
        tree = scipy.cluster.hierarchy.linkage(features, method="average")
        labels = scipy.cluster.hierarchy.fcluster(tree, t=1.0, criterion="distance")
    orders_all = np.asarray(chart.all_orders)
    out = []
    for lab in np.unique(labels):
        idx = labels == lab
        members, mo = p[idx], o[idx]
        support = np.unique(mo).size / max(orders_all.size, 1)
        pole = poles_from_natural(np.median(fn[idx]), np.median(zeta[idx]))
        out.append(PoleCluster(complex(pole), members, mo, float(support)))
    return out


def select_poles(
    chart: StabilizationChart,
    n_modes: int | None = None,
    *,
    min_fraction: float = 0.3,
    min_members: int = 3,
) -> list[PoleCluster]:
    """Physical modes from the stabilization chart, without a GUI.

    Parameters
    ----------
    chart : StabilizationChart
    n_modes : int, optional
        Take the ``n_modes`` clusters with the most members (``None``: every cluster with
        ``support >= min_fraction`` and at least ``min_members`` members).
    min_fraction : float
        Minimum support (fraction of the chart's orders holding a member) of an automatically
        selected mode.
    min_members : int
        Minimum number of stable poles in a cluster.

    Returns
    -------
    list of PoleCluster
        Sorted by natural frequency.
    """
    clusters = [c for c in _clusters(chart) if c.members.size >= min_members]
    if n_modes is None:
        chosen = [c for c in clusters if c.support >= min_fraction]
    else:
        if int(n_modes) != n_modes or n_modes < 1:
            raise ParameterError("modes", f"expected an integer >= 1, got {n_modes!r}")
        ranked = sorted(clusters, key=lambda c: (c.members.size, c.support), reverse=True)
        chosen = ranked[: int(n_modes)]
        if len(chosen) < n_modes:
            warnings.warn(
                f"the stabilization chart shows only {len(chosen)} stable modes, "
                f"{n_modes} were asked for; raise the maximum order or widen the band",
                SuspiciousParameterWarning,
                stacklevel=2,
            )
    return sorted(chosen, key=lambda c: c.natural_frequency_hz)


def sweep(fit_order: Callable[[int], np.ndarray], orders: Sequence[int]) -> dict[int, np.ndarray]:
    """Poles per order from any estimator ``fit_order(n) -> poles`` (e.g. RFP, ``n/2`` modes)."""
    out = {}
    for n in orders:
        try:
            out[int(n)] = np.asarray(fit_order(int(n)), dtype=complex)
        except (ParameterError, np.linalg.LinAlgError):
            out[int(n)] = np.zeros(0, dtype=complex)
    return out
