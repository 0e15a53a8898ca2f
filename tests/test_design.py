"""Shaft damping (thesis 6.2), the risk figure and design sweeps.

References: exact polygon areas (shoelace, hand-computed overlaps), synthetic maps whose
groan area is known by construction, the lead's measured critical speeds of the calibrated
preset (``docs/map.md``: Omega_c23 0.369 -> 0.332 rad/s, Omega_c12 0.561 -> 0.474 rad/s at
8 bar for d = 2 -> 2.5 N m s), the thesis' direction of change (more damping, less groan),
and plain simulations on either side of a critical speed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

import creepgroan as cg
import creepgroan.cli.main
from creepgroan.countermeasures.design import (
    Envelope,
    compare_variants,
    critical_speeds,
    damping_study,
    groan_risk,
    parameter_sweep,
    parameter_value,
    sweep_table,
    variant,
)
from creepgroan.errors import ParameterError

MODEL = cg.load_preset("idealized-brake")


# ---------------------------------------------------------------------------------------------
# envelope geometry


def test_envelope_areas_are_exact():
    rect = Envelope.rectangle((0.1, 0.8), pressure=(2.0, 10.0))
    assert rect.area == pytest.approx(0.7 * 8.0)
    tri = Envelope(((0.0, 0.0), (2.0, 0.0), (0.0, 2.0)))
    assert tri.area == pytest.approx(2.0)
    # unit cells on a grid 0, 1, 2 (cells clipped to the grid: [0, .5], [.5, 1.5], [1.5, 2])
    cells = tri.cell_areas([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    # by hand: the hypotenuse x + y = 2 cuts the cells [0,.5]x[1.5,2] and [1.5,2]x[0,.5]
    # into triangles of area 0.125; [.5,1.5]^2 in half; the lower-left quarter-cell is full
    expected = np.array([[0.25, 0.5, 0.125], [0.5, 0.5, 0.0], [0.125, 0.0, 0.0]])
    np.testing.assert_allclose(cells, expected, atol=1e-15)
    assert cells.sum() == pytest.approx(tri.area)
    # a concave polygon: an L of area 3
    ell = Envelope(((0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)))
    assert ell.cell_areas(np.linspace(0, 2, 7), np.linspace(0, 2, 5)).sum() == pytest.approx(3.0)


def test_envelope_rejects_bad_input():
    with pytest.raises(ParameterError, match="increasing ranges"):
        Envelope.rectangle((0.8, 0.1), pressure=(2, 10))
    with pytest.raises(ParameterError, match="at least 3"):
        Envelope(((0, 0), (1, 1)))
    with pytest.raises(ParameterError, match="zero area"):
        Envelope(((0, 0), (1, 1), (2, 2)))


def _synthetic_map(speeds, pressures, boundary):
    """Region III above ``boundary(speed)`` (in cells), I below: a known groan area."""
    region = np.where(pressures[None, :] >= boundary(speeds)[:, None], 3, 1).astype(np.int8)
    return xr.Dataset(
        {"region": (("speed", "pressure"), region)},
        coords={"speed": speeds, "pressure": pressures},
    )


def test_groan_risk_of_a_synthetic_map_is_the_known_area():
    speeds = np.linspace(0.0, 1.0, 11)
    pressures = np.linspace(0.0, 10.0, 21)  # spacing 0.5 bar
    ds = _synthetic_map(speeds, pressures, lambda w: np.full(w.shape, 6.0))
    # cells with p >= 6 span [5.75, 10] (half cells at the grid's end)
    risk = groan_risk(ds, Envelope.rectangle((0.0, 1.0), pressure=(0.0, 10.0)))
    assert risk.groan_area == pytest.approx(1.0 * 4.25)
    assert risk.area_iii == pytest.approx(4.25) and risk.area_ii == 0
    assert risk.fraction == pytest.approx(0.425)
    inner = Envelope.rectangle((0.2, 0.6), pressure=(5.0, 9.0))
    assert groan_risk(ds, inner).groan_area == pytest.approx(0.4 * (9.0 - 5.75))
    with pytest.raises(ParameterError, match="reaches beyond the map"):
        groan_risk(ds, Envelope.rectangle((0.5, 1.2), pressure=(1.0, 9.0)))
    with pytest.raises(ParameterError, match="over normal_force"):
        groan_risk(ds, Envelope.rectangle((0.1, 0.5), normal_force=(1.0, 9.0)))


def test_groan_risk_converges_to_the_area_under_a_boundary_curve():
    """Region III above p = 2 + 8 w^2 on [0, 1] x [0, 10]: area 10 - 2 - 8/3 = 16/3.

    The cells a monotone boundary crosses bound the error: at most one column and one row of
    cells, ``dp + 10 dw``."""
    env = Envelope.rectangle((0.0, 1.0), pressure=(0.0, 10.0))
    for n in (21, 41, 81, 161, 321):
        ds = _synthetic_map(np.linspace(0, 1, n), np.linspace(0, 10, n), lambda w: 2 + 8 * w * w)
        error = abs(groan_risk(ds, env).groan_area - 16 / 3)
        assert error <= 10 / (n - 1) + 10 / (n - 1)
    assert error < 2e-3
    # the polygon path (clipping) agrees with the rectangle's closed form
    poly = Envelope(((0, 0), (1, 0), (1, 10), (0, 10), (0, 5)))  # a rectangle with 5 corners
    assert not poly.is_rectangle
    ds = _synthetic_map(np.linspace(0, 1, 41), np.linspace(0, 10, 41), lambda w: 2 + 8 * w * w)
    assert groan_risk(ds, poly).groan_area == pytest.approx(groan_risk(ds, env).groan_area)


# ---------------------------------------------------------------------------------------------
# shaft damping (6.2)


def test_damping_moves_both_critical_speeds_at_8_bar_down():
    """Acceptance: the lead's numbers with the calibrated preset (thesis: 0.62 and 0.42 rad/s
    measured without, 0.35 rad/s with damping material)."""
    w23_a, w12_a = critical_speeds(MODEL, 8.0, bracket=(0.1, 1.0))
    damped = variant(MODEL, "shaft.damping", 2.5)
    w23_b, w12_b = critical_speeds(damped, 8.0, bracket=(0.1, 1.0))
    assert w23_a == pytest.approx(0.369, abs=1e-3)
    assert w12_a == pytest.approx(0.561, abs=2e-3)
    assert w23_b == pytest.approx(0.332, abs=1e-3)
    assert w12_b == pytest.approx(0.474, abs=2e-3)
    assert w23_b < w23_a and w12_b < w12_a
    # independent check of Omega_c12 by plain runs from stick: stick-slip persists 3 % below,
    # dies 3 % above (4 s)
    for model, w12 in ((MODEL, w12_a), (damped, w12_b)):
        late = []
        for w in (0.97 * w12, 1.03 * w12):
            ds = cg.simulate(model, 4.0, speed=w, pressure=8.0, rtol=1e-7, sample_rate=4000)
            late.append(float(ds.stick.values[ds.time.values > 3.7].mean()))
        assert late[0] > 0.01 and late[1] == 0.0


@pytest.fixture(scope="module")
def study():
    grid = cg.MapGrid.linspace((0.1, 0.9, 9), (1.0, 11.0, 9), "pressure")
    env = Envelope.rectangle((0.1, 0.9), pressure=(2.0, 10.0))
    return damping_study(MODEL, grid, env, (2.0, 2.5), workers=1, critical_pressure=None)


def test_more_shaft_damping_shrinks_regions_ii_and_iii(study):
    area = study["groan_area"].values
    assert area[1] < area[0]  # thesis 6.2: "the area of regions II and III is decreased"
    assert study["relative_change"].values[1] == pytest.approx(area[1] / area[0] - 1)
    assert study["groan_area_change"].values[0] == 0
    groan = np.isin(study.region.values, (2, 3))
    assert not np.any(groan[1] & ~groan[0])  # damping never adds a groaning cell here
    np.testing.assert_allclose(study["shaft_damping"].values, [2.0, 2.5])
    np.testing.assert_allclose(study["area_II"].values + study["area_III"].values, area, rtol=1e-12)


def test_variant_maps_and_risk_pictures(study, tmp_path):
    from creepgroan.plot.countermeasures import plot_risk, plot_variant_maps

    fig = plot_variant_maps(study, measured={"d = 2 N m s": [(0.62, 8.0), (0.42, 8.0)]})
    assert isinstance(fig, Figure)
    fig.savefig(tmp_path / "maps.png")
    assert isinstance(plot_risk(study), Figure)
    path = cg.write_netcdf(study, tmp_path / "study.nc")
    back = cg.read_netcdf(path)
    assert list(back["variant"].values) == ["d = 2 N m s", "d = 2.5 N m s"]


# ---------------------------------------------------------------------------------------------
# sweeps


def test_variant_goes_through_the_model_file():
    m = variant(MODEL, "friction.mu_difference", 0.012)
    assert m.friction.mu_static == pytest.approx(0.325 + 0.012)
    assert parameter_value(m, "friction.mu_difference") == pytest.approx(0.012)
    assert parameter_value(MODEL, "pad.stiffness") == 9.87e6
    assert math.isnan(parameter_value(MODEL, "pad.nothing"))
    with pytest.raises(ParameterError, match=r"shaft\.damping"):
        variant(MODEL, "shaft.damping", -1.0)
    with pytest.raises(ParameterError, match="did you mean"):
        variant(MODEL, "shaft.dampin", 2.0)


def test_sweep_ranks_designs_by_the_groan_area(tmp_path):
    grid = cg.MapGrid.linspace((0.1, 0.9, 7), (1.0, 11.0, 7), "pressure")
    env = Envelope.rectangle((0.1, 0.9), pressure=(1.0, 11.0))
    sweep = parameter_sweep(
        MODEL,
        {"shaft.damping": [1.5, 3.0], "friction.mu_difference": [0.005, 0.013]},
        grid,
        env,
        workers=1,
    )
    area = dict(zip(zip(sweep["parameter"].values, sweep["value"].values, strict=True),
                    sweep["groan_area"].values, strict=True))  # fmt: skip
    base = float(sweep["baseline_groan_area"])
    # physics (thesis 6.2 and 3.2): damping and a smaller mu_s - mu_d reduce groan
    assert area[("shaft.damping", 3.0)] < base < area[("shaft.damping", 1.5)]
    assert area[("friction.mu_difference", 0.005)] < base < area[("friction.mu_difference", 0.013)]
    ranks = sweep["rank"].values
    assert sorted(ranks) == [1, 2, 3, 4]
    best = int(np.argmin(sweep["groan_area"].values))
    assert ranks[best] == 1
    lines = sweep_table(sweep)
    assert lines[0].startswith("baseline: groan area")
    assert len(lines) == 2 + 4
    from creepgroan.plot.countermeasures import plot_tornado

    fig = plot_tornado(sweep)
    assert isinstance(fig, Figure)
    fig.savefig(tmp_path / "tornado.png")


def test_sweep_rejects_an_invalid_variant_before_any_map():
    grid = cg.MapGrid.linspace((0.1, 0.9, 3), (1.0, 11.0, 3), "pressure")
    env = Envelope.rectangle((0.1, 0.9), pressure=(1.0, 11.0))
    with pytest.raises(ParameterError, match=r"pad\.mass=-2"):
        parameter_sweep(MODEL, {"pad.mass": [1.0, -2.0]}, grid, env, workers=1)


def test_compare_variants_needs_variants():
    grid = cg.MapGrid.linspace((0.1, 0.9, 3), (1.0, 11.0, 3), "pressure")
    with pytest.raises(ParameterError, match="at least one"):
        compare_variants({}, grid, Envelope.rectangle((0.1, 0.9), pressure=(1, 11)))


# ---------------------------------------------------------------------------------------------
# CLI


def test_cli_damping_writes_map_and_prints_areas(cli, capsys, tmp_path):
    out, png = tmp_path / "d.nc", tmp_path / "d.png"
    rc = cli([
        "countermeasure", "damping", "idealized-brake", "--speed", "0.1:0.9:6",
        "--pressure", "1:11:6", "--envelope-speed", "0.1:0.8", "--envelope-load", "2:10",
        "--critical-at", "none", "--workers", "1", "--out", str(out), "--plot", str(png),
    ])  # fmt: skip
    text = capsys.readouterr().out.strip().splitlines()
    assert rc == 0
    assert text[0].startswith("d = 2 N m s: groan area II + III")
    assert text[1].startswith("d = 2.5 N m s:") and "%" in text[1]
    assert out.is_file() and png.is_file()
    ds = cg.read_netcdf(out)
    assert ds["groan_area"].values[1] < ds["groan_area"].values[0]


def test_cli_sweep_prints_the_ranking(cli, capsys, tmp_path):
    rc = cli([
        "countermeasure", "sweep", "idealized-brake", "--vary", "shaft.damping=1.5,2.5",
        "--speed", "0.1:0.9:5", "--pressure", "1:11:5", "--workers", "1",
        "--plot", str(tmp_path / "t.png"),
    ])  # fmt: skip
    text = capsys.readouterr().out
    assert rc == 0
    assert "rank" in text and "shaft.damping" in text
    assert (tmp_path / "t.png").is_file()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["damping", "--damping", "2,2"], "--damping: the damping values must differ"),
        (["damping", "--damping", "2,x"], "--damping: expected a number"),
        (["damping", "--envelope-speed", "0.05:0.5"], "--envelope: the operating envelope"),
        (["damping", "--envelope", "0.1,2;0.5,2"], "envelope: needs at least 3"),
        (["sweep", "--vary", "shaft.dampin=1,2"], "did you mean"),
        (["sweep", "--vary", "pad.mass=-1"], "--vary pad.mass=-1"),
        (["sweep", "--vary", "shaft.damping"], "--vary: expected KEY=V1,V2"),
    ],
)
def test_cli_errors_are_one_line_and_write_nothing(cli, capsys, tmp_path, argv, message):
    out = tmp_path / "x.nc"
    rc = cli([
        "countermeasure", argv[0], "idealized-brake", "--speed", "0.1:0.9:3",
        "--pressure", "1:11:3", *argv[1:], "--out", str(out), "--plot", str(tmp_path / "x.png"),
    ])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], err
    assert list(tmp_path.iterdir()) == []
