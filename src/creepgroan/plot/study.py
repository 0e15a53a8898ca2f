"""Pictures of a study report: the map with the measured critical points on it."""

from __future__ import annotations

from collections.abc import Sequence

import xarray as xr
from matplotlib.figure import Figure

from creepgroan.plot.maps import plot_map

#: Marker and colour of each boundary's measured points (II/III: triangle, I/II: circle).
POINT_STYLE = {"II/III": ("^", "#b71c1c"), "I/II": ("o", "#0d47a1")}


def plot_map_with_points(
    ds: xr.Dataset,
    measured: Sequence[tuple[str, float, float, str]] = (),
    predicted: Sequence[tuple[str, float, float]] = (),
    *,
    title: str | None = None,
) -> Figure:
    """The map of creep groan with measured (filled) and predicted (open) critical points.

    Parameters
    ----------
    ds : xarray.Dataset
        A map from :func:`creepgroan.analysis.maps.creep_groan_map`.
    measured : sequence of (boundary, speed [rad/s], load, label)
        Measured critical points, in the map's load unit.
    predicted : sequence of (boundary, speed [rad/s], load)
        The model's values of the same points (the ramped coordinate replaced).
    title : str, optional
    """
    fig = plot_map(ds, title=title)
    ax = fig.axes[0]
    seen: set[str] = set()
    for boundary, w, load, _ in measured:
        marker, color = POINT_STYLE[boundary]
        label = f"measured {boundary}" if f"m{boundary}" not in seen else None
        seen.add(f"m{boundary}")
        ax.plot(w, load, marker=marker, ms=9, color=color, mec="k", ls="none", label=label)
    for boundary, w, load in predicted:
        marker, color = POINT_STYLE[boundary]
        label = f"model {boundary}" if f"p{boundary}" not in seen else None
        seen.add(f"p{boundary}")
        ax.plot(
            w, load, marker=marker, ms=11, mfc="none", mec=color, mew=1.8, ls="none", label=label
        )
    if measured or predicted:
        handles, labels = ax.get_legend_handles_labels()
        old = ax.get_legend()
        patches = list(old.legend_handles) if old is not None else []
        texts = [t.get_text() for t in old.get_texts()] if old is not None else []
        keep = [(h, t) for h, t in zip(patches, texts, strict=True) if t not in labels]
        ax.legend(
            handles=[h for h, _ in keep] + handles,
            labels=[t for _, t in keep] + labels,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=8,
            borderaxespad=0.0,
        )
    return fig


def plot_record_against_model(record: xr.Dataset, sim: xr.Dataset) -> Figure:
    """Torsion angle and rate of a measured record (grey) and of a simulation (blue)."""
    names = [n for n in ("torsion_angle", "torsion_rate") if n in record and n in sim]
    fig = Figure(figsize=(9.0, 1.9 + 1.8 * len(names)), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    t0 = float(record["time"].values[0])
    for ax, name in zip(axes, names, strict=True):
        ax.plot(
            record["time"].values - t0, record[name].values, color="0.5", lw=1.4, label="measured"
        )
        ax.plot(sim["time"].values, sim[name].values, color="#1565c0", lw=0.9, label="model")
        unit = record[name].attrs.get("units", "")
        ax.set_ylabel(f"{name.replace('_', ' ')} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(0.0, float(sim["time"].values[-1]))
    return fig


def plot_curves(ds: xr.Dataset) -> Figure:
    """Every one-dimensional variable of ``ds`` against its coordinate, one panel each."""
    names = [n for n in ds.data_vars if ds[n].ndim == 1 and ds[n].dtype.kind in "fiu"]
    fig = Figure(figsize=(8.0, 1.6 + 1.8 * max(len(names), 1)), layout="constrained")
    axes = fig.subplots(max(len(names), 1), 1, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=False):
        dim = ds[name].dims[0]
        x = ds[dim].values if dim in ds.coords else range(ds.sizes[dim])
        ax.plot(x, ds[name].values, lw=1.2)
        ax.set_ylabel(f"{name} [{ds[name].attrs.get('units', '')}]")
        ax.set_xlabel(f"{dim} [{ds[dim].attrs.get('units', '') if dim in ds.coords else ''}]")
        ax.grid(True, alpha=0.3)
    return fig
