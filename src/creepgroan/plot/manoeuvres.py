"""Pictures of drive manoeuvres (thesis Fig. 6.12-6.14) and of the ABS (Fig. 6.16/6.17).

Input: the Dataset of :func:`creepgroan.countermeasures.vehicle.run_manoeuvre` (or read back
from its NetCDF). The path is drawn on the map of creep groan (I white, II green, III
yellow, as :mod:`creepgroan.plot.maps`), red where it groans and blue where it does not (the
thesis' colours): the map-based path with region-II memory as a thick line, the coupled
simulation's path as a thin one on top. Time histories mark stick phases red and slip blue.
Every function returns a :class:`matplotlib.figure.Figure` built without pyplot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from creepgroan.errors import ParameterError
from creepgroan.plot.maps import plot_map
from creepgroan.plot.units import show_in_units

__all__ = [
    "GROAN_COLOR",
    "QUIET_COLOR",
    "plot_abs_comparison",
    "plot_manoeuvre",
    "plot_path_on_map",
    "save_manoeuvre_plot",
]

#: Path colour with creep groan (thesis: red); also the stick phases.
GROAN_COLOR = "tab:red"
#: Path colour without creep groan (thesis: blue); also the slip phases.
QUIET_COLOR = "tab:blue"

_DPI = 150


def _case(ds: xr.Dataset, case: str | None) -> xr.Dataset:
    if "case" not in ds.dims:
        return ds
    names = [str(c) for c in ds["case"].values]
    if case is None:
        case = names[-1]
    if case not in names:
        raise ParameterError("case", f"unknown case {case!r} (available: {', '.join(names)})")
    return ds.sel(case=case)


def _flag(values) -> np.ndarray:
    v = np.asarray(values)
    if np.issubdtype(v.dtype, np.floating):
        return np.nan_to_num(v) > 0.5
    return v.astype(bool)


def _colored(ax, x, y, flag, on: str, off: str, **kwargs) -> None:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y, flag = x[ok], y[ok], np.asarray(flag, dtype=bool)[ok]
    if x.size < 2:
        return
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges + 1, [x.size]))  # each run ends on the next one's first point
    segments = [np.column_stack((x[a:b], y[a:b])) for a, b in zip(starts, stops, strict=True)]
    colors = [on if flag[a] else off for a in starts]
    ax.add_collection(LineCollection(segments, colors=colors, **kwargs))
    ax.update_datalim(np.column_stack((x, y)))
    ax.autoscale_view()


def _map_dataset(ds: xr.Dataset) -> xr.Dataset:
    for name in ("map_region", "map_boundary_12", "map_boundary_23"):
        if name not in ds:
            raise ParameterError(name, "the Dataset has no map of creep groan (run_manoeuvre)")
    out = xr.Dataset(
        {
            "region": (("speed", "pressure"), np.asarray(ds["map_region"].values)),
            "boundary_12": (("speed",), np.asarray(ds["map_boundary_12"].values)),
            "boundary_23": (("speed",), np.asarray(ds["map_boundary_23"].values)),
        },
        coords={
            "speed": ("speed", np.asarray(ds["map_speed"].values)),
            "pressure": ("pressure", np.asarray(ds["map_pressure"].values), {"units": "bar"}),
        },
    )
    out.attrs["model_name"] = ds.attrs.get("model_name", "")
    return out


def _groan_text(sel: xr.Dataset) -> str:
    parts = []
    if "groan_time_map" in sel:
        parts.append(f"map {float(sel['groan_time_map']):.2f} s")
    if "groan_time_coupled" in sel:
        parts.append(f"coupled {float(sel['groan_time_coupled']):.2f} s")
    return "groan: " + ", ".join(parts) if parts else ""


def plot_path_on_map(ds: xr.Dataset, case: str | None = None, *, ax=None) -> Figure:
    """The manoeuvre's path on the map of creep groan (Fig. 6.12 (a), 6.16 (a)).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`~creepgroan.countermeasures.vehicle.run_manoeuvre`.
    case : str, optional
        Which case (default the last: ``with_abs`` when there is one).
    ax : matplotlib Axes, optional
    """
    sel = _case(ds, case)
    if ax is None:
        fig = Figure(figsize=(7.0, 5.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    groan_map = _map_dataset(ds)
    plot_map(groan_map, ax=ax, title="")
    if "path_speed" in sel:
        _colored(
            ax,
            sel["path_speed"].values,
            sel["path_pressure"].values,
            _flag(sel["path_groan"].values),
            GROAN_COLOR,
            QUIET_COLOR,
            linewidths=3.0,
            alpha=0.6,
        )
    if "speed" in sel and "pressure" in sel and "time" in sel.dims:
        _colored(
            ax,
            sel["speed"].values,
            sel["pressure"].values,
            _flag(sel["groan"].values),
            GROAN_COLOR,
            QUIET_COLOR,
            linewidths=0.8,
        )
    legend = ax.get_legend()
    extra = [
        Line2D([], [], color=GROAN_COLOR, lw=3, alpha=0.6, label="path, groan (map, II memory)"),
        Line2D([], [], color=QUIET_COLOR, lw=3, alpha=0.6, label="path, no groan (map)"),
        Line2D([], [], color="0.2", lw=0.8, label="coupled simulation (same colours)"),
    ]
    old = list(legend.legend_handles) if legend is not None else []
    # under the axes: inside it would cover the regions the path crosses
    ax.legend(handles=old + extra, loc="upper left", bbox_to_anchor=(0.0, -0.09), ncol=2,
              fontsize=7)  # fmt: skip
    g = ds.map_pressure.values
    s = ds.map_speed.values
    ax.set_xlim(s[0], s[-1])
    ax.set_ylim(g[0], g[-1])
    ax.set_xlabel(r"wheel speed $\Omega$ = the brake's motor speed $\Omega_0$ [rad/s]")
    _km_per_h(ax, ds)
    name = ds.attrs.get("manoeuvre_name", "") or ds.attrs.get("model_name", "")
    label = f" ({sel['case'].item()})" if "case" in sel.coords else ""
    ax.set_title(f"{name}{label} on the map of creep groan\n{_groan_text(sel)}", fontsize=9)
    return fig


def _km_per_h(ax, ds: xr.Dataset) -> None:
    """A top axis with the vehicle speed ``Omega r_w`` [km/h] over a wheel speed axis."""
    r = ds.attrs.get("vehicle.wheel_radius")
    if r is None or not float(r) > 0:
        return
    k = 3.6 * float(r)
    functions = (lambda w: w * k, lambda v: v / k)
    sec = ax.secondary_xaxis("top", functions=functions)
    sec.set_xlabel(f"vehicle speed [km/h] (wheel radius {float(r):g} m)", fontsize=8)
    sec.tick_params(labelsize=8)


def _time_panels(ds: xr.Dataset, sel: xr.Dataset, axes) -> None:
    ax_p, ax_w, ax_a = axes
    t = sel["time"].values
    ok = np.isfinite(sel["speed"].values)
    t = t[ok]
    sub = sel.isel(time=np.flatnonzero(ok))
    # (b) pressure and wheel speed, groan shaded
    ax_p.plot(t, sub["pressure"].values, color="0.15", lw=1.0, label="brake pressure p")
    if "pedal_pressure" in sub:
        ax_p.plot(t, sub["pedal_pressure"].values, color="0.5", lw=0.8, ls="--", label="pedal p_d")
    ax_p.set_ylabel("pressure [bar]")
    top = float(np.nanmax(sub["pedal_pressure"].values if "pedal_pressure" in sub else [0.0]))
    top = max(top, float(np.nanmax(sub["pressure"].values)), 1e-3)
    ax_p.set_ylim(0.0, 1.15 * top)
    ax_s = ax_p.twinx()
    ax_s.plot(t, sub["speed"].values, color="tab:green", lw=1.0, label=r"wheel speed $\Omega$")
    ax_s.set_ylabel(r"wheel speed $\Omega$ [rad/s]", color="tab:green")
    groan = _flag(sub["groan"].values)
    _shade(ax_p, t, groan, GROAN_COLOR, 0.25, "groan (coupled)")
    if "path_time" in sel.dims:
        pt = sel["path_time"].values
        pg = _flag(sel["path_groan"].values)
        lo, hi = ax_p.get_ylim()
        y = np.where(pg, hi - 0.03 * (hi - lo), np.nan)
        ax_p.plot(pt, y, color=GROAN_COLOR, lw=4, solid_capstyle="butt", label="groan (map)")
    ax_p.legend(loc="upper left", bbox_to_anchor=(1.12, 1.0), fontsize=7)
    ax_p.set_title(f"pressure and wheel speed; {_groan_text(sel)}", fontsize=9)
    # (c) disk speed, stick red
    stick = _flag(sub["stick"].values)
    _colored(ax_w, t, sub["disk_speed"].values, stick, GROAN_COLOR, QUIET_COLOR, linewidths=0.7)
    ax_w.set_ylabel(r"disk speed $\Omega-\Delta\dot\theta$ [rad/s]")
    ax_w.legend(
        handles=[
            Line2D([], [], color=GROAN_COLOR, label="stick"),
            Line2D([], [], color=QUIET_COLOR, label="slip"),
        ],
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
    )
    ax_w.set_title("angular velocity of the disk", fontsize=9)
    # (d) pad acceleration
    if "pad_acceleration" in sub:
        _colored(
            ax_a, t, sub["pad_acceleration"].values, stick, GROAN_COLOR, QUIET_COLOR, linewidths=0.5
        )
        ax_a.set_ylabel(r"pad acceleration $\ddot x$ [m/s$^2$]")
        peak = float(np.nanmax(np.abs(sub["pad_acceleration"].values)))
        ax_a.set_title(f"acceleration of the pad (peak {peak:.3g} m/s$^2$)", fontsize=9)
    ax_a.set_xlabel("time [s]")
    for ax in axes:
        ax.set_xlim(t[0], t[-1])


def _shade(ax, t, flag, color, alpha, label) -> None:
    first = True
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    for a, b in zip(starts, stops, strict=True):
        if flag[a]:
            ax.axvspan(
                t[a],
                t[min(b, t.size - 1)],
                color=color,
                alpha=alpha,
                lw=0,
                label=label if first else None,
            )
            first = False


def plot_manoeuvre(ds: xr.Dataset, case: str | None = None) -> Figure:
    """One manoeuvre (Fig. 6.12-6.14, with 6.16 (b, c)): path on the map, pressure and wheel
    speed with the groan of both ways, disk speed (stick red) and pad acceleration.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`~creepgroan.countermeasures.vehicle.run_manoeuvre`.
    case : str, optional
        Which case (default the last).
    """
    sel = _case(ds, case)
    fig = Figure(figsize=(12.0, 8.0), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25))
    plot_path_on_map(ds, case, ax=fig.add_subplot(grid[:, 0]))
    ax_p = fig.add_subplot(grid[0, 1])
    axes = [
        ax_p,
        fig.add_subplot(grid[1, 1], sharex=ax_p),
        fig.add_subplot(grid[2, 1], sharex=ax_p),
    ]
    _time_panels(ds, sel, axes)
    return fig


def plot_abs_comparison(ds: xr.Dataset) -> Figure:
    """Without against with the ABS (Fig. 6.16 against 6.17): per column the path on the map,
    the disk speed (stick red) and the pad acceleration."""
    names = [str(c) for c in ds["case"].values] if "case" in ds.dims else []
    if names != ["without_abs", "with_abs"]:
        raise ParameterError(
            "case", f"needs the cases without_abs and with_abs, got {names or 'none'}"
        )
    fig = Figure(figsize=(12.0, 11.0), layout="constrained")
    grid = fig.add_gridspec(4, 2, height_ratios=(1.6, 1.0, 1.0, 1.0))
    share = None
    for col, name in enumerate(names):
        sel = ds.sel(case=name)
        plot_path_on_map(ds, name, ax=fig.add_subplot(grid[0, col]))
        ax_p = fig.add_subplot(grid[1, col], sharex=share)
        share = share or ax_p
        axes = [
            ax_p,
            fig.add_subplot(grid[2, col], sharex=ax_p),
            fig.add_subplot(grid[3, col], sharex=ax_p),
        ]
        _time_panels(ds, sel, axes)
    return fig


def save_manoeuvre_plot(ds: xr.Dataset, path: str | Path, *, dpi: int = _DPI) -> Path:
    """Write the picture: the ABS comparison when both cases are present, else the manoeuvre."""
    path = Path(path)
    names = [str(c) for c in ds["case"].values] if "case" in ds.dims else []
    fig = plot_abs_comparison(ds) if names == ["without_abs", "with_abs"] else plot_manoeuvre(ds)
    show_in_units(fig).savefig(path, dpi=dpi)
    return path
