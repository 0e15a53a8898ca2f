"""Pictures of measurements: detected events, the Coulomb identification, the experimental map.

* :func:`plot_events`: torsion angle, torsion rate with the motor speed, and pad acceleration
  over time, stick red and slip blue (the detected flag), creep-groan events shaded and
  labelled, the pad-acceleration impulses marked at stick-to-slip (triangles) and slip-to-stick
  (circles) (thesis Fig. 4.3, 4.14).
* :func:`plot_coulomb_identification`: the phase portrait with the stick segments, the entry
  ``dtheta_1`` and exit ``dtheta_2`` of each used stick phase and the symmetry axis
  ``mu_d N r / k_theta`` (thesis Fig. 4.1).
* :func:`plot_experimental_map`: the measured boundary points (triangles II/III, circles I/II),
  their polynomial regressions with confidence bands (red II/III, blue I/II), over a simulated
  map drawn by :func:`creepgroan.plot.maps.plot_map` (thesis Fig. 5.13 over 5.10).

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot. The numerical
core never imports this module.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patheffects import withStroke

from creepgroan.errors import ParameterError
from creepgroan.plot.simulation import SLIP_COLOR, STICK_COLOR

__all__ = ["plot_coulomb_identification", "plot_events", "plot_experimental_map"]

#: II/III boundary (groan starts on the way up) and I/II boundary, as in plot_map.
C23_COLOR = "#c62828"
C12_COLOR = "#1565c0"
EVENT_COLOR = "#ececec"


def _colored(ax, x, y, stick, **kwargs):
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    edges = np.flatnonzero(stick[1:] != stick[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges + 1, [x.size]))
    segments = [np.column_stack((x[a:b], y[a:b])) for a, b in zip(starts, stops, strict=True)]
    colors = [STICK_COLOR if stick[a] else SLIP_COLOR for a in starts]
    ax.add_collection(LineCollection(segments, colors=colors, **kwargs))
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.any():
        ax.update_datalim(np.column_stack((x[ok], y[ok])))
        ax.autoscale_view()


def _stick_handles():
    return [
        Line2D([], [], color=STICK_COLOR, label="stick"),
        Line2D([], [], color=SLIP_COLOR, label="slip"),
    ]


def plot_events(ds, detection, *, time_range: tuple[float, float] | None = None) -> Figure:
    """Signals with the detected stick/slip phases and creep-groan events.

    Parameters
    ----------
    ds : xarray.Dataset
        The measurement the detection ran on.
    detection : creepgroan.signals.events.Detection
    time_range : (float, float), optional
        Show only this time window [s].

    Returns
    -------
    matplotlib.figure.Figure
    """
    seg = detection.segmentation
    t = seg.time
    keep = np.ones(t.size, dtype=bool)
    if time_range is not None:
        a, b = time_range
        if not b > a:
            raise ParameterError("time_range", f"needs start < end, got {time_range!r}")
        keep = (t >= a) & (t <= b)
        if not keep.any():
            raise ParameterError("time_range", "no samples in the window")
    panels = []
    if "torsion_angle" in ds:
        panels.append(("angle", r"torsion angle $\Delta\theta$ [rad]"))
    panels.append(("rate", r"torsion rate $\Delta\dot\theta$ [rad/s]"))
    if "pad_acceleration" in ds:
        panels.append(("acc", r"pad acceleration $\ddot x$ [m/s$^2$]"))
    fig = Figure(figsize=(9.0, 2.4 * len(panels) + 0.6), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    stick = seg.stick[keep]
    tk = t[keep]
    for ax, (kind, label) in zip(axes, panels, strict=True):
        if kind == "angle":
            y = np.asarray(ds["torsion_angle"].values, dtype=float)[keep]
        elif kind == "rate":
            y = seg.torsion_rate[keep]
        else:
            y = np.asarray(ds["pad_acceleration"].values, dtype=float)[keep]
        _colored(ax, tk, y, stick, linewidth=0.8)
        if kind == "rate":
            ax.plot(tk, seg.speed[keep], color="0.3", lw=0.8, ls="--", label=r"$\Omega_0$")
        ax.set_ylabel(label)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
        for k, ev in enumerate(detection.events):
            ax.axvspan(ev.start, ev.end, color=EVENT_COLOR, zorder=0, lw=0)
            if ax is axes[0]:
                mid = 0.5 * (ev.start + ev.end)
                ax.annotate(
                    f"event {k + 1}: {ev.frequency:.1f} Hz",
                    (mid, 1.0),
                    xycoords=("data", "axes fraction"),
                    ha="center",
                    va="bottom",
                    fontsize=8,
                )
        if kind == "acc":
            tt = detection.transition_impulse_time
            rel = detection.transition_kind == "stick->slip"
            shown = np.isfinite(tt)
            if time_range is not None:
                shown &= (tt >= time_range[0]) & (tt <= time_range[1])
            acc = np.asarray(ds["pad_acceleration"].values, dtype=float)
            peak = np.interp(np.where(shown, tt, t[0]), t, acc)
            ax.plot(
                tt[shown & rel],
                peak[shown & rel],
                "v",
                color="k",
                ms=4,
                label="impulse stick->slip",
            )
            ax.plot(
                tt[shown & ~rel],
                peak[shown & ~rel],
                "o",
                mfc="none",
                color="k",
                ms=4,
                label="impulse slip->stick",
            )
    handles = _stick_handles()
    # legends beside the axes: over the record they would cover cycles
    beside = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 8}
    axes[0].legend(handles=handles, **beside)
    for ax in axes[1:]:
        extra, _ = ax.get_legend_handles_labels()
        if extra:
            ax.legend(**beside)
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(tk[0], tk[-1])
    source = Path(detection.source or str(ds.attrs.get("source", ""))).name
    n = len(detection.events)
    fig.suptitle(
        f"{source}: {n} creep-groan event{'s' if n != 1 else ''}, "
        f"stick fraction {seg.stick_fraction:.3f}",
        fontsize=10,
    )
    return fig


def plot_coulomb_identification(ds, result) -> Figure:
    """Phase portrait with the stick entry and exit of each cycle marked (thesis Fig. 4.1).

    Parameters
    ----------
    ds : xarray.Dataset
        The measurement (``torsion_angle``; ``torsion_rate`` or the segmentation's rate).
    result : creepgroan.identify.coulomb.CoulombIdentification

    Returns
    -------
    matplotlib.figure.Figure
    """
    seg = result.segmentation
    angle = np.asarray(ds["torsion_angle"].values, dtype=float)
    rate = seg.torsion_rate
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    _colored(ax, angle, rate, seg.stick, linewidth=0.6, alpha=0.8)
    ax.plot(
        result.entry_angle,
        result.stick_rate,
        "o",
        mfc="white",
        mec="k",
        ms=6,
        label=r"stick entry $\Delta\theta_1$",
        zorder=5,
    )
    ax.plot(
        result.exit_angle,
        result.stick_rate,
        "s",
        mfc="k",
        mec="k",
        ms=5,
        label=r"stick exit $\Delta\theta_2$",
        zorder=5,
    )
    th1, th2 = float(np.mean(result.entry_angle)), float(np.mean(result.exit_angle))
    ax.axvline(th1, color="0.4", ls="--", lw=0.8)
    ax.axvline(th2, color="0.4", ls="--", lw=0.8)
    ax.axvline(result.symmetry_axis, color="0.2", ls=":", lw=1.0, label=r"$\mu_d N r/k_\theta$")
    ax.axhline(0.0, color="0.7", lw=0.5)
    ax.set_xlabel(r"torsion angle $\Delta\theta$ [rad]")
    ax.set_ylabel(r"torsion rate $\Delta\dot\theta$ [rad/s]")
    ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
    handles = _stick_handles() + ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="lower left", fontsize=8)

    def pm(x, s):
        return f"{x:.4f}" + ("" if not np.isfinite(s) else rf" $\pm$ {s:.1g}")

    text = (
        f"Eq. 4.1 ({result.method}), {result.n_cycles} cycles\n"
        rf"$\mu_d$ = {pm(result.mu_dynamic, result.mu_dynamic_spread)}" + "\n"
        rf"$\mu_s - \mu_d$ = {pm(result.delta_mu, result.delta_mu_spread)}"
    )
    ax.text(
        0.5,
        0.5,
        text,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=9,
        bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"},
    )
    ax.set_title("Coulomb identification from the limit cycle (Fig. 4.1)")
    return fig


def plot_experimental_map(exp, over=None, *, title: str | None = None) -> Figure:
    """Measured boundary points and their regressions, over a simulated map (Fig. 5.13).

    Parameters
    ----------
    exp : xarray.Dataset
        From :func:`creepgroan.identify.experimental_map.experimental_map`.
    over : xarray.Dataset, optional
        A simulated map (speed x pressure) to draw underneath.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    if over is not None:
        if "pressure" not in over.dims:
            raise ParameterError("--over", "the simulated map must be over speed x pressure")
        from creepgroan.plot.maps import plot_map

        plot_map(over, ax=ax)
    w = exp["speed"].values
    conf = float(exp.attrs.get("confidence", 0.95))
    mine = []
    for name, color, marker, label in (
        ("p_c23", C23_COLOR, "^", "II/III"),
        ("p_c12", C12_COLOR, "o", "I/II"),
    ):
        ps = exp["point_speed"].values
        pp = exp[f"point_{name}"].values
        ok = np.isfinite(pp)
        (h,) = ax.plot(
            ps[ok],
            pp[ok],
            marker,
            mfc="white" if marker == "o" else color,
            mec=color,
            color=color,
            ls="none",
            ms=7,
            zorder=6,
        )
        mine.append((h, f"measured {name} ({label})"))
        if f"{name}_fit" in exp:
            degree = exp.attrs.get(f"{name}.degree", "?")
            (h,) = ax.plot(
                w,
                exp[f"{name}_fit"].values,
                color=color,
                lw=2.0,
                zorder=5,
                path_effects=[withStroke(linewidth=4.0, foreground="white")],
            )
            mine.append((h, f"regression {name}, degree {degree}"))
            lo, hi = exp[f"{name}_lower"].values, exp[f"{name}_upper"].values
            if np.all(np.isfinite(lo)):
                h = ax.fill_between(w, lo, hi, color=color, alpha=0.18, lw=0, zorder=4)
                mine.append((h, f"{conf:.0%} confidence band"))
    base_handles, base_labels = [], []
    old = ax.get_legend()
    if old is not None:
        base_handles = list(old.legend_handles)
        base_labels = [tx.get_text() for tx in old.get_texts()]
        old.remove()
    else:
        ax.set_xlabel(r"motor speed $\Omega_0$ [rad/s]")
        ax.set_ylabel("brake pressure [bar]")
        ax.set_ylim(bottom=0.0)
    ax.legend(
        handles=base_handles + [h for h, _ in mine],
        labels=base_labels + [lab for _, lab in mine],
        loc="upper left",
        fontsize=7,
        framealpha=0.9,
    )
    ax.set_title(title or "experimental map of creep groan (Fig. 5.13)")
    return fig
