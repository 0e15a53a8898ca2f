"""Uncertainty of the identified parameters: Gauss-Newton covariance at the optimum,
inflated by the residuals' autocorrelation time, 95 % intervals and weak flags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan.identify.bristle.parameters import PARAMETERS, SearchSpace

# ---------------------------------------------------------------------------------------------
# uncertainty


@dataclass(frozen=True)
class ParameterEstimate:
    """One identified parameter with its 95 % interval.

    Attributes
    ----------
    name, symbol, unit : str
    value : float
    lower, upper : float
        95 % interval (Gauss-Newton, inflated for correlated residuals; on a
        log scale for ``v_s``, ``sigma0``, ``sigma1``).
    relative_halfwidth : float
        Half the interval's width over the value (inf if undetermined).
    at_bound : bool
        The estimate sits on a bound of the search box.
    weakly_determined : bool
        ``relative_halfwidth > threshold`` or ``at_bound`` or no curvature.
    """

    name: str
    symbol: str
    unit: str
    value: float
    lower: float
    upper: float
    relative_halfwidth: float
    at_bound: bool
    weakly_determined: bool


def autocorrelation_time(residuals: np.ndarray) -> float:
    """Integrated autocorrelation time ``1 + 2 sum rho_k`` of a residual series (>= 1).

    The sum runs over lags until the first non-positive autocorrelation
    (initial positive sequence); white noise gives 1. Used to inflate the
    Gauss-Newton covariance when residuals are correlated (model error).
    """
    r = np.asarray(residuals, dtype=float)
    r = r - r.mean()
    n = r.size
    if n < 4 or not np.any(r):
        return 1.0
    size = 1 << (2 * n - 1).bit_length()
    spec = np.fft.rfft(r, size)
    acf = np.fft.irfft(spec * np.conj(spec), size)[:n]
    acf = acf / acf[0]
    tau = 1.0
    for k in range(1, n // 2):
        if acf[k] <= 0:
            break
        tau += 2.0 * acf[k]
    return max(tau, 1.0)


def _uncertainty(
    space: SearchSpace,
    u: np.ndarray,
    jac_v: np.ndarray,
    residuals: np.ndarray,
    n_channel: int,
    threshold: float,
) -> tuple[tuple[ParameterEstimate, ...], np.ndarray, float, float]:
    """Estimates with 95 % intervals from the Jacobian at the optimum.

    ``jac_v`` holds the residuals' derivatives by the unit-cube coordinates of
    ``X`` and, after them, by any nuisance parameters (the initial state); the
    covariance is computed for all and its ``X`` block reported, so the
    intervals include what the nuisances take.
    """
    n_res, q = jac_v.shape
    p = len(PARAMETERS)
    dof = max(n_res - q, 1)
    s2 = float(residuals @ residuals) / dof
    tau = max(
        autocorrelation_time(residuals[:n_channel]),
        autocorrelation_time(residuals[n_channel:]),
    )
    # Natural coordinates (linear X, or log10 X): J_nat = J_u / span.
    span = np.concatenate([space.natural_span(), np.ones(q - p)])
    jac = jac_v / span
    jtj = jac.T @ jac
    scale = np.sqrt(np.diag(jtj))
    safe = np.where(scale > 0, scale, 1.0)
    norm = jtj / np.outer(safe, safe)
    w, vec = np.linalg.eigh(norm)
    tiny = w < 1e-12 * max(float(w.max()), 1e-300)
    singular = (scale == 0) | np.any(np.abs(vec[:, tiny]) > 0.1, axis=1)
    inv = np.linalg.pinv(norm) if tiny.any() else np.linalg.inv(norm)
    cov_all = inv / np.outer(safe, safe) * s2 * tau
    cov = cov_all[:p, :p]
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    x = space.to_physical(u)
    estimates = []
    for i, spec in enumerate(PARAMETERS):
        at_bound = bool(u[i] <= 1e-4 or u[i] >= 1 - 1e-4)
        if singular[i] or (spec.log and 1.96 * sd[i] > 50.0):  # beyond 50 decades: no bound
            lo, hi, rel = (0.0 if spec.log else -math.inf), math.inf, math.inf
        elif spec.log:
            f = 10.0 ** (1.96 * sd[i])
            lo, hi, rel = x[i] / f, x[i] * f, (f - 1.0 / f) / 2.0
        else:
            lo, hi = x[i] - 1.96 * sd[i], x[i] + 1.96 * sd[i]
            rel = 1.96 * sd[i] / abs(x[i]) if x[i] != 0 else math.inf
        weak = bool(singular[i] or at_bound or not rel <= threshold)
        estimates.append(
            ParameterEstimate(
                spec.name,
                spec.symbol,
                spec.unit,
                float(x[i]),
                float(lo),
                float(hi),
                float(rel),
                at_bound,
                weak,
            )
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    return tuple(estimates), corr, s2, tau


def _jacobian(
    problem,
    v,
    rtol: float,
    r0: np.ndarray | None = None,
    *,
    central: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Finite-difference Jacobian of the residuals by ``v``.

    Central differences (one-sided on a bound of the box) for the uncertainty,
    forward differences (half the simulations) for the polish's steps. Steps:
    1e-5 of the box for ``X`` (in the unit cube), 1e-2 of the nuisance unit for
    the initial state; both far above the integrator's noise at ``rtol``, far
    below the curvature scales.
    """
    p = len(PARAMETERS)
    v = np.asarray(v, dtype=float)
    if r0 is None:
        r0 = problem.residuals(v, rtol)
    jac = np.empty((r0.size, v.size))
    for j in range(v.size):
        h = 1e-5 if j < p else 1e-2
        vp, vm = v.copy(), v.copy()
        if j < p and v[j] + h > 1.0:
            h = -h  # step into the box
        vp[j] = v[j] + h
        rp = problem.residuals(vp, rtol)
        if not central:
            jac[:, j] = (rp - r0) / h
            continue
        vm[j] = v[j] - h if j >= p else min(max(v[j] - h, 0.0), 1.0)
        rm = problem.residuals(vm, rtol) if vm[j] != v[j] else r0
        jac[:, j] = (rp - rm) / (vp[j] - vm[j])
    return r0, jac
