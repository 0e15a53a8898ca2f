"""`creepgroan simulate` end to end: acceptance figures, outputs, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.cli.main import main
from creepgroan.signals.spectrum import amplitude_spectrum, find_peaks


def _one_error_line(capsys, where: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and f"{where}:" in err[0], err[0]
    assert "Traceback" not in err[0]
    return err[0]


def test_idealized_brake_groans_at_the_measured_frequency(tmp_path, capsys):
    """Thesis 2.1: 0.2 rad/s, 9 bar, stick-slip at 36.25 Hz (acceptance: within 3 %)."""
    out = tmp_path / "ideal.nc"
    plots = tmp_path / "plots"
    run = ["simulate", "idealized-brake", "--speed", "0.2", "--pressure", "9", "--duration", "2"]
    code = main([*run, "--out", str(out), "--plots", str(plots)])
    assert code == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("stick-slip: yes")
    freq = float(line.split("frequency:")[1].split("Hz")[0])
    assert abs(freq - 36.25) / 36.25 < 0.03
    ds = cg.read_netcdf(out)
    assert ds.sizes["time"] == 40001 and ds.time.attrs["units"] == "s"
    for name, unit in [
        ("torsion_angle", "rad"),
        ("torsion_rate", "rad/s"),
        ("pad_displacement", "m"),
        ("pad_velocity", "m/s"),
        ("pad_acceleration", "m/s^2"),
        ("friction_force", "N"),
        ("relative_velocity", "m/s"),
        ("bristle_deflection", "m"),
        ("speed", "rad/s"),
        ("normal_force", "N"),
        ("pressure", "bar"),
    ]:
        assert ds[name].attrs["units"] == unit
    assert ds.stick.dtype == bool and 0.0 < float(ds.stick.mean()) < 0.5
    np.testing.assert_allclose(ds.normal_force.values, 9e5 * ds.attrs["brake.pressure_area"])
    assert "[friction]" in ds.attrs["model_toml"]
    pngs = sorted(p.name for p in plots.glob("*.png"))
    assert pngs == ["phase_portrait.png", "spectrum.png", "time_histories.png"]


def test_real_brake_groans_near_30_hz_with_its_second_harmonic():
    """Thesis 2.2 / 5.4: 0.31 rad/s, 8 bar: 30 Hz measured, with a peak at 60 Hz."""
    ds = cg.simulate(cg.load_preset("real-brake"), 2.0, speed=0.31, pressure=8.0, rtol=1e-7)
    late = ds.torsion_rate.values[ds.time.values >= 1.0]
    f, a = amplitude_spectrum(late, 20_000.0)
    peaks, amps = find_peaks(f, a, n=6, min_prominence=0.01 * a.max())
    f0 = peaks[0]
    assert abs(f0 - 30.0) / 30.0 < 0.10  # 32.2 Hz: the shaft of Eq. 5.23 alone is 32.5 Hz
    second = [p for p in peaks if abs(p - 2 * f0) < 1.0]
    assert second, peaks
    assert amps[list(peaks).index(second[0])] > 0.02 * amps[0]


@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["no-such-preset"], "no-such-preset"),
        (["/nonexistent/brake.toml"], "/nonexistent/brake.toml"),
        (["idealized-brake", "--duration", "0"], "--duration"),
        (["idealized-brake", "--duration", "nan"], "--duration"),
        (["idealized-brake", "--speed", "fast"], "--speed"),
        (["idealized-brake", "--speed", "-1"], "--speed"),
        (["idealized-brake", "--pressure", "1:2:3"], "--pressure"),
        (["idealized-brake", "--sample-rate", "0"], "--sample-rate"),
        (["idealized-brake", "--initial", "moving"], "--initial"),
        (["idealized-brake", "--solver", "euler"], "--solver"),
        (["idealized-brake", "--set", "shaft.inertia=0"], "shaft.inertia"),
        (["idealized-brake", "--set", "shaft.inertia=-2"], "shaft.inertia"),
        (["idealized-brake", "--set", "friction.mu_static=2.5"], "friction.mu_static"),
        (["idealized-brake", "--set", "shaft.damping='2 kg'"], "shaft.damping"),
        (["idealized-brake", "--set", "shaft.stifness=3"], "--set shaft.stifness"),
        (["idealized-brake", "--out", "/nonexistent/dir/x.nc"], "--out"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_output(args, where, capsys, tmp_path):
    out = tmp_path / "x.nc"
    extra = [] if "--out" in args else ["--out", str(out)]
    code = main(["simulate", *args, *extra])
    assert code == 2
    _one_error_line(capsys, where)
    assert not out.exists()
    assert not list(tmp_path.iterdir())  # no temporary file left either


def test_nan_in_a_model_file_is_refused(tmp_path, capsys):
    text = cg.io.presets.preset_text("idealized-brake").replace("inertia = 0.2025", "inertia = nan")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["simulate", str(path), "--duration", "0.01"]) == 2
    _one_error_line(capsys, str(path))


def test_swapped_friction_coefficients_warn_but_run(capsys):
    swap = ["--set", "friction.mu_static=0.3", "--set", "friction.mu_dynamic=0.35"]
    code = main(["simulate", "idealized-brake", "--duration", "0.05", *swap])
    assert code == 0
    captured = capsys.readouterr()
    assert "swapped" in captured.err
    assert captured.out.startswith("stick-slip: no")


def test_speed_ramp_writes_a_spectrogram(tmp_path, capsys):
    plots = tmp_path / "p"
    run = ["simulate", "idealized-brake", "--speed", "0.1:0.3", "--duration", "1"]
    code = main([*run, "--plots", str(plots), "--sample-rate", "5000"])
    assert code == 0
    assert (plots / "spectrogram.png").stat().st_size > 0
    capsys.readouterr()


def test_rosenbrock_solver_gives_the_same_groan():
    """The Rodas4 kernel (benchmark's fastest) and Radau agree on the thesis' operating point."""
    from creepgroan.solvers.smooth import Rodas4

    model = cg.load_preset("idealized-brake")
    a = cg.simulate(model, 0.5, rtol=1e-8)
    b = cg.simulate(model, 0.5, rtol=1e-8, solver=Rodas4())
    assert b.attrs["solver"] == "rodas4" and a.attrs["solver"] == "radau"
    ptp = float(np.ptp(a.torsion_angle.values))
    assert float(np.max(np.abs(a.torsion_angle.values - b.torsion_angle.values))) < 1e-4 * ptp
