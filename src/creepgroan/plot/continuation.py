"""The branch of periodic orbits: amplitude over the parameter, regions shaded."""

from __future__ import annotations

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


def _regions(branch) -> list[tuple[float, float, int]]:
    """Spans of the parameter axis by region, from the branch's own special points.

    Steady sliding is unstable on the side of the Hopf point where the first orbits
    are not (region III there); between the Hopf point and the fold the stable
    stick-slip cycle coexists with stable sliding (II); beyond the fold no cycle (I).
    """
    x = branch.parameter
    lo, hi = float(np.nanmin(x)), float(np.nanmax(x))
    h = branch.hopf
    fold = branch.first("fold")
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


def plot_branch(branch, *, title: str | None = None, ax=None) -> Figure:
    """Peak-to-peak torsion amplitude over the parameter: stable solid, unstable dashed.

    Special points are marked; the parameter axis is shaded by the region of the map
    of creep groan that the branch implies (I white, II green, III yellow).
    """
    if ax is None:
        fig = Figure(figsize=(7.5, 4.4), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    for a, b, r in _regions(branch):
        ax.axvspan(a, b, color=REGION_COLORS[r][0], alpha=0.45, lw=0)
    x, amp, st = branch.parameter, branch.amplitude, branch.stable
    # draw runs of equal stability, each joined to its neighbour
    start = 0
    for k in range(1, x.size + 1):
        if k == x.size or st[k] != st[start]:
            sl = slice(max(start - 1, 0), k)
            ax.plot(x[sl], amp[sl], color="k", lw=1.6, ls="-" if st[start] else "--")
            start = k
    handles = []
    for kind, (mk, color, label) in _MARKERS.items():
        if kind == "hopf":
            pts = [(branch.hopf, 0.0)]
        else:
            pts = [(e["parameter"], e["amplitude"]) for e in branch.events.get(kind, [])]
        if not pts:
            continue
        px, py = zip(*pts, strict=True)
        ax.plot(px, py, ls="none", marker=mk, color=color, ms=7, zorder=5)
        handles.append(
            ax.plot([], [], ls="none", marker=mk, color=color, label=label)[0]
        )  # fmt: skip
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
    ax.set_xlim(float(np.nanmin(x)), float(np.nanmax(x)))
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    held = ", ".join(f"{k} {v:g}" for k, v in branch.fixed.items())
    ax.set_title(title or f"{branch.model_name}: periodic orbits ({held})")
    return fig
