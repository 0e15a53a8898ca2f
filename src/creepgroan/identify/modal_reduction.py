"""Poles to the modes of Eq. 5.9, H2 norms and reduction (Eq. 5.10), the fitting pipeline.

The velocity FRF from friction force to pad-minus-suspension velocity is a sum of modes
(Eq. 5.9)::

    H(s) = sum_i alpha_i s / (s^2 + d_i s + k_i)        [s/kg],  s = j omega

With the pole ``lambda_i = -d_i/2 + j sqrt(k_i - d_i^2/4)`` a mode is
``r_i/(s - lambda_i) + conj(r_i)/(s - conj(lambda_i))`` with numerator
``2 Re(r_i) s - 2 Re(r_i conj(lambda_i))``, so ``d_i = -2 Re(lambda_i)``,
``k_i = |lambda_i|^2`` and ``alpha_i = 2 Re(r_i)``; the velocity form demands
``Re(r_i conj(lambda_i)) = 0``, which a fitted residue only approximately meets. The default
is therefore to re-estimate the ``alpha_i`` by linear least squares with the poles fixed
(:func:`fit_modal_gains`, the LSFD step), which imposes the form of Eq. 5.9 exactly.

H2 norm of one mode (Eq. 5.10's ranking criterion), in closed form: with
``|H_i(j omega)|^2 = alpha^2 omega^2 / ((k - omega^2)^2 + d^2 omega^2)`` and
``int_{-inf}^{inf} omega^2 / ((k - omega^2)^2 + d^2 omega^2) d omega = pi / d``
(residues, or the Gramian: the realisation ``x' = [[0, 1], [-k, -d]] x + [0, 1]^T u``,
``y = [0, alpha] x`` has controllability Gramian ``diag(1/(2 d k), 1/(2 d))``)::

    ||H_i||_2 = sqrt(1/(2 pi) int |H_i|^2 d omega) = |alpha_i| / sqrt(2 d_i)    [s^0.5/kg]

independent of ``k_i``. Modes with ``||H_i||_2 > eps`` are kept (Eq. 5.10).

:func:`fit_frf` runs the whole chain: band selection, poles by LSCF (default) or rational
fraction polynomials, optional exponential-window correction, gains by least squares, and the
result as a :class:`ModalFit` whose modes write themselves as ``[[modes]]`` tables
(:func:`modes_toml`) for a ``modal`` model file.

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from creepgroan.errors import ParameterError
from creepgroan.identify import lscf as _lscf
from creepgroan.identify.rfp import RationalFraction, rfp_fit
from creepgroan.models import Modal, Mode

__all__ = [
    "IdentifiedMode",
    "ModalFit",
    "fit_frf",
    "fit_modal_gains",
    "h2_norm",
    "modal_frf",
    "mode_from_pole_residue",
    "model_h2_norm",
    "modes_toml",
    "reduce_modes",
    "with_modes",
]


def h2_norm(alpha, damping) -> np.ndarray | float:
    """Closed-form H2 norm ``|alpha| / sqrt(2 d)`` of ``alpha s / (s^2 + d s + k)``.

    Parameters
    ----------
    alpha : float or array_like
        Modal gain ``alpha_i`` [1/kg].
    damping : float or array_like
        ``d_i`` [1/s], > 0.

    Returns
    -------
    float or numpy.ndarray
        ``||H_i||_2`` [s^0.5/kg] (``inf`` for an undamped mode).
    """
    a = np.abs(np.asarray(alpha, dtype=float))
    d = np.asarray(damping, dtype=float)
    with np.errstate(divide="ignore"):
        out = a / np.sqrt(2.0 * d)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode ``alpha s / (s^2 + d s + k)`` of Eq. 5.9.

    Unlike :class:`creepgroan.models.Mode`, ``alpha`` may come out negative from a fit; such a
    mode cannot go into a model file (:meth:`to_mode` refuses it).

    Parameters
    ----------
    alpha : float
        ``alpha_i`` [1/kg].
    damping : float
        ``d_i`` [1/s].
    stiffness : float
        ``k_i`` [1/s^2].
    """

    alpha: float
    damping: float
    stiffness: float

    @classmethod
    def from_pole(cls, pole: complex, alpha: float) -> IdentifiedMode:
        """The mode with pole ``lambda`` [rad/s]: ``d = -2 Re(lambda)``, ``k = |lambda|^2``."""
        pole = complex(pole)
        return cls(float(alpha), float(-2.0 * pole.real), float(abs(pole) ** 2))

    @property
    def pole(self) -> complex:
        """``lambda = -d/2 + j sqrt(k - d^2/4)`` [rad/s] (upper half-plane)."""
        disc = self.stiffness - 0.25 * self.damping**2
        return (
            complex(-0.5 * self.damping, math.sqrt(disc))
            if disc >= 0
            else complex(-0.5 * self.damping + math.sqrt(-disc), 0.0)
        )

    @property
    def natural_frequency_hz(self) -> float:
        """``sqrt(k) / (2 pi)`` [Hz]."""
        return math.sqrt(self.stiffness) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """``d / (2 sqrt(k))`` [-]."""
        return self.damping / (2.0 * math.sqrt(self.stiffness))

    @property
    def h2_norm(self) -> float:
        """``|alpha| / sqrt(2 d)`` [s^0.5/kg] (Eq. 5.10's criterion)."""
        return float(h2_norm(self.alpha, self.damping))

    def frf(self, frequency) -> np.ndarray:
        """``alpha s / (s^2 + d s + k)`` at ``s = 2 pi j f``, ``f`` [Hz]; in s/kg."""
        s = 2j * np.pi * np.asarray(frequency, dtype=float)
        return self.alpha * s / (s * s + self.damping * s + self.stiffness)

    def to_mode(self):
        """The :class:`creepgroan.models.Mode` of a model file (needs ``alpha > 0``)."""

        if not self.alpha > 0:
            raise ParameterError(
                "modes.alpha",
                f"the mode at {self.natural_frequency_hz:.1f} Hz has alpha = {self.alpha:.4g} "
                "<= 0; a modal model needs alpha > 0",
            )
        return Mode(alpha=self.alpha, damping=self.damping, stiffness=self.stiffness)


def mode_from_pole_residue(pole: complex, residue: complex) -> IdentifiedMode:
    """The mode of a pole pair and its residue: ``alpha = 2 Re(r)`` (Eq. 5.9).

    Parameters
    ----------
    pole : complex
        ``lambda`` [rad/s] in the upper half-plane.
    residue : complex
        ``r`` at ``lambda`` [s/kg x rad/s].

    Returns
    -------
    IdentifiedMode
        The numerator's constant ``-2 Re(r conj(lambda))``, which Eq. 5.9 has not, is dropped.
    """
    return IdentifiedMode.from_pole(pole, 2.0 * complex(residue).real)


def modal_frf(modes: Sequence, frequency) -> np.ndarray:
    """``sum_i alpha_i s / (s^2 + d_i s + k_i)`` at ``frequency`` [Hz] (Eq. 5.9) [s/kg].

    Parameters
    ----------
    modes : sequence
        Objects with ``alpha``, ``damping``, ``stiffness`` (:class:`IdentifiedMode` or
        :class:`creepgroan.models.Mode`).
    frequency : array_like
        [Hz].
    """
    s = 2j * np.pi * np.asarray(frequency, dtype=float)
    out = np.zeros(s.shape, dtype=complex)
    for m in modes:
        out += m.alpha * s / (s * s + m.damping * s + m.stiffness)
    return out


def model_h2_norm(modes: Sequence) -> float:
    """H2 norm of the sum of modes, from the Lyapunov equation of a state-space realisation.

    (Modes are not orthogonal in H2, so this differs from the root sum of squares of the
    single-mode norms.)

    Parameters
    ----------
    modes : sequence
        With ``alpha``, ``damping`` > 0, ``stiffness``.

    Returns
    -------
    float
        ``||sum H_i||_2`` [s^0.5/kg].
    """
    n = len(modes)
    if n == 0:
        return 0.0
    a = np.zeros((2 * n, 2 * n))
    b = np.zeros((2 * n, 1))
    c = np.zeros((1, 2 * n))
    for i, m in enumerate(modes):
        a[2 * i, 2 * i + 1] = 1.0
        a[2 * i + 1, 2 * i] = -m.stiffness
        a[2 * i + 1, 2 * i + 1] = -m.damping
        b[2 * i + 1, 0] = 1.0
        c[0, 2 * i + 1] = m.alpha
    gram = scipy.linalg.solve_continuous_lyapunov(a, -b @ b.T)
    return float(math.sqrt(max((c @ gram @ c.T).item(), 0.0)))


def reduce_modes(modes: Sequence, eps: float) -> tuple[tuple, tuple]:
    """Keep the modes with ``||H_i||_2 > eps`` (Eq. 5.10).

    Parameters
    ----------
    modes : sequence of IdentifiedMode
    eps : float
        Threshold [s^0.5/kg], >= 0.

    Returns
    -------
    kept, dropped : tuple of IdentifiedMode
        Both in the order given.
    """
    eps = float(eps)
    if not (math.isfinite(eps) and eps >= 0):
        raise ParameterError("reduce", f"threshold must be a finite number >= 0, got {eps!r}")
    kept = tuple(m for m in modes if m.h2_norm > eps)
    dropped = tuple(m for m in modes if not m.h2_norm > eps)
    return kept, dropped


def fit_modal_gains(
    frequency,
    frf,
    poles,
    *,
    weighting="relative",
    residuals: bool = False,
    shift: float = 0.0,
) -> tuple[np.ndarray, tuple[float, float]]:
    """Least-squares ``alpha_i`` of Eq. 5.9 for fixed poles (LSFD), real by construction.

    Minimises ``sum_k w_k^2 |sum_i alpha_i g_i(s_k) + R(s_k) - h_k|^2`` with
    ``g_i(s) = s / (s^2 + d_i s + k_i)`` evaluated at ``s + shift`` (the FRF of an
    exponentially windowed record with time constant ``tau`` is ``H(s + 1/tau)``).

    Parameters
    ----------
    frequency : array_like
        [Hz].
    frf : array_like
        Complex velocity FRF [s/kg].
    poles : array_like
        Upper half-plane poles [rad/s] of the true (unwindowed) system.
    weighting : {"relative", "uniform"} or array_like
        ``w_k``: ``1/|h_k|`` (default), ones, or given.
    residuals : bool
        Also fit the residual terms of out-of-band modes, ``R(s) = r_low / s + r_high s``
        (modes below the band act like masses, those above like springs).
    shift : float
        ``1/tau`` [1/s] of an exponential window (0: none).

    Returns
    -------
    alphas : numpy.ndarray
        [1/kg], one per pole.
    residual_terms : (float, float)
        ``(r_low [1/(kg s)], r_high [s^2/kg])``, zeros unless ``residuals``.
    """
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(frf, dtype=complex)
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if isinstance(weighting, str):
        if weighting == "relative":
            w = 1.0 / np.abs(h)
        elif weighting == "uniform":
            w = np.ones(f.size)
        else:
            raise ParameterError(
                "weighting", f"expected 'relative', 'uniform' or an array, got {weighting!r}"
            )
    else:
        w = np.asarray(weighting, dtype=float)
    s = 2j * np.pi * f + shift
    d = -2.0 * p.real
    k = np.abs(p) ** 2
    cols = [s / (s * s + di * s + ki) for di, ki in zip(d, k, strict=True)]
    if residuals:
        cols += [1.0 / s, s]
    g = np.column_stack(cols) * w[:, None]
    # Scale columns for a well-conditioned real least-squares problem.
    norms = np.linalg.norm(g, axis=0)
    norms[norms == 0] = 1.0
    a = np.vstack([g.real, g.imag]) / norms
    rhs = np.concatenate([(w * h).real, (w * h).imag])
    sol = np.linalg.lstsq(a, rhs, rcond=None)[0] / norms
    alphas = sol[: p.size]
    res = (float(sol[p.size]), float(sol[p.size + 1])) if residuals else (0.0, 0.0)
    return alphas, res


@dataclass(frozen=True)
class ModalFit:
    """The result of :func:`fit_frf`.

    Parameters
    ----------
    frequency : numpy.ndarray
        Frequencies of the fitted band [Hz].
    frf : numpy.ndarray
        The velocity FRF fitted [s/kg].
    modes : tuple of IdentifiedMode
        All identified modes, by natural frequency.
    method : str
        ``"lscf"`` or ``"rfp"``.
    band : (float, float)
        ``(f_min, f_max)`` [Hz].
    chart : StabilizationChart or None
        The stabilization chart (LSCF always, RFP with ``n_modes="auto"``).
    rational : RationalFraction or None
        The RFP fit (RFP with a given number of modes).
    residual_terms : (float, float)
        ``(r_low, r_high)`` of :func:`fit_modal_gains` (zeros unless asked for).
    window_shift : float
        ``1/tau`` [1/s] removed from the poles (exponential window), 0 if none.
    """

    frequency: np.ndarray
    frf: np.ndarray
    modes: tuple[IdentifiedMode, ...]
    method: str
    band: tuple[float, float]
    chart: _lscf.StabilizationChart | None = None
    rational: RationalFraction | None = None
    residual_terms: tuple[float, float] = (0.0, 0.0)
    window_shift: float = 0.0

    def model_frf(self, frequency=None, modes: Sequence | None = None) -> np.ndarray:
        """The FRF of ``modes`` (default: all) [s/kg], as measured (window included)."""
        f = self.frequency if frequency is None else np.asarray(frequency, dtype=float)
        ms = self.modes if modes is None else modes
        s = 2j * np.pi * f + self.window_shift
        out = np.zeros(f.shape, dtype=complex)
        for m in ms:
            out += m.alpha * s / (s * s + m.damping * s + m.stiffness)
        if modes is None:
            lo, hi = self.residual_terms
            out += lo / s + hi * s
        return out

    def relative_error(self, modes: Sequence | None = None) -> float:
        """RMS of ``|H_model - H| / |H|`` over the band [-]."""
        err = np.abs(self.model_frf(modes=modes) - self.frf) / np.abs(self.frf)
        return float(np.sqrt(np.mean(err**2)))

    def reduce(self, eps: float) -> tuple[tuple, tuple]:
        """:func:`reduce_modes` of :attr:`modes`."""
        return reduce_modes(self.modes, eps)


def _band(frequency, frf, band) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(frf, dtype=complex)
    if f.ndim != 1 or h.shape != f.shape:
        raise ParameterError(
            "frf", f"frequency and FRF must be 1-d of equal length, got {f.shape}, {h.shape}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ParameterError("frf", "frequencies and FRF values must be finite (no NaN)")
    if np.any(np.diff(f) <= 0):
        raise ParameterError("frf", "frequencies must be strictly increasing")
    lo, hi = (max(float(f.min()), 0.0), float(f.max())) if band is None else map(float, band)
    if not hi > lo:
        raise ParameterError("band", f"needs F2 > F1, got {lo}:{hi}")
    sel = (f >= lo) & (f <= hi) & (f > 0) & (h != 0)
    if np.count_nonzero(sel) < 8:
        raise ParameterError(
            "band", f"{np.count_nonzero(sel)} frequencies in {lo:g}:{hi:g} Hz; need >= 8"
        )
    return f[sel], h[sel], (float(f[sel][0]), float(f[sel][-1]))


def fit_frf(
    frequency,
    frf,
    *,
    method: str = "lscf",
    n_modes: int | str = "auto",
    band: tuple[float, float] | None = None,
    weighting="relative",
    max_order: int | None = None,
    residuals: bool = False,
    exponential_tau: float | None = None,
    min_fraction: float = 0.3,
) -> ModalFit:
    """Identify the modes of Eq. 5.9 from a velocity FRF.

    Parameters
    ----------
    frequency : array_like
        [Hz], increasing (f = 0 is dropped).
    frf : array_like
        Complex velocity FRF [s/kg] (pad minus suspension per force, Eq. 5.22; convert
        accelerance first with :func:`creepgroan.identify.frf.to_velocity`).
    method : {"lscf", "rfp"}
        Poles by LSCF with a stabilization chart, or by rational fraction polynomials with
        Forsythe orthogonal polynomials (the thesis' method, 5.3).
    n_modes : int or "auto"
        Number of modes. ``"auto"``: every mode the stabilization chart supports (RFP: a
        chart over ``1..max_order/2`` modes). An integer: LSCF takes the best-supported modes
        of its chart; RFP fits exactly that many modes (denominator degree ``2 n_modes``, as
        the thesis' "12 modes") and keeps the physical ones.
    band : (float, float), optional
        ``(f_min, f_max)`` [Hz] to fit; default: all.
    weighting : {"relative", "uniform"}
        Error weights of the RFP and of the gains (LSCF always weights uniformly).
    max_order : int, optional
        Highest model order of the chart (default: 64 for LSCF, 32 for RFP ``auto``,
        capped by the number of frequencies).
    residuals : bool
        Fit residual terms for modes outside the band (not written as modes).
    exponential_tau : float, optional
        Time constant [s] of an exponential window applied to the records (the FRF is then
        ``H(s + 1/tau)``): the poles are corrected by ``+1/tau``.
    min_fraction : float
        Minimum support of an automatically selected mode (see
        :func:`creepgroan.identify.lscf.select_poles`).

    Returns
    -------
    ModalFit
    """
    f, h, used = _band(frequency, frf, band)
    shift = 0.0
    if exponential_tau is not None and exponential_tau > 0:
        shift = 1.0 / float(exponential_tau)
    auto = isinstance(n_modes, str)
    if auto and n_modes != "auto":
        raise ParameterError("modes", f"expected 'auto' or an integer >= 1, got {n_modes!r}")
    if not auto and (int(n_modes) != n_modes or n_modes < 1):
        raise ParameterError("modes", f"expected 'auto' or an integer >= 1, got {n_modes!r}")
    chart = None
    rational = None
    if method == "lscf":
        top = min(64 if max_order is None else int(max_order), (f.size - 1) // 2)
        poles_by_order = _lscf.lscf_poles(f, h, range(2, top + 1), weighting="uniform")
        chart = _lscf.stabilization_chart(poles_by_order, used)
        clusters = _lscf.select_poles(
            chart, None if auto else int(n_modes), min_fraction=min_fraction
        )
        poles = np.array([c.pole for c in clusters], dtype=complex)
    elif method == "rfp":
        if auto:
            top = min(32 if max_order is None else int(max_order), (f.size - 1) // 2)
            poles_by_order = _lscf.sweep(
                lambda n: rfp_fit(f, h, n // 2, weighting=weighting).poles, range(2, top + 1, 2)
            )
            chart = _lscf.stabilization_chart(poles_by_order, used)
            clusters = _lscf.select_poles(chart, None, min_fraction=min_fraction)
            poles = np.array([c.pole for c in clusters], dtype=complex)
        else:
            rational = rfp_fit(f, h, int(n_modes), weighting=weighting)
            p = rational.poles
            fn = np.abs(p) / (2 * np.pi)
            phys = (p.imag > 0) & (p.real < 0) & (fn >= used[0]) & (fn <= used[1])
            phys &= -p.real / np.abs(p) <= 0.3
            poles = p[phys]
    else:
        raise ParameterError("method", f"expected 'lscf' or 'rfp', got {method!r}")
    # The windowed FRF is H(s + 1/tau): its poles sit 1/tau to the left of the true ones.
    poles = poles + shift
    alphas, res = (
        fit_modal_gains(f, h, poles, weighting=weighting, residuals=residuals, shift=shift)
        if poles.size
        else (np.zeros(0), (0.0, 0.0))
    )
    modes = [IdentifiedMode.from_pole(p, a) for p, a in zip(poles, alphas, strict=True)]
    modes.sort(key=lambda m: m.stiffness)
    return ModalFit(
        frequency=f,
        frf=h,
        modes=tuple(modes),
        method=method,
        band=used,
        chart=chart,
        rational=rational,
        residual_terms=res,
        window_shift=shift,
    )


def _num(x: float) -> str:
    return repr(float(x))


def modes_toml(modes: Sequence, header: Sequence[str] = ()) -> str:
    """``[[modes]]`` tables (Eq. 5.9) to paste into, or append to, a ``modal`` model file.

    Parameters
    ----------
    modes : sequence
        :class:`IdentifiedMode` (``alpha > 0``) or :class:`creepgroan.models.Mode`.
    header : sequence of str
        Comment lines written first (without ``#``).

    Returns
    -------
    str
        TOML text: comments and one ``[[modes]]`` table per mode (alpha [1/kg], damping
        [1/s], stiffness [1/s^2]), each with its natural frequency, damping ratio and H2
        norm as a comment.
    """
    lines = [f"# {h}".rstrip() for h in header]
    for i, m in enumerate(modes):
        mode = m.to_mode() if isinstance(m, IdentifiedMode) else m
        ident = IdentifiedMode(mode.alpha, mode.damping, mode.stiffness)
        lines += [
            "",
            f"# mode {i + 1}: {ident.natural_frequency_hz:.2f} Hz, damping ratio "
            f"{ident.damping_ratio:.4f}, H2 norm {ident.h2_norm:.4g} s^0.5/kg",
            "[[modes]]",
            f"alpha = {_num(mode.alpha)}  # [1/kg]",
            f"damping = {_num(mode.damping)}  # [1/s]",
            f"stiffness = {_num(mode.stiffness)}  # [1/s^2]",
        ]
    return "\n".join(lines).lstrip("\n") + "\n"


def with_modes(model, modes: Sequence):
    """The brake ``model`` with its pad structure replaced by ``modes`` (a ``modal`` model).

    Parameters
    ----------
    model : BrakeModel
        Any model with a shaft (its shaft, friction law, operating point and pressure area
        are kept).
    modes : sequence
        :class:`IdentifiedMode` (``alpha > 0``) or :class:`creepgroan.models.Mode`.

    Returns
    -------
    BrakeModel
    """

    shaft = getattr(model.structure, "shaft", None)
    if shaft is None:
        raise ParameterError("model", "the model has no shaft to attach the modes to")
    ms = tuple(m.to_mode() if isinstance(m, IdentifiedMode) else m for m in modes)
    return dataclasses.replace(model, structure=Modal(shaft=shaft, modes=ms))
