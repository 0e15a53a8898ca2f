"""Units on the command line, the result formats (NetCDF with CF attributes, CSV, MATLAB).

The conversions are checked against their definitions (1 MPa = 10 bar, 1 rpm = 2 pi/60 rad/s,
v = omega r_w, 1 psi = 6894.757 Pa); the formats by reading each file back with an
independent reader (h5py, the CSV rig reader, scipy.io) and comparing with the Dataset.
"""

from __future__ import annotations

import math
import types

import h5py
import numpy as np
import pytest
import scipy.io
import xarray as xr

import creepgroan as cg
from creepgroan.cli import _args
from creepgroan.errors import ParameterError
from creepgroan.io.measurements import read_measurement
from creepgroan.io.netcdf import read_netcdf, write_netcdf
from creepgroan.io.units import quantity
from creepgroan.models.serialize import dump_model


def _one_error_line(capsys, where: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {where}"), err
    return err[0]


# ----------------------------------------------------------------------------- units


@pytest.mark.parametrize(
    ("text", "kind", "expected"),
    [
        ("0.9 MPa", "pressure", 9.0),
        ("90 kPa", "pressure", 0.9),
        ("10 psi", "pressure", 6894.757293168361 * 10 / 1e5),
        ("9", "pressure", 9.0),
        ("30 rpm", "speed", math.pi),
        ("90 deg/s", "speed", math.pi / 2),
        ("1 rev/s", "speed", 2 * math.pi),
        ("2 kN", "normal_force", 2000.0),
        ("250 ms", "time", 0.25),
    ],
)
def test_quantities_convert_by_their_definitions(text, kind, expected):
    assert quantity(text, kind, "--x") == pytest.approx(expected, rel=1e-12)


def test_vehicle_speed_is_omega_times_wheel_radius():
    omega = quantity("1.5 km/h", "speed", "--speed", wheel_radius=0.3)
    assert omega * 0.3 == pytest.approx(1.5 / 3.6, rel=1e-12)
    with pytest.raises(ParameterError, match="wheel radius"):
        quantity("1.5 km/h", "speed", "--speed", wheel_radius=lambda: None)


@pytest.mark.parametrize(
    ("text", "why"),
    [("1 Hz", "allowed units: rad/s, rpm"), ("3 kg", "allowed units"), ("2 foo", "unknown unit")],
)
def test_bad_units_are_refused_with_the_allowed_ones(text, why):
    with pytest.raises(ParameterError, match=why):
        quantity(text, "speed", "--speed")


def test_ranges_with_units_become_plain_ranges():
    class Args:
        pressure = "0.1 MPa:1.2 MPa:40"
        speed = "60 rpm:120 rpm"

    args = Args()
    _args.quantities_to_numbers(args)
    assert args.pressure == "1:12:40"
    a, b = (float(x) for x in args.speed.split(":"))
    assert (a, b) == pytest.approx((2 * math.pi, 4 * math.pi))
    args.pressure = "0.1:1.2 MPa:40"
    with pytest.raises(ParameterError, match="unit on every value"):
        _args.quantities_to_numbers(args)


def test_named_values_with_units_become_numbers():
    args = types.SimpleNamespace(at=["speed=30 rpm", "pressure=0.9 MPa", "other=1"])
    _args.quantities_to_numbers(args)
    assert args.at[1:] == ["pressure=9", "other=1"]
    assert float(args.at[0].split("=")[1]) == pytest.approx(math.pi)


@pytest.mark.parametrize(
    ("extra", "where", "says"),
    [
        (["--pressure", "0.9 kg"], "--pressure", "bar, MPa"),
        (["--speed", "1 Hz"], "--speed", "rpm"),
        (["--speed", "1.5 km/h"], "--speed", "wheel radius"),
        (["--units", "psi"], "--units", "bar, MPa, kPa, rad/s, rpm, km/h"),
        (["--units", "km/h"], "--units", "wheel radius"),
    ],
)
def test_cli_bad_units_exit_2_with_the_allowed_ones(cli, capsys, extra, where, says):
    base = {"--speed": "0.2", "--pressure": "9"}
    for flag, value in zip(extra[::2], extra[1::2], strict=True):
        base[flag] = value
    argv = ["stability", "idealized-brake", *(w for kv in base.items() for w in kv)]
    assert cli(argv) == 2
    assert says in _one_error_line(capsys, where)


def test_cli_units_in_and_out(cli, capsys, tmp_path):
    """The same operating point given in MPa/rpm and in bar/rad/s; shown back in rpm."""
    assert cli(["stability", "idealized-brake", "--speed", "30 rpm", "--pressure", "0.9 MPa"]) == 0
    in_units = capsys.readouterr().out
    assert cli(["stability", "idealized-brake", "--speed", str(math.pi), "--pressure", "9"]) == 0
    assert capsys.readouterr().out == in_units
    assert in_units.startswith("speed 3.14159 rad/s")
    assert cli(["stability", "idealized-brake", "--speed", "30 rpm", "--units", "rpm"]) == 0
    assert capsys.readouterr().out.startswith("speed 30 rpm")
    # a vehicle speed through the model file's wheel radius
    text = dump_model(cg.load_preset("idealized-brake"))
    model = tmp_path / "car.toml"
    meta = '[meta]\nwheel_radius = "300 mm"'
    with_radius = text.replace("[meta]", meta, 1) if "[meta]" in text else f"{meta}\n{text}"
    model.write_text(with_radius)
    assert cli(["stability", str(model), "--speed", "1.5 km/h", "--units", "km/h"]) == 0
    assert capsys.readouterr().out.startswith("speed 1.5 km/h")
    assert cli(["stability", str(model), "--speed", "1.5 km/h"]) == 0
    assert capsys.readouterr().out.startswith(f"speed {1.5 / 3.6 / 0.3:g} rad/s")


def test_printed_values_are_converted_only_for_speeds_and_pressures():
    units = {"bar": ("MPa", 0.1), "rad/s": ("rpm", 30 / math.pi)}
    text = "speed 0.2 rad/s at 9 bar; peak-to-peak dtheta_dot 0.5 rad/s, 2 rad/s^2"
    shown = _args.printed_in_units(text, units)
    assert shown == "speed 1.91 rpm at 0.9 MPa; peak-to-peak dtheta_dot 0.5 rad/s, 2 rad/s^2"


def test_picture_axes_in_the_units_asked_for():
    import matplotlib.pyplot as plt

    from creepgroan.plot.units import show_in_units

    fig, ax = plt.subplots()
    ax.plot([0.05, 1.0], [0.0, 12.0])
    ax.set_xlabel(r"motor speed $\Omega_0$ [rad/s]")
    ax.set_ylabel("brake pressure [bar]")
    ax.set_xlim(0.05, 1.0)
    ax.set_ylim(0.0, 12.0)
    show_in_units(fig, {"bar": ("MPa", 0.1), "rad/s": ("rpm", 30 / math.pi)})
    fig.canvas.draw()
    assert ax.get_ylabel() == "brake pressure [MPa]" and ax.get_xlabel().endswith("[rpm]")
    for axis, factor, top in ((ax.yaxis, 0.1, 1.2), (ax.xaxis, 30 / math.pi, 9.55)):
        ticks = [t for t in axis.get_majorticklocs() if axis.get_view_interval()[0] <= t]
        shown = np.array(
            [float(t.get_text().replace("\u2212", "-")) for t in axis.get_ticklabels()]
        )
        assert np.allclose(np.array(axis.get_majorticklocs()) * factor, shown)
        # round numbers in the shown unit
        assert np.allclose(shown * 10, np.round(shown * 10)) and len(ticks) >= 3
        assert shown.max() <= top * 1.25
    plt.close(fig)


# ----------------------------------------------------------------------------- formats


@pytest.fixture(scope="module")
def run_ds():
    model = cg.load_preset("idealized-brake").at(speed=0.2, pressure=9.0)
    return cg.simulate(model, duration=0.3, sample_rate=4000.0)


def test_unknown_suffix_is_refused(cli, capsys, tmp_path):
    out = tmp_path / "run.xlsx"
    argv = ["simulate", "idealized-brake", "--duration", "0.01", "--out", str(out)]
    assert cli(argv) == 2
    assert ".csv or .mat" in _one_error_line(capsys, "--out")
    assert list(tmp_path.iterdir()) == []


def test_netcdf_carries_cf_attributes_and_is_compressed(run_ds, tmp_path):
    path = write_netcdf(run_ds, tmp_path / "run.nc")
    ds = read_netcdf(path)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds.attrs["source"] == f"creepgroan {cg.__version__}"
    assert "[shaft]" in ds.attrs["model_toml"]
    for name, var in ds.variables.items():
        assert var.attrs.get("units") is not None and var.attrs.get("long_name"), name
    with h5py.File(path) as fh:
        assert fh["torsion_angle"].compression == "gzip" and fh["torsion_angle"].shuffle
    np.testing.assert_array_equal(ds.torsion_angle.values, run_ds.torsion_angle.values)


def test_csv_is_a_recording_the_rig_reader_reads_back(run_ds, tmp_path):
    path = write_netcdf(run_ds, tmp_path / "run.csv")
    text = path.read_text()
    assert "# Conventions: CF-1.10" in text and "torsion_angle [rad]" in text
    back = read_measurement(path)
    np.testing.assert_allclose(back.time.values, run_ds.time.values, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        back.torsion_angle.values, run_ds.torsion_angle.values, rtol=1e-9, atol=1e-15
    )


def test_map_csv_is_long_form(tmp_path):
    speed, pressure = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0])
    region = np.arange(6).reshape(3, 2) % 4 + 1
    ds = xr.Dataset({"region": (("speed", "pressure"), region)},
                       coords={"speed": speed, "pressure": pressure})  # fmt: skip
    rows = write_netcdf(ds, tmp_path / "map.csv").read_text().splitlines()
    body = [r for r in rows if not r.startswith("#")]
    assert body[0] == "speed [rad/s],pressure [bar],region"
    table = np.array([[float(x) for x in r.split(",")] for r in body[1:]])
    assert table.shape == (6, 3)
    for w, p, r in table:
        assert r == region[list(speed).index(w), list(pressure).index(p)]


def test_mat_round_trip(run_ds, tmp_path):
    path = write_netcdf(run_ds, tmp_path / "run.mat")
    mat = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    np.testing.assert_array_equal(mat["torsion_angle"], run_ds.torsion_angle.values)
    assert mat["units"].torsion_angle == "rad" and mat["dims"].torsion_angle == "time"
    assert mat["attrs"].Conventions == "CF-1.10"
    back = read_measurement(path)  # a .mat recording, as detect, identify and observe read it
    for name in ("torsion_angle", "pad_acceleration", "speed"):
        np.testing.assert_allclose(back[name].values, run_ds[name].values, rtol=1e-12)


# ----------------------------------------------------------------------------- CF, every writer

DATA = "examples/data"
#: One command line per kind of result writer (``{out}`` is the NetCDF file); True: it has a model.
COMMAND_OUTPUTS = [
    ("simulate idealized-brake --duration 0.05 --pressure '0.9 MPa' --out {out}", True),
    ("map idealized-brake --speed 0.1:0.5:3 --pressure 1:9:3 --workers 1 --out {out}", True),
    ("bifurcation idealized-brake --speed 0.2 --pressure 1:9:3 --out {out}", True),
    ("ramp idealized-brake --pressure 1:5 --at 0.2 --ramp-time 0.3 --out {out}", True),
    (
        "countermeasure damping idealized-brake --speed 0.1:0.5:3 --pressure 1:9:3 "
        "--critical-at none --workers 1 --out {out}",
        True,
    ),
    (f"detect {DATA}/rig.csv --channels {DATA}/channels.toml --out {{out}}", False),
    (f"observe {DATA}/rig.mat --model idealized-brake --out {{out}}", True),
    (
        f"map-experimental {DATA}/ramp-0.2.csv {DATA}/ramp-0.3.csv --channels "
        f"{DATA}/ramp-channels.toml --model idealized-brake --degree 1 --out {{out}}",
        False,
    ),
    (
        "continuation idealized-brake --set model.type=one-dof --pressure 2.4:3.0 "
        "--at speed=0.2 --out {out}",
        True,
    ),
    (
        "robustness idealized-brake --speed 0.1:0.5:3 --pressure 1:9:3 --samples 2 "
        "--scatter 'shaft.damping=uniform:2:2.5' --scatter friction.mu_difference=normal:0.009:0 "
        "--workers 1 --out {out}",
        True,
    ),
]


@pytest.mark.parametrize(("line", "has_model"), COMMAND_OUTPUTS, ids=lambda v: str(v)[:28])
def test_every_command_writes_cf_netcdf(line, has_model, cli, capsys, tmp_path, monkeypatch):
    import shlex
    from pathlib import Path

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    out = tmp_path / "result.nc"
    argv = shlex.split(line.format(out=out))
    assert cli(argv) == 0, capsys.readouterr().err
    with h5py.File(out) as fh:  # the file as stored, not as xarray decodes it
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in fh.attrs.items()}
    assert attrs["Conventions"] == "CF-1.10"
    assert attrs["source"] == f"creepgroan {cg.__version__}"
    stamp, command = attrs["history"].splitlines()[-1].split(" ", 1)
    assert np.datetime64(stamp.rstrip("Z")) <= np.datetime64("now")
    assert command == shlex.join(["creepgroan", *argv])
    assert attrs["date_created"].endswith("Z")
    ds = read_netcdf(out)
    if has_model:
        toml = ds.attrs.get("model_toml") or ds.attrs.get("model")
        assert toml is not None and "[shaft]" in toml
    for name, var in ds.variables.items():
        assert var.attrs.get("units") is not None, f"{name} has no units"
        assert var.attrs.get("long_name"), f"{name} has no long_name"
    for load in ("pressure", "normal_force"):
        if load in ds.variables and "time" not in ds[load].dims:
            assert load in ds.coords, f"the map load {load} is not a coordinate"
