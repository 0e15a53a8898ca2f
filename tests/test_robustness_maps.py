"""The robustness study against independent truth: zero scatter is the plain map; with one
scattered parameter the probability at a cell is the distribution's mass on the groaning
side of the cell's boundary, found by the boundary solver directly; the result does not
depend on the scheduling or on resuming."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import creepgroan
from creepgroan.analysis.maps import MapGrid, creep_groan_map
from creepgroan.analysis.robustness import Distribution, Scatter, groan_robustness, with_values
from creepgroan.identify.boundaries import model_boundary
from creepgroan.io.calibration_points import CalibrationPoint

DAMPING = Distribution("uniform", (2.0, 2.5))  # thesis 6.2: 2 to 2.5 N m s
#: (0.35 rad/s, 8 bar) lies between Omega_c23 of d = 2.5 and d = 2 N m s,
#: (0.5 rad/s, 8 bar) between their Omega_c12 (docs/map.md).
CELLS = MapGrid((0.35, 0.5), (8.0,), "pressure")
N = 32


@pytest.fixture(scope="module")
def ideal():
    return creepgroan.load_preset("idealized-brake")


@pytest.fixture(scope="module")
def one_parameter(ideal, tmp_path_factory):
    ckpt = tmp_path_factory.mktemp("robustness") / "ckpt"
    result = groan_robustness(
        ideal, [Scatter("shaft.damping", DAMPING)], CELLS, N, seed=5, workers=2,
        checkpoint_dir=ckpt,
    )  # fmt: skip
    return result.to_dataset(), ckpt


def _damping_on_boundary(model, boundary: str, speed: float, load: float) -> float:
    """The shaft damping at which the cell (speed, load) lies on the model's boundary."""
    point = CalibrationPoint(boundary, speed, load, label="cell")

    def gap(d: float) -> float:
        m = with_values(model, ("shaft.damping",), (d,))
        return model_boundary(m, point, rel_tol=1e-5) - load

    return brentq(gap, *DAMPING.params, xtol=1e-5)


def test_zero_scatter_gives_the_plain_maps_indicator_exactly(ideal):
    grid = MapGrid(tuple(np.linspace(0.1, 0.7, 4)), tuple(np.linspace(1.0, 10.0, 5)), "pressure")
    plain = creep_groan_map(ideal, grid, workers=1).region.values
    scatter = [
        Scatter("shaft.damping", Distribution("normal", (2.0, 0.0))),
        Scatter("friction.mu_difference", Distribution("uniform", (0.009, 0.009))),
    ]
    ds = groan_robustness(ideal, scatter, grid, 8, workers=1).to_dataset()
    assert ds.attrs["sample_maps"] == 1
    assert len(set(plain.ravel().tolist()) - {0}) >= 3, "the grid shows several regions"
    for k in (1, 2, 3, 4):
        assert np.array_equal(ds[f"p_region_{k}"].values, (plain == k).astype(float))
    assert np.array_equal(ds.p_groan.values, np.isin(plain, (2, 3)).astype(float))
    assert np.array_equal(ds.p_history.values, (plain == 2).astype(float))
    assert np.all(np.isnan(ds.s1_groan_area.values))  # nothing varies: no index


def test_one_parameter_probability_is_the_mass_beyond_the_boundary(ideal, one_parameter):
    ds, _ = one_parameter
    d23 = _damping_on_boundary(ideal, "II/III", 0.35, 8.0)
    d12 = _damping_on_boundary(ideal, "I/II", 0.5, 8.0)
    assert 2.0 < d23 < 2.5 and 2.0 < d12 < 2.5
    # less damping, more groan: unstable below d23, stick-slip cycle below d12
    unstable = ds.p_region_3.values[0, 0] + ds.p_region_4.values[0, 0]
    assert ds.p_region_4.values[0, 0] == 0
    truth23, truth12 = DAMPING.cdf(d23), DAMPING.cdf(d12)
    lo, hi = ds.p_region_3_ci.values[0, 0]
    assert lo <= truth23 <= hi
    lo, hi = ds.p_groan_ci.values[1, 0]
    assert lo <= truth12 <= hi
    # Sobol points stratify each column: within one stratum of the 2 N samples
    assert abs(unstable - truth23) <= 1.0 / N
    assert abs(ds.p_groan.values[1, 0] - truth12) <= 1.0 / N
    # the II/III critical speed at 8 bar lies between the two speed lines exactly for the
    # samples that are unstable at 0.35 rad/s
    assert ds.omega_c23_count.values[0] == round(unstable * 2 * N)
    q = ds.omega_c23_quantiles.values[:, 0]
    assert np.all((0.35 < q) & (q < 0.5))


def test_the_result_is_bitwise_the_same_on_one_worker_and_after_resuming(ideal, one_parameter):
    ds, ckpt = one_parameter
    tiles = sorted(ckpt.glob("tile-?????.npz"))
    assert len(tiles) == ds.attrs["sample_maps"]
    for p in tiles[::2]:
        p.unlink()
    again = groan_robustness(
        ideal, [Scatter("shaft.damping", DAMPING)], CELLS, N, seed=5, workers=1,
        checkpoint_dir=ckpt, resume=True,
    ).to_dataset()  # fmt: skip
    for name, var in ds.data_vars.items():
        a, b = np.asarray(var.values), np.asarray(again[name].values)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.filterwarnings("ignore::ResourceWarning")
@pytest.mark.filterwarnings("ignore:Port:UserWarning")
def test_a_dask_cluster_gives_bitwise_the_local_processes_result(ideal, one_parameter):
    distributed = pytest.importorskip("distributed")
    ds, _ = one_parameter  # two local worker processes
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
        host="127.0.0.1", dashboard_address=None,
    ) as cluster:  # fmt: skip
        remote = groan_robustness(
            ideal, [Scatter("shaft.damping", DAMPING)], CELLS, N, seed=5,
            scheduler=cluster.scheduler_address,
        ).to_dataset()  # fmt: skip
    assert list(remote.data_vars) == list(ds.data_vars)
    for name, var in ds.data_vars.items():
        a, b = np.asarray(var.values), np.asarray(remote[name].values)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
