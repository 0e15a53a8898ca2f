"""The map of creep groan as in the thesis: I white, II green, III yellow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from creepgroan.plot.units import show_in_units

REGION_COLORS = {
    0: ("#7f7f7f", "failed"),
    1: ("#ffffff", "I: stable, no stick-slip"),
    2: ("#4caf50", "II: stable + stick-slip cycle"),
    3: ("#ffeb3b", "III: unstable, stick-slip"),
    4: ("#ff9800", "4: unstable, pure slip cycle"),
}


def plot_map(ds: xr.Dataset, *, title: str | None = None, ax=None) -> Figure:
    """Regions over speed (x) and load (y) with the I/II and II/III boundaries drawn.

    Parameters
    ----------
    ds : xarray.Dataset
        A map from :func:`creepgroan.analysis.maps.creep_groan_map`.
    title : str, optional
    ax : matplotlib Axes, optional
        Draw into it instead of a new figure.
    """
    load = "pressure" if "pressure" in ds.region.dims else "normal_force"
    speed = ds["speed"].values
    loads = ds[load].values
    if ax is None:
        fig = Figure(figsize=(9.0, 5.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    cmap = ListedColormap([REGION_COLORS[k][0] for k in range(5)])
    norm = BoundaryNorm(np.arange(-0.5, 5.5), cmap.N)
    ax.pcolormesh(
        _edges(speed), _edges(loads), ds.region.values.T, cmap=cmap, norm=norm, shading="flat"
    )
    b23 = ds["boundary_23"].values
    b12 = ds["boundary_12"].values
    ax.plot(speed, b23, color="#c62828", lw=1.8, label="II/III boundary (Hopf)")
    ax.plot(speed, b12, color="#1565c0", lw=1.8, ls="--", label="I/II boundary")
    present = sorted(set(np.unique(ds.region.values).tolist()))
    handles = [
        Patch(facecolor=REGION_COLORS[k][0], edgecolor="0.3", label=REGION_COLORS[k][1])
        for k in present
    ]
    lines, _ = ax.get_legend_handles_labels()
    # Beside the axes: inside, any corner can cover a region of some map.
    ax.legend(
        handles=handles + lines, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
        borderaxespad=0.0,
    )  # fmt: skip
    unit = ds[load].attrs.get("units", "")
    ax.set_xlabel(r"motor speed $\Omega_0$ [rad/s]")
    ax.set_ylabel(f"{'brake pressure' if load == 'pressure' else 'normal force'} [{unit}]")
    ax.set_xlim(_edges(speed)[0], _edges(speed)[-1])
    ax.set_ylim(_edges(loads)[0], _edges(loads)[-1])
    name = ds.attrs.get("model_name", "")
    mode = ds.attrs.get("mode", "")
    ax.set_title(title or f"map of creep groan: {name} ({mode})")
    return fig


def save_map_plot(ds: xr.Dataset, path: str | Path, *, dpi: int = 150) -> Path:
    path = Path(path)
    show_in_units(plot_map(ds)).savefig(path, dpi=dpi)
    return path


def _edges(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.size == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])
