"""Process hygiene of ``creepgroan map``: SIGTERM, a killed worker, a lost scheduler.

Each case runs a small map (3 tiles) as a separate process, breaks it once the first tile
is checkpointed, and checks: one ``error:`` line and no traceback, the documented exit
code, no process of the map left alive (psutil), the finished tiles kept, and that
``--resume`` then gives a map bitwise identical to one computed without interruption.

The map process is the real command line with one change (``_held.start_held``): the tiles after
the first wait until the test releases them. A tile takes a tenth of a second, so without
it the last tiles could finish, and the map end, between the first tile on disk and the
signal; held, the signal always finds one tile finished and the others running, on a
fast machine as on a loaded one.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import creepgroan
from _held import release, start_held
from creepgroan.analysis.limit_cycle import CycleSettings
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.cli.main import main
from creepgroan.io.netcdf import read_netcdf

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

MODEL = "idealized-brake"
SPEED, LOAD = (0.1, 0.6, 12), (1.0, 12.0, 6)
GRID = ["--speed", "0.1:0.6:12", "--pressure", "1:12:6", "--exhaustive"]
#: Generous: the machine may be shared and slow; a healthy run ends far sooner.
PATIENCE = 300.0


@pytest.fixture(scope="module")
def reference():
    """The same map computed in one go, in this process (no checkpoints)."""
    grid = MapGrid(tuple(np.linspace(*SPEED)), tuple(np.linspace(*LOAD)), "pressure")
    options = MapOptions(exhaustive=True, cycle=CycleSettings(rtol=1e-6))
    return creep_groan_map(creepgroan.load_preset(MODEL), grid, options, workers=1)


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", str(Path(creepgroan.__file__).parents[2] / ".numba_cache"))
    env["OPENBLAS_NUM_THREADS"] = "1"
    env["MPLBACKEND"] = "Agg"
    return env


def _start_map(tmp_path: Path, *extra: str) -> subprocess.Popen:
    with open(tmp_path / "stderr.txt", "w") as err:  # the child keeps its own descriptor
        argv = ["map", MODEL, *GRID, "--out", "m.nc", *extra]
        return start_held(tmp_path, "creepgroan.analysis.maps:compute_tile", 1, argv,
                          env=_env(), stderr=err)  # fmt: skip


def _wait_for_first_tile(tmp_path: Path, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + PATIENCE
    tiles = tmp_path / "m.nc.tiles"
    while time.monotonic() < deadline:
        if tiles.is_dir() and any(tiles.glob("tile-?????.npz")):
            return
        if proc.poll() is not None:
            pytest.fail(f"map ended early: {(tmp_path / 'stderr.txt').read_text()}")
        time.sleep(0.02)
    proc.kill()
    pytest.fail("no tile within the patience")


def _one_error_line(tmp_path: Path) -> str:
    text = (tmp_path / "stderr.txt").read_text()
    assert "Traceback" not in text, text
    errors = [ln for ln in text.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, text
    return errors[0]


def _all_gone(procs: list[psutil.Process]) -> None:
    _, alive = psutil.wait_procs(procs, timeout=30)
    assert not alive, f"left behind: {[p.pid for p in alive]}"


def _resume_and_compare(tmp_path: Path, reference, monkeypatch) -> None:
    kept = sorted(p.name for p in (tmp_path / "m.nc.tiles").glob("tile-?????.npz"))
    assert kept == ["tile-00000.npz"], "the finished tile is kept (the others were held)"
    assert not (tmp_path / "m.nc").exists()
    monkeypatch.chdir(tmp_path)
    assert main(["map", MODEL, *GRID, "--out", "m.nc", "--resume", "--workers", "1"]) == 0
    resumed = read_netcdf(tmp_path / "m.nc")
    for name, var in reference.data_vars.items():
        a, b = np.asarray(var.values), np.asarray(resumed[name].values)
        assert a.shape == b.shape, name
        if a.dtype.kind == "f":
            assert a.tobytes() == b.astype(a.dtype).tobytes(), name
        else:
            assert np.array_equal(a.astype(str), b.astype(str)), name
    assert not (tmp_path / "m.nc.tiles").exists()


def test_sigterm_ends_workers_keeps_tiles_and_resumes_bitwise(tmp_path, reference, monkeypatch):
    proc = _start_map(tmp_path, "--workers", "2")
    _wait_for_first_tile(tmp_path, proc)
    family = psutil.Process(proc.pid).children(recursive=True)
    assert family, "the map runs worker processes"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(PATIENCE) == 143
    line = _one_error_line(tmp_path)
    assert "SIGTERM" in line and "--resume" in line
    _all_gone(family)
    _resume_and_compare(tmp_path, reference, monkeypatch)


def test_killed_worker_ends_the_map_in_one_line_and_resumes_bitwise(
    tmp_path, reference, monkeypatch
):
    proc = _start_map(tmp_path, "--workers", "2")
    _wait_for_first_tile(tmp_path, proc)
    family = psutil.Process(proc.pid).children(recursive=True)
    # the pool's workers: not the fork server (their parent) nor multiprocessing's
    # resource tracker, the other helpers a pool starts
    workers = [
        p for p in family if not p.children() and "resource_tracker" not in " ".join(p.cmdline())
    ]
    assert workers
    workers[0].send_signal(signal.SIGKILL)
    assert proc.wait(PATIENCE) == 2
    line = _one_error_line(tmp_path)
    assert "worker process was lost" in line and "--resume" in line
    _all_gone(family)
    _resume_and_compare(tmp_path, reference, monkeypatch)


def _dask(tmp_path: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", *args],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_env(),
    )


def _start_scheduler(tmp_path, info):
    """A dask scheduler process on 127.0.0.1 that writes its address to ``info``."""
    return _dask(
        tmp_path,
        "distributed.cli.dask_scheduler",
        "--host",
        "127.0.0.1",
        "--port",
        "0",
        "--no-dashboard",
        "--scheduler-file",
        str(info),
    )


def _scheduler_address(info, scheduler: subprocess.Popen) -> str:
    """The address the scheduler wrote to ``info``, once the whole file is there.

    The scheduler writes the file in place (no temporary and rename): a file that exists
    and is not empty may still be incomplete, so wait until it parses.
    """
    deadline = time.monotonic() + PATIENCE
    while time.monotonic() < deadline:
        try:
            return json.loads(info.read_text())["address"]
        except (OSError, ValueError, KeyError):
            pass
        if scheduler.poll() is not None:
            pytest.fail(f"the dask scheduler ended early (exit code {scheduler.returncode})")
        time.sleep(0.05)
    pytest.fail("the dask scheduler wrote no address within the patience")


def test_lost_scheduler_ends_the_map_in_one_line_and_resumes_bitwise(
    tmp_path, reference, monkeypatch
):
    pytest.importorskip("distributed")
    info = tmp_path / "scheduler.json"
    scheduler = _start_scheduler(tmp_path, info)
    worker = None
    try:
        address = _scheduler_address(info, scheduler)
        worker = _dask(
            tmp_path,
            "distributed.cli.dask_worker",
            "--scheduler-file",
            str(info),
            "--nthreads",
            "1",
            "--no-nanny",  # one worker process, no nanny process to start first
            "--no-dashboard",
        )
        proc = _start_map(tmp_path, "--scheduler", address)
        _wait_for_first_tile(tmp_path, proc)
        family = [psutil.Process(proc.pid), *psutil.Process(proc.pid).children(recursive=True)]
        scheduler.send_signal(signal.SIGKILL)
        scheduler.wait(30)
        assert proc.wait(PATIENCE) == 2
        line = _one_error_line(tmp_path)
        assert "lost the scheduler" in line and "--resume" in line
        _all_gone(family)
    finally:
        release(tmp_path)
        for p in (scheduler, worker):
            if p is not None and p.poll() is None:
                p.terminate()
                try:
                    p.wait(30)
                except subprocess.TimeoutExpired:
                    p.kill()
    _resume_and_compare(tmp_path, reference, monkeypatch)


def test_no_worker_on_the_scheduler_gives_up_after_the_cluster_timeout(
    tmp_path, monkeypatch, capsys
):
    pytest.importorskip("distributed")
    info = tmp_path / "scheduler.json"
    scheduler = _start_scheduler(tmp_path, info)
    try:
        address = _scheduler_address(info, scheduler)
        monkeypatch.chdir(tmp_path)
        started = time.monotonic()
        rc = main(["map", MODEL, *GRID, "--out", "m.nc", "--scheduler", address,
                   "--cluster-timeout", "1"])  # fmt: skip
        waited = time.monotonic() - started
    finally:
        scheduler.terminate()
        scheduler.wait(30)
    err = capsys.readouterr().err.splitlines()
    assert rc == 2
    assert any(ln.startswith("map: waiting for workers") for ln in err), err
    errors = [ln for ln in err if ln.startswith("error:")]
    assert len(errors) == 1 and "--cluster-timeout" in errors[0]
    assert waited < 60
    assert not [p.name for p in tmp_path.iterdir() if p.name != "scheduler.json"]


def test_a_local_cluster_binds_to_the_loopback_interface(monkeypatch):
    """``--scheduler local``: scheduler and dashboard on 127.0.0.1 only."""
    distributed = pytest.importorskip("distributed")
    from creepgroan.analysis import _dask

    seen = {}

    class Refused(Exception):
        pass

    def fake_cluster(**kwargs):
        seen.update(kwargs)
        raise Refused

    monkeypatch.setattr(distributed, "LocalCluster", fake_cluster)
    with pytest.raises(Refused):
        _dask._connect("local", 2)
    assert seen["host"] == "127.0.0.1"
    assert seen["dashboard_address"].startswith("127.0.0.1:")
    assert seen["n_workers"] == 2


def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    # `creepgroan ... | head`: the pipe closes before the command prints; that is not an
    # output-file problem (no "error: output: cannot write" line); no temporary is left,
    # and a result file left is complete (continuation prints while its outputs are open).
    proc = subprocess.Popen(
        [sys.executable, "-m", "creepgroan.cli.main", "continuation", "idealized-brake-coulomb",
         "--speed", "0.1:0.3", "--at", "pressure=3", "--out", "x.nc"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    with proc:
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=120) == 141, err
    assert "error" not in err and "Traceback" not in err, err
    left = {p.name for p in tmp_path.iterdir()}
    assert left <= {"x.nc"}, left
    if left:
        assert read_netcdf(tmp_path / "x.nc")["period"].size > 0
