"""The branch of periodic orbits: amplitude over the parameter, regions shaded."""

from __future__ import annotations

import textwrap

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from creepgroan.plot.maps import REGION_COLORS

_MARKERS = {
    "hopf": ("o", "#c62828", "Hopf"),
    "grazing": ("s", "#6a1b9a", "grazing"),
    "fold": ("D", "#1565c0", "fold (I/II)"),
    "period_doubling": ("^", "#ef6c00", "period doubling"),
    "torus": ("v", "#00838f", "torus"),
}


def _legend(branch, kind: str, label: str) -> str:
    """The marker's legend text; of several folds only the one at the region edge is I/II."""
    if kind == "fold" and len(_points(branch, "fold")) > 1:
        return "fold (at the edge of region II: I/II)"
    return label


def _regions(branch) -> list[tuple[float, float, int]]:
    """Spans of the parameter axis by region, from the branch's own special points.

    Steady sliding is unstable on the side of the Hopf point where the first orbits
    are not (region III there); between the Hopf point and the fold the stable
    stick-slip cycle coexists with stable sliding (II); beyond the fold no cycle (I).
    """
    x = branch.parameter
    lo, hi = _limits(branch)
    h = branch.hopf
    fold = branch.first("fold")
    if not np.isfinite(h):  # a stick-slip branch of a set-valued law: II up to its end
        if not np.isfinite(fold):
            return [(lo, hi, 2 if branch.stable.any() else 1)]
        spans = [(lo, fold, 2), (fold, hi, 1)] if np.median(x) < fold else [
            (lo, fold, 1), (fold, hi, 2)]  # fmt: skip
        return [(a, b, r) for a, b, r in spans if b > a]
    near = x[1] if x.size > 1 else h
    sub = near < h  # the unstable cycle lies on the stable side of sliding: subcritical
    spans = []
    if np.isfinite(fold) and sub:
        spans += [(lo, fold, 1), (fold, h, 2), (h, hi, 3)]
    elif np.isfinite(fold):
        spans += [(lo, h, 3), (h, fold, 2), (fold, hi, 1)]
    elif sub:
        spans += [(lo, h, 2 if branch.stable.any() else 1), (h, hi, 3)]
    else:
        spans += [(lo, h, 3), (h, hi, 1)]
    return [(a, b, r) for a, b, r in spans if b > a]


def _limits(branch) -> tuple[float, float]:
    lo, hi = branch.bounds
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = float(np.nanmin(branch.parameter)), float(np.nanmax(branch.parameter))
    return float(lo), float(hi)


def _draw(ax, branch) -> None:
    x, amp, st = branch.parameter, branch.amplitude, branch.stable
    # runs of equal stability, each joined to its neighbour
    start = 0
    for k in range(1, x.size + 1):
        if k == x.size or st[k] != st[start]:
            sl = slice(max(start - 1, 0), k)
            ax.plot(x[sl], amp[sl], color="k", lw=1.6, ls="-" if st[start] else "--")
            start = k
    for kind, (mk, color, _) in _MARKERS.items():
        pts = _points(branch, kind)
        if pts:
            px, py = zip(*pts, strict=True)
            ax.plot(px, py, ls="none", marker=mk, color=color, ms=7, zorder=5)


def _points(branch, kind: str) -> list[tuple[float, float]]:
    if kind == "hopf":
        return [(branch.hopf, 0.0)] if np.isfinite(branch.hopf) else []
    return [(e["parameter"], e["amplitude"]) for e in branch.events.get(kind, [])]


def plot_branch(branch, *, title: str | None = None, ax=None, inset: bool = True) -> Figure:
    """Peak-to-peak torsion amplitude over the parameter: stable solid, unstable dashed.

    Special points are marked; the parameter axis is shaded by the region of the map
    of creep groan that the branch implies (I white, II green, III yellow). With
    ``inset``, a zoom on the fold and the grazing point.
    """
    if ax is None:
        fig = Figure(figsize=(7.5, 4.4), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    for a, b, r in _regions(branch):
        ax.axvspan(a, b, color=REGION_COLORS[r][0], alpha=0.45, lw=0)
    _draw(ax, branch)
    handles = [
        ax.plot([], [], ls="none", marker=mk, color=color, label=_legend(branch, kind, label))[0]
        for kind, (mk, color, label) in _MARKERS.items()
        if _points(branch, kind)
    ]
    handles.append(ax.plot([], [], color="k", lw=1.6, label="stable orbit")[0])
    handles.append(ax.plot([], [], color="k", lw=1.6, ls="--", label="unstable orbit")[0])
    regions = sorted({r for _, _, r in _regions(branch)})
    handles += [
        Patch(facecolor=REGION_COLORS[r][0], edgecolor="0.3", label=REGION_COLORS[r][1])
        for r in regions
    ]
    unit = branch.unit
    ax.set_xlabel(f"{branch.parameter_name.replace('_', ' ')} [{unit}]")
    ax.set_ylabel("torsion amplitude, peak-to-peak [rad]")
    ax.set_ylim(bottom=0.0)
    ax.set_xlim(*_limits(branch))
    if inset and np.isfinite(branch.first("fold")) and np.isfinite(branch.hopf):
        _inset(ax, branch)
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    ax.set_title(title or f"{branch.model_name}: periodic orbits ({branch.held()})")
    return fig


def _inset(ax, branch) -> None:
    """A zoom on the turn of the branch: the fold and the grazing point."""
    ev = [e for k in ("fold", "grazing") for e in branch.events.get(k, [])]
    px = np.array([e["parameter"] for e in ev])
    py = np.array([e["amplitude"] for e in ev])
    lo, hi = _limits(branch)
    width = max(np.ptp(px), 1e-3 * abs(px.mean())) * 4.0
    x0, x1 = px.min() - 0.3 * width, px.max() + 0.7 * width
    sel = (branch.parameter >= x0) & (branch.parameter <= x1)
    ys = np.concatenate([py, branch.amplitude[sel]])
    y0, y1 = ys.min(), ys.max()
    pad = 0.15 * max(y1 - y0, 1e-3 * y1)
    sub = ax.inset_axes([0.12, 0.42, 0.3, 0.4])
    for a, b, r in _regions(branch):
        sub.axvspan(a, b, color=REGION_COLORS[r][0], alpha=0.45, lw=0)
    _draw(sub, branch)
    sub.set_xlim(max(x0, lo), min(x1, hi))
    sub.set_ylim(y0 - pad, y1 + pad)
    sub.tick_params(labelsize=7)
    sub.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    sub.yaxis.get_offset_text().set_fontsize(7)
    ax.indicate_inset_zoom(sub, edgecolor="0.4")


def plot_boundary_curve(curve, *, title: str | None = None, ax=None) -> Figure:
    """A boundary curve over the speed (the Hopf curve beside the I/II one)."""
    if ax is None:
        fig = Figure(figsize=(7.0, 4.2), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.plot(curve.speed, curve.hopf, color="#c62828", lw=1.8, label="II/III boundary (Hopf)")
    if curve.boundary == "I/II":
        set_valued = curve.note.startswith("I/II of a set-valued")
        what = "end of the stick-slip branch" if set_valued else "fold of periodic orbits"
        ax.plot(
            curve.speed, curve.load, color="#1565c0", lw=1.8, ls="--", marker=".",
            label=f"I/II boundary ({what})",
        )  # fmt: skip
    ax.set_xlabel("speed [rad/s]")
    ax.set_ylabel(f"{curve.load_kind.replace('_', ' ')} [{curve.unit}]")
    ax.set_ylim(bottom=0.0)
    if np.isfinite(curve.load).any():
        ax.legend(fontsize=8)
    else:  # no boundary (Coulomb friction has no II/III one): say why
        ax.set_xlim(curve.speed[0], curve.speed[-1])
        ax.text(0.5, 0.5, textwrap.fill(curve.note or "no boundary", 60), ha="center",
                va="center", transform=ax.transAxes)  # fmt: skip
    ax.set_title(title or f"{curve.model_name}: {curve.boundary} boundary by continuation")
    return fig


def plot_bifurcation_with_branch(ds, branch, *, title: str | None = None) -> Figure:
    """The bifurcation diagram of simulations (thesis Fig. 3.13) with the continued branch.

    ``ds`` from :func:`creepgroan.analysis.bifurcation.bifurcation` along the same
    parameter: its stick-slip amplitudes (dots, from simulations started in stick) and the
    branch's orbits (stable solid, unstable dashed, special points marked) share the
    amplitude axis.
    """
    from creepgroan.plot.bifurcation import plot_bifurcation

    fig = plot_bifurcation(ds, title=title)
    amp_ax = fig.axes[1]
    _draw(amp_ax, branch)
    top = max(amp_ax.get_ylim()[1], float(np.nanmax(branch.amplitude)))
    amp_ax.set_ylim(0.0, 1.08 * top)
    handles = [
        amp_ax.plot([], [], ls="none", marker=mk, color=color, label=label)[0]
        for kind, (mk, color, label) in _MARKERS.items()
        if _points(branch, kind)
    ]
    handles.append(amp_ax.plot([], [], color="k", lw=1.6, label="stable orbit")[0])
    handles.append(amp_ax.plot([], [], color="k", lw=1.6, ls="--", label="unstable orbit")[0])
    amp_ax.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8
    )
    return fig
