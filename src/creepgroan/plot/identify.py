"""Pictures of the identification (thesis Fig. 4.4, 4.5, 4.8) and of the friction observer
(Fig. 4.17, Table 4.4).

Measured against simulated signals follow the thesis' colours (experiment blue,
simulation red); the observed friction force is coloured by the observer's
stick/slip segmentation like every simulation picture (stick red, slip blue).
Every function returns a :class:`matplotlib.figure.Figure` built without
pyplot.
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from creepgroan.errors import ParameterError
from creepgroan.plot.simulation import SLIP_COLOR, STICK_COLOR

__all__ = [
    "EXPERIMENT_COLOR",
    "SIMULATION_COLOR",
    "plot_bristle_fit",
    "plot_observed_friction",
]

#: Measured signals (thesis Fig. 4.2, 4.5: experiment blue).
EXPERIMENT_COLOR = "tab:blue"
#: Simulated signals (thesis: simulation red).
SIMULATION_COLOR = "tab:red"
#: Further models in a comparison.
_MODEL_COLORS = ("tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:olive")


def _sci(ax, axis: str = "y") -> None:
    ax.ticklabel_format(axis=axis, style="sci", scilimits=(-3, 4), useMathText=True)


def plot_bristle_fit(result) -> Figure:
    """Measured against simulated angle and rate, the phase portrait and ``W`` per generation.

    Parameters
    ----------
    result : creepgroan.identify.bristle.BristleIdentification

    Returns
    -------
    matplotlib.figure.Figure
        (a) torsion angle and (b) torsion rate over time (Fig. 4.5), (c) phase
        portrait (Fig. 4.8), (d) best ``W`` of Eq. 4.2 over the evaluations
        (Fig. 4.4 (b)) with the identified parameters, their 95 % intervals and
        the weakly determined ones marked.
    """
    ds = result.fit_dataset()
    t = ds["time"].values
    fig = Figure(figsize=(11.0, 8.5), layout="constrained")
    grid = fig.add_gridspec(6, 2, height_ratios=(2, 2, 1.2, 2, 2, 1.2))
    left = [fig.add_subplot(grid[0:2, 0]), fig.add_subplot(grid[3:5, 0])]
    below = [fig.add_subplot(grid[2, 0], sharex=left[0]), fig.add_subplot(grid[5, 0])]
    below[1].sharex(left[0])
    right = [fig.add_subplot(grid[0:3, 1]), fig.add_subplot(grid[3:6, 1])]
    pairs = (
        ("torsion_angle", r"$\Delta\theta$ [rad]", "rad", left[0], below[0], "(a)"),
        ("torsion_rate", r"$\Delta\dot\theta$ [rad/s]", "rad/s", left[1], below[1], "(b)"),
    )
    for name, label, unit, ax, res, tag in pairs:
        measured = np.asarray(ds[f"measured_{name}"].values, dtype=float)
        simulated = np.asarray(ds[f"simulated_{name}"].values, dtype=float)
        # the fit underneath, the measurement on top: neither hides the other
        ax.plot(t, simulated, color=SIMULATION_COLOR, lw=1.6, alpha=0.7, label="simulated")
        ax.plot(t, measured, color=EXPERIMENT_COLOR, lw=0.6, label="measured")
        ax.set_ylabel(label)
        ax.set_title(f"{tag} {name.replace('_', ' ')}", loc="left", fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelbottom=False)
        _sci(ax)
        res.plot(t, measured - simulated, color="0.25", lw=0.6)
        res.axhline(0.0, color="0.6", lw=0.6)
        res.set_ylabel(f"residual [{unit}]", fontsize="small")
        res.set_xlabel("time $t$ [s]")
        res.grid(True, alpha=0.3)
        _sci(res)
    fig.align_ylabels([*left, *below])
    left[0].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, fontsize="small")
    axes = np.array([[left[0], right[0]], [left[1], right[1]]])
    ax = axes[0, 1]
    ax.plot(
        ds["measured_torsion_angle"],
        ds["measured_torsion_rate"],
        color=EXPERIMENT_COLOR,
        lw=0.4,
        label="measured",
    )
    ax.plot(
        ds["simulated_torsion_angle"],
        ds["simulated_torsion_rate"],
        color=SIMULATION_COLOR,
        lw=0.9,
        label="simulated",
    )
    ax.set_xlabel(r"torsion angle $\Delta\theta$ [rad]")
    ax.set_ylabel(r"torsion rate $\Delta\dot\theta$ [rad/s]")
    ax.set_title("(c) phase portrait", loc="left", fontsize="medium")
    ax.grid(True, alpha=0.3)
    _sci(ax, "both")
    ax.legend(loc="best", fontsize="small")
    ax = axes[1, 1]
    hist = np.asarray(result.history, dtype=float)
    if hist.size:
        ax.semilogy(hist[:, 0], hist[:, 1], color="0.2", lw=1.0, label=f"{result.method} best W")
    ax.axhline(result.objective, color=SIMULATION_COLOR, lw=0.8, ls="--", label="after polish")
    ax.set_xlabel("simulations")
    ax.set_ylabel("objective $W(X)$ [rad/s]")
    ax.set_title("(d) objective of Eq. 4.2", loc="left", fontsize="medium")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize="small")
    lines = []
    for e in result.estimates:
        if e.relative_halfwidth <= 10.0:
            band = f"$\\pm${100 * e.relative_halfwidth:.2g}%"
        else:
            band = "undetermined"
        flag = "  (weak)" if e.weakly_determined else ""
        unit = f" {e.unit}" if e.unit else ""
        lines.append(f"{e.symbol} = {e.value:.4g}{unit}  {band}{flag}")
    ax.text(
        0.02,
        0.03,
        "\n".join(lines),
        transform=ax.transAxes,
        fontsize="x-small",
        va="bottom",
        family="monospace",
        bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.8"},
    )
    name = result.model.name or "model"
    fig.suptitle(f"{name}: bristle identification ({result.method}, W = {result.objective:.4g})")
    return fig


def _runs_line(ax, x, y, flag, **kwargs) -> None:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges + 1, [x.size]))
    segs = [np.column_stack((x[a:b], y[a:b])) for a, b in zip(starts, stops, strict=True)]
    colors = [STICK_COLOR if flag[a] else SLIP_COLOR for a in starts]
    ax.add_collection(LineCollection(segs, colors=colors, **kwargs))
    ax.update_datalim(np.column_stack((x, y)))
    ax.autoscale_view()


def plot_observed_friction(
    observed,
    comparison=None,
    *,
    detail: tuple[float, float] | None = None,
) -> Figure:
    """The observed friction force (Fig. 4.17) and, optionally, the models' (Table 4.4).

    Parameters
    ----------
    observed : xarray.Dataset
        The output of :func:`creepgroan.identify.observer.observe`.
    comparison : xarray.Dataset, optional
        The output of :func:`creepgroan.identify.observer.compare_friction`:
        the models' forces join the detail panel, their statistics a table.
    detail : (t0, t1), optional
        Interval of panel (b) [s]; default two stick-slip periods after the
        observer converged.

    Returns
    -------
    matplotlib.figure.Figure
    """
    for name in ("friction_force", "stick", "converged"):
        if name not in observed:
            raise ParameterError(name, "not in the Dataset: expected the output of observe()")
    t = np.asarray(observed["time"].values, dtype=float)
    f = np.asarray(observed["friction_force"].values, dtype=float)
    stick = np.asarray(observed["stick"].values, dtype=bool)
    conv = np.asarray(observed["converged"].values, dtype=bool)
    fig = Figure(figsize=(10.0, 8.5 if comparison is not None else 6.5), layout="constrained")
    if comparison is not None:
        axes = fig.subplots(3, 1, height_ratios=(1.0, 1.0, 0.32))
        axes[2].axis("off")
    else:
        axes = fig.subplots(2, 1)
    ax = axes[0]
    _runs_line(ax, t, f, stick, linewidths=0.7)
    t_conv = t[np.argmax(conv)] if conv.any() else t[-1]
    ax.axvspan(t[0], t_conv, color="0.9", zorder=0, label="observer settling")
    ax.set_ylabel(r"observed friction force $\hat F_R$ [N]")
    ax.set_xlabel("time $t$ [s]")
    ax.set_title("(a) observed friction force", loc="left", fontsize="medium")
    ax.grid(True, alpha=0.3)
    handles = [
        Line2D([], [], color=STICK_COLOR, label="stick"),
        Line2D([], [], color=SLIP_COLOR, label="slip"),
    ]
    ax.legend(handles=handles, loc="lower right", fontsize="small")
    if conv.any():
        lo, hi = np.percentile(f[conv], [0.5, 99.5])
        pad = 0.15 * (hi - lo) + 1e-9
        ax.set_ylim(lo - pad, hi + pad)
    if detail is None:
        period = _period(t, stick, conv)
        start = t_conv
        detail = (start, min(start + 2.0 * period, t[-1]))
    sel = (t >= detail[0]) & (t <= detail[1])
    ax = axes[1]
    if sel.sum() >= 2:
        _runs_line(ax, t[sel], f[sel], stick[sel], linewidths=1.2)
    if comparison is not None:
        sources = [str(s) for s in comparison["source"].values]
        forces = np.asarray(comparison["friction_force"].values)
        for i, src in enumerate(sources[1:], start=1):
            ax.plot(
                t[sel],
                forces[i][sel],
                color=_MODEL_COLORS[(i - 1) % len(_MODEL_COLORS)],
                lw=0.9,
                ls="--",
                label=src,
            )
        rows = []
        for i, src in enumerate(sources):
            rel = float(comparison["relative_rms_difference"].values[i])
            rows.append(
                f"{src:<26}{comparison['slip_mean'].values[i]:9.1f} N"
                f"{comparison['stick_max'].values[i]:11.1f} N"
                f"{comparison['rms_difference'].values[i]:9.2f} N ({100 * rel:4.2f}%)"
            )
        header = f"{'source':<26}{'slip mean':>11}{'stick max':>13}{'RMS diff':>16}"
        axes[2].text(
            0.0,
            1.0,
            "Table 4.4: friction force, observed and simulated from the record's initial state\n"
            + header
            + "\n"
            + "\n".join(rows),
            transform=axes[2].transAxes,
            fontsize="small",
            family="monospace",
            va="top",
        )
        ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"friction force [N]")
    ax.set_title("(b) detail", loc="left", fontsize="medium")
    ax.grid(True, alpha=0.3)
    name = str(observed.attrs.get("model_name", "")).strip()
    what = "friction observer (Eq. 4.4-4.7)"
    fig.suptitle(f"{name}: {what}" if name else what)
    return fig


def _period(t: np.ndarray, stick: np.ndarray, conv: np.ndarray) -> float:
    """Mean time between stick onsets after convergence (the whole record if none)."""
    onsets = np.flatnonzero(stick[1:] & ~stick[:-1] & conv[1:]) + 1
    if onsets.size >= 2:
        return float(np.mean(np.diff(t[onsets])))
    return float(t[-1] - t[0]) / 2.0
