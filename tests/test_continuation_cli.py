"""``creepgroan continuation``: printed lines, the NetCDF attributes, the picture, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from creepgroan.cli.main import main

MODEL = ["idealized-brake", "--set", "model.type=one-dof"]


def test_branch_written_printed_and_drawn(tmp_path, capsys):
    out, png = tmp_path / "branch.nc", tmp_path / "branch.png"
    argv = ["continuation", *MODEL, "--pressure", "2.4:3.0", "--at", "speed=0.2"]
    assert main([*argv, "--out", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    lines = {ln.split(":")[0]: ln for ln in text.splitlines() if ":" in ln}
    assert {"hopf", "grazing", "fold"} <= set(lines)
    with xr.open_dataset(out) as ds:
        for key in ("hopf", "grazing", "fold"):
            assert math.isfinite(ds.attrs[key])
        assert f"{ds.attrs['fold']:.6g}" in lines["fold"]
        assert 2.4 < ds.attrs["fold"] < ds.attrs["hopf"] < 3.0
        names = {"pressure", "period", "amplitude", "min_relative_speed", "stable"}
        assert names <= set(ds.variables)
        assert ds["pressure"].attrs["units"] == "bar"
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--pressure", "3:2"], "--pressure"),
        (["--pressure", "3.5:4"], "no Hopf point"),
        (["--pressure", "1:4", "--at", "load=3"], "--at"),
        (["--param", "friction.nonsense=1:2"], "friction.nonsense"),
        (["--pressure", "1:4", "--at", "pressure=2"], "--at"),
    ],
)
def test_bad_input_is_one_line_and_leaves_no_file(tmp_path, capsys, extra, message):
    out = tmp_path / "b.nc"
    assert main(["continuation", *MODEL, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_map_takes_its_boundaries_from_continuation(tmp_path):
    out = tmp_path / "map.nc"
    argv = ["map", *MODEL, "--speed", "0.2:0.3:2", "--pressure", "0:6:9", "--out", str(out)]
    assert main([*argv, "--boundaries", "continuation"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["boundaries"] == "continuation"
        step = float(ds.pressure[1] - ds.pressure[0])
        # the grid's boundaries agree with the continuation within the grid resolution
        for name in ("boundary_12", "boundary_23"):
            grid, cont = ds[f"{name}_grid"].values, ds[name].values
            seen = np.isfinite(grid)
            assert np.all(np.abs(cont - grid)[seen] <= step), name
        # where the grid saw no region II, no grid load lies between the two curves
        loads = ds.pressure.values
        for k in np.flatnonzero(~np.isfinite(ds.boundary_12_grid.values)):
            lo, hi = ds.boundary_12.values[k], ds.boundary_23.values[k]
            assert not np.any((loads > lo) & (loads < hi))
