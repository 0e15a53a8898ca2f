"""The picture of a ramp experiment (thesis Fig. 3.24/3.25, 4.10/4.12, 5.11).

Upper panel: the torsion oscillation ``dtheta - dtheta_eq`` (blue) and the ramped input (red,
second axis) over time, the detected critical points marked on the input and labelled, the
Hopf point from the eigenvalues as a dashed line, detected groan shaded. Lower panel: the
short-time Fourier transform of the torsion oscillation (Hamming window, as in the thesis) by
:func:`creepgroan.signals.stft.spectrogram`, in dB relative to its largest value.

Built without pyplot (a :class:`matplotlib.figure.Figure`), like :mod:`creepgroan.plot.simulation`.
The numerical core never imports this module.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from creepgroan.errors import ParameterError
from creepgroan.plot.simulation import SLIP_COLOR, STICK_COLOR, draw_spectrogram
from creepgroan.signals.stft import spectrogram

__all__ = ["default_window_length", "plot_ramp"]

_INPUT_LABELS = {
    "pressure": r"brake pressure $p$ [bar]",
    "speed": r"motor speed $\Omega_0$ [rad/s]",
    "normal_force": r"normal force $N$ [N]",
}

_UNITS = {"speed": "rad/s", "pressure": "bar", "normal_force": "N"}

_CRITICAL_TEX = {
    "p_c23": r"$p_{c23}$",
    "p_c12": r"$p_{c12}$",
    "Omega_c23": r"$\Omega_{c23}$",
    "Omega_c12": r"$\Omega_{c12}$",
    "N_c23": r"$N_{c23}$",
    "N_c12": r"$N_{c12}$",
}


def default_window_length(duration: float) -> float:
    """STFT window [s]: the thesis' 6.3 s for long ramps, ``duration / 16`` for shorter ones."""
    return float(min(6.3, max(duration / 16.0, 0.25)))


def _intervals(t: np.ndarray, flag: np.ndarray) -> list[tuple[float, float]]:
    if flag.size == 0:
        return []
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    return [(t[a], t[b - 1]) for a, b in zip(starts, stops, strict=True) if flag[a]]


def plot_ramp(
    result,
    *,
    window_length: float | None = None,
    max_frequency: float = 120.0,
    dynamic_range: float = 40.0,
    overlap: float = 0.75,
) -> Figure:
    """Torsion oscillation, ramped input and critical points over its STFT.

    Parameters
    ----------
    result : creepgroan.analysis.ramps.RampResult
    window_length : float, optional
        STFT window [s]; default :func:`default_window_length` of the record (the thesis used a
        Hamming window of 6.3 s).
    max_frequency : float, default 120
        Upper end of the frequency axis [Hz] (stick-slip near 36 Hz and its second harmonic).
    dynamic_range : float, default 40
        Colour range below the maximum [dB].
    overlap : float, default 0.75
        Overlap of consecutive STFT windows.

    Returns
    -------
    matplotlib.figure.Figure
    """
    ds = result.dataset
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size < 8:
        raise ParameterError("time", f"too few samples for a ramp picture ({t.size})")
    fs = (t.size - 1) / (t[-1] - t[0])
    oscillation = ds["torsion_angle"].values - ds["torsion_equilibrium"].values
    value = result.ramp_value(t)
    duration = t[-1] - t[0]
    if window_length is None:
        window_length = default_window_length(duration)
    if window_length > duration:
        raise ParameterError(
            "window_length", f"{window_length:g} s is longer than the record ({duration:g} s)"
        )

    fig = Figure(figsize=(9.5, 7.2), layout="constrained")
    ax_t, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=(1.0, 1.25))

    for a, b in _intervals(t, np.asarray(result.groan, dtype=bool)):
        ax_t.axvspan(a, b, color="0.85", linewidth=0, zorder=0)
    ax_t.plot(t, oscillation, color=SLIP_COLOR, linewidth=0.4)
    ax_t.set_ylabel(r"$\Delta\tilde\theta = \Delta\theta - \Delta\theta_{eq}$ [rad]")
    ax_t.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
    ax_t.grid(True, alpha=0.3)
    ax_t.set_zorder(1)
    ax_t.patch.set_visible(False)

    ax_in = ax_t.twinx()
    ax_in.plot(t, value, color=STICK_COLOR, linewidth=1.3)
    ax_in.set_ylabel(_INPUT_LABELS[result.quantity], color=STICK_COLOR)
    ax_in.tick_params(axis="y", colors=STICK_COLOR)
    if math.isfinite(result.hopf):
        ax_in.axhline(result.hopf, color=STICK_COLOR, linestyle="--", linewidth=0.8, alpha=0.7)
    for key, v in result.critical.items():
        tc = result.critical_time[key]
        if not math.isfinite(v):
            continue
        ax_in.plot([tc], [v], "o", color="black", markerfacecolor=STICK_COLOR, markersize=7)
        up = result.quantity != "speed" and key.endswith("c23")
        ax_in.annotate(
            f"{_CRITICAL_TEX.get(key, key)} = {v:.3g} {result.units}",
            (tc, v),
            xytext=(8, 8 if up else -14),
            textcoords="offset points",
            fontsize="small",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6", "alpha": 0.9},
        )
        ax_s.axvline(tc, color="white", linestyle=":", linewidth=1.0)
    handles = [
        Line2D([], [], color=SLIP_COLOR, label=r"$\Delta\tilde\theta$"),
        Line2D([], [], color=STICK_COLOR, label=result.quantity.replace("_", " ")),
        Patch(color="0.85", label="groan detected"),
    ]
    if math.isfinite(result.hopf):
        handles.append(
            Line2D(
                [],
                [],
                color=STICK_COLOR,
                linestyle="--",
                linewidth=0.8,
                label=f"Hopf (eigenvalues) {result.hopf:.3g} {result.units}",
            )
        )
    ax_t.legend(handles=handles, loc="upper left", fontsize="small", framealpha=0.9)

    # STFT of the oscillation, after low-pass decimation to about 2.5 x max_frequency
    q = max(1, math.floor(fs / (2.5 * max_frequency)))
    x = scipy.signal.resample_poly(oscillation, 1, q) if q > 1 else oscillation
    fs_q = fs / q
    spec = spectrogram(
        x,
        fs_q,
        window_length,
        overlap=overlap,
        window="hamming",
        max_frequency=max_frequency,
        t0=t[0],
        units="rad",
    )
    draw_spectrogram(
        fig,
        ax_s,
        spec,
        dynamic_range=dynamic_range,
        max_frequency=min(max_frequency, fs_q / 2.0),
        time_range=(t[0], t[-1]),
        title="STFT of the torsion oscillation",
    )
    name = str(ds.attrs.get("model_name", "")).strip()
    fixed_units = _UNITS[result.fixed_quantity]
    what = (
        f"{result.quantity.replace('_', ' ')} ramp {result.low:g} -> {result.high:g} -> "
        f"{result.low:g} {result.units} ({result.ramp_time:g} s per leg), "
        f"{result.fixed_quantity.replace('_', ' ')} {result.fixed:g} {fixed_units}"
    )
    fig.suptitle(f"{name}: {what}" if name else what)
    return fig
