"""Picture of a calibration: the calibrated boundaries with the measured points, the residuals.

Left: the II/III (red) and I/II (blue) pressure boundaries of the calibrated model over speed,
the measured points on them (triangles II/III, circles I/II, as in thesis Fig. 5.13; open
markers for points measured with per-point settings such as added damping). Right: each
point's relative residual and its leave-one-out error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from creepgroan.plot.measurements import C12_COLOR, C23_COLOR
from creepgroan.plot.units import show_in_units

__all__ = ["plot_calibration", "save_calibration_plot"]


def plot_calibration(result, curves: dict) -> Figure:
    """Figure of a :class:`~creepgroan.identify.calibration.Calibration`.

    Parameters
    ----------
    result : Calibration
    curves : dict
        From :meth:`Calibration.boundary_curves`: ``speed`` and the ``II/III`` and
        ``I/II`` loads.
    """
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax, axr = fig.subplots(1, 2, width_ratios=(1.4, 1))
    kind = curves.get("load_kind", "pressure")
    unit = "bar" if kind == "pressure" else "N"
    w = curves["speed"]
    ax.plot(w, curves["II/III"], color=C23_COLOR, label="II/III (model)")
    ax.plot(w, curves["I/II"], color=C12_COLOR, label="I/II (model)")
    for p in result.points:
        if p.load_kind != kind:
            continue
        color = C23_COLOR if p.boundary == "II/III" else C12_COLOR
        marker = "^" if p.boundary == "II/III" else "o"
        face = "none" if p.overrides else color
        ax.plot(p.speed, p.load, marker=marker, color=color, mfc=face, ms=9, ls="none")
    ax.plot([], [], "k^", label="measured II/III")
    ax.plot([], [], "ko", label="measured I/II")
    ax.set_xlabel("motor speed [rad/s]")
    ax.set_ylabel(f"{kind.replace('_', ' ')} [{unit}]")
    ax.set_title(f"calibrated {result.start_model.name or 'model'}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    names = [p.name for p in result.points]
    y = np.arange(len(names))
    axr.barh(y - 0.18, 100 * result.residuals, height=0.36, color="0.3", label="residual")
    loo = np.nan_to_num(100 * result.loo_error)
    axr.barh(y + 0.18, loo, height=0.36, color="#ef6c00", label="leave-one-out")
    axr.set_yticks(y, names, fontsize=7)
    axr.axvline(0, color="k", lw=0.8)
    axr.set_xlabel("relative error [%]")
    axr.invert_yaxis()
    axr.legend(fontsize=8)
    axr.grid(alpha=0.3, axis="x")
    return fig


def save_calibration_plot(result, path, *, dpi: int = 150) -> Path:
    """Compute the boundary curves, draw and save the picture (PNG)."""
    fig = plot_calibration(result, result.boundary_curves())
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        show_in_units(fig).savefig(tmp, dpi=dpi)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
