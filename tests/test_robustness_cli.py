"""``creepgroan robustness``: distributions with units, a small run on the real-brake rig, and
process hygiene (SIGTERM ends the workers, keeps the sample maps, ``--resume`` continues to
a bitwise identical result)."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import creepgroan
from _held import start_held
from creepgroan.analysis.robustness import samples
from creepgroan.cli.main import main
from creepgroan.errors import ParameterError
from creepgroan.io.netcdf import read_netcdf
from creepgroan.io.scatter import parse_scatter

PATIENCE = 300.0


def test_distributions_take_model_file_units():
    s = parse_scatter("shaft.damping=uniform:2 N*m*s:2.5 N*m*s")
    assert s.key == "shaft.damping" and s.distribution.params == (2.0, 2.5)
    assert s.units == "N*m*s"
    s = parse_scatter("friction.stribeck_velocity=truncnormal:25 mm/s:2 mm/s:20 mm/s:30 mm/s")
    assert np.allclose(s.distribution.params, (0.025, 0.002, 0.02, 0.03))
    s = parse_scatter("modes[2].alpha=lognormal:0.13:0.1")
    assert s.distribution.params == (0.13, 0.1)
    assert parse_scatter("friction.mu_difference=normal:0.009:0.0009").distribution.kind == "normal"
    with pytest.raises(ParameterError, match="does not convert"):
        parse_scatter("shaft.damping=uniform:2 m:3 m")
    with pytest.raises(ParameterError, match="not a model-file key"):
        parse_scatter("pad.weight=uniform:1:2")


def test_a_small_study_of_the_real_brake_writes_its_dataset_and_picture(tmp_path, monkeypatch):
    """Thesis ranges: mu_s - mu_d +-30 %, Stribeck velocity +-20 %."""
    monkeypatch.chdir(tmp_path)
    argv = ["robustness", "real-brake", "--speed", "0.1:0.6:2", "--pressure", "1:9:2",
            "--scatter", "friction.mu_difference=uniform:0.021:0.039",
            "--scatter", "friction.stribeck_velocity=uniform:43.76 mm/s:65.64 mm/s",
            "--samples", "2", "--workers", "1", "--out", "r.nc", "--plot", "r.png"]  # fmt: skip
    assert main(argv) == 0
    ds = read_netcdf(tmp_path / "r.nc")
    total = sum(ds[f"p_region_{k}"].values for k in (1, 2, 3, 4))
    assert np.allclose(total, 1.0)
    assert np.allclose(ds.p_groan.values, ds.p_region_2.values + ds.p_region_3.values)
    lo, hi = ds.p_groan_ci.values[..., 0], ds.p_groan_ci.values[..., 1]
    assert np.all((lo <= ds.p_groan.values) & (ds.p_groan.values <= hi))
    assert (tmp_path / "r.png").stat().st_size > 10_000
    assert not (tmp_path / "r.nc.samples").exists()
    # each parameter's samples in its own units (CF: one unit per variable), in range
    velocity = ds.sample_friction_stribeck_velocity
    assert velocity.attrs["units"] == "m/s" and velocity.attrs["nominal_value"] == 0.0547
    assert np.all((0.04376 <= velocity.values) & (velocity.values <= 0.06564))
    assert ds.sample_friction_mu_difference.attrs["units"] == "1"
    assert list(ds.parameter_units.values) == ["1", "m/s"]


# -- process hygiene -------------------------------------------------------------------------

MODEL = "idealized-brake"
N = 4
ARGS = ["--speed", "0.1:0.6:6", "--pressure", "1:12:4", "--scatter",
        "shaft.damping=uniform:2:2.5", "--samples", str(N)]  # fmt: skip


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("NUMBA_CACHE_DIR", str(Path(creepgroan.__file__).parents[2] / ".numba_cache"))
    env.update(OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    return env


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigterm_ends_the_workers_keeps_the_samples_and_resumes_bitwise(tmp_path, monkeypatch):
    err_path = tmp_path / "stderr.txt"
    # the sample maps after the first never end: SIGTERM finds one finished, others running
    argv = ["robustness", MODEL, *ARGS, "--workers", "2", "--out", "r.nc"]
    with open(err_path, "w") as err:
        proc = start_held(tmp_path, "creepgroan.analysis.robustness.samples:compute_sample", 1,
                          argv, env=_env(), stderr=err)  # fmt: skip
    ckpt = tmp_path / "r.nc.samples"
    deadline = time.monotonic() + PATIENCE
    while not (ckpt.is_dir() and any(ckpt.glob("tile-?????.npz"))):
        assert proc.poll() is None, err_path.read_text()
        assert time.monotonic() < deadline, "no sample map within the patience"
        time.sleep(0.02)
    family = psutil.Process(proc.pid).children(recursive=True)
    assert family, "the study runs worker processes"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(PATIENCE) == 143
    text = err_path.read_text()
    errors = [ln for ln in text.splitlines() if ln.startswith("error:")]
    assert "Traceback" not in text and len(errors) == 1, text
    assert "SIGTERM" in errors[0] and "--resume" in errors[0]
    _, alive = psutil.wait_procs(family, timeout=30)
    assert not alive
    assert not (tmp_path / "r.nc").exists()
    kept = len(list(ckpt.glob("tile-?????.npz")))
    assert kept == 1  # the first (the others were held)
    monkeypatch.chdir(tmp_path)
    done = []
    monkeypatch.setattr(samples, "compute_sample", _counted(samples.compute_sample, done))
    assert main(["robustness", MODEL, *ARGS, "--workers", "1", "--out", "r.nc", "--resume"]) == 0
    ds = read_netcdf(tmp_path / "r.nc")
    assert len(done) == ds.attrs["sample_maps"] - kept  # only the missing maps were computed
    assert not ckpt.exists()
    # (that a resumed study is bitwise the uninterrupted one: tests/test_robustness_maps.py)


def test_sigterm_while_the_study_is_written_keeps_the_samples_and_says_resume(
    tmp_path, monkeypatch, capsys
):
    """SIGTERM after the last sample map, while the NetCDF file is written: the one line of
    an interrupted study, every sample map kept, no output; ``--resume`` computes none."""
    import creepgroan.io.netcdf
    from creepgroan.errors import Terminated

    def terminated(ds, path):
        raise Terminated("terminated (SIGTERM)")

    argv = ["robustness", MODEL, *ARGS, "--workers", "1", "--out", "r.nc"]
    monkeypatch.chdir(tmp_path)
    with monkeypatch.context() as m:
        m.setattr(creepgroan.io.netcdf, "write_netcdf", terminated)
        assert main(argv) == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "SIGTERM" in err[0] and "--resume" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc.samples"]
    done = []
    monkeypatch.setattr(samples, "compute_sample", _counted(samples.compute_sample, done))
    assert main([*argv, "--resume"]) == 0
    assert done == [] and sorted(p.name for p in tmp_path.iterdir()) == ["r.nc"]


def _counted(func, done: list):
    def wrapper(*args):
        done.append(args[-1].index)
        return func(*args)

    return wrapper


_REAL_COMPUTE = samples.compute_sample


def _dies_on_the_last(model, grid, options, keys, task):
    """A worker that is killed (out of memory, say) while computing the last sample."""
    if task.index == _LAST:
        time.sleep(1.0)  # the other worker finishes the rest first
        os._exit(9)
    return _REAL_COMPUTE(model, grid, options, keys, task)


_LAST = 3  # one parameter, n = 2: A, B (A_B(1) = B): four distinct samples


def test_a_lost_worker_ends_the_study_with_the_samples_kept(tmp_path, monkeypatch):
    from creepgroan.analysis.maps import MapGrid
    from creepgroan.analysis.robustness import Distribution, Scatter, groan_robustness
    from creepgroan.errors import WorkLost

    model = creepgroan.load_preset(MODEL)
    grid = MapGrid((0.35, 0.5), (8.0,), "pressure")
    scatter = [Scatter("shaft.damping", Distribution("uniform", (2.0, 2.5)))]
    ckpt = tmp_path / "ckpt"
    monkeypatch.setattr(samples, "compute_sample", _dies_on_the_last)
    with pytest.raises(WorkLost, match=r"worker process was lost.*kept.*--resume"):
        groan_robustness(model, scatter, grid, 2, workers=2, checkpoint_dir=ckpt)
    kept = sorted(p.name for p in ckpt.glob("tile-?????.npz"))
    assert kept and "tile-00003.npz" not in kept
    monkeypatch.setattr(samples, "compute_sample", _REAL_COMPUTE)
    ds = groan_robustness(model, scatter, grid, 2, workers=1, checkpoint_dir=ckpt, resume=True)
    assert ds.to_dataset().attrs["sample_maps"] == 4
