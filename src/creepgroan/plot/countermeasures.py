"""Pictures of the countermeasures (thesis 6.1, 6.2): dither ramps, maps overlaid, tornado.

* :func:`plot_voltage_ramp`: Fig. 6.4/6.8, the torsion oscillation (blue) under a voltage
  ramp (red), the critical voltages marked (blue: groan disappears, ``U_c1``; red: it
  appears again, ``U_c2``);
* :func:`plot_dither_maps`: the region boundaries at several dither amplitudes;
* :func:`plot_amplitude_map`: regions over (dither amplitude, load or speed);
* :func:`plot_variant_maps`: Fig. 6.9, the boundaries of brake variants overlaid (baseline
  dashed, variants solid), the operating envelope, optionally measured critical points;
* :func:`plot_risk`: the groan area (II + III) inside the envelope per variant;
* :func:`plot_tornado`: the sweep's change of the groan area per parameter;
* :func:`plot_excitation_study`: time-domain critical amplitude over frequency against the
  averaged model.

Figures are :class:`matplotlib.figure.Figure` objects (never pyplot state); the map colours
are those of :mod:`creepgroan.plot.maps`, stick red and slip blue as everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib import colormaps
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from creepgroan.errors import ParameterError
from creepgroan.plot.maps import REGION_COLORS, _edges
from creepgroan.plot.simulation import SLIP_COLOR, STICK_COLOR
from creepgroan.plot.units import show_in_units

__all__ = [
    "plot_amplitude_map",
    "plot_dither_maps",
    "plot_excitation_study",
    "plot_risk",
    "plot_tornado",
    "plot_variant_maps",
    "plot_voltage_ramp",
    "save_figure",
]

_LOAD_LABEL = {"pressure": "brake pressure $p$ [bar]", "normal_force": "normal force $N$ [N]"}
_AXIS_LABEL = {"speed": r"motor speed $\Omega_0$ [rad/s]", **_LOAD_LABEL}


def _load_of(ds: xr.Dataset) -> str:
    return "pressure" if "pressure" in ds["region"].dims else "normal_force"


def _regions_mesh(ax, x, y, region):
    cmap = ListedColormap([REGION_COLORS[k][0] for k in range(5)])
    norm = BoundaryNorm(np.arange(-0.5, 5.5), cmap.N)
    ax.pcolormesh(_edges(x), _edges(y), region, cmap=cmap, norm=norm, shading="flat")


def _region_handles(region) -> list:
    present = sorted(set(np.unique(np.asarray(region)).tolist()))
    return [
        Patch(facecolor=REGION_COLORS[k][0], edgecolor="0.3", label=REGION_COLORS[k][1])
        for k in present
    ]


def _intervals(t: np.ndarray, flag: np.ndarray) -> list[tuple[float, float]]:
    if flag.size == 0:
        return []
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    return [(t[a], t[b - 1]) for a, b in zip(starts, stops, strict=True) if flag[a]]


def plot_voltage_ramp(result, *, show_predicted: bool = True) -> Figure:
    """The torsion oscillation under a voltage ramp up and down (Fig. 6.4, 6.8).

    Parameters
    ----------
    result : creepgroan.countermeasures.dither.VoltageRampResult
    show_predicted : bool
        Draw the averaged model's ``U_c1``/``U_c2`` without ramp as dashed lines.
    """
    ds = result.dataset
    t = ds["time"].values
    fig = Figure(figsize=(9.5, 4.8), layout="constrained")
    ax = fig.add_subplot()
    for a, b in _intervals(t, np.asarray(ds["groan"].values, dtype=bool)):
        ax.axvspan(a, b, color="0.88", linewidth=0, zorder=0)
    ax.plot(t, ds["torsion_oscillation"].values, color=SLIP_COLOR, linewidth=0.4)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(r"$\Delta\tilde\theta = \Delta\theta - \Delta\theta_{eq}$ [rad]")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
    ax.grid(True, alpha=0.3)
    ax.set_xlim(t[0], t[-1])
    ax.set_zorder(1)
    ax.patch.set_visible(False)
    ax_u = ax.twinx()
    ax_u.plot(t, ds["voltage"].values, color=STICK_COLOR, linewidth=1.3)
    ax_u.set_ylabel("voltage amplitude $U_p$ [V]", color=STICK_COLOR)
    ax_u.tick_params(axis="y", colors=STICK_COLOR)
    ax_u.set_ylim(0.0, 1.08 * result.u_max)
    handles = [
        Line2D([], [], color=SLIP_COLOR, label=r"$\Delta\tilde\theta$"),
        Line2D([], [], color=STICK_COLOR, label="$U_p$"),
        Patch(color="0.88", label="groan detected"),
    ]
    marks = (
        ("U_c1", result.u_c1, "stop", "up", SLIP_COLOR, "groan disappears"),
        ("U_c2", result.u_c2, "start", "down", STICK_COLOR, "groan appears again"),
    )
    for name, value, kind, leg, color, what in marks:
        if not math.isfinite(value):
            continue
        tc = next(
            (e.time for e in result.transitions if e.kind == kind and e.leg == leg and
             e.value == value),
            math.nan,
        )  # fmt: skip
        ax_u.plot([tc], [value], "o", color="black", markerfacecolor=color, markersize=8)
        ax_u.annotate(
            f"$U_{{{name[2:]}}}$ = {value:.3g} V",
            (tc, value),
            xytext=(8, 6),
            textcoords="offset points",
            fontsize="small",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6", "alpha": 0.9},
        )
        handles.append(
            Line2D([], [], marker="o", ls="", color="black", markerfacecolor=color, label=what)
        )
    if show_predicted and result.predicted is not None:
        u1, u2 = result.predicted.voltages(result.pad)
        for u, style, label in ((u1, "--", "I/II"), (u2, ":", "II/III")):
            if math.isfinite(u):
                ax_u.axhline(u, color="0.35", linestyle=style, linewidth=0.9)
                handles.append(
                    Line2D([], [], color="0.35", ls=style, label=f"averaged {label}: {u:.3g} V")
                )
    ax.legend(handles=handles, loc="upper left", fontsize="small", framealpha=0.9)
    name = str(ds.attrs.get("model_name", "")).strip()
    load = (
        f"{result.pressure:g} bar" if result.pressure is not None else f"{result.normal_force:g} N"
    )
    what = (
        f"{result.pad.direction} dither, {result.pad.symbol} = {result.pad.gain:g}/V x $U_p$, "
        f"{result.speed:g} rad/s, {load}"
    )
    ax.set_title(f"{name}: {what}" if name else what, fontsize="medium")
    return fig


def plot_dither_maps(ds: xr.Dataset, *, cmap: str = "viridis") -> Figure:
    """Region boundaries over (speed, load) at every dither amplitude of ``ds``.

    ``ds`` from :func:`creepgroan.countermeasures.dither.dither_maps`. The regions of the
    first amplitude are shaded; each amplitude's II/III boundary is solid, its I/II boundary
    dashed, coloured by amplitude.
    """
    load = _load_of(ds)
    speed = ds["speed"].values
    loads = ds[load].values
    amps = ds["dither_amplitude"].values
    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    ax = fig.add_subplot()
    _regions_mesh(ax, speed, loads, ds["region"].isel(dither_amplitude=0).values.T)
    colors = colormaps[cmap](np.linspace(0.0, 0.9, max(amps.size, 2)))
    symbol = "beta" if ds.attrs.get("dither.direction") == "in-plane" else "alpha"
    handles = _region_handles(ds["region"].isel(dither_amplitude=0).values)
    for k, a in enumerate(amps):
        sel = ds.isel(dither_amplitude=k)
        ax.plot(speed, sel["boundary_23"].values, color=colors[k], lw=1.8)
        ax.plot(speed, sel["boundary_12"].values, color=colors[k], lw=1.5, ls="--")
        label = f"{symbol} = {a:.3g}"
        if "voltage" in ds.coords:
            label += f" ({float(ds['voltage'].values[k]):.3g} V)"
        handles.append(Line2D([], [], color=colors[k], lw=1.8, label=label))
    handles.append(Line2D([], [], color="0.3", lw=1.5, label="II/III (Hopf)"))
    handles.append(Line2D([], [], color="0.3", lw=1.5, ls="--", label="I/II"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_xlabel(_AXIS_LABEL["speed"])
    ax.set_ylabel(_LOAD_LABEL[load])
    ax.set_xlim(_edges(speed)[0], _edges(speed)[-1])
    ax.set_ylim(_edges(loads)[0], _edges(loads)[-1])
    direction = ds.attrs.get("dither.direction", "")
    ax.set_title(
        f"map of creep groan under {direction} dither: {ds.attrs.get('model_name', '')} "
        f"(regions: {symbol} = {amps[0]:.3g})",
        fontsize="medium",
    )
    return fig


def plot_amplitude_map(ds: xr.Dataset) -> Figure:
    """Regions over (dither amplitude, load or speed) with the critical amplitudes drawn.

    ``ds`` from :func:`creepgroan.countermeasures.dither.amplitude_map`; the voltage is a
    second axis when the map has one.
    """
    axis = next(d for d in ds["region"].dims if d != "dither_amplitude")
    amps = ds["dither_amplitude"].values
    y = ds[axis].values
    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    _regions_mesh(ax, amps, y, ds["region"].transpose(axis, "dither_amplitude").values)
    ax.plot(ds["amplitude_c23"].values, y, color="#c62828", lw=1.8, label="II/III (Hopf)")
    ax.plot(ds["amplitude_c12"].values, y, color="#1565c0", lw=1.8, ls="--", label="I/II")
    lines, _ = ax.get_legend_handles_labels()
    ax.legend(
        handles=_region_handles(ds["region"].values) + lines,
        loc="upper right",
        fontsize=8,
        framealpha=0.9,
    )
    ax.set_xlabel(ds["dither_amplitude"].attrs.get("long_name", "dither amplitude"))
    ax.set_ylabel(_AXIS_LABEL[axis])
    ax.set_xlim(_edges(amps)[0], _edges(amps)[-1])
    ax.set_ylim(_edges(y)[0], _edges(y)[-1])
    if "voltage" in ds.coords and amps.size > 1:
        gain = float(ds.attrs["dither.gain"])
        top = ax.secondary_xaxis("top", functions=(lambda a: a / gain, lambda u: u * gain))
        top.set_xlabel("voltage amplitude $U_p$ [V]")
    held = [k for k in ds.attrs if k.startswith("held_") and not k.endswith("_units")]
    where = ""
    if held:
        k = held[0]
        where = f", {k[5:].replace('_', ' ')} {ds.attrs[k]:g} {ds.attrs.get(k + '_units', '')}"
    ax.set_title(f"dither map: {ds.attrs.get('model_name', '')}{where}", fontsize="medium")
    return fig


def plot_variant_maps(
    ds: xr.Dataset,
    *,
    measured: Mapping[str, Sequence[tuple[float, float]]] | None = None,
    shade: str | None = None,
) -> Figure:
    """The maps of brake variants overlaid (Fig. 6.9).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`creepgroan.countermeasures.design.compare_variants` (or
        ``damping_study``).
    measured : mapping of str to sequence of (speed, load), optional
        Measured critical points per variant label, drawn as markers (rhombus for the
        baseline, circles for the others, as in the thesis).
    shade : str, optional
        The variant whose regions are shaded (default the last).
    """
    load = _load_of(ds)
    speed = ds["speed"].values
    loads = ds[load].values
    labels = [str(v) for v in ds["variant"].values]
    shade = labels[-1] if shade is None else shade
    if shade not in labels:
        raise ParameterError("shade", f"unknown variant {shade!r}; allowed: {', '.join(labels)}")
    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    ax = fig.add_subplot()
    k_shade = labels.index(shade)
    _regions_mesh(ax, speed, loads, ds["region"].isel(variant=k_shade).values.T)
    handles = _region_handles(ds["region"].isel(variant=k_shade).values)
    colors = ["0.15", "#c62828", "#1565c0", "#6a1b9a", "#ef6c00", "#2e7d32"]
    for k, label in enumerate(labels):
        sel = ds.isel(variant=k)
        style = "--" if k == 0 else "-"
        c = colors[k % len(colors)]
        ax.plot(speed, sel["boundary_23"].values, color=c, lw=1.8, ls=style)
        ax.plot(speed, sel["boundary_12"].values, color=c, lw=1.2, ls=style, alpha=0.8)
        text = label
        if "groan_area" in ds:
            text += f": II+III area {float(sel['groan_area']):.3g}"
        handles.append(Line2D([], [], color=c, lw=1.8, ls=style, label=text))
        for point in (measured or {}).get(label, ()):
            ax.plot(
                [point[0]], [point[1]], "D" if k == 0 else "o", color=c,
                markerfacecolor="white", markersize=7, markeredgewidth=1.5,
            )  # fmt: skip
    if "envelope_vertices" in ds:
        ax.add_patch(
            Polygon(
                ds["envelope_vertices"].values, closed=True, fill=False, ec="0.3", lw=1.0,
                ls=":", label="operating envelope",
            )
        )  # fmt: skip
        handles.append(Line2D([], [], color="0.3", lw=1.0, ls=":", label="operating envelope"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_xlabel(_AXIS_LABEL["speed"])
    ax.set_ylabel(_LOAD_LABEL[load])
    ax.set_xlim(_edges(speed)[0], _edges(speed)[-1])
    ax.set_ylim(_edges(loads)[0], _edges(loads)[-1])
    ax.set_title(
        f"maps overlaid: {ds.attrs.get('model_name', '')} (regions of {shade!r}; "
        "upper curves II/III, lower I/II)",
        fontsize="medium",
    )
    return fig


def plot_risk(ds: xr.Dataset) -> Figure:
    """The groan area (II and III stacked) inside the envelope per variant."""
    labels = [str(v) for v in ds["variant"].values]
    a2 = ds["area_II"].values
    a3 = ds["area_III"].values
    fig = Figure(figsize=(6.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(labels))
    ax.bar(x, a3, color=REGION_COLORS[3][0], edgecolor="0.3", label="III")
    ax.bar(x, a2, bottom=a3, color=REGION_COLORS[2][0], edgecolor="0.3", label="II")
    for i, total in enumerate(a2 + a3):
        rel = float(ds["relative_change"].values[i])
        text = f"{total:.3g}" + ("" if i == 0 or math.isnan(rel) else f" ({100 * rel:+.0f} %)")
        ax.annotate(text, (i, total), xytext=(0, 3), textcoords="offset points", ha="center")
    ax.set_xticks(x, labels)
    ax.set_ylabel(f"groan area II + III [{ds['groan_area'].attrs.get('units', '')}]")
    ax.set_ylim(0, 1.15 * max(float(np.max(a2 + a3)), 1e-12))
    ax.legend(fontsize="small")
    ax.set_title(
        f"risk of creep groan inside the envelope (area {ds.attrs.get('envelope_area', 0):.3g})",
        fontsize="medium",
    )
    return fig


def plot_tornado(sweep: xr.Dataset) -> Figure:
    """Tornado picture of a parameter sweep: change of the groan area per parameter.

    One row per parameter, sorted by the largest effect; a bar from 0 to the relative change
    of each tried value, labelled with the value (baseline value in brackets).
    """
    params = list(dict.fromkeys(str(p) for p in sweep["parameter"].values))
    rel = sweep["relative_change"].values
    vals = sweep["value"].values
    base = sweep["baseline_value"].values
    pnames = np.array([str(p) for p in sweep["parameter"].values])
    spans = {p: float(np.nanmax(np.abs(rel[pnames == p]), initial=0.0)) for p in params}
    params.sort(key=lambda p: spans[p])
    fig = Figure(figsize=(8.0, 1.2 + 0.55 * len(params)), layout="constrained")
    ax = fig.add_subplot()
    for row, p in enumerate(params):
        idx = np.flatnonzero(pnames == p)
        b = base[idx[0]]
        for i in idx:
            r = 100.0 * rel[i]
            if not math.isfinite(r):
                continue
            color = REGION_COLORS[2][0] if r < 0 else STICK_COLOR
            lower = vals[i] < b if math.isfinite(b) else True
            ax.barh(row, r, height=0.6, color=color, alpha=0.65 if lower else 0.95, ec="0.3")
            ax.annotate(
                f"{vals[i]:.3g}",
                (r, row),
                xytext=(4 if r >= 0 else -4, 0),
                textcoords="offset points",
                ha="left" if r >= 0 else "right",
                va="center",
                fontsize="small",
            )
    ax.axvline(0.0, color="0.2", lw=1.0)
    ax.set_yticks(
        np.arange(len(params)),
        [f"{p} ({base[np.flatnonzero(pnames == p)[0]]:.3g})" for p in params],
    )
    ax.set_xlabel("change of the groan area II + III against the baseline [%]")
    lim = max(5.0, 1.25 * 100.0 * max(spans.values(), default=0.0))
    ax.set_xlim(-lim, lim)
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_title(
        f"design sweep: {sweep.attrs.get('model_name', '')}, baseline groan area "
        f"{float(sweep['baseline_groan_area']):.3g} (green: less groan)",
        fontsize="medium",
    )
    return fig


def plot_excitation_study(ds: xr.Dataset) -> Figure:
    """Time-domain critical excitation amplitude over frequency, against the averaged model."""
    f = ds["frequency"].values
    crit = ds["critical_amplitude"].values
    lo = ds["bracket_low"].values
    hi = ds["bracket_high"].values
    direction = ds.attrs.get("excitation.direction", "")
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    ok = np.isfinite(crit)
    ax.errorbar(
        f[ok], crit[ok], yerr=[crit[ok] - lo[ok], hi[ok] - crit[ok]], fmt="o-",
        color=SLIP_COLOR, capsize=3, label="time domain: groan dies out above",
    )  # fmt: skip
    if (~ok).any():
        ax.plot(f[~ok], hi[~ok], "^", color=STICK_COLOR, ls="", label="groan persists up to")
    if direction == "out-of-plane":
        a = float(ds["averaged_amplitude_c12"])
        ax.axhline(a, color="0.3", ls="--", label=f"averaged, Eq. 6.7: alpha_c12 = {a:.3g}")
        ax.set_ylabel("relative normal-force amplitude $a_n$ [-]")
    else:
        b = float(ds.get("averaged_displacement_c12", xr.DataArray(math.nan)))
        if math.isfinite(b):
            ax.axhline(b, color="0.3", ls="--", label=f"averaged, Eq. 6.13: b_c12 = {b:.3g} m")
        ax.set_ylabel("in-plane displacement amplitude $b$ [m]")
        ax.set_yscale("log")
    ax.set_xscale("log")
    ax.set_xlabel("excitation frequency $f$ [Hz]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(
        f"{direction} excitation, time domain vs averaged: {ds.attrs.get('model_name', '')}",
        fontsize="medium",
    )
    return fig


def save_figure(fig: Figure, path, *, dpi: int = 150):
    """Save ``fig`` to ``path`` (format from the suffix)."""

    path = Path(path)
    show_in_units(fig).savefig(path, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    return path
