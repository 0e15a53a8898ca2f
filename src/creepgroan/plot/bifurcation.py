"""The bifurcation diagram (thesis Fig. 3.13): eigenvalue and cycle amplitude."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from creepgroan.plot.maps import REGION_COLORS


def plot_bifurcation(ds: xr.Dataset, *, title: str | None = None) -> Figure:
    """Largest real eigenvalue (red) and stick-slip amplitude (blue), regions shaded."""
    name = ds.attrs["swept"]
    x = ds[name].values
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    edges = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]])
    for i, r in enumerate(ds.region.values):
        ax.axvspan(edges[i], edges[i + 1], color=REGION_COLORS[int(r)][0], alpha=0.5, lw=0)
    # the region's name on each run of equal cells, at the foot of its shading
    region = np.asarray(ds.region.values, dtype=int)
    starts = np.flatnonzero(np.r_[True, region[1:] != region[:-1]])
    ends = np.r_[starts[1:], region.size]
    top = ax.get_xaxis_transform()
    for i0, i1 in zip(starts, ends, strict=True):
        label = REGION_COLORS[int(region[i0])][1].split(":")[0]
        ax.text(0.5 * (edges[i0] + edges[i1]), 0.03, label, transform=top, ha="center",
                va="bottom", fontsize=11, fontweight="bold", color="0.25")  # fmt: skip
    ax.plot(x, ds.max_real_eigenvalue.values, color="#c62828", lw=1.6)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_ylabel("largest real part of eigenvalues [1/s]", color="#c62828")
    unit = ds[name].attrs.get("units", "")
    ax.set_xlabel(f"{name.replace('_', ' ')} [{unit}]")
    ax2 = ax.twinx()
    ax2.plot(x, ds.amplitude.values, color="#1565c0", lw=1.6, marker=".", ms=3)
    ax2.set_ylabel(r"stick-slip cycle: peak-to-peak $\Delta\theta$ [rad]", color="#1565c0")
    ax2.set_ylim(bottom=0.0)
    regions = sorted(set(int(r) for r in ds.region.values))
    labels = ", ".join(REGION_COLORS[r][1].split(":")[0] for r in regions)
    ax.set_title(title or f"{ds.attrs.get('model_name', '')}: regions {labels}")
    ax.set_xlim(x[0], x[-1])
    if x[0] > 0 and x[-1] / x[0] > 100:
        ax.set_xscale("log")
    return fig
