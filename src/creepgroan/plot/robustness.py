"""The robustness study's picture: the groan-probability map and the sensitivity bars."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from creepgroan.plot.maps import _edges

__all__ = ["plot_robustness"]

#: Probability levels of the contours.
LEVELS = (0.1, 0.5, 0.9)


def plot_robustness(ds: xr.Dataset, *, title: str | None = None) -> Figure:
    """Left: ``p_groan`` over speed (x) and load (y), 10/50/90 % contours, the median
    II/III and I/II boundaries. Right: first-order and total Sobol indices of the groan
    area and of the critical speeds at the reference load, per parameter.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`creepgroan.analysis.robustness.groan_robustness`.
    title : str, optional
    """
    load = next(d for d in ds.p_groan.dims if d != "speed")
    speed = ds.speed.values
    loads = ds[load].values
    unit = ds[load].attrs.get("units", "")
    fig = Figure(figsize=(12.0, 5.0), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    mesh = ax.pcolormesh(
        _edges(speed), _edges(loads), ds.p_groan.values.T, cmap="YlOrRd", vmin=0.0, vmax=1.0,
        shading="flat",
    )  # fmt: skip
    fig.colorbar(mesh, ax=ax, label="probability of creep groan")
    p = np.nan_to_num(ds.p_groan.values.T, nan=0.0)
    if speed.size > 1 and loads.size > 1 and np.ptp(p) > 0:
        cs = ax.contour(speed, loads, p, levels=LEVELS, colors="k",
                        linestyles=("dotted", "solid", "dashed"), linewidths=1.2)  # fmt: skip
        ax.clabel(cs, fmt=lambda v: f"{100 * v:.0f} %", fontsize=8)
    q = list(ds["quantile"].values)
    if 0.5 in q:
        m = q.index(0.5)
        ax.plot(speed, ds.p_c23_quantiles.values[m], color="#1565c0", lw=1.4,
                label="median II/III boundary")  # fmt: skip
        ax.plot(speed, ds.p_c12_quantiles.values[m], color="#2e7d32", lw=1.4, ls="--",
                label="median I/II boundary")  # fmt: skip
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlim(_edges(speed)[0], _edges(speed)[-1])
    ax.set_ylim(_edges(loads)[0], _edges(loads)[-1])
    ax.set_xlabel(r"motor speed $\Omega_0$ [rad/s]")
    ax.set_ylabel(f"{'brake pressure' if load == 'pressure' else 'normal force'} [{unit}]")
    n = ds.attrs.get("base_samples", "")
    ax.set_title(
        title
        or f"groan probability: {ds.attrs.get('model_name', '')} "
        f"({ds.attrs.get('method', '')}, n = {n})"
    )
    keys = [str(k) for k in ds.parameter.values]
    ref = ds.attrs.get("reference_load", np.nan)
    outputs = [
        ("groan_area", "groan area"),
        ("omega_c23_ref", rf"$\Omega_{{c23}}$ at {ref:g} {unit}"),
        ("omega_c12_ref", rf"$\Omega_{{c12}}$ at {ref:g} {unit}"),
    ]
    y = np.arange(len(keys))
    h = 0.8 / len(outputs)
    colors = ("#d84315", "#1565c0", "#2e7d32")
    for j, (name, label) in enumerate(outputs):
        s1 = np.nan_to_num(ds[f"s1_{name}"].values, nan=0.0)
        st = np.nan_to_num(ds[f"st_{name}"].values, nan=0.0)
        pos = y + (j - (len(outputs) - 1) / 2) * h
        bx.barh(pos, st, height=h, color=colors[j], alpha=0.35, label=f"{label}: total")
        bx.barh(pos, s1, height=0.5 * h, color=colors[j], label=f"{label}: first order")
    bx.set_yticks(y, keys)
    bx.invert_yaxis()
    shown = [ds[f"{k}_{name}"].values for name, _ in outputs for k in ("s1", "st")]
    low = min([0.0, *(float(np.nanmin(v)) for v in shown if np.isfinite(v).any())])
    high = max([1.0, *(float(np.nanmax(v)) for v in shown if np.isfinite(v).any())])
    bx.set_xlim(low - 0.05, high + 0.05)
    bx.axvline(0.0, color="0.3", lw=0.8)
    bx.set_xlabel("Sobol index")
    bx.set_title("sensitivity")
    bx.legend(loc="lower right", fontsize=7)
    return fig
