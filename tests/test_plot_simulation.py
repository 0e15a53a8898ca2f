"""Pictures of a simulation result: files are written, figures are labelled."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from creepgroan.plot.simulation import (
    SLIP_COLOR,
    STICK_COLOR,
    input_varies,
    plot_phase_portrait,
    plot_spectrogram,
    plot_spectrum,
    plot_time_histories,
    save_simulation_plots,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def synthetic_dataset(
    *,
    pad: bool = True,
    ramp: bool = False,
    duration: float = 1.0,
    sample_rate: float = 5_000.0,
    frequency: float = 36.0,
) -> xr.Dataset:
    """Stick-slip of the shaft (linear rise in stick, half-cosine in slip), a ringing pad."""
    t = np.arange(round(duration * sample_rate)) / sample_rate
    if ramp:  # frequency and equilibrium follow a ramped normal force
        force = np.linspace(2.0, 10.0, t.size)
        phase = np.cumsum(frequency * (1.2 - 0.04 * force)) / sample_rate
    else:
        force = np.full(t.size, 6.0)
        phase = frequency * t
    cycle = np.mod(phase, 1.0)
    share = 0.3
    stick = cycle < share
    amplitude = 1.2e-4
    s = (cycle - share) / (1.0 - share)
    angle = np.where(
        stick, -amplitude + 2.0 * amplitude * cycle / share, amplitude * np.cos(np.pi * s)
    )
    angle = angle + 5.0e-4 * force / 6.0
    rate = np.gradient(angle, t)
    speed = np.full(t.size, 0.2)
    friction = np.where(stick, 1.6 + 0.2 * cycle / share, 1.6)
    data = {
        "torsion_angle": ("time", angle, {"units": "rad", "long_name": "torsion angle"}),
        "torsion_rate": ("time", rate, {"units": "rad/s", "long_name": "torsion rate"}),
        "friction_force": ("time", friction, {"units": "N", "long_name": "friction force"}),
        "stick": (
            "time",
            stick.astype(np.int8),
            {"flag_values": [0, 1], "flag_meanings": "slip stick"},
        ),
        "speed": ("time", speed, {"units": "rad/s", "long_name": "motor speed"}),
        "normal_force": ("time", force, {"units": "N", "long_name": "normal force"}),
    }
    if pad:
        slip_time = np.mod(phase - share, 1.0) / frequency  # time since the last slip onset
        x = 2e-6 * np.exp(-slip_time / 0.004) * np.sin(2.0 * np.pi * 146.0 * slip_time)
        xdot = np.gradient(x, t)
        data["pad_displacement"] = ("time", x, {"units": "m", "long_name": "pad displacement"})
        data["pad_velocity"] = ("time", xdot, {"units": "m/s", "long_name": "pad velocity"})
        data["pad_acceleration"] = (
            "time",
            np.gradient(xdot, t),
            {"units": "m/s^2", "long_name": "pad acceleration"},
        )
    return xr.Dataset(
        data,
        coords={"time": ("time", t, {"units": "s", "long_name": "time"})},
        attrs={
            "model_name": "synthetic brake",
            "structure": "two-dof" if pad else "one-dof",
            "sample_rate": sample_rate,
        },
    )


def _assert_pngs(paths, names):
    assert [p.name for p in paths] == names
    for p in paths:
        assert p.is_file()
        data = p.read_bytes()
        assert len(data) > 10_000
        assert data.startswith(PNG_MAGIC)


@pytest.mark.parametrize("pad", [True, False])
def test_save_simulation_plots_constant_inputs(tmp_path, pad):
    ds = synthetic_dataset(pad=pad)
    assert input_varies(ds) == []
    paths = save_simulation_plots(ds, tmp_path / "plots")
    _assert_pngs(paths, ["time_histories.png", "phase_portrait.png", "spectrum.png"])
    assert not (tmp_path / "plots" / "spectrogram.png").exists()


def test_save_simulation_plots_ramped_input_adds_spectrogram(tmp_path):
    ds = synthetic_dataset(ramp=True, duration=4.0)
    assert input_varies(ds) == ["normal_force"]
    paths = save_simulation_plots(ds, tmp_path)
    _assert_pngs(
        paths, ["time_histories.png", "phase_portrait.png", "spectrum.png", "spectrogram.png"]
    )


def test_time_histories_axes_colours_and_labels():
    ds = synthetic_dataset(pad=True)
    fig = plot_time_histories(ds)
    assert isinstance(fig, Figure)
    axes = fig.axes
    assert len(axes) == 4
    labels = [ax.get_ylabel() for ax in axes]
    assert labels[0].endswith("[rad]") and labels[1].endswith("[rad/s]")
    assert "pad acceleration" in labels[2] and "$^{2}$" in labels[2]
    assert labels[3].endswith("[N]")
    assert axes[-1].get_xlabel().endswith("[s]")
    assert "synthetic brake" in fig.get_suptitle()
    lc = next(c for c in axes[0].collections if isinstance(c, LineCollection))
    colors = {tuple(np.round(c, 3)) for c in lc.get_colors()}
    assert len(colors) == 2  # stick and slip
    # without pad variables: three axes
    assert len(plot_time_histories(synthetic_dataset(pad=False)).axes) == 3
    fig = plot_time_histories(ds, time_range=(0.5, 0.6))
    assert fig.axes[0].get_xlim()[0] >= 0.5


def test_phase_portrait_and_spectrum_panels():
    ds = synthetic_dataset(pad=True)
    fig = plot_phase_portrait(ds)
    assert len(fig.axes) == 2
    assert fig.axes[0].get_xlabel().endswith("[rad]")
    assert fig.axes[1].get_ylabel().endswith("[m/s]")
    assert len(plot_phase_portrait(synthetic_dataset(pad=False)).axes) == 1

    fig = plot_spectrum(ds)
    assert len(fig.axes) == 2
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any(t.startswith("36.0 Hz") for t in texts)
    assert fig.axes[-1].get_xlabel() == "frequency $f$ [Hz]"
    assert len(plot_spectrum(synthetic_dataset(pad=False)).axes) == 1


def test_spectrogram_figure():
    ds = synthetic_dataset(ramp=True, duration=4.0)
    fig = plot_spectrogram(ds, window_length=0.5)
    assert "spectrogram" in fig.get_suptitle()
    assert "Hamming" in fig.axes[1].get_title()
    assert fig.axes[1].get_ylabel() == "frequency $f$ [Hz]"


def test_colour_constants_follow_the_thesis():
    assert "red" in STICK_COLOR and "blue" in SLIP_COLOR
