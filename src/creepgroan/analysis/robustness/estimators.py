"""Estimators of a robustness study: binomial confidence intervals and Sobol indices.

* Binomial intervals of a probability estimated as ``k`` successes in ``n`` independent
  samples: Wilson's score interval (1927) or the Clopper-Pearson interval (1934, exact:
  it covers the true probability at least at the nominal level). For quasi-random samples
  (Sobol, Latin hypercube) the estimate's error is smaller than for independent ones, so
  both intervals are conservative there.
* Variance-based (Sobol) sensitivity indices from Saltelli's matrices (see
  :mod:`.distributions`): the first-order index by Saltelli et al. (2010, Table 2 (b)),
  ``S_i = mean(f_B (f_ABi - f_A)) / V``, and the total index by Jansen (1999),
  ``S_Ti = mean((f_A - f_ABi)^2) / (2 V)``, with ``V`` the variance of ``f_A`` and ``f_B``
  together. Bootstrap intervals resample the rows.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from creepgroan.errors import ParameterError

__all__ = ["INTERVALS", "binomial_interval", "sobol_indices", "sobol_interval"]

#: Binomial interval methods.
INTERVALS = ("wilson", "clopper-pearson")


def binomial_interval(
    k, n, confidence: float = 0.95, method: str = "wilson"
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bound of a probability from ``k`` successes in ``n`` trials.

    Parameters
    ----------
    k, n : array_like of int
        Successes and trials (``0 <= k <= n``); where ``n = 0`` both bounds are NaN.
    confidence : float
        In (0, 1).
    method : {"wilson", "clopper-pearson"}

    Returns
    -------
    (lower, upper) : numpy.ndarray
    """
    if not 0.0 < float(confidence) < 1.0:
        raise ParameterError("confidence", f"must lie in (0, 1), got {confidence!r}")
    if method not in INTERVALS:
        raise ParameterError("interval", f"unknown {method!r}; allowed: {', '.join(INTERVALS)}")
    k = np.asarray(k, dtype=float)
    n = np.asarray(n, dtype=float)
    k, n = np.broadcast_arrays(k, n)
    alpha = 1.0 - float(confidence)
    empty = n <= 0
    nn = np.where(empty, 1.0, n)
    kk = np.where(empty, 0.0, k)
    if method == "wilson":
        z = stats.norm.ppf(1.0 - alpha / 2.0)
        denom = nn + z * z
        centre = (kk + z * z / 2.0) / denom
        half = z / denom * np.sqrt(kk * (nn - kk) / nn + z * z / 4.0)
        lower, upper = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
        lower = np.where(kk == 0, 0.0, lower)
        upper = np.where(kk == nn, 1.0, upper)
    else:
        lower = np.where(kk > 0, stats.beta.ppf(alpha / 2.0, np.maximum(kk, 1), nn - kk + 1), 0.0)
        upper = np.where(
            kk < nn, stats.beta.ppf(1.0 - alpha / 2.0, kk + 1, np.maximum(nn - kk, 1)), 1.0
        )
    return np.where(empty, np.nan, lower), np.where(empty, np.nan, upper)


def sobol_indices(f_a, f_b, f_ab) -> tuple[np.ndarray, np.ndarray]:
    """First-order (Saltelli 2010) and total (Jansen) Sobol indices.

    Parameters
    ----------
    f_a, f_b : array_like
        ``(n, ...)``: the output at the rows of ``A`` and ``B``.
    f_ab : array_like
        ``(d, n, ...)``: the output at the rows of each ``A_B^(i)``.

    Returns
    -------
    (first, total) : numpy.ndarray
        ``(d, ...)``. NaN where the output does not vary (``V = 0``) or is not finite in
        every row.
    """
    f_a = np.asarray(f_a, dtype=float)
    f_b = np.asarray(f_b, dtype=float)
    f_ab = np.asarray(f_ab, dtype=float)
    if f_a.shape != f_b.shape or f_ab.shape[1:] != f_a.shape or f_a.shape[0] < 2:
        raise ParameterError("sobol_indices", "needs f_a, f_b (n, ...) and f_ab (d, n, ...)")
    both = np.concatenate([f_a, f_b])
    good = np.all(np.isfinite(both), axis=0) & np.all(np.isfinite(f_ab), axis=(0, 1))
    var = np.var(np.where(good, both, 0.0), axis=0, ddof=1)
    ok = good & (var > 0)
    scale = np.where(ok, var, 1.0)
    fa = np.where(good, f_a, 0.0)
    fb = np.where(good, f_b, 0.0)
    fab = np.where(good, f_ab, 0.0)
    first = np.mean(fb[None] * (fab - fa[None]), axis=1) / scale
    total = 0.5 * np.mean((fa[None] - fab) ** 2, axis=1) / scale
    return np.where(ok, first, np.nan), np.where(ok, total, np.nan)


def sobol_interval(
    f_a, f_b, f_ab, *, confidence: float = 0.95, resamples: int = 200, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Bootstrap percentile intervals of :func:`sobol_indices` (scalar output).

    Returns
    -------
    (first, total) : numpy.ndarray
        ``(d, 2)``: lower and upper bound of each index.
    """
    f_a = np.asarray(f_a, dtype=float)
    f_b = np.asarray(f_b, dtype=float)
    f_ab = np.asarray(f_ab, dtype=float)
    n = f_a.shape[0]
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, n, size=(resamples, n))
    s1 = np.empty((resamples, f_ab.shape[0]))
    st = np.empty_like(s1)
    for r, idx in enumerate(rows):
        s1[r], st[r] = sobol_indices(f_a[idx], f_b[idx], f_ab[:, idx])
    q = [(1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0]
    return _quantiles(s1, q), _quantiles(st, q)


def _quantiles(x: np.ndarray, q) -> np.ndarray:
    out = np.full((x.shape[1], len(q)), np.nan)
    for j in range(x.shape[1]):
        col = x[:, j][np.isfinite(x[:, j])]
        if col.size:
            out[j] = np.quantile(col, q)
    return out
