"""Rational fraction polynomials (thesis 5.3, Eq. 5.13-5.20) with Forsythe orthogonal polynomials.

The FRF is fitted by a ratio of polynomials in ``s = j omega`` with real coefficients
(Eq. 5.13)::

    H(omega) = sum_{k=0}^{m} a_k s^k / (s^n + sum_{k=0}^{n-1} b_k s^k)

by the linearised (Levy) error ``e~_i = N(j omega_i) - h_i D(j omega_i)`` of Eq. 5.15. Written in
powers of ``j omega`` (the matrices ``P``, ``T``, ``W`` of Eq. 5.17) the normal equations
(Eq. 5.20) are hopelessly ill-conditioned: their entries range from 1 to ``omega^(2n)``.
Following Richardson & Formenti (1982), the thesis' reference [111], numerator and
denominator are instead expanded in polynomials ``phi_k(s) = j^k R_k(omega)`` where the real
polynomials ``R_k`` are orthonormal over the measured frequencies (taken with their mirror
images at ``-omega_i``, so ``R_k`` has the parity of ``k`` and ``phi_k`` real coefficients
in ``s``): with weight ``w_i^2`` for the numerator and ``w_i^2 |h_i|^2`` for the denominator
(Forsythe's three-term recurrence). Then ``Re(Phi^H W^2 Phi) = I`` and
``Re(Theta^H W^2 |h|^2 Theta) = I``, the numerator coefficients drop out
(``c = X d``, ``X = Re(Phi^H W^2 h Theta)``), and the denominator follows from the small,
well-conditioned system ``(I - X'^T X') d' = X'^T x_n`` (the leading coefficient ``d_n = 1``).

Two things are added to the thesis' one-shot fit, both optional:

* weights ``w_i``: ``"relative"`` (``1/|h_i|``, the default: the error is measured relative
  to the FRF, which suits noise proportional to the response) or ``"uniform"`` (Eq. 5.18 as
  printed);
* Sanathanan-Koerner iterations: the weights are divided by ``|D_prev(j omega_i)|`` of the
  previous iterate, which turns the linearised error into the true output error
  ``N/D - h`` at convergence. Without them (``iterations=0``), the Levy error over-weights
  high frequencies (``|D|`` grows like ``omega^n``) and weak low-frequency modes are lost.

Poles are the eigenvalues of the comrade matrix of the denominator in its orthogonal basis
(no conversion to monomials, which would bring the ill-conditioning back); residues are
``N(lambda)/D'(lambda)``.

:func:`rfp_normal_equations` assembles and solves the printed Eq. 5.20 in the monomial basis
for comparison (its condition number is what the orthogonal basis avoids).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from creepgroan.errors import ParameterError

__all__ = [
    "ForsytheBasis",
    "RationalFraction",
    "forsythe_basis",
    "rfp_fit",
    "rfp_normal_equations",
]


@dataclass(frozen=True)
class ForsytheBasis:
    """Real polynomials ``R_0..R_K`` orthonormal over mirrored frequencies (Forsythe 1957).

    ``R_{k+1}(x) = (x R_k(x) - v_k R_{k-1}(x)) / e_k`` with ``R_0 = r0``, orthonormal in
    ``sum_i q_i R_j(x_i) R_k(x_i)`` for ``j, k`` of equal parity (over the mirrored set
    ``+-x_i`` the odd/even products cancel, so the recurrence has no diagonal term).

    Parameters
    ----------
    v : numpy.ndarray
        Recurrence coefficients ``v_k`` (``v_0 = 0``), shape ``(K,)``.
    e : numpy.ndarray
        Normalisers ``e_k > 0``, shape ``(K,)``.
    r0 : float
        The constant ``R_0``.
    """

    v: np.ndarray
    e: np.ndarray
    r0: float

    @property
    def degree(self) -> int:
        """The highest degree ``K``."""
        return int(self.e.size)

    def real_values(self, x) -> np.ndarray:
        """``R_k(x)`` for ``k = 0..K`` at real or complex ``x``, shape ``(len(x), K + 1)``."""
        x = np.asarray(x)
        out = np.empty((x.size, self.degree + 1), dtype=np.result_type(x, float))
        out[:, 0] = self.r0
        prev = np.zeros(x.size, dtype=out.dtype)
        for k in range(self.degree):
            out[:, k + 1] = (x * out[:, k] - self.v[k] * prev) / self.e[k]
            prev = out[:, k]
        return out

    def values(self, x) -> np.ndarray:
        """``phi_k = j^k R_k(x)`` for ``k = 0..K``, shape ``(len(x), K + 1)``.

        As functions of ``s = j x`` these are polynomials with real coefficients.
        """
        return self.real_values(x) * (1j ** np.arange(self.degree + 1))

    def leading_coefficient(self) -> float:
        """The coefficient of ``s^K`` in ``phi_K(s)`` (equal to that of ``x^K`` in ``R_K``)."""
        return float(self.r0 / np.prod(self.e))

    def roots(self, coefficients) -> np.ndarray:
        """Roots ``s`` of ``sum_k c_k phi_k(s)`` from the comrade matrix (no monomials).

        Parameters
        ----------
        coefficients : array_like
            Real ``c_0..c_K`` with ``c_K != 0``.

        Returns
        -------
        numpy.ndarray
            The ``K`` complex roots in ``s = j x``.
        """
        c = np.asarray(coefficients, dtype=float)
        k = self.degree
        if c.size != k + 1 or c[-1] == 0.0:
            raise ParameterError("rfp", "comrade matrix needs K + 1 coefficients, c_K != 0")
        a = c * (1j ** np.arange(k + 1))  # coefficients of R_k(x)
        # x R_j = e_j R_{j+1} + v_j R_{j-1}: a tridiagonal Jacobi matrix, the last row
        # corrected with R_K = -sum_{j<K} a_j R_j / a_K at a root.
        jac = np.zeros((k, k), dtype=complex)
        idx = np.arange(k - 1)
        jac[idx, idx + 1] = self.e[:-1]
        jac[idx + 1, idx] = self.v[1:k]
        jac[k - 1, :] -= self.e[k - 1] * a[:k] / a[k]
        x = np.linalg.eigvals(jac)
        return 1j * x


def forsythe_basis(x, weight, degree: int) -> ForsytheBasis:
    """Orthonormal polynomials over the mirrored points ``+-x_i`` with weights ``q_i``.

    Parameters
    ----------
    x : array_like
        Normalised angular frequencies ``omega_i / omega_max`` (real, >= 0).
    weight : array_like
        Weights ``q_i > 0`` (``w_i^2`` for the numerator, ``w_i^2 |h_i|^2`` for the denominator).
    degree : int
        Highest degree ``K``.

    Returns
    -------
    ForsytheBasis
    """
    x = np.asarray(x, dtype=float)
    q = np.asarray(weight, dtype=float)
    v = np.zeros(degree)
    e = np.zeros(degree)
    r0 = 1.0 / np.sqrt(q.sum())
    prev = np.zeros_like(x)
    cur = np.full_like(x, r0)
    for k in range(degree):
        v[k] = np.sum(q * x * cur * prev) if k else 0.0
        nxt = x * cur - v[k] * prev
        e[k] = np.sqrt(np.sum(q * nxt * nxt))
        if not e[k] > 0.0 or not np.isfinite(e[k]):
            raise ParameterError(
                "rfp", f"orthogonal polynomial of degree {k + 1} vanishes: too few frequencies"
            )
        prev, cur = cur, nxt / e[k]
    return ForsytheBasis(v, e, float(r0))


@dataclass(frozen=True)
class RationalFraction:
    """A fitted rational fraction ``N(s) / D(s)`` (Eq. 5.13) in orthogonal polynomials.

    Parameters
    ----------
    numerator_basis, denominator_basis : ForsytheBasis
        The bases in the normalised variable ``x = omega / omega_scale``.
    numerator, denominator : numpy.ndarray
        Real coefficients in those bases (the denominator's last one is 1).
    omega_scale : float
        ``omega_max`` of the fit [rad/s].
    condition : float
        2-norm condition number of the last reduced normal matrix ``I - X'^T X'``.
    iterations : int
        Sanathanan-Koerner iterations done.
    """

    numerator_basis: ForsytheBasis
    denominator_basis: ForsytheBasis
    numerator: np.ndarray
    denominator: np.ndarray
    omega_scale: float
    condition: float
    iterations: int

    def __call__(self, frequency) -> np.ndarray:
        """The fitted FRF at ``frequency`` [Hz]."""
        x = 2.0 * np.pi * np.asarray(frequency, dtype=float) / self.omega_scale
        num = self.numerator_basis.values(x) @ self.numerator
        den = self.denominator_basis.values(x) @ self.denominator
        return num / den

    @property
    def poles(self) -> np.ndarray:
        """All ``n`` poles ``lambda`` [rad/s] (roots of the denominator)."""
        return self.omega_scale * self.denominator_basis.roots(self.denominator)

    def residues(self, poles=None) -> np.ndarray:
        """Residues ``r = N(lambda) / D'(lambda)`` [FRF unit x rad/s] at ``poles``.

        Parameters
        ----------
        poles : array_like, optional
            A subset of :attr:`poles` (default: all).
        """
        every = self.poles / self.omega_scale
        chosen = every if poles is None else np.asarray(poles) / self.omega_scale
        num = self.numerator_basis.values(-1j * chosen) @ self.numerator
        lead = self.denominator[-1] * self.denominator_basis.leading_coefficient()
        out = np.empty(chosen.size, dtype=complex)
        for i, lam in enumerate(chosen):
            others = every[np.argmin(np.abs(every - lam)) != np.arange(every.size)]
            out[i] = num[i] / (lead * np.prod(lam - others))
        return self.omega_scale * out


def _weights(where: str, h: np.ndarray, weighting) -> np.ndarray:
    if isinstance(weighting, str):
        if weighting == "relative":
            return 1.0 / np.abs(h)
        if weighting == "uniform":
            return np.ones(h.size)
        raise ParameterError(
            where, f"weighting must be 'relative', 'uniform' or an array, got {weighting!r}"
        )
    w = np.asarray(weighting, dtype=float)
    if w.shape != h.shape or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ParameterError(where, f"weights must be {h.size} finite numbers > 0")
    return w


def _check(frequency, frf, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(frf, dtype=complex)
    if f.ndim != 1 or h.shape != f.shape:
        raise ParameterError(
            "rfp", f"frequency and FRF must be 1-d of equal length, got {f.shape}, {h.shape}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ParameterError("rfp", "frequencies and FRF values must be finite")
    if np.any(f < 0) or np.any(np.diff(f) <= 0):
        raise ParameterError("rfp", "frequencies must be >= 0 and strictly increasing")
    if np.any(h == 0):
        raise ParameterError(
            "rfp", "the FRF is exactly zero somewhere (drop those bins, e.g. f = 0)"
        )
    if int(n_modes) != n_modes or n_modes < 1:
        raise ParameterError("rfp", f"number of modes must be an integer >= 1, got {n_modes!r}")
    if f.size < 4 * n_modes + 1:
        raise ParameterError(
            "rfp", f"{n_modes} modes need more than {4 * n_modes} frequencies, got {f.size}"
        )
    return f, h


def rfp_fit(
    frequency,
    frf,
    n_modes: int,
    *,
    numerator_degree: int | None = None,
    weighting="relative",
    iterations: int = 30,
    tol: float = 1e-9,
) -> RationalFraction:
    """Fit ``n_modes`` second-order modes by rational fraction polynomials (Eq. 5.13-5.20).

    Parameters
    ----------
    frequency : array_like
        Frequencies [Hz], increasing.
    frf : array_like
        Complex FRF at those frequencies (any unit; the velocity FRF of Eq. 5.8 in s/kg).
    n_modes : int
        Number of modes: denominator degree ``n = 2 n_modes``.
    numerator_degree : int, optional
        ``m`` of Eq. 5.13; default ``2 n_modes - 1`` (Eq. 5.8: numerator below denominator).
    weighting : {"relative", "uniform"} or array_like
        Error weights ``w_i``: ``1/|h_i|``, ones (the thesis' Eq. 5.18), or given.
    iterations : int
        Maximum Sanathanan-Koerner reweightings by ``1/|D_prev|``; ``0`` is the thesis' one-shot
        fit (Eq. 5.20, solved in the orthogonal basis).
    tol : float
        Stop when the relative change of the denominator values falls below ``tol``.

    Returns
    -------
    RationalFraction
        With :attr:`~RationalFraction.poles`, :meth:`~RationalFraction.residues` and the
        condition number of the reduced normal matrix.
    """
    f, h = _check(frequency, frf, n_modes)
    n = 2 * int(n_modes)
    m = n - 1 if numerator_degree is None else int(numerator_degree)
    if not 0 <= m < n:
        raise ParameterError("numerator_degree", f"must lie in [0, {n - 1}], got {m}")
    base = _weights("weighting", h, weighting)
    omega = 2.0 * np.pi * f
    scale = float(omega.max())
    x = omega / scale
    w = base.copy()
    den_prev = None
    done = 0
    for it in range(int(iterations) + 1):
        phi_b = forsythe_basis(x, w**2, m)
        theta_b = forsythe_basis(x, w**2 * np.abs(h) ** 2, n)
        phi = phi_b.values(x)
        theta = theta_b.values(x)
        xmat = np.real(phi.conj().T @ ((w**2 * h)[:, None] * theta))
        xp, xn = xmat[:, :n], xmat[:, n]
        reduced = np.eye(n) - xp.T @ xp
        try:
            dprime = np.linalg.solve(reduced, xp.T @ xn)
        except np.linalg.LinAlgError:
            raise ParameterError(
                "rfp", "singular normal equations: fewer modes or more data"
            ) from None
        d = np.concatenate([dprime, [1.0]])
        c = xp @ dprime + xn
        den = np.abs(theta @ d)
        den /= np.linalg.norm(den)  # D is defined up to a factor: compare shapes
        done = it
        if den_prev is not None and np.linalg.norm(den - den_prev) < tol:
            break
        if it == iterations:
            break
        den_prev = den
        w = base / den
    return RationalFraction(
        numerator_basis=phi_b,
        denominator_basis=theta_b,
        numerator=c,
        denominator=d,
        omega_scale=scale,
        condition=float(np.linalg.cond(reduced)),
        iterations=done,
    )


def rfp_normal_equations(
    frequency, frf, n_modes: int, *, numerator_degree: int | None = None, normalize: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """The printed normal equations (Eq. 5.16-5.20) in powers of ``j omega``, solved directly.

    With ``P`` (``m + 1`` columns: the printed ``(j omega)^n`` in ``P`` should read
    ``(j omega)^m``), ``T``, ``W`` of Eq. 5.17 and real unknowns ``A``, ``B``::

        [ Re(P^H P)   -Re(P^H T) ] [A]   [  Re(P^H W) ]
        [ -Re(T^H P)   Re(T^H T) ] [B] = [ -Re(T^H W) ]

    (Eq. 5.20 re-derived from ``J = |P A - T B - W|^2``: the printed right-hand side has
    ``+Re(T^H W)``, and Eq. 5.18-5.19 carry the same sign slip in their ``B``-``W`` terms;
    the real parts make the coefficients real, the printed ``Re(P^* T B)`` of Eq. 5.19 is
    ``Re(P^H T) B``).

    Parameters
    ----------
    frequency, frf, n_modes, numerator_degree
        As in :func:`rfp_fit`.
    normalize : bool
        Use ``omega / omega_max`` instead of ``omega`` [rad/s] (what the thesis does not say).

    Returns
    -------
    poles : numpy.ndarray
        Roots of ``s^n + sum b_k s^k`` [rad/s] (garbage when the system is too ill-conditioned).
    coefficients : numpy.ndarray
        ``[a_0..a_m, b_0..b_{n-1}]`` (in the normalised variable if ``normalize``).
    condition : float
        2-norm condition number of the matrix of Eq. 5.20.
    """
    f, h = _check(frequency, frf, n_modes)
    n = 2 * int(n_modes)
    m = n - 1 if numerator_degree is None else int(numerator_degree)
    omega = 2.0 * np.pi * f
    scale = float(omega.max()) if normalize else 1.0
    s = 1j * omega / scale
    p = s[:, None] ** np.arange(m + 1)
    t = h[:, None] * s[:, None] ** np.arange(n)
    wv = h * s**n
    top = np.hstack([np.real(p.conj().T @ p), -np.real(p.conj().T @ t)])
    bottom = np.hstack([-np.real(t.conj().T @ p), np.real(t.conj().T @ t)])
    matrix = np.vstack([top, bottom])
    rhs = np.concatenate([np.real(p.conj().T @ wv), -np.real(t.conj().T @ wv)])
    with np.errstate(all="ignore"):
        cond = float(np.linalg.cond(matrix))
        try:
            sol = np.linalg.solve(matrix, rhs)
        except np.linalg.LinAlgError:
            sol = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
        b = sol[m + 1 :]
        poles = (
            scale * np.roots(np.concatenate([[1.0], b[::-1]]))
            if np.all(np.isfinite(b))
            else np.full(n, np.nan + 0j)
        )
    return poles, sol, cond
