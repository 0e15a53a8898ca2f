"""The map of creep groan: classification physics, fast vs exhaustive, resume, Dask."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import creepgroan as cg
from _held import start_held
from creepgroan.analysis.limit_cycle import (
    REGION_I,
    REGION_II,
    REGION_III,
    classify,
    find_stick_slip_cycle,
)
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.cli.main import main
from creepgroan.io.netcdf import read_netcdf

MODEL = cg.load_preset("idealized-brake")


@pytest.mark.parametrize(
    ("speed", "pressure", "region"),
    [(0.2, 9.0, REGION_III), (0.2, 1.5, REGION_I), (0.5, 8.0, REGION_II), (0.9, 8.0, REGION_I)],
)
def test_regions_at_known_points(speed, pressure, region):
    c = classify(MODEL, speed=speed, pressure=pressure)
    assert c.region == region
    assert (c.max_real_eigenvalue > 0) == (region == REGION_III)
    if region in (REGION_II, REGION_III):
        assert c.cycle.converged
        # a stick-slip cycle near the shaft's torsion frequency (36 Hz)
        assert 30.0 < c.cycle.frequency < 40.0
        assert 0.0 < c.cycle.stick_fraction < 0.5


def _boundary(speed: float, lo: float, hi: float) -> float:
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if find_stick_slip_cycle(MODEL, speed=speed, pressure=mid).exists:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _sticks_late(pressure: float, speed: float, duration: float) -> float:
    ds = cg.simulate(MODEL, duration, speed=speed, pressure=pressure, rtol=1e-7, sample_rate=5e3)
    late = ds.stick.values[ds.time.values > duration - 0.3]
    return float(late.mean())


def test_a_slowly_decaying_transient_is_not_a_cycle():
    """Just below the I/II boundary stick-slip decays slowly; a long plain run agrees."""
    b = _boundary(0.3, 2.5, 5.0)
    below, above = b * 0.99, b * 1.01
    c_below = find_stick_slip_cycle(MODEL, speed=0.3, pressure=below)
    c_above = find_stick_slip_cycle(MODEL, speed=0.3, pressure=above)
    assert not c_below.exists
    assert c_below.n_cycles >= 2  # it did stick-slip for a while before dying out
    assert c_above.exists and c_above.converged
    # Independent evidence: plain simulations from the same stick start, 4 s long.
    assert _sticks_late(below, 0.3, 4.0) == 0.0
    assert _sticks_late(above, 0.3, 4.0) > 0.01


def _small_grid() -> MapGrid:
    return MapGrid.linspace((0.1, 0.8, 10), (0.5, 10.0, 10), "pressure")


def _touches_boundary(region: np.ndarray, i: int, j: int) -> bool:
    r = region[i, j]
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        a, b = i + di, j + dj
        if 0 <= a < region.shape[0] and 0 <= b < region.shape[1] and region[a, b] != r:
            return True
    return False


def test_fast_equals_exhaustive():
    grid = _small_grid()
    fast = creep_groan_map(MODEL, grid, MapOptions(), workers=1)
    full = creep_groan_map(MODEL, grid, MapOptions(exhaustive=True), workers=1)
    assert fast.attrs["mode"] == "fast" and full.attrs["mode"] == "exhaustive"
    agree = fast.region.values == full.region.values
    assert agree.mean() >= 0.99
    for i, j in zip(*np.nonzero(~agree), strict=True):
        assert _touches_boundary(full.region.values, i, j)
    # the fast mode simulated far fewer cells
    assert fast.cycle_computed.sum() < 0.5 * full.cycle_computed.sum()
    # all three regions present, boundaries ordered: I/II below II/III at each speed
    assert {1, 2, 3} <= set(np.unique(full.region.values))
    both = np.isfinite(fast.boundary_12.values) & np.isfinite(fast.boundary_23.values)
    assert np.all(fast.boundary_12.values[both] < fast.boundary_23.values[both])
    # the II/III boundary is where the eigenvalue changes sign
    for j, p23 in enumerate(fast.boundary_23.values):
        if np.isfinite(p23):
            s = cg.stability(MODEL, speed=float(fast.speed[j]), pressure=float(p23))
            assert abs(s.max_real_eigenvalue) < 1e-6


def test_map_dataset_schema(tmp_path):
    grid = MapGrid.linspace((0.2, 0.4, 2), (2.0, 9.0, 3), "pressure")
    ds = creep_groan_map(MODEL, grid, workers=1)
    assert ds.region.dims == ("speed", "pressure")
    assert ds.region.dtype == np.int8
    assert ds.speed.attrs["units"] == "rad/s" and ds.pressure.attrs["units"] == "bar"
    assert ds.max_real_eigenvalue.attrs["units"] == "1/s"
    assert ds.amplitude.attrs["units"] == "rad" and ds.frequency.attrs["units"] == "Hz"
    np.testing.assert_allclose(ds.normal_force.values, ds.pressure.values * 1e5 * 2.826e-3)
    path = cg.write_netcdf(ds, tmp_path / "m.nc")
    back = read_netcdf(path)
    np.testing.assert_array_equal(back.region.values, ds.region.values)
    assert back.stick_slip.dtype == bool


def test_resume_after_sigkill_gives_the_same_map(tmp_path):
    grid = ["--speed", "0.1:0.8:24", "--pressure", "0.5:10:24", "--workers", "1"]
    ref = tmp_path / "ref.nc"
    assert main(["map", "idealized-brake", *grid, "--out", str(ref)]) == 0
    out = tmp_path / "map.nc"
    tiles = Path(f"{out}.tiles")
    # the tiles after the second never end: the kill always finds the map half done
    argv = ["map", "idealized-brake", *grid, "--out", str(out)]
    with start_held(tmp_path, "creepgroan.analysis.maps:compute_tile", 2, argv) as proc:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if tiles.is_dir() and len(list(tiles.glob("tile-?????.npz"))) >= 2:
                break
            if proc.poll() is not None:
                pytest.fail("the map ended before it could be killed")
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not out.exists()  # nothing half-written
    done_before = sorted(p.name for p in tiles.glob("tile-?????.npz"))
    assert done_before == ["tile-00000.npz", "tile-00001.npz"]  # the others were held
    assert main(["map", "idealized-brake", *grid, "--out", str(out), "--resume"]) == 0
    assert not tiles.exists()
    a, b = read_netcdf(ref), read_netcdf(out)
    for name in ("region", "max_real_eigenvalue", "amplitude", "boundary_12", "boundary_23"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_sigterm_while_the_map_is_written_keeps_the_tiles_and_says_resume(
    tmp_path, monkeypatch, capsys
):
    """SIGTERM after the last tile, while the NetCDF file is written: the same one line as
    during the tiles (the tiles are all kept, ``--resume`` finishes at once), no output."""
    import creepgroan.io.netcdf
    from creepgroan.errors import Terminated

    def terminated(ds, path):
        raise Terminated("terminated (SIGTERM)")

    grid = ["--speed", "0.2:0.3:2", "--pressure", "1:2:2", "--workers", "1"]
    argv = ["map", "idealized-brake", *grid, "--out", "m.nc"]
    monkeypatch.chdir(tmp_path)
    with monkeypatch.context() as m:
        m.setattr(creepgroan.io.netcdf, "write_netcdf", terminated)
        assert main(argv) == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "SIGTERM" in err[0] and "--resume" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.nc.tiles"]
    assert main([*argv, "--resume"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.nc"]


def test_resume_refuses_checkpoints_of_another_map(tmp_path, capsys):
    out = tmp_path / "m.nc"
    tiles = Path(f"{out}.tiles")
    tiles.mkdir()
    (tiles / "fingerprint").write_text("something else")
    grid = ["--speed", "0.2:0.3:2", "--pressure", "1:2:2"]
    code = main(["map", "idealized-brake", *grid, "--out", str(out), "--resume"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume:")


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
@pytest.mark.filterwarnings("ignore:Port:UserWarning")
def test_dask_cluster_equals_local():
    distributed = pytest.importorskip("distributed")
    grid = MapGrid.linspace((0.15, 0.6, 6), (1.0, 9.0, 6), "pressure")
    options = MapOptions(tile_lines=2)
    local = creep_groan_map(MODEL, grid, options, workers=1)
    # A worker in this process, reached over TCP (the tiles and results are serialized as
    # for a remote one); a worker process computing tiles bitwise as here:
    # tests/test_reliability_processes.py (the lost scheduler, resumed).
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
        host="127.0.0.1", dashboard_address=None,
    ) as cluster:  # fmt: skip
        remote = creep_groan_map(MODEL, grid, options, scheduler=cluster.scheduler_address)
    for name in ("region", "max_real_eigenvalue", "amplitude", "frequency", "boundary_12"):
        np.testing.assert_array_equal(local[name].values, remote[name].values)


@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["--speed", "0.1:0.5", "--pressure", "1:2:3"], "--speed"),
        (["--speed", "0:0.5:3", "--pressure", "1:2:3"], "--speed"),
        (["--speed", "0.1:0.5:x", "--pressure", "1:2:3"], "--speed"),
        (["--speed", "0.5:0.1:3", "--pressure", "1:2:3"], "--speed"),
        (["--speed", "0.1:0.5:3", "--pressure", "1:2:3", "--resume"], "--resume"),
        (["--speed", "0.1:0.5:3", "--pressure", "1:2:3", "--out", "/nonexistent/m.nc"], "--out"),
    ],
)
def test_map_bad_input(args, where, capsys):
    assert main(["map", "idealized-brake", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {where}")
