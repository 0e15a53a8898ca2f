"""Pictures of one simulation result (the Dataset of ``docs/dataset-schema.md``).

Time histories and phase portraits are coloured by the ``stick`` flag as in the thesis: stick
phases red, slip phases blue. Every function returns a :class:`matplotlib.figure.Figure` built
without pyplot, so nothing here touches pyplot's global state or needs a display; saving works
with any backend (``Agg`` included).

The numerical core never imports this module.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import scipy.ndimage
import scipy.signal
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from creepgroan.errors import ParameterError
from creepgroan.plot.units import show_in_units
from creepgroan.signals.spectrum import amplitude_spectrum, find_peaks
from creepgroan.signals.stft import spectrogram
from creepgroan.signals.stickslip import analysis_window

__all__ = [
    "SLIP_COLOR",
    "STICK_COLOR",
    "input_varies",
    "plot_phase_portrait",
    "plot_spectrogram",
    "plot_spectrum",
    "plot_time_histories",
    "save_simulation_plots",
]

#: Colour of stick phases (thesis: red).
STICK_COLOR = "tab:red"
#: Colour of slip phases (thesis: blue).
SLIP_COLOR = "tab:blue"

_SYMBOLS = {
    "torsion_angle": r"$\Delta\theta$",
    "torsion_rate": r"$\Delta\dot\theta$",
    "pad_displacement": r"$x$",
    "pad_velocity": r"$\dot x$",
    "pad_acceleration": r"$\ddot x$",
    "friction_force": r"$F_R$",
    "relative_velocity": r"$v$",
    "speed": r"$\Omega_0$",
    "normal_force": r"$N$",
    "pressure": r"$p$",
}

#: Short axis words of the variables that have a symbol (the Datasets' long names may
#: carry the symbol and formula again, which would repeat in a label and clip).
_WORDS = {
    "torsion_angle": "torsion angle",
    "torsion_rate": "torsion rate",
    "pad_displacement": "pad displacement",
    "pad_velocity": "pad velocity",
    "pad_acceleration": "pad acceleration",
    "friction_force": "friction force",
    "relative_velocity": "sliding velocity",
    "speed": "motor speed",
    "normal_force": "normal force",
    "pressure": "brake pressure",
}

_DPI = 150


# ---------------------------------------------------------------------------------------------
# helpers


def _units(da) -> str:
    units = str(da.attrs.get("units", "")).strip()
    if not units or units == "1":
        return ""
    # m/s^2 -> m/s$^{2}$ (mathtext superscript)
    out = []
    for part in units.split("^"):
        if out:
            digits = ""
            while part and (part[0].isdigit() or part[0] == "-"):
                digits, part = digits + part[0], part[1:]
            out.append(f"$^{{{digits}}}$" + part)
        else:
            out.append(part)
    return "".join(out)


def _label(ds, name: str) -> str:
    """Axis label 'long name  symbol [units]' of a variable."""
    da = ds[name]
    long_name = _WORDS.get(name) or str(da.attrs.get("long_name", name.replace("_", " ")))
    symbol = _SYMBOLS.get(name)
    units = _units(da)
    text = f"{long_name} {symbol}" if symbol else long_name
    return f"{text} [{units}]" if units else text


def _title(ds, what: str) -> str:
    name = str(ds.attrs.get("model_name", "")).strip()
    return f"{name}: {what}" if name else what


def _stick_flag(ds) -> np.ndarray | None:
    if "stick" not in ds:
        return None
    values = np.asarray(ds["stick"].values)
    if np.issubdtype(values.dtype, np.floating):
        return values > 0.5
    return values.astype(bool)


def _sample_rate(ds) -> float:
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size >= 2 and t[-1] > t[0]:
        return (t.size - 1) / (t[-1] - t[0])
    rate = ds.attrs.get("sample_rate")
    if rate is None:
        raise ParameterError("time", "needs at least two samples (or a sample_rate attribute)")
    return float(rate)


def _require(ds, *names: str) -> None:
    if "time" not in ds.dims:
        raise ParameterError("time", "the Dataset has no time dimension")
    for name in names:
        if name not in ds:
            raise ParameterError(name, f"the Dataset has no {name} variable")


def _sci(ax, axis: str = "y") -> None:
    """Scientific tick labels (with a x10^k offset) for very small or large values."""
    ax.ticklabel_format(axis=axis, style="sci", scilimits=(-3, 4), useMathText=True)


def _colored_line(ax, x: np.ndarray, y: np.ndarray, stick: np.ndarray | None, **kwargs):
    """Draw y(x) as a LineCollection, one polyline per stick/slip run (red/blue)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if stick is None or x.size < 2:
        segments = [np.column_stack((x, y))]
        colors = [SLIP_COLOR]
    else:
        edges = np.flatnonzero(stick[1:] != stick[:-1]) + 1
        starts = np.concatenate(([0], edges))
        # each run ends on the first point of the next one, so the curve stays connected
        stops = np.concatenate((edges + 1, [x.size]))
        segments = [np.column_stack((x[a:b], y[a:b])) for a, b in zip(starts, stops, strict=True)]
        colors = [STICK_COLOR if stick[a] else SLIP_COLOR for a in starts]
    lc = LineCollection(segments, colors=colors, **kwargs)
    ax.add_collection(lc)
    finite = np.isfinite(x) & np.isfinite(y)
    if np.any(finite):
        ax.update_datalim(np.column_stack((x[finite], y[finite])))
        ax.autoscale_view()
    return lc


def _stick_legend(ax, stick: np.ndarray | None, **kwargs) -> None:
    if stick is None:
        return
    handles = [
        Line2D([], [], color=STICK_COLOR, label="stick"),
        Line2D([], [], color=SLIP_COLOR, label="slip"),
    ]
    ax.legend(handles=handles, **kwargs)


def input_varies(ds, rtol: float = 1e-6) -> list[str]:
    """The inputs (``speed``, ``normal_force``) that change over the record.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result.
    rtol : float, default 1e-6
        An input varies when its peak-to-peak value exceeds ``rtol`` times its largest
        magnitude.

    Returns
    -------
    list of str
        Names of the varying inputs, in the order ``speed``, ``normal_force``.
    """
    out = []
    for name in ("speed", "normal_force"):
        if name not in ds or "time" not in ds[name].dims or ds[name].size < 2:
            continue
        v = np.asarray(ds[name].values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size >= 2 and np.ptp(v) > rtol * np.max(np.abs(v)):
            out.append(name)
    return out


# ---------------------------------------------------------------------------------------------
# figures


def plot_time_histories(ds, *, time_range: tuple[float, float] | None = None) -> Figure:
    """Stacked time histories, coloured by stick (red) and slip (blue).

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result with ``torsion_angle`` [rad], ``torsion_rate`` [rad/s] and, where
        present, ``pad_acceleration`` [m/s^2] and ``friction_force`` [N].
    time_range : (float, float), optional
        Plot only this interval [s]; default the whole record.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per variable, sharing the time axis [s].
    """
    _require(ds, "torsion_angle")
    if time_range is not None:
        ds = ds.sel(time=slice(*time_range))
    names = [
        n
        for n in ("torsion_angle", "torsion_rate", "pad_acceleration", "friction_force")
        if n in ds
    ]
    stick = _stick_flag(ds)
    t = np.asarray(ds["time"].values, dtype=float)
    fig = Figure(figsize=(9.0, 1.9 + 1.7 * len(names)), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        _colored_line(ax, t, ds[name].values, stick, linewidths=0.8)
        ax.set_ylabel(_label(ds, name))
        ax.grid(True, alpha=0.3)
        _sci(ax)
    if t.size:
        axes[-1].set_xlim(t[0], t[-1])
    axes[-1].set_xlabel("time $t$ [s]")
    fig.align_ylabels(axes)
    _stick_legend(axes[0], stick, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle(_title(ds, "time histories"))
    return fig


def plot_phase_portrait(ds) -> Figure:
    """Phase portraits: the shaft's (and the pad's, if present) limit cycle.

    The first half of the record (the transient) is drawn thin and grey, the analysed second
    half coloured by stick (red) and slip (blue).

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result with ``torsion_angle`` [rad] and ``torsion_rate`` [rad/s]; with
        ``pad_displacement`` [m] and ``pad_velocity`` [m/s] a second panel shows the pad.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require(ds, "torsion_angle", "torsion_rate")
    pairs = [("torsion_angle", "torsion_rate", "shaft")]
    if "pad_displacement" in ds and "pad_velocity" in ds:
        pairs.append(("pad_displacement", "pad_velocity", "pad"))
    fig = Figure(figsize=(5.2 * len(pairs), 4.6), layout="constrained")
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    half = analysis_window(ds)
    transient = ds.isel(time=slice(0, half.start + 1))
    steady = ds.isel(time=half)
    stick = _stick_flag(steady)
    for ax, (xname, yname, what) in zip(axes, pairs, strict=True):
        ax.plot(
            transient[xname].values,
            transient[yname].values,
            color="0.7",
            linewidth=0.5,
            label="transient",
        )
        _colored_line(ax, steady[xname].values, steady[yname].values, stick, linewidths=1.0)
        ax.set_xlabel(_label(ds, xname))
        ax.set_ylabel(_label(ds, yname))
        ax.set_title(what)
        ax.grid(True, alpha=0.3)
        _sci(ax, "both")
    handles = [Line2D([], [], color="0.7", linewidth=0.5, label="transient (1st half)")]
    if stick is not None:
        handles += [
            Line2D([], [], color=STICK_COLOR, label="stick"),
            Line2D([], [], color=SLIP_COLOR, label="slip"),
        ]
    else:
        handles.append(Line2D([], [], color=SLIP_COLOR, label="2nd half"))
    axes[0].legend(handles=handles, loc="best", fontsize="small")
    fig.suptitle(_title(ds, "phase portrait"))
    return fig


def plot_spectrum(
    ds,
    *,
    max_frequency: float = 500.0,
    n_peaks: int = 4,
    window: str = "hann",
) -> Figure:
    """Amplitude spectra of the torsion rate and of the pad acceleration (if present).

    Computed over the analysed second half of the record (:func:`amplitude_spectrum`, linear
    detrend), with the largest peaks marked and labelled with their frequencies.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result with ``torsion_rate`` [rad/s] (and ``pad_acceleration`` [m/s^2]).
    max_frequency : float, default 500
        Upper end of the frequency axis [Hz] (creep groan lies below 500 Hz).
    n_peaks : int, default 4
        Number of peaks labelled per spectrum.
    window : str, default ``"hann"``
        Window of the spectra.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require(ds, "torsion_rate")
    names = [n for n in ("torsion_rate", "pad_acceleration") if n in ds]
    fs = _sample_rate(ds)
    fmax = min(float(max_frequency), fs / 2.0)
    steady = ds.isel(time=analysis_window(ds))
    fig = Figure(figsize=(9.0, 1.2 + 2.8 * len(names)), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        x = np.asarray(steady[name].values, dtype=float)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel(f"spectrum of {_label(ds, name)}", fontsize="small")
        if x.size < 2 or not np.all(np.isfinite(x)):
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
            continue
        freq, amp = amplitude_spectrum(x, fs, window=window)
        keep = freq <= fmax
        ax.plot(freq[keep], amp[keep], color=SLIP_COLOR, linewidth=0.9)
        pf, pa = find_peaks(freq[keep], amp[keep], n=n_peaks, min_separation=2.0)
        ax.plot(pf, pa, "v", color=STICK_COLOR, markersize=5)
        for f, a in zip(pf, pa, strict=True):
            ax.annotate(
                f"{f:.1f} Hz",
                (f, a),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize="small",
            )
        top = float(np.max(amp[keep])) if np.any(keep) else 1.0
        ax.set_ylim(0.0, 1.15 * top if top > 0 else 1.0)
        _sci(ax)
    axes[-1].set_xlim(0.0, fmax)
    axes[-1].set_xlabel("frequency $f$ [Hz]")
    t = np.asarray(steady["time"].values, dtype=float)
    span = f" ({t[0]:.3g} s to {t[-1]:.3g} s)" if t.size else ""
    # "amplitude" here is a sine's amplitude, half its peak-to-peak (the summaries give the
    # peak-to-peak of the record)
    fig.suptitle(_title(ds, f"amplitude spectra{span}: sine amplitudes, half peak-to-peak"))
    return fig


def _default_window_length(duration: float) -> float:
    """A few seconds for slow ramps (the thesis used 6.3 s), shorter for short records."""
    return max(duration / 16.0, min(1.0, duration / 4.0))


def _moving_equilibrium(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over ``n`` samples; straight-line fits over the first/last ``n``.

    The line fits keep a ramped equilibrium unbiased near the ends of the record, where a
    centred window does not fit.
    """
    n = min(max(int(n), 1), x.size)
    if n < 3:
        return x.copy()
    out = scipy.ndimage.uniform_filter1d(x, size=n, mode="nearest")
    half = n // 2
    k = np.arange(n, dtype=float)
    head = np.polynomial.polynomial.polyfit(k, x[:n], 1)
    tail = np.polynomial.polynomial.polyfit(k, x[-n:], 1)
    out[:half] = np.polynomial.polynomial.polyval(k[:half], head)
    out[x.size - half :] = np.polynomial.polynomial.polyval(k[n - half :], tail)
    return out


def plot_spectrogram(
    ds,
    window_length: float | None = None,
    *,
    max_frequency: float = 200.0,
    dynamic_range: float = 40.0,
    overlap: float = 0.75,
) -> Figure:
    """Short-time Fourier transform of the torsion angle's vibration (thesis Fig. 3.24/3.25).

    The upper panel shows the equilibrium-free torsion angle ``dtheta - dtheta_eq`` (blue)
    and the varying inputs (red); the lower panel its spectrogram (Hamming window), in dB
    relative to its largest value. The equilibrium ``dtheta_eq(t)`` is estimated by a centred
    moving mean over one STFT window (a straight-line fit over the first and last window);
    each STFT slice is linearly detrended in addition.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result with ``torsion_angle`` [rad] (and ``speed`` [rad/s] /
        ``normal_force`` [N]).
    window_length : float, optional
        STFT window [s]. Default: ``max(duration / 16, min(1 s, duration / 4))``.
    max_frequency : float, default 200
        Upper end of the frequency axis [Hz]; the signal is low-pass filtered and decimated to
        about 2.5 times this before the STFT.
    dynamic_range : float, default 40
        Colour range below the maximum [dB] (the Hamming window's side lobes lie at -43 dB).
    overlap : float, default 0.75
        Overlap of consecutive STFT windows (fraction).

    Returns
    -------
    matplotlib.figure.Figure
    """
    _require(ds, "torsion_angle")
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size < 8:
        raise ParameterError("time", f"too few samples for a spectrogram ({t.size})")
    fs = _sample_rate(ds)
    duration = t[-1] - t[0]
    if window_length is None:
        window_length = _default_window_length(duration)
    angle = np.asarray(ds["torsion_angle"].values, dtype=float)

    vibration = angle - _moving_equilibrium(angle, round(window_length * fs))

    # low-pass and decimate: the STFT only needs frequencies up to max_frequency
    q = max(1, math.floor(fs / (2.5 * max_frequency)))
    x = scipy.signal.resample_poly(vibration, 1, q) if q > 1 else vibration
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

    fig = Figure(figsize=(9.0, 6.8), layout="constrained")
    ax_t, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=(1.0, 1.6))
    ax_t.plot(t, vibration, color=SLIP_COLOR, linewidth=0.5)
    ax_t.set_ylabel(r"$\Delta\tilde\theta = \Delta\theta - \Delta\theta_{eq}$ [rad]")
    ax_t.grid(True, alpha=0.3)
    _sci(ax_t)
    varying = input_varies(ds)
    handles = [Line2D([], [], color=SLIP_COLOR, label=r"$\Delta\tilde\theta$")]
    twin = ax_t
    for i, name in enumerate(varying):
        twin = ax_t.twinx()
        if i:
            twin.spines.right.set_position(("axes", 1.0 + 0.12 * i))
        color = STICK_COLOR if i == 0 else "tab:orange"
        twin.plot(t, ds[name].values, color=color, linewidth=1.2)
        twin.set_ylabel(_label(ds, name), color=color)
        twin.tick_params(axis="y", colors=color)
        handles.append(Line2D([], [], color=color, label=_SYMBOLS.get(name, name)))
    ax_t.legend(handles=handles, loc="upper left", fontsize="small")

    draw_spectrogram(
        fig,
        ax_s,
        spec,
        dynamic_range=dynamic_range,
        max_frequency=min(max_frequency, fs_q / 2.0),
        time_range=(t[0], t[-1]),
        title="STFT",
    )
    fig.suptitle(_title(ds, "spectrogram of the torsion angle"))
    return fig


def save_simulation_plots(
    ds,
    directory: str | Path,
    *,
    dpi: int = _DPI,
    formats: Sequence[str] = ("png",),
    time_range: tuple[float, float] | None = None,
) -> list[Path]:
    """Write the standard pictures of a simulation into a directory.

    Writes ``time_histories``, ``phase_portrait`` and ``spectrum``, and ``spectrogram`` only
    when an input (``speed`` or ``normal_force``) varies in time (:func:`input_varies`).

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result.
    directory : str or pathlib.Path
        Output directory; created if missing, existing files are overwritten.
    dpi : int, default 150
        Resolution of raster formats [dots per inch].
    formats : sequence of str, default ``("png",)``
        File formats (extensions) to write each picture in.
    time_range : (float, float), optional
        Draw every picture of this interval [s] only; default the whole record.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order above.
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    if time_range is not None:
        ds = ds.sel(time=slice(*time_range))
        if ds.sizes["time"] < 16:
            raise ParameterError(
                "--time-range", f"{time_range[0]:g}:{time_range[1]:g} s holds too few samples"
            )
    makers = [
        ("time_histories", plot_time_histories),
        ("phase_portrait", plot_phase_portrait),
        ("spectrum", plot_spectrum),
    ]
    if input_varies(ds):
        makers.append(("spectrogram", plot_spectrogram))
    written: list[Path] = []
    for stem, make in makers:
        fig = show_in_units(make(ds))
        for fmt in formats:
            path = out / f"{stem}.{fmt.lstrip('.')}"
            fig.savefig(path, dpi=dpi)
            written.append(path)
    return written


def draw_spectrogram(
    fig: Figure,
    ax,
    spec,
    *,
    dynamic_range: float,
    max_frequency: float,
    time_range: tuple[float, float],
    title: str,
) -> None:
    """Draw an STFT (``signals.stft.spectrogram`` output) in dB re its peak into ``ax``.

    Parameters
    ----------
    spec : xarray.DataArray
        Dims ``frequency`` [Hz] and ``time`` [s]; attributes ``window_length`` [s], ``overlap``.
    dynamic_range : float
        Shown range below the peak [dB].
    max_frequency : float
        Upper frequency limit [Hz].
    time_range : (float, float)
        Time axis limits [s].
    title : str
        Start of the axes title (window and overlap are appended).
    """
    amp = spec.values
    peak = float(np.max(amp)) if amp.size else 0.0
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(amp / peak) if peak > 0 else np.zeros_like(amp)
    f = spec["frequency"].values
    ts = spec["time"].values
    df = f[1] - f[0] if f.size > 1 else 1.0
    dt = ts[1] - ts[0] if ts.size > 1 else float(spec.attrs["window_length"])
    image = ax.imshow(
        db,
        origin="lower",
        aspect="auto",
        interpolation="nearest",
        extent=(ts[0] - dt / 2, ts[-1] + dt / 2, f[0] - df / 2, f[-1] + df / 2),
        vmin=-abs(dynamic_range),
        vmax=0.0,
        cmap="viridis",
    )
    cbar = fig.colorbar(image, ax=ax, pad=0.01)
    cbar.set_label(f"amplitude [dB re {peak:.3g} rad]")
    ax.set_ylim(0.0, max_frequency)
    ax.set_ylabel("frequency $f$ [Hz]")
    ax.set_xlabel("time $t$ [s]")
    ax.set_xlim(*time_range)
    ax.set_title(
        f"{title}, Hamming window {spec.attrs['window_length']:.3g} s, "
        f"overlap {spec.attrs['overlap']:.0%}",
        fontsize="medium",
    )
