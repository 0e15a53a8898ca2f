"""The experimental map (thesis 5.4, Fig. 5.13): regression of boundary points, tables, ramps.

References: points sampled from known curves (exact recovery without noise, the stated
confidence level in a Monte Carlo with noise), a hand-built map with known boundaries, and for
ramp recordings the critical pressures the ramp simulation itself detects from its true stick
flag and the Hopf point from the eigenvalues.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import creepgroan
import creepgroan.cli.main
from creepgroan.errors import ParameterError
from creepgroan.identify.experimental_map import (
    BoundaryPoints,
    compare_with_map,
    experimental_map,
    experimental_regions,
    fit_boundary,
    ramp_boundary,
    read_boundary_points,
)
from creepgroan.io.measurements import read_measurement
from creepgroan.io.synthetic import write_recording
from creepgroan.plot.measurements import plot_experimental_map

SPEEDS = np.linspace(0.1, 1.0, 8)


def c12(w):
    return 1.0 + 3.0 * w - 1.5 * w**2


def c23(w):
    return 1.6 + 3.2 * w - 1.4 * w**2


def test_noise_free_points_of_a_quadratic_are_recovered_exactly():
    fit = fit_boundary(SPEEDS, c12(SPEEDS), 2)
    np.testing.assert_allclose(fit.power_coefficients(), [1.0, 3.0, -1.5], rtol=1e-10)
    w = np.linspace(0.1, 1.0, 37)
    np.testing.assert_allclose(fit(w), c12(w), rtol=1e-12)
    assert fit.dof == 5 and fit.residual_std < 1e-12


def test_confidence_band_covers_the_true_curve_at_its_level():
    rng = np.random.default_rng(0)
    w = np.array([0.15, 0.55, 0.95])
    hits, trials, sigma = np.zeros(w.size), 400, 0.05
    for _ in range(trials):
        fit = fit_boundary(SPEEDS, c12(SPEEDS) + sigma * rng.standard_normal(SPEEDS.size), 2)
        lo, hi = fit.band(w, 0.95)
        hits += (lo <= c12(w)) & (c12(w) <= hi)
    coverage = hits / trials
    # 95 % +- 3 binomial standard deviations (1.1 %)
    assert np.all(np.abs(coverage - 0.95) < 0.033), coverage
    fit = fit_boundary(SPEEDS, c12(SPEEDS) + sigma * rng.standard_normal(SPEEDS.size), 2)
    assert fit.residual_std == pytest.approx(sigma, rel=0.6)
    se = np.sqrt(np.diag(fit.covariance))
    assert np.all(
        np.abs(fit.coefficients - fit_boundary(SPEEDS, c12(SPEEDS), 2).coefficients) < 5 * se
    )


def test_a_smooth_non_polynomial_boundary_is_approximated():
    def curve(w):
        return 1.2 + 2.0 * np.sqrt(w)

    fit = fit_boundary(SPEEDS, curve(SPEEDS), 3)
    w = np.linspace(0.1, 1.0, 91)
    assert np.max(np.abs(fit(w) - curve(w))) < 0.02  # bar


def test_tables_in_csv_and_toml(tmp_path):
    csv = tmp_path / "points.csv"
    csv.write_text(
        "# measured on the rig\nspeed [rpm],p_c12 [MPa],p_c23 [bar]\n"
        "1.9099,0.13,1.9\n2.8648,,2.2\n4.7746,0.22,2.9\n"
    )
    pts = read_boundary_points(csv)
    np.testing.assert_allclose(pts.speed, [0.2, 0.3, 0.5], rtol=1e-4)
    np.testing.assert_allclose(pts.p_c12, [1.3, np.nan, 2.2])
    np.testing.assert_allclose(pts.p_c23, [1.9, 2.2, 2.9])
    w, p = pts.boundary("p_c12")
    np.testing.assert_allclose(p, [1.3, 2.2])
    assert w.size == 2
    toml = tmp_path / "points.toml"
    toml.write_text(
        '[[point]]\nspeed = "0.2 rad/s"\np_c12 = 1.3\np_c23 = "0.19 MPa"\n'
        "[[point]]\nspeed = 0.5\np_c23 = 2.9\n"
    )
    pts = read_boundary_points(toml)
    np.testing.assert_allclose(pts.p_c23, [1.9, 2.9])
    assert math.isnan(pts.p_c12[1])
    bad = tmp_path / "bad.toml"
    bad.write_text("[[point]]\nspeed = 0.2\np_c3 = 1.0\n")
    with pytest.raises(ParameterError, match="unknown key"):
        read_boundary_points(bad)


def _known_map() -> xr.Dataset:
    """A map with the boundaries c12, c23 (regions 1/2/3), as creep_groan_map writes it."""
    speed = np.linspace(0.1, 1.0, 30)
    pressure = np.linspace(0.0, 5.0, 40)
    b12, b23 = c12(speed), c23(speed)
    p = pressure[None, :]
    region = np.where(p < b12[:, None], 1, np.where(p < b23[:, None], 2, 3)).astype(np.int8)
    return xr.Dataset(
        {
            "region": (("speed", "pressure"), region),
            "boundary_12": ("speed", b12, {"units": "bar"}),
            "boundary_23": ("speed", b23, {"units": "bar"}),
        },
        coords={
            "speed": ("speed", speed, {"units": "rad/s"}),
            "pressure": ("pressure", pressure, {"units": "bar"}),
        },
        attrs={"model_name": "known", "mode": "test"},
    )


def test_experimental_map_against_a_simulated_one():
    pts = BoundaryPoints(SPEEDS, c12(SPEEDS), c23(SPEEDS), "known")
    exp = experimental_map(pts, 2)
    sim = _known_map()
    cmp = compare_with_map(exp, sim)
    assert cmp["rms_12"] < 1e-9 and cmp["rms_23"] < 1e-9
    assert cmp["agreement"] == 1.0 and cmp["cells"] == sim.region.size
    regions = experimental_regions(exp, [0.5], [0.0, 2.5, 4.9])  # c12 = 2.125, c23 = 2.85
    np.testing.assert_array_equal(regions, [[1, 2, 3]])
    # a map shifted by 0.3 bar disagrees on the cells between the curves
    shifted = experimental_map(BoundaryPoints(SPEEDS, c12(SPEEDS) + 0.3, c23(SPEEDS)), 2)
    assert compare_with_map(shifted, sim)["rms_12"] == pytest.approx(0.3, rel=1e-6)
    assert compare_with_map(shifted, sim)["agreement"] < 0.95
    fig = plot_experimental_map(exp, sim)
    assert isinstance(fig, Figure)
    assert isinstance(plot_experimental_map(exp), Figure)


def test_too_few_points_for_the_degree():
    with pytest.raises(ParameterError, match="distinct"):
        fit_boundary([0.1, 0.2, 0.3], [1.0, 1.1, 1.2], 3)
    exp = experimental_map(BoundaryPoints([0.1, 0.2], [1.0, 1.2], [2.0, 2.2]), 2)
    assert exp.attrs["p_c12.degree"] == 1 and exp.attrs["p_c12.dof"] == 0
    assert np.all(np.isnan(exp.p_c12_lower.values))


# ---------------------------------------------------------------------------------------------
# from ramp recordings


@pytest.fixture(scope="module")
def ramp_csv(tmp_path_factory):
    """Pressure 2 -> 4 -> 2 bar at 0.2 rad/s, written as a noisy rig recording."""
    from creepgroan.analysis.ramps import ramp_experiment

    model = creepgroan.load_preset("idealized-brake")
    r = ramp_experiment(
        model, "pressure", 2.0, 4.0, 10.0, fixed=0.2, sample_rate=5000.0, store_rate=None
    )
    path = tmp_path_factory.mktemp("ramp") / "ramp.csv"
    write_recording(r.dataset, path, noise=0.01, seed=2)
    return model, r, path


def test_boundary_points_from_a_ramp_recording(ramp_csv):
    model, truth, path = ramp_csv
    ds = read_measurement(path)
    for with_model in (model, None):
        b = ramp_boundary(ds, with_model)
        assert b.speed == pytest.approx(0.2, rel=1e-3)
        assert b.p_c23 == pytest.approx(truth.c23, rel=0.01)
        assert b.p_c12 == pytest.approx(truth.c12, rel=0.06)
        assert b.p_c12 < truth.hopf < b.p_c23  # hysteresis: region II between them


def test_map_experimental_command(tmp_path, capsys, cli, ramp_csv):
    table = tmp_path / "points.csv"
    rows = "\n".join(f"{w},{c12(w)},{c23(w)}" for w in SPEEDS)
    table.write_text("speed [rad/s],p_c12 [bar],p_c23 [bar]\n" + rows + "\n")
    over = tmp_path / "map.nc"
    creepgroan.write_netcdf(_known_map(), over)
    png, nc = tmp_path / "exp.png", tmp_path / "exp.nc"
    code = cli(
        ["map-experimental", str(table), "--over", str(over), "--plot", str(png), "--out", str(nc)]
    )
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("p_c12(Omega) = 1 +3 Omega -1.5 Omega^2 bar")
    assert out[1].startswith("p_c23(Omega) = 1.6 +3.2 Omega -1.4 Omega^2 bar")
    assert "regions agree on 100.0 %" in out[2]
    assert png.stat().st_size > 10_000
    ds = creepgroan.read_netcdf(nc)
    np.testing.assert_allclose(ds.p_c23_coef.values, [1.6, 3.2, -1.4], rtol=1e-9)
    # from a ramp recording: the detected critical pressures are printed
    _, truth, path = ramp_csv
    assert cli(["map-experimental", str(path), "--model", "idealized-brake"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith(f"{path}: Omega = 0.2 rad/s  p_c23 = ")
    printed = float(out[0].split("p_c23 = ")[1].split(" bar")[0])
    assert printed == pytest.approx(truth.c23, rel=0.01)
    assert "degree lowered to 0" in out[1]


@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["--degree", "1.5"], "--degree"),
        (["--confidence", "1"], "--confidence"),
        (["--plot", "x.gif"], "--plot"),
        (["--over", "/nonexistent/map.nc"], "/nonexistent/map.nc"),
    ],
)
def test_map_experimental_bad_input(tmp_path, capsys, cli, args, where):
    table = tmp_path / "points.csv"
    table.write_text("speed [rad/s],p_c12 [bar]\n0.1,1.0\n0.2,1.2\n0.3,1.3\n")
    out = tmp_path / "never.nc"
    assert cli(["map-experimental", str(table), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and where in err[0], err
    assert not out.exists()


def test_map_experimental_table_errors(tmp_path, capsys, cli):
    nospeed = tmp_path / "nospeed.csv"
    nospeed.write_text("p_c12 [bar],p_c23 [bar]\n1.0,2.0\n")
    badunit = tmp_path / "badunit.csv"
    badunit.write_text("speed [rad/s],p_c12 [m],p_c23 [bar]\n0.1,1.0,2.0\n")
    for path, what in ((nospeed, "speed"), (badunit, "does not convert")):
        assert cli(["map-experimental", str(path)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and what in err and "\n" not in err
