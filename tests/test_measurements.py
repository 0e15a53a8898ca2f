"""Measurement files: every reader round-trips a synthetic recording; units, channel maps, errors.

The reference is the noise-free simulation: a recording written with ``noise`` and read back must
differ from it by white noise of standard deviation ``noise * std(channel)`` (the documented
noise model), after the units of the file were converted back.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import creepgroan
import creepgroan.cli.main
from creepgroan.errors import ParameterError
from creepgroan.io.channels import (
    ChannelMap,
    ChannelSpec,
    dumps_channel_map,
    loads_channel_map,
)
from creepgroan.io.measurements import (
    UnscaledDataWarning,
    convert_values,
    read_frf,
    read_measurement,
    read_raw,
)
from creepgroan.io.synthetic import (
    RIG_STRAIN_FACTOR,
    Recorded,
    add_noise,
    noise_level,
    write_frf_uff,
    write_recording,
    write_rig_recording,
)

CHANNELS = ("torsion_angle", "torsion_rate", "pad_acceleration", "pressure", "speed")


@pytest.fixture(scope="module")
def sim():
    """Coulomb 2-DOF stick-slip, 0.1 s (switch method: fast)."""
    model = creepgroan.load_preset("idealized-brake-coulomb")
    return creepgroan.simulate(model, 0.1, speed=0.1, pressure=9.0)


def _check_noise(ds, sim, names, noise=0.01):
    for name in names:
        truth = sim[name].values
        resid = ds[name].values - truth
        sigma = noise_level(truth, noise)
        assert ds[name].attrs["units"] == sim[name].attrs["units"] or name == "pressure"
        # the residual is the added white noise: std within 5 %, mean within 4 standard errors
        assert np.std(resid) == pytest.approx(sigma, rel=0.05), name
        assert abs(np.mean(resid)) < 4 * sigma / math.sqrt(resid.size), name


@pytest.mark.parametrize(
    ("suffix", "fmt"),
    [
        (".csv", None),
        (".h5", None),
        (".tdms", None),
        (".uff", None),
        (".uff", "uff58b"),
        (".nc", None),
    ],
)
def test_every_reader_round_trips_a_noisy_recording(tmp_path, sim, suffix, fmt):
    path = tmp_path / f"rec{suffix}"
    write_recording(sim, path, fmt, noise=0.01, seed=7)
    ds = read_measurement(path)
    assert set(ds.data_vars) == set(CHANNELS)
    assert ds.attrs["sample_rate"] == pytest.approx(20_000.0, rel=1e-9)
    np.testing.assert_allclose(ds["time"].values, sim["time"].values, rtol=0, atol=1e-9)
    _check_noise(ds, sim, CHANNELS)


@pytest.mark.parametrize("suffix", [".csv", ".h5", ".tdms", ".uff", ".nc"])
def test_noise_free_recordings_are_exact(tmp_path, sim, suffix):
    path = tmp_path / f"exact{suffix}"
    write_recording(sim, path, noise=0.0)
    ds = read_measurement(path)
    for name in CHANNELS:
        # CSV and ASCII UFF store 10-12 significant digits
        np.testing.assert_allclose(ds[name].values, sim[name].values, rtol=1e-9, atol=1e-15)


def test_csv_units_are_converted(tmp_path):
    """Hand-written values: 2 mrad, 0.9 MPa, 60 rpm and 1/min, 1 g, 2 ms steps."""
    path = tmp_path / "units.csv"
    rows = [f"{2 * k},{2.0 + k},0.9,60,30,1" for k in range(8)]
    header = (
        "t [ms],torsion_angle [mrad],pressure [MPa],speed [rpm],motor [1/min],pad_acceleration [g]"
    )
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    cmap = loads_channel_map(
        '[channels]\ntorsion_angle = "torsion_angle"\npressure = "pressure"\n'
        'speed = "speed"\npad_acceleration = "pad_acceleration"\n'
        'normal_force = { channel = "motor", unit = "kN" }\n'
        '[time]\nchannel = "t"\n'
    )
    ds = read_measurement(path, cmap)
    assert ds.attrs["sample_rate"] == pytest.approx(500.0)
    np.testing.assert_allclose(ds.time.values, 0.002 * np.arange(8))
    np.testing.assert_allclose(ds.torsion_angle.values, 1e-3 * (2.0 + np.arange(8)))
    np.testing.assert_allclose(ds.pressure.values, 9.0)
    np.testing.assert_allclose(ds.speed.values, 2 * math.pi)
    np.testing.assert_allclose(ds.pad_acceleration.values, 9.80665)
    np.testing.assert_allclose(ds.normal_force.values, 30e3)  # the map's unit overrides
    assert ds.pressure.attrs["file_units"] == "MPa" and ds.pressure.attrs["units"] == "bar"
    # a motor speed "1/min" is revolutions per minute, not radians per minute
    np.testing.assert_allclose(convert_values([60.0], "1/min", "rad/s", "x"), [2 * math.pi])


@pytest.mark.parametrize("suffix", [".csv", ".h5", ".uff"])
def test_recordings_in_other_units_convert_back(tmp_path, sim, suffix):
    """A layout in ms, mrad, MPa and rpm reads back in s, rad, bar and rad/s."""
    layout = {
        "time": Recorded("t", "ms"),
        "torsion_angle": Recorded("angle", "mrad"),
        "pressure": Recorded("p", "MPa"),
        "speed": Recorded("n", "rpm"),
    }
    path = write_recording(sim, tmp_path / f"units{suffix}", noise=0.01, seed=5, layout=layout)
    raw = read_raw(path)
    angle = raw.find("angle")
    assert angle.unit == "mrad"
    np.testing.assert_allclose(np.mean(angle.values), 1e3 * np.mean(sim.torsion_angle), rtol=1e-3)
    cmap = loads_channel_map(
        '[channels]\ntorsion_angle = "angle"\npressure = "p"\nspeed = "n"\n[time]\nchannel = "t"\n'
        if suffix != ".uff"
        else '[channels]\ntorsion_angle = "angle"\npressure = "p"\nspeed = "n"\n'
    )
    ds = read_measurement(path, cmap)
    np.testing.assert_allclose(ds.time.values, sim.time.values, rtol=0, atol=1e-9)
    _check_noise(ds, sim, ("torsion_angle", "pressure", "speed"))


def test_rig_like_dataset_reads_back_through_its_channel_map(tmp_path, sim):
    rig = write_rig_recording(sim, tmp_path, noise=0.01, seed=3)
    assert set(rig.files) == {"csv", "tdms"}
    header = rig.files["csv"].read_text().splitlines()[0]
    assert (
        header == "Time [s],Shaft strain [um/m],Pad acc [g],Brake pressure [bar],Motor speed [rpm]"
    )
    raw = read_raw(rig.files["tdms"])
    assert "Rig/Shaft strain" in raw.channels
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the scaled int16 counts raise no UnscaledDataWarning
        readings = [read_measurement(path, rig.channel_map) for path in rig.files.values()]
    names = ("torsion_angle", "pad_acceleration", "pressure", "speed")
    for ds in readings:
        assert set(ds.data_vars) == set(names)  # no torsion rate: the rig measures none
        assert ds.torsion_angle.attrs["strain_factor"] == RIG_STRAIN_FACTOR
        _check_noise(ds, sim, names)
    # both files hold the same noisy samples (the TDMS strain quantised to 16 bits)
    a, b = readings
    q = np.ptp(sim.torsion_angle.values) / 60000.0
    assert np.max(np.abs(a.torsion_angle.values - b.torsion_angle.values)) < q
    np.testing.assert_allclose(a.speed.values, b.speed.values, rtol=1e-9)


def test_unscaled_tdms_warns_and_a_calibration_fixes_it(tmp_path, sim):
    path = tmp_path / "raw.tdms"
    write_recording(sim, path, tdms_counts=("pad_acceleration",), tdms_scaling=False, noise=0)
    with pytest.warns(UnscaledDataWarning, match="RAW UNSCALED DATA"):
        ds = read_measurement(path)
    acc = sim.pad_acceleration.values
    lo, hi = acc.min(), acc.max()
    slope, centre = (hi - lo) / 60000.0, 0.5 * (lo + hi)
    # the counts are what the file holds: integers
    assert np.all(ds.pad_acceleration.values == np.round(ds.pad_acceleration.values))
    cmap = ChannelMap(
        {
            "torsion_angle": ChannelSpec("torsion_angle"),
            "pad_acceleration": ChannelSpec(
                "pad_acceleration", unit="m/s^2", scale=slope, offset=centre
            ),
        }
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fixed = read_measurement(path, cmap)
    assert np.max(np.abs(fixed.pad_acceleration.values - acc)) <= 0.5 * slope * (1 + 1e-9)


def test_hdf5_with_a_sample_rate_attribute_and_no_time_dataset(tmp_path):
    import h5py

    path = tmp_path / "rate.h5"
    with h5py.File(path, "w") as fh:
        fh.attrs["sample_rate"] = 1000.0
        fh.attrs["start_time"] = 0.5
        g = fh.create_group("rig")
        d = g.create_dataset("torsion_angle", data=np.linspace(0, 1, 11))
        d.attrs["units"] = "deg"
    ds = read_measurement(path)
    np.testing.assert_allclose(ds.time.values, 0.5 + np.arange(11) / 1000.0)
    np.testing.assert_allclose(ds.torsion_angle.values, np.deg2rad(np.linspace(0, 1, 11)))
    assert ds.torsion_angle.attrs["file_channel"] == "rig/torsion_angle"


@pytest.mark.parametrize("binary", [False, True])
def test_frf_round_trip_through_uff58(tmp_path, binary):
    f = 1.0 + 1.25 * np.arange(400)  # UFF keeps the increment to 6 significant digits
    s = 2j * np.pi * f
    h = 0.07617 * s / (s**2 + 359.3 * s + 6.434e6)  # one pad mode of Eq. 5.23
    frf = xr.Dataset(
        {"pad_frf": ("frequency", h, {"units": "(m/s^2)/(N)", "response_node": 3})},
        coords={"frequency": ("frequency", f, {"units": "Hz"})},
    )
    path = write_frf_uff(tmp_path / "frf.uff", frf, binary=binary)
    back = read_frf(path)
    np.testing.assert_allclose(back.frequency.values, f, rtol=1e-9)
    np.testing.assert_allclose(back["pad_frf"].values, h, rtol=1e-9, atol=1e-15)
    assert back["pad_frf"].attrs["units"] == "(m/s^2)/(N)"
    assert back["pad_frf"].attrs["response_node"] == 3
    with pytest.raises(ParameterError, match="frequency-domain"):
        read_measurement(path)


def test_channel_map_round_trips_and_rejects_mistakes():
    cmap = ChannelMap(
        {
            "torsion_strain": ChannelSpec("SG 1", unit="um/m", factor=60.0),
            "pressure": ChannelSpec("p", unit="MPa"),
            "hammer_force": ChannelSpec("F", unit="N", scale=2.5e-3, offset=-1.0),
        }
    )
    back = loads_channel_map(dumps_channel_map(cmap))
    assert back.channels == cmap.channels
    bad = {
        '[channels]\npresure = "p"': "did you mean 'pressure'",
        '[channels]\ntorsion_strain = "SG"': "factor",
        '[channels]\npressure = { channel = "p", gain = 2 }': "unknown key",
        '[channels]\npressure = { channel = "p", unit = "parsecs^-x" }': "unknown unit",
        '[channels]\npressure = { channel = "p", factor = 2.0 }': "torsion_strain only",
        "[channels]\npressure = [": "not valid TOML",
        '[chanels]\npressure = "p"': "unknown section",
    }
    for text, message in bad.items():
        with pytest.raises(ParameterError, match=message):
            loads_channel_map(text, "map.toml")


def test_add_noise_is_seeded_and_independent_per_channel(sim):
    a = add_noise(sim, 0.01, seed=1)
    b = add_noise(sim, 0.01, seed=1)
    c = add_noise(sim, 0.01, seed=2)
    only = add_noise(sim, 0.01, seed=1, channels=["torsion_angle"])
    np.testing.assert_array_equal(a.torsion_angle.values, b.torsion_angle.values)
    assert not np.array_equal(a.torsion_angle.values, c.torsion_angle.values)
    # the noise of a channel does not depend on which others get noise
    np.testing.assert_array_equal(a.torsion_angle.values, only.torsion_angle.values)
    np.testing.assert_array_equal(only.torsion_rate.values, sim.torsion_rate.values)


# ---------------------------------------------------------------------------------------------
# error rows: one line, exit code 2, no output written


def _csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


def _good_rows(n=200):
    t = np.arange(n) / 1000.0
    return [(t[k], 1e-3 * math.sin(2 * math.pi * 36 * t[k]), 0.2) for k in range(n)]


HEADER = "time [s],torsion_angle [rad],speed [rad/s]"


def _error_cases(tmp_path):
    rows = _good_rows()
    back = [list(r) for r in rows]
    back[50][0] = back[49][0]
    gap = [list(r) for r in rows if not 100 <= rows.index(r) < 103]
    nan = [list(r) for r in rows]
    nan[70][1] = "nan"
    cmap = tmp_path / "map.toml"
    cmap.write_text('[channels]\ntorsion_angle = "torsion_angle"\npad_acceleration = "acc"\n')
    return {
        "missing file": ([str(tmp_path / "none.csv")], "none.csv", "no such file"),
        "missing channel": (
            [str(_csv(tmp_path / "a.csv", HEADER, rows)), "--channels", str(cmap)],
            "acc",
            "no such channel",
        ),
        "unit does not convert": (
            [str(_csv(tmp_path / "b.csv", "time [s],torsion_angle [V],speed [rad/s]", rows))],
            "torsion_angle",
            "does not convert to rad",
        ),
        "time not increasing": (
            [str(_csv(tmp_path / "c.csv", HEADER, back))],
            "time",
            "not strictly increasing",
        ),
        "samples dropped": (
            [str(_csv(tmp_path / "d.csv", HEADER, gap))],
            "time",
            "not uniformly sampled",
        ),
        "NaN": ([str(_csv(tmp_path / "e.csv", HEADER, nan))], "torsion_angle", "not finite"),
        "no unit": (
            [str(_csv(tmp_path / "f.csv", "time [s],torsion_angle,speed [rad/s]", rows))],
            "torsion_angle",
            "has no unit",
        ),
        "not a number": (
            [str(_csv(tmp_path / "g.csv", HEADER, [*rows[:5], ("x", 1, 2)]))],
            "g.csv",
            "bad data row",
        ),
        "no canonical channel": (
            [str(_csv(tmp_path / "h.csv", "time [s],angle [rad]", [r[:2] for r in rows]))],
            "h.csv",
            "give a channel map",
        ),
        "unknown suffix": ([str(tmp_path / "x.xyz")], "x.xyz", "unknown file type"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "missing file",
        "missing channel",
        "unit does not convert",
        "time not increasing",
        "samples dropped",
        "NaN",
        "no unit",
        "not a number",
        "no canonical channel",
        "unknown suffix",
    ],
)
def test_bad_files_give_one_line_and_exit_code_2(tmp_path, capsys, monkeypatch, case):
    monkeypatch.setitem(creepgroan.cli.main.COMMANDS, "detect", "creepgroan.cli.detect")
    args, where, what = _error_cases(tmp_path)[case]
    out = tmp_path / "out.nc"
    code = creepgroan.cli.main.main(["detect", *args, "--out", str(out)])
    assert code == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and where in err[0] and what in err[0], err[0]
    assert captured.out == ""
    assert not out.exists()
    assert not list(tmp_path.glob(".*partial"))


def test_detect_command_shows_the_unscaled_data_warning_on_one_line(
    tmp_path, capsys, monkeypatch, sim
):
    monkeypatch.setitem(creepgroan.cli.main.COMMANDS, "detect", "creepgroan.cli.detect")
    path = tmp_path / "raw.tdms"
    write_recording(sim, path, tdms_counts=("pad_acceleration",), tdms_scaling=False, noise=0)
    with warnings.catch_warnings():
        warnings.simplefilter("always", UnscaledDataWarning)
        assert creepgroan.cli.main.main(["detect", str(path)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("UnscaledDataWarning: ") and "RAW UNSCALED" in err[0]


_TRUNCATED_READS = """
import sys
from creepgroan.errors import ParameterError
from creepgroan.io.measurements import read_raw
from creepgroan.io.netcdf import read_netcdf

whole, cut, read = sys.argv[1], sys.argv[2], {"h5": read_raw, "nc": read_netcdf}[sys.argv[3]]
data = open(whole, "rb").read()
for at in map(int, sys.argv[4:]):
    with open(cut, "wb") as fh:
        fh.write(data[:at])
    try:
        read(cut)
        print(at, "read")
    except ParameterError as exc:
        print(at, "error", str(exc).replace(chr(10), " "))
    sys.stdout.flush()
"""


@pytest.mark.parametrize("suffix", [".h5", ".nc"])
def test_a_truncated_hdf5_file_is_refused_at_once_wherever_it_is_cut(tmp_path, suffix):
    """Cut at every byte of the superblock and at 150 places after it, in a subprocess with a
    timeout (an HDF5 library stuck on metadata that points past the end fails the test, not
    the suite): each cut file is refused with its length and the length it was written with."""
    import subprocess
    import sys

    import h5py

    from creepgroan.io.netcdf import write_netcdf

    whole = tmp_path / f"whole{suffix}"
    t = np.arange(400) / 1000.0
    if suffix == ".h5":  # a recording as the rig's logger writes it
        with h5py.File(whole, "w") as fh:
            fh.attrs["sample_rate"] = 1000.0
            for name, unit, values in (("time", "s", t), ("torsion_angle", "rad", np.sin(t))):
                fh.create_dataset(name, data=values).attrs["units"] = unit
    else:
        ds = xr.Dataset({"torsion_angle": ("time", np.sin(t), {"units": "rad"})}, {"time": t})
        write_netcdf(ds, whole)
    size = whole.stat().st_size
    places = sorted({*range(8, 120), *np.linspace(120, size - 1, 150).astype(int).tolist()})
    key = suffix.lstrip(".")
    out = subprocess.run(
        [sys.executable, "-c", _TRUNCATED_READS, str(whole), str(tmp_path / f"cut{suffix}"), key]
        + [str(p) for p in places],
        capture_output=True,
        text=True,
        timeout=240,
        check=True,
    )
    rows = [line.split(" ", 2) for line in out.stdout.splitlines()]
    assert [int(r[0]) for r in rows] == places
    for at, outcome, text in rows:
        assert outcome == "error", (at, outcome)
        assert "truncated" in text and "\n" not in text, (at, text)
        if int(at) >= 120:  # past the superblock: the two lengths
            assert f"{at} of the {size} bytes" in text, (at, text)
    from creepgroan.io._hdf5 import truncation

    assert truncation(whole) is None


def test_a_damaged_tdms_file_gives_one_error_line_whatever_npTDMS_logs(tmp_path, monkeypatch):
    # npTDMS logs what it reads past through a handler bound to the stderr of its import;
    # here that stream is closed (as a replaced, closed stream of a host program would be).
    # The command's stderr must still be its one error line, npTDMS' words folded into it.
    import contextlib
    import io

    from nptdms.log import log_manager

    src = Path(__file__).parents[1] / "examples" / "data" / "rig.tdms"
    whole = src.read_bytes()
    (tmp_path / "cut.tdms").write_bytes(whole[: len(whole) // 2])
    closed = io.StringIO()
    closed.close()
    monkeypatch.setattr(log_manager.console_handler, "stream", closed)
    monkeypatch.chdir(tmp_path)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = creepgroan.cli.main.main(["detect", "cut.tdms"])
    lines = err.getvalue().splitlines()
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("error: cut.tdms:"), lines
    assert "nptdms" in lines[0]  # what npTDMS said, in the error line
