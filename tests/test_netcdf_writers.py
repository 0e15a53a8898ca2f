"""The two NetCDF writers make the same file: h5netcdf's own API (the path without xarray,
which ``creepgroan simulate --out x.nc`` takes) against xarray's ``to_netcdf``.

Both write the one description that :func:`creepgroan.io.netcdf.netcdf_ready` makes of a
result (provenance, CF attributes, flags, quantization); the files are then compared as a
user reads them (``xarray.load_dataset``: values, dimensions, coordinates, every attribute)
and as HDF5 stores them (h5py: data types, chunks, filters, fill values, attributes). The
two writers share no code past that description, so each checks the other.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import xarray as xr

import creepgroan as cg
from creepgroan._dataset import DatasetDescription
from creepgroan.io import netcdf
from creepgroan.io.netcdf import PROVENANCE, SIGNIFICANT_DIGITS, read_netcdf, write_netcdf
from creepgroan.simulation import simulate_description


@pytest.fixture(scope="module")
def simulation() -> DatasetDescription:
    model = cg.load_preset("idealized-brake")
    return simulate_description(model, 0.1, speed=0.2, pressure=9.0)


def _map_like() -> xr.Dataset:
    """A map's shape: two axes, a load as a non-dimension coordinate, flags, integers, a
    dimension without a coordinate variable, a coordinate no variable uses."""
    rng = np.random.default_rng(1)
    speed = np.linspace(0.05, 1.0, 40)
    force = np.linspace(100.0, 3000.0, 30)
    return xr.Dataset(
        {
            "region": (("speed", "normal_force"), rng.integers(1, 5, (40, 30)).astype(np.int8)),
            "groan": (("speed", "normal_force"), rng.random((40, 30)) > 0.5),
            "amplitude": (("speed", "normal_force"), rng.random((40, 30)), {"units": "rad"}),
            "pressure": ("normal_force", force / 2826.0, {"units": "bar"}),
            "eigenvalues": (("speed", "mode"), rng.standard_normal((40, 3))),
        },
        coords={
            "speed": ("speed", speed, {"units": "rad/s"}),
            "normal_force": ("normal_force", force),
            "case_weight": ("case", np.array([0.25, 0.75])),
        },
        attrs={"model_name": "m", "n_workers": 2, "converged": True, "tolerance": 1e-9},
    )


def _both(ready: DatasetDescription, tmp_path) -> tuple:
    lean, reference = tmp_path / "lean.nc", tmp_path / "xarray.nc"
    assert netcdf._h5netcdf_writable(ready)
    netcdf._write_h5netcdf(ready, str(lean))
    netcdf._write_xarray(ready, str(reference))
    return lean, reference


def _hdf5_layout(path) -> dict:
    """Every object's data type, shape, chunks, filters, fill value and attributes (the
    dimension-scale references as the names they point to)."""
    out = {}
    with h5py.File(path, "r") as f:

        def attrs(obj) -> dict:
            found = {}
            for key, value in obj.attrs.items():
                if key == "DIMENSION_LIST":
                    value = [[f[ref].name for ref in refs] for refs in value]
                elif key == "REFERENCE_LIST":
                    value = sorted((f[e["dataset"]].name, int(e["dimension"])) for e in value)
                found[key] = repr(np.asarray(value).tolist())  # NaN equals NaN
            return found

        out["/"] = attrs(f)

        def visit(name, obj) -> None:
            if isinstance(obj, h5py.Dataset):
                out[name] = (
                    str(obj.dtype),
                    obj.shape,
                    obj.chunks,
                    obj.compression,
                    obj.compression_opts,
                    obj.shuffle,
                    repr(obj.fillvalue),
                    attrs(obj),
                )

        f.visititems(visit)
    return out


def _check_same(lean, reference) -> xr.Dataset:
    a, b = xr.load_dataset(lean, engine="h5netcdf"), xr.load_dataset(reference, engine="h5netcdf")
    xr.testing.assert_identical(a, b)
    assert list(a.variables) == list(b.variables)
    assert _hdf5_layout(lean) == _hdf5_layout(reference)
    xr.testing.assert_identical(read_netcdf(lean), read_netcdf(reference))
    return a


def test_a_simulation_is_written_alike(simulation, tmp_path):
    token = PROVENANCE.set({"history": "creepgroan simulate idealized-brake", "model_toml": None})
    try:
        ready = netcdf.netcdf_ready(simulation)
    finally:
        PROVENANCE.reset(token)
    ds = _check_same(*_both(ready, tmp_path))
    assert ds.attrs["Conventions"] == "CF-1.10" and "[friction]" in ds.attrs["model_toml"]
    assert ds.attrs["history"].endswith("creepgroan simulate idealized-brake")
    assert ds.attrs["source"] == f"creepgroan {cg.__version__}"
    assert ds["torsion_angle"].attrs["units"] == "rad"
    with h5py.File(tmp_path / "lean.nc") as f:  # compressed: shuffle, then gzip 6
        angle = f["torsion_angle"]
        assert (angle.compression, angle.compression_opts, angle.shuffle) == ("gzip", 6, True)
        assert np.isnan(angle.fillvalue) and f["stick"].dtype == np.int8
    # the values are the simulation's, the flag a bool again
    back = read_netcdf(tmp_path / "lean.nc")
    np.testing.assert_array_equal(back["torsion_angle"].values, simulation["torsion_angle"].data)
    np.testing.assert_array_equal(back["stick"].values, simulation["stick"].data)


def test_quantized_variables_are_written_alike(simulation, tmp_path):
    token = SIGNIFICANT_DIGITS.set(4)
    try:
        ready = netcdf.netcdf_ready(simulation)
    finally:
        SIGNIFICANT_DIGITS.reset(token)
    ds = _check_same(*_both(ready, tmp_path))
    assert ds.attrs["Conventions"] == "CF-1.11"
    assert ds["torsion_angle"].attrs["quantization_nsb"] == 14
    assert ds["quantization_info"].attrs["algorithm"] == "bitround"
    exact = simulation["torsion_angle"].data
    assert 0 < np.max(np.abs(ds["torsion_angle"].values - exact)) <= 0.5e-4 * np.max(abs(exact))


def test_a_map_with_auxiliary_coordinates_is_written_alike(tmp_path):
    """The load beside the map's axes becomes a coordinate, named in the ``coordinates``
    attribute of the variables on its dimension; a coordinate no variable has goes into the
    global ``coordinates`` attribute (as xarray's writer does)."""
    ready = netcdf.netcdf_ready(_map_like())
    assert "pressure" in ready.coord_names
    ds = _check_same(*_both(ready, tmp_path))
    assert "pressure" in ds.coords and "case_weight" in ds.coords
    with h5py.File(tmp_path / "lean.nc") as f:
        assert f["region"].attrs["coordinates"] == "pressure"
        assert f.attrs["coordinates"] == "case_weight"
    assert read_netcdf(tmp_path / "lean.nc")["groan"].dtype == bool


def test_write_netcdf_takes_the_path_without_xarray_for_numbers(simulation, tmp_path, monkeypatch):
    def refuse(ready, tmp):
        raise AssertionError("xarray's writer was used")

    monkeypatch.setattr(netcdf, "_write_xarray", refuse)
    write_netcdf(simulation, tmp_path / "a.nc")
    write_netcdf(_map_like(), tmp_path / "b.nc")
    assert read_netcdf(tmp_path / "a.nc").sizes["time"] == simulation.sizes["time"]


def test_text_and_times_go_through_xarrays_writer(tmp_path):
    ds = xr.Dataset(
        {
            "label": ("case", np.array(["low", "high"], dtype=object)),
            "when": ("case", np.array(["2024-01-01", "2024-01-02"], dtype="datetime64[ns]")),
            "value": ("case", [1.0, 2.0]),
        }
    )
    assert not netcdf._h5netcdf_writable(netcdf.netcdf_ready(ds))
    back = read_netcdf(write_netcdf(ds, tmp_path / "t.nc"))
    assert list(back["label"].values) == ["low", "high"]
    np.testing.assert_array_equal(back["when"].values, ds["when"].values)
    # and a file read back (its variables carry the encodings it was read with)
    again = read_netcdf(write_netcdf(back, tmp_path / "u.nc"))
    xr.testing.assert_equal(again.drop_attrs(), back.drop_attrs())


def test_the_dataset_of_simulate_is_made_from_the_description(simulation):
    """Regression guard: ``simulate`` is ``simulate_description(...).to_xarray()``; the
    parts go through xarray and back unchanged."""
    ds = simulation.to_xarray()
    assert list(ds.data_vars) == list(simulation.data_vars)
    assert ds["stick"].dtype == bool and ds.attrs == simulation.attrs
    back = DatasetDescription.from_xarray(ds)
    assert list(back.variables) == list(simulation.variables)
    assert back.coord_names == simulation.coord_names == {"time"}
    for name, var in simulation.variables.items():
        np.testing.assert_array_equal(back[name].data, var.data)
        assert back[name].attrs == var.attrs and back[name].dims == var.dims
