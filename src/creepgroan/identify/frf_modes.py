"""From a measured FRF file to the ``[[modes]]`` of a modal model (thesis 5.2-5.3).

:func:`identify_modes` is the whole pipeline of ``creepgroan fit-frf``: read the FRF (UFF 58
or CSV), subtract a suspension FRF (Eq. 5.22), turn it into a velocity FRF, fit the modes
``alpha_i s/(s^2 + d_i s + k_i)`` of Eq. 5.9 (:func:`~creepgroan.identify.modal_reduction.fit_frf`),
keep those whose H2 norm ``alpha_i/sqrt(2 d_i)`` exceeds a threshold (Eq. 5.10) and the
passive ones (``alpha > 0``) a modal model can take. The result, :class:`ModeIdentification`,
offers the ``[[modes]]`` tables (:meth:`~ModeIdentification.to_toml`) and the result protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.identify.frf import RESPONSES, relative_frf, to_velocity
from creepgroan.identify.modal_reduction import (
    IdentifiedMode,
    ModalFit,
    fit_frf,
    modes_toml,
    reduce_modes,
)
from creepgroan.io.frf_files import read_frf

__all__ = ["ModeIdentification", "identify_modes"]


@dataclass(frozen=True)
class ModeIdentification:
    """The modes identified from an FRF file, and the reduced, passive set kept.

    Attributes
    ----------
    fit : ModalFit
        Every mode fitted.
    kept : tuple of IdentifiedMode
        The modes above the H2 threshold with ``alpha > 0`` (what the model file takes).
    left_out : tuple of IdentifiedMode
        Modes above the threshold with ``alpha <= 0`` (not passive; not written).
    threshold : float or None
        The H2-norm threshold applied [s^0.5/kg] (None: no reduction).
    source : str
        What was fitted (file, index, subtracted suspension).
    coherence : (numpy.ndarray, numpy.ndarray) or None
        The measurement's frequencies [Hz] and ordinary coherence [-], where the file has it.
    """

    fit: ModalFit
    kept: tuple[IdentifiedMode, ...]
    left_out: tuple[IdentifiedMode, ...]
    threshold: float | None
    source: str
    coherence: tuple | None = None

    @property
    def error_all(self) -> float:
        """RMS relative error of the fit with every mode [-]."""
        return self.fit.relative_error()

    @property
    def error_kept(self) -> float:
        """RMS relative error with the kept modes only [-]."""
        return self.fit.relative_error(self.kept)

    def to_toml(self) -> str:
        """The kept modes as ``[[modes]]`` tables with a header saying how they were found."""
        fit = self.fit
        header = [
            f"[[modes]] identified by creepgroan fit-frf from {self.source}",
            f"method {fit.method}, band {fit.band[0]:g}-{fit.band[1]:g} Hz, "
            f"{len(fit.modes)} modes fitted (RMS relative error {100 * self.error_all:.2f} %)",
        ]
        if self.threshold is not None:
            header.append(
                f"reduced by H2 norm > {self.threshold:.4g} s^0.5/kg (Eq. 5.10): "
                f"{len(self.kept)} modes (RMS relative error {100 * self.error_kept:.2f} %)"
            )
        header.append("velocity FRF: sum alpha_i s / (s^2 + d_i s + k_i) [s/kg] (Eq. 5.9)")
        return modes_toml(self.kept, header)

    def summary(self) -> str:
        """The fit's line and a table of every mode (kept or not)."""
        fit = self.fit
        kept_ids = {id(m) for m in self.kept}
        line = (
            f"fit-frf: {fit.method}, band {fit.band[0]:g}-{fit.band[1]:g} Hz, "
            f"{len(fit.modes)} modes, RMS relative error {100 * self.error_all:.2f} %"
        )
        if self.threshold is not None:
            line += (
                f"; H2 > {self.threshold:.3g}: {len(self.kept)} modes, "
                f"error {100 * self.error_kept:.2f} %"
            )
        rows = [
            line,
            f"{'mode':>4} {'f [Hz]':>9} {'zeta':>7} {'alpha [1/kg]':>13} {'d [1/s]':>10} "
            f"{'k [1/s^2]':>11} {'H2 [s^.5/kg]':>12}  kept",
        ]
        for i, m in enumerate(fit.modes):
            h2 = m.h2_norm
            rows.append(
                f"{i + 1:>4} {m.natural_frequency_hz:>9.2f} {m.damping_ratio:>7.4f} "
                f"{m.alpha:>13.5g} {m.damping:>10.5g} {m.stiffness:>11.5g} "
                f"{h2 if math.isfinite(h2) else float('inf'):>12.4g}  "
                f"{'yes' if id(m) in kept_ids else 'no'}"
            )
        return "\n".join(rows)

    def warnings(self) -> list[str]:
        """One line per mode left out for ``alpha <= 0``."""
        return [
            f"the mode at {m.natural_frequency_hz:.2f} Hz has alpha = {m.alpha:.4g} <= 0 and "
            "is left out (a modal model needs alpha > 0)"
            for m in self.left_out
        ]

    def to_dataset(self) -> xr.Dataset:
        """Every mode on dim ``mode``: frequency, damping ratio, alpha, d, k, H2 norm, kept."""
        modes = self.fit.modes
        kept_ids = {id(m) for m in self.kept}

        def var(values, units, long_name):
            return (
                "mode",
                np.asarray(values, dtype=float),
                {"units": units, "long_name": long_name},
            )

        return xr.Dataset(
            {
                "natural_frequency": var(
                    [m.natural_frequency_hz for m in modes], "Hz", "natural frequency"
                ),
                "damping_ratio": var([m.damping_ratio for m in modes], "1", "damping ratio"),
                "alpha": var([m.alpha for m in modes], "1/kg", "modal participation alpha_i"),
                "damping": var([m.damping for m in modes], "1/s", "modal damping d_i"),
                "stiffness": var([m.stiffness for m in modes], "1/s^2", "modal stiffness k_i"),
                "h2_norm": var([m.h2_norm for m in modes], "s^0.5/kg", "H2 norm (Eq. 5.10)"),
                "kept": ("mode", np.array([id(m) in kept_ids for m in modes]), {"units": "1"}),
            },
            coords={"mode": ("mode", np.arange(1, len(modes) + 1), {"units": "1"})},
            attrs={
                "creepgroan_kind": "frf_modes",
                "source": self.source,
                "method": self.fit.method,
                "band": np.asarray(self.fit.band, dtype=float),
                "band_units": "Hz",
                "h2_threshold": float("nan") if self.threshold is None else self.threshold,
                "h2_threshold_units": "s^0.5/kg",
                "relative_error": self.error_all,
                "relative_error_kept": self.error_kept,
                "modes_toml": self.to_toml(),
            },
        )

    def plot(self):
        """The measured and fitted FRF (thesis Fig. 5.5): a matplotlib Figure."""
        from creepgroan.plot.frf import plot_frf_fit

        reduced = self.kept if self.threshold is not None else None
        return plot_frf_fit(self.fit, reduced, coherence=self.coherence)

    def chart(self):
        """The stabilization chart: a matplotlib Figure."""
        from creepgroan.plot.frf import plot_stabilization_chart

        if self.fit.chart is None:
            raise ParameterError(
                "chart", "this fit has no stabilization chart (RFP with a fixed number of modes)"
            )
        fit = self.fit
        return plot_stabilization_chart(
            fit.chart, frequency=fit.frequency, frf=fit.frf, selected=fit.modes
        )


def _threshold(reduce, modes) -> float | None:
    if reduce is None:
        return None
    if isinstance(reduce, str) and reduce.strip().endswith("%"):
        try:
            pct = float(reduce.strip()[:-1])
        except ValueError:
            raise ParameterError("reduce", f"expected EPS or P%, got {reduce!r}") from None
        if not (math.isfinite(pct) and 0 <= pct < 100):
            raise ParameterError("reduce", f"a percentage below 100 %, got {reduce!r}")
        return pct / 100.0 * max(m.h2_norm for m in modes)
    try:
        eps = float(reduce)
    except ValueError:
        raise ParameterError("reduce", f"expected EPS or P%, got {reduce!r}") from None
    if not (math.isfinite(eps) and eps >= 0):
        raise ParameterError("reduce", f"must be >= 0, got {reduce!r}")
    return eps


def _check(method, weighting, n_modes, response, max_order, minus) -> None:
    if method not in ("lscf", "rfp"):
        raise ParameterError("method", f"expected lscf or rfp, got {method!r}")
    if weighting not in ("relative", "uniform"):
        raise ParameterError("weighting", f"expected relative or uniform, got {weighting!r}")
    if n_modes != "auto" and not (
        isinstance(n_modes, int | np.integer) and not isinstance(n_modes, bool) and n_modes >= 1
    ):
        raise ParameterError("n_modes", f"expected auto or an integer >= 1, got {n_modes!r}")
    if response is not None and response not in RESPONSES:
        raise ParameterError(
            "response", f"expected one of {', '.join(RESPONSES)}, got {response!r}"
        )
    if max_order is not None and not max_order >= 2:
        raise ParameterError("max_order", "must be >= 2")
    if isinstance(minus, int) and minus < 0:
        raise ParameterError("minus", f"expected an index >= 0 or a file, got {minus!r}")


def identify_modes(
    path: str | Path,
    *,
    index: int | None = None,
    minus: int | str | Path | None = None,
    response: str | None = None,
    method: str = "lscf",
    n_modes: int | str = "auto",
    band: tuple[float, float] | None = None,
    reduce: float | str | None = None,
    weighting: str = "relative",
    max_order: int | None = None,
    residuals: bool = False,
    exponential_tau: float | None = None,
) -> ModeIdentification:
    """Identify the pad's modes from an FRF file.

    Parameters
    ----------
    path : str or Path
        A UFF 58 (``.uff``, ``.unv``) or CSV (``frequency [Hz],real,imag``) FRF file
        (:func:`creepgroan.io.frf_files.read_frf`).
    index : int, optional
        Which FRF of a universal file (0-based).
    minus : int, str or Path, optional
        A suspension FRF to subtract (Eq. 5.22): its index in ``path``, or another file.
    response : str, optional
        ``displacement``, ``velocity`` or ``acceleration``, when the file does not say.
    method : {"lscf", "rfp"}
        Least-squares complex frequency domain with a stabilization chart, or the thesis'
        rational fraction polynomials.
    n_modes : int or "auto"
    band : (float, float), optional
        The frequency band fitted [Hz] (default: all).
    reduce : float or str, optional
        Keep the modes with H2 norm above this [s^0.5/kg], or above ``"P%"`` of the largest.
    weighting : {"relative", "uniform"}
        Error weights: ``1/|H|`` (noise proportional to the FRF) or uniform.
    max_order : int, optional
        Highest model order of the stabilization chart (>= 2).
    residuals : bool
        Fit residual terms for modes outside the band.
    exponential_tau : float, optional
        Time constant [s] of an exponential window in the measurement (corrected); default
        the file's ``exponential_tau`` attribute where it has one.

    Returns
    -------
    ModeIdentification

    Raises
    ------
    ParameterError
        Bad options, an unreadable file, no physical mode, none above the threshold, none
        passive.
    """
    _check(method, weighting, n_modes, response, max_order, minus)
    ds = read_frf(path, index=index, response=response)
    source = f"{path}" + (f" [{index}]" if index is not None else "")
    if minus is not None:
        if isinstance(minus, int):
            suspension = read_frf(path, index=minus, response=response)
            source += f" minus [{minus}]"
        else:
            suspension = read_frf(minus, response=response)
            source += f" minus {minus}"
        ds = relative_frf(ds, suspension)
    velocity = to_velocity(ds)
    if exponential_tau is None and float(ds.attrs.get("exponential_tau", 0.0)) > 0:
        exponential_tau = float(ds.attrs["exponential_tau"])
    fit = fit_frf(
        velocity.frequency.values,
        velocity.frf.values,
        method=method,
        n_modes=n_modes,
        band=band,
        weighting=weighting,
        max_order=max_order,
        residuals=residuals,
        exponential_tau=exponential_tau,
    )
    if not fit.modes:
        raise ParameterError(
            str(path), "no physical mode found; widen --band, raise --max-order or give --modes N"
        )
    eps = _threshold(reduce, fit.modes)
    above = fit.modes
    if eps is not None:
        above, _ = reduce_modes(fit.modes, eps)
        if not above:
            raise ParameterError("reduce", f"no mode has an H2 norm above {eps:.4g}")
    kept = tuple(m for m in above if m.alpha > 0)
    if not kept:
        raise ParameterError(str(path), "no mode with alpha > 0 to write")
    coherence = None
    if "coherence" in velocity:
        coherence = (velocity.frequency.values, velocity.coherence.values)
    left_out = tuple(m for m in above if not m.alpha > 0)
    return ModeIdentification(fit, kept, left_out, eps, source, coherence)
