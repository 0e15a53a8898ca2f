"""Pictures of an FRF fit: thesis Fig. 5.5 (measured FRF with full and reduced models) and the
stabilization chart of the LSCF / RFP pole sweep.

Measured data blue, the full fit red (as in Fig. 5.5), the H2-reduced model black dashed.
Every function returns a :class:`matplotlib.figure.Figure` built without pyplot.
The numerical core never imports this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from creepgroan.errors import ParameterError
from creepgroan.identify.lscf import FREQUENCY_STABLE, NEW, STABLE, StabilizationChart
from creepgroan.identify.modal_reduction import ModalFit

__all__ = [
    "FIT_COLOR",
    "MEASURED_COLOR",
    "REDUCED_COLOR",
    "plot_frf_fit",
    "plot_stabilization_chart",
    "save_frf_fit_plot",
    "save_stabilization_chart",
]

MEASURED_COLOR = "#1f5fbf"  # thesis Fig. 5.5: measured FRF blue
FIT_COLOR = "#d62728"  # estimated FRF red
REDUCED_COLOR = "#111111"
_STATUS_STYLE = {
    NEW: dict(marker=".", color="0.65", s=10, label="new pole"),
    FREQUENCY_STABLE: dict(marker="x", color="#1f77b4", s=14, label="stable frequency"),
    STABLE: dict(marker="+", color="#d62728", s=26, label="stable frequency and damping"),
}


def plot_frf_fit(
    fit: ModalFit,
    reduced: Sequence | None = None,
    *,
    title: str | None = None,
    log_frequency: bool = False,
    coherence=None,
) -> Figure:
    """Magnitude and phase of the measured FRF with the full and the reduced modal models,
    the relative residual of each, and the coherence of the measurement when known.

    The measured FRF is drawn last, as thin dots, so the fit never hides it; the residual
    panel shows ``|H_measured - H_model| / |H_model|`` in per cent.

    Parameters
    ----------
    fit : ModalFit
        From :func:`creepgroan.identify.modal_reduction.fit_frf`.
    reduced : sequence of IdentifiedMode, optional
        The modes kept by the H2 reduction (Eq. 5.10), drawn dashed.
    title : str, optional
    log_frequency : bool
        Logarithmic frequency axis.
    coherence : (array_like, array_like), optional
        The measurement's frequencies [Hz] and ordinary coherence [-]: a panel of its own.

    Returns
    -------
    matplotlib.figure.Figure
    """
    f = fit.frequency
    has_coherence = coherence is not None
    if has_coherence:  # the measurement's frequencies may be wider than the fitted band
        coherence = np.interp(f, *(np.asarray(c, dtype=float) for c in coherence))
    heights = (2.0, 1.0, 1.0, 0.8) if has_coherence else (2.0, 1.0, 1.0)
    fig = Figure(figsize=(8.0, 2.2 * sum(heights) + 0.6), layout="constrained")
    axes = fig.subplots(len(heights), 1, sharex=True, height_ratios=heights)
    mag, ph, res = axes[:3]
    models = [(f"fit, {len(fit.modes)} modes", fit.model_frf(), FIT_COLOR, "-", 1.4)]
    if reduced is not None:
        models.append(
            (
                f"reduced, {len(reduced)} modes",
                fit.model_frf(modes=reduced),
                REDUCED_COLOR,
                "--",
                1.4,
            )
        )
    for label, h, color, ls, lw in models:
        mag.plot(f, np.abs(h), color=color, ls=ls, lw=lw, label=label, zorder=2)
        ph.plot(f, np.degrees(np.angle(h)), color=color, ls=ls, lw=lw, zorder=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = 100.0 * np.abs(fit.frf - h) / np.abs(h)
        res.plot(f, rel, color=color, ls=ls, lw=0.8, label=label)
    dots = {"ls": "", "marker": ".", "ms": 2.0, "color": MEASURED_COLOR, "zorder": 3}
    mag.plot(f, np.abs(fit.frf), label="measured", **dots)
    ph.plot(f, np.degrees(np.angle(fit.frf)), **dots)
    for m in reduced if reduced is not None else fit.modes:
        for ax in axes:
            ax.axvline(m.natural_frequency_hz, color="0.6", lw=0.6, ls=":")
    mag.set_yscale("log")
    if log_frequency:
        mag.set_xscale("log")
    mag.set_ylabel(r"$|H_{x1-xL,F}|$ [s/kg]")
    ph.set_ylabel("phase [deg]")
    ph.set_ylim(-180, 180)
    ph.set_yticks([-180, -90, 0, 90, 180])
    res.set_ylabel("residual [%]")
    res.set_yscale("log")
    if has_coherence:
        axes[3].plot(f, coherence, color="0.3", lw=0.8)
        axes[3].set_ylim(0.0, 1.05)
        axes[3].set_ylabel(r"coherence $\gamma^2$")
    for ax in axes:
        ax.label_outer()
    axes[-1].set_xlabel("frequency [Hz]")
    fig.align_ylabels(axes)
    mag.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    err = fit.relative_error()
    mag.set_title(title or f"FRF fit ({fit.method.upper()}): RMS relative error {100 * err:.1f} %")
    return fig


def plot_stabilization_chart(
    chart: StabilizationChart,
    *,
    frequency=None,
    frf=None,
    selected: Sequence | None = None,
    title: str | None = None,
) -> Figure:
    """Poles per model order (new, frequency-stable, stable) over the FRF magnitude.

    Parameters
    ----------
    chart : StabilizationChart
    frequency, frf : array_like, optional
        The FRF [Hz], [s/kg] drawn on a second axis.
    selected : sequence, optional
        Selected modes (objects with ``natural_frequency_hz``) marked by vertical lines.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    fn = chart.natural_frequency_hz
    handles = []
    for status, style in _STATUS_STYLE.items():
        sel = chart.status == status
        kw = {k: v for k, v in style.items() if k != "label"}
        ax.scatter(fn[sel], chart.orders[sel], **kw)
        handles.append(
            Line2D(
                [], [], ls="", marker=style["marker"], color=style["color"], label=style["label"]
            )
        )
    if selected:
        for m in selected:
            ax.axvline(m.natural_frequency_hz, color="#2ca02c", lw=0.9, alpha=0.8)
        handles.append(Line2D([], [], color="#2ca02c", label=f"selected ({len(selected)})"))
    ax.set_xlabel("natural frequency [Hz]")
    ax.set_ylabel("model order")
    ax.set_xlim(*chart.band)
    if chart.all_orders:
        ax.set_ylim(0, max(chart.all_orders) + 1)
    if frequency is not None and frf is not None:
        ax2 = ax.twinx()
        ax2.plot(frequency, np.abs(frf), color=MEASURED_COLOR, lw=0.8, alpha=0.6)
        ax2.set_yscale("log")
        ax2.set_ylabel(r"$|H|$ [s/kg]", color=MEASURED_COLOR)
        handles.append(Line2D([], [], color=MEASURED_COLOR, alpha=0.6, label="|FRF|"))
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    ax.set_title(
        title
        or (
            f"stabilization chart: df < {100 * chart.frequency_tol:g} %, "
            rf"$\Delta\zeta$ < {100 * chart.damping_tol:g} %"
        )
    )
    return fig


def save_frf_fit_plot(
    path, fit: ModalFit, reduced: Sequence | None = None, *, dpi: int = 150, coherence=None
) -> Path:
    """Write :func:`plot_frf_fit` to ``path``."""
    path = Path(path)
    plot_frf_fit(fit, reduced, coherence=coherence).savefig(path, dpi=dpi)
    return path


def save_stabilization_chart(path, fit: ModalFit, *, dpi: int = 150) -> Path:
    """Write :func:`plot_stabilization_chart` of ``fit.chart`` to ``path``."""
    path = Path(path)
    if fit.chart is None:
        raise ParameterError(
            "chart", "this fit has no stabilization chart (RFP with a fixed number of modes)"
        )
    plot_stabilization_chart(
        fit.chart, frequency=fit.frequency, frf=fit.frf, selected=fit.modes
    ).savefig(path, dpi=dpi)
    return path
