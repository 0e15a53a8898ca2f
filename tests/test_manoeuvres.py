"""Drive manoeuvres and the ABS (thesis 6.3, Eq. 6.14-6.19).

References: the closed forms of Eq. 6.16/6.17 (constant friction coefficient), the exact
solution of Eq. 6.19 against a numerical ODE solution, synthetic maps with known boundaries
and paths with known crossing times, the plain :func:`creepgroan.simulate` at constant
inputs, and the acceptance relations of the issue on the example manoeuvres.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

import creepgroan as cg
import creepgroan.cli.main
from creepgroan.analysis.maps import MapGrid, creep_groan_map
from creepgroan.countermeasures.abs import (
    AbsController,
    AbsSettings,
    abs_pressure,
    detect_creep_groan,
    reference_speeds,
)
from creepgroan.countermeasures.manoeuvre_file import load_manoeuvre, loads_manoeuvre
from creepgroan.countermeasures.vehicle import (
    CouplingSettings,
    Manoeuvre,
    Vehicle,
    coupled_manoeuvre,
    groan_intervals,
    groan_time,
    groan_with_memory,
    map_based_manoeuvre,
    path_regions,
    pedal_ramp_speed,
    run_manoeuvre,
    steady_brake_torque,
)
from creepgroan.errors import ParameterError
from creepgroan.models import BAR, Schedule

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "manoeuvres"
VEHICLE = Vehicle(1200.0, 0.3, 180.0, resistance=118.0)
FAST = CouplingSettings(sample_rate=2000.0)


# ---------------------------------------------------------------------------------------------
# synthetic maps with known boundaries


def _synthetic_map(b12, b23, speeds=None, pressures=None) -> xr.Dataset:
    """A map whose regions follow the boundary functions b12(speed) < b23(speed) exactly."""
    s = np.linspace(0.02, 1.2, 31) if speeds is None else np.asarray(speeds)
    p = np.linspace(0.0, 10.0, 41) if pressures is None else np.asarray(pressures)
    lo, hi = b12(s)[:, None], b23(s)[:, None]
    region = np.where(p[None, :] >= hi, 3, np.where(p[None, :] >= lo, 2, 1)).astype(np.int8)
    in_range = lambda b: np.where((b >= p[0]) & (b <= p[-1]), b, np.nan)  # noqa: E731
    return xr.Dataset(
        {
            "region": (("speed", "pressure"), region),
            "boundary_12": (("speed",), in_range(b12(s))),
            "boundary_23": (("speed",), in_range(b23(s))),
            "n_hopf": (("speed",), (b23(s) <= p[-1]).astype(np.int16)),
        },
        coords={"speed": s, "pressure": p},
    )


def _b12(w):
    return 12.0 * np.asarray(w)


def _b23(w):
    return 20.0 * np.asarray(w) + 1.0


def test_regions_between_the_grid_follow_the_boundary_curves():
    """Linear boundaries are interpolated exactly; the nearest cell would miss by a cell."""
    groan_map = _synthetic_map(_b12, _b23)
    rng = np.random.default_rng(1)
    w = rng.uniform(0.03, 0.41, 2000)  # where both boundaries lie inside the map
    p = rng.uniform(0.0, 10.0, 2000)
    expected = np.where(p >= _b23(w), 3, np.where(p >= _b12(w), 2, 1))
    np.testing.assert_array_equal(path_regions(groan_map, w, p), expected)


def test_region_ii_memory_gives_the_crossing_times_of_the_path():
    """Accelerating at 4 bar: III until b23 = p (t = 0.5 s), II until b12 = p (t = 7/3 s);
    decelerating: I, then II from t = 2/3 s, III from t = 2.5 s."""
    groan_map = _synthetic_map(_b12, _b23)
    t = np.linspace(0.0, 3.0, 30001)
    up = path_regions(groan_map, 0.1 + 0.1 * t, np.full_like(t, 4.0))
    for initial in (True, False):  # region III at the start: groan either way
        groan = groan_with_memory(up, initial)
        (start, stop), *rest = groan_intervals(t, groan)
        assert not rest and start == 0.0
        assert stop == pytest.approx(7.0 / 3.0, abs=2e-4)
    down = path_regions(groan_map, 0.4 - 0.1 * t, np.full_like(t, 4.0))
    assert t[np.argmax(down == 2)] == pytest.approx(2.0 / 3.0, abs=2e-4)
    groan = groan_with_memory(down, False)
    (start, stop), *rest = groan_intervals(t, groan)
    assert not rest and start == pytest.approx(2.5, abs=2e-4) and stop == t[-1]
    assert groan_time(t, groan) == pytest.approx(0.5, abs=2e-4)
    # the memory rules on their own: II keeps, III sets, I clears
    np.testing.assert_array_equal(
        groan_with_memory([2, 2, 3, 2, 1, 2, 0, 3], True), [1, 1, 1, 1, 0, 0, 0, 1]
    )


# ---------------------------------------------------------------------------------------------
# the vehicle against Eq. 6.16 / 6.17


def _flat_friction_model():
    """The idealized brake with mu_s = mu_d: a constant coefficient as in Eq. 6.16."""
    return cg.load_preset("idealized-brake", ["friction.mu_static=0.325"])


def _kappa(model) -> float:
    return 0.325 * model.pressure_area * BAR * model.structure.shaft.radius


@pytest.mark.parametrize("rate", [0.08, -0.1])
def test_vehicle_speed_follows_eq_6_16_and_6_17(rate):
    """RK4 of Eq. 6.14 with the steady brake torque is exact for the quadratic of Eq. 6.16."""
    model = _flat_friction_model()
    p0 = 5.1
    pedal = Schedule((0.0, 20.0), (p0, p0 - 20.0 * rate))
    man = Manoeuvre(VEHICLE, model, pedal, 6.0, 0.3, "equilibrium")
    path = map_based_manoeuvre(man, _synthetic_map(_b12, _b23), step=0.01)
    t = path.path_time.values
    disk = model.structure.shaft.inertia
    ref = pedal_ramp_speed(VEHICLE, _kappa(model), p0, rate, 0.3, t, disk_inertia=disk)
    assert np.all(ref > 0)
    np.testing.assert_allclose(path.path_speed.values, ref, rtol=1e-11, atol=1e-12)
    torque = steady_brake_torque(model, path.path_speed.values, path.path_pressure.values)
    np.testing.assert_allclose(torque, _kappa(model) * path.path_pressure.values, rtol=1e-12)


def test_vehicle_stops_where_eq_6_17_reaches_zero_and_the_brakes_hold():
    model = _flat_friction_model()
    pedal = Schedule((0.0, 40.0), (5.0, 9.0))
    man = Manoeuvre(VEHICLE, model, pedal, 14.0, 0.6, "equilibrium")
    path = map_based_manoeuvre(man, _synthetic_map(_b12, _b23), step=0.002)
    disk = model.structure.shaft.inertia
    # the positive root of Omega(t) = 0 (Eq. 6.17 with a_0 = -0.1 bar/s)
    j = VEHICLE.inertia(disk)
    a = (180.0 - 0.3 * 118.0 - 2 * _kappa(model) * 5.0) / j
    b = 2 * _kappa(model) * -0.1 / (2 * j)
    t_stop = (-a - np.sqrt(a * a - 4 * b * 0.6)) / (2 * b)
    t = path.path_time.values
    first_zero = t[np.argmax(path.path_speed.values == 0.0)]
    assert first_zero == pytest.approx(t_stop, abs=0.004)
    assert np.all(path.path_speed.values[t >= first_zero] == 0.0)  # no rolling back, no creep
    assert not path.path_groan.values[t >= first_zero].any()


def test_coupled_vehicle_with_constant_friction_follows_eq_6_16():
    """The coupled simulation transmits the brake torque through the shaft: with mu_s = mu_d
    (no stick-slip) the wheel speed is Eq. 6.16 with the disks' inertia added, plus the
    bristle law's lag under a falling normal force: with ``dz/dt ~ d(g/sigma0)/dt`` the
    friction is ``mu N + sigma1 mu dN/dt / sigma0``, a constant torque difference."""
    model = _flat_friction_model()
    pedal = Schedule((0.0, 20.0), (5.1, 3.5))
    man = Manoeuvre(VEHICLE, model, pedal, 1.5, 0.3, "equilibrium")
    ds = coupled_manoeuvre(man, dataclasses.replace(FAST, disturbance=0.0))
    t = ds.time.values
    disk = model.structure.shaft.inertia
    ref = pedal_ramp_speed(VEHICLE, _kappa(model), 5.1, 0.08, 0.3, t, disk_inertia=disk)
    law, shaft = model.friction, model.structure.shaft
    force_rate = -0.08 * BAR * model.pressure_area  # [N/s]
    lag = law.bristle_damping * law.mu_dynamic * force_rate / law.bristle_stiffness  # [N]
    lag_speed = -2 * shaft.radius * lag / VEHICLE.inertia(disk) * t
    assert np.max(np.abs(ds.speed.values - ref - lag_speed)) < 2e-6 < 0.1 * lag_speed[-1]
    assert not ds.groan.values.any() and ds.attrs["coupling_iterations_max"] <= 3
    np.testing.assert_allclose(ds.disk_speed.values, ds.speed.values, atol=1e-3)


def test_coupled_run_with_a_heavy_vehicle_is_the_plain_simulation():
    """A vehicle too heavy to change speed turns the coupling into simulate() at constant inputs;
    the macro steps must not change the stick-slip."""
    model = cg.load_preset("idealized-brake")
    heavy = Vehicle(1e13, 0.3, 0.0)
    man = Manoeuvre(heavy, model, Schedule.constant(6.0), 0.5, 0.2, "stick")
    ds = coupled_manoeuvre(man, dataclasses.replace(FAST, disturbance=0.0))
    ref = cg.simulate(model, 0.5, speed=0.2, pressure=6.0, initial="stick", sample_rate=2000.0)
    assert np.ptp(ds.speed.values) < 1e-9
    scale = np.ptp(ref.torsion_angle.values)
    np.testing.assert_allclose(ds.torsion_angle.values, ref.torsion_angle.values, atol=1e-5 * scale)
    np.testing.assert_array_equal(ds.stick.values, ref.stick.values)
    np.testing.assert_allclose(ds.pad_acceleration.values, ref.pad_acceleration.values, atol=1e-2)
    assert ds.groan.values[ds.time.values > 0.1].all()


# ---------------------------------------------------------------------------------------------
# the ABS


@pytest.mark.parametrize("release", [True, False])
def test_abs_pressure_is_the_exact_solution_of_eq_6_19(release):
    b_de, b_in = 5.0, 10.0
    p0, pd0, pd1, dur = 2.0, 4.0, 6.5, 0.3
    times = np.linspace(0.0, dur, 31)

    def rhs(t, p):
        pd = pd0 + (pd1 - pd0) * t / dur
        return [-b_de * p[0]] if release else [b_in * (pd - p[0])]

    sol = solve_ivp(rhs, (0.0, dur), [p0], t_eval=times, rtol=1e-11, atol=1e-12)
    got = abs_pressure(p0, pd0, pd1, dur, release, b_de, b_in, times)
    np.testing.assert_allclose(got, sol.y[0], rtol=1e-8)


def test_abs_reapply_settles_at_the_pedal_pressure_errata_9():
    """The printed dp/dt = -b_in p + p_d would settle at p_d / b_in = 0.5 bar; ours at p_d."""
    p = abs_pressure(0.5, 5.0, 5.0, 3.0, False, 5.0, 10.0)
    assert p[0] == pytest.approx(5.0, rel=1e-12)
    # and never above the pedal: a released pedal vents the wheel cylinder
    assert abs_pressure(4.0, 3.0, 1.0, 0.1, False, 5.0, 10.0, [0.0, 0.05, 0.1]) == pytest.approx(
        [3.0, 2.0, 1.0]
    )


def test_creep_groan_is_one_disk_near_zero_while_the_other_turns():
    fs = 2000.0
    t = np.arange(0, 0.3, 1 / fs)
    w2 = np.full_like(t, 0.2)
    blocked = (t % 0.028) < 0.01  # the disk blocks for 10 ms every stick-slip period
    w1 = np.where(blocked, 0.001, 0.3)
    flags = detect_creep_groan(np.vstack([w1, w2]))
    np.testing.assert_array_equal(flags[0], blocked)
    assert not flags[1].any()
    np.testing.assert_allclose(reference_speeds([w1, w2])[0], w2)
    # both disks blocked together (in phase, or a standing car): the comparison sees nothing,
    # the comparison with the vehicle reference speed does
    both = np.vstack([w1, w1])
    assert not detect_creep_groan(both).any()
    np.testing.assert_array_equal(detect_creep_groan(w1, w2), blocked)
    assert not detect_creep_groan(np.zeros(5), np.zeros(5)).any()


def test_ecu_keeps_groan_for_the_hold_time_and_switches_the_valves():
    ctrl = AbsController(AbsSettings(5.0, 10.0, hold_time=0.1), 5.0)
    ctrl.observe([0.00, 0.01, 0.02], [True, False, False])
    assert ctrl.groan(0.1) and not ctrl.groan(0.1001)
    release, p = ctrl.advance(0.0, 0.1, Schedule.constant(5.0))
    assert release and p[0] == pytest.approx(5.0 * np.exp(-0.5))
    release, _ = ctrl.advance(0.2, 0.3, Schedule.constant(5.0))
    assert not release and ctrl.pressure == pytest.approx(5.0 - (5.0 - 5 * np.exp(-0.5)) / np.e)


def test_abs_settings_are_checked():
    with pytest.raises(ParameterError, match=r"abs\.b_de"):
        AbsSettings(0.0, 10.0)
    with pytest.raises(ParameterError, match=r"abs\.threshold"):
        AbsSettings(5.0, 10.0, threshold=1.5)
    with pytest.raises(ParameterError, match=r"abs\.control_period"):
        AbsSettings(5.0, 10.0, control_period=0.5)


# ---------------------------------------------------------------------------------------------
# acceptance on the example manoeuvres (a coarse map, 2 kHz samples)


@pytest.fixture(scope="module")
def idealized_map():
    model = cg.load_preset("idealized-brake")
    grid = MapGrid.linspace((0.02, 1.2, 31), (0.0, 10.0, 21), "pressure")
    return creep_groan_map(model, grid, workers=1)


def _example(name: str, **changes) -> Manoeuvre:
    return dataclasses.replace(load_manoeuvre(EXAMPLES / f"{name}.toml").manoeuvre, **changes)


def _agree(ds) -> bool:
    return bool(ds["groan_times_agree"].item())


def test_drive_off_groans_longer_than_stopping_and_cadence_cuts_it(idealized_map):
    drive_off = run_manoeuvre(_example("drive-off", duration=5.5), idealized_map, FAST)
    t_drive = float(drive_off.groan_time_coupled.item())
    assert 4.0 < float(drive_off.groan_time_map.item()) < 5.3 and _agree(drive_off)
    # the stop of stopping.toml, from t = 6 s on (same path: the car at 0.5155 rad/s, 5.6 bar)
    stop_man = _example(
        "stopping",
        duration=4.0,
        initial_speed=0.5155,
        pedal=Schedule((0.0, 34.0), (5.6, 9.0)),
    )
    stopping = run_manoeuvre(stop_man, idealized_map, FAST)
    t_stop_map = float(stopping.groan_time_map.item())
    t_stop_sim = float(stopping.groan_time_coupled.item())
    assert 0.5 < t_stop_sim < t_stop_map < 2.5
    assert t_drive > 2 * t_stop_map and float(drive_off.groan_time_map.item()) > 2 * t_stop_map
    # they differ for the stop: the coupled groan starts late (the unstable equilibrium needs
    # time to grow into stick-slip), and both end as the car stands still
    (m0, m1), *_ = groan_intervals(stopping.path_time.values, stopping.path_groan.values[0])
    (c0, c1), *_ = groan_intervals(stopping.time.values, stopping.groan.values[0])
    assert c0 > m0 + 0.3 and c1 == pytest.approx(m1, abs=0.05)
    cadence = run_manoeuvre(_example("cadence", duration=2.0), idealized_map, FAST)
    t_cad = float(cadence.groan_time_coupled.item())
    assert t_cad < 0.5 < 4.0 < t_drive and _agree(cadence)
    assert float(cadence.groan_time_map.item()) < 0.5
    # the re-applied pressure enters region II without groan (near the equilibrium)
    regions = cadence.path_region.values[0]
    groan = cadence.path_groan.values[0]
    late = cadence.path_time.values > 0.5
    assert (regions[late] == 2).any() and not groan[late].any()


def test_abs_leaves_only_short_bursts(idealized_map, tmp_path):
    man = _example("abs", duration=3.0)
    ds = run_manoeuvre(man, idealized_map, FAST)
    assert list(ds.case.values) == ["without_abs", "with_abs"]
    without, with_abs = ds.sel(case="without_abs"), ds.sel(case="with_abs")
    assert float(without.groan_time_coupled) > 2.9 and float(without.groan_time_map) > 2.9
    assert float(with_abs.longest_burst) < 0.3 and float(with_abs.groan_time_coupled) < 0.3
    assert _agree(with_abs) and _agree(without)
    # the ABS released the pressure while it detected groan, and came back to the pedal's
    p = with_abs.pressure.values
    assert p.min() < 2.5 and p[-1] == pytest.approx(5.0, abs=1e-3)
    assert with_abs.abs_detection.values.any() and with_abs.abs_release.values.any()
    late = ds.time.values > 1.0
    acc_with = np.abs(with_abs.pad_acceleration.values[late]).max()
    acc_without = np.abs(without.pad_acceleration.values[late]).max()
    assert acc_with < 0.5 * acc_without
    # the result travels through NetCDF and is drawn
    from creepgroan.plot.manoeuvres import save_manoeuvre_plot

    cg.write_netcdf(ds, tmp_path / "abs.nc")
    back = cg.read_netcdf(tmp_path / "abs.nc")
    assert back.groan.dtype == bool and back.path_groan.dtype == bool
    save_manoeuvre_plot(back, tmp_path / "abs.png")
    assert (tmp_path / "abs.png").stat().st_size > 10_000


# ---------------------------------------------------------------------------------------------
# manoeuvre files and the command line


_SMALL = """
[meta]
name = "small"
[vehicle]
mass = "1.2 t"
wheel_radius = "300 mm"
drive_torque = 180.0
resistance = 118.0
[brake]
model = "idealized-brake"
set = ["shaft.damping=2.5"]
[pressure]
initial = 5.1
rate = "-0.08 bar/s"
[manoeuvre]
duration = 0.4
initial_speed = 0.05
[simulation]
sample_rate = 1000
[map]
speed = [0.02, 1.0, 6]
pressure = [0.0, 8.0, 9]
"""


def test_manoeuvre_file_with_units_and_a_ramp():
    spec = loads_manoeuvre(_SMALL, source="small.toml")
    man = spec.manoeuvre
    assert man.vehicle.mass == pytest.approx(1200.0) and man.vehicle.wheel_radius == 0.3
    assert man.pedal(10.0) == pytest.approx(5.1 - 0.8) and man.pedal(100.0) == 0.0
    assert man.model.structure.shaft.damping == 2.5 and man.initial == "stick"
    assert spec.settings.sample_rate == 1000.0 and spec.map_grid.shape == (6, 9)


@pytest.mark.parametrize(
    ("edit", "where", "what"),
    [
        (("mass = ", "mas = "), "vehicle.mas", 'did you mean "mass"'),
        (("[simulation]", "[simulaton]"), "simulaton", 'did you mean "simulation"'),
        (("initial = 5.1", 'initial = "5 m"'), "pressure.initial", "does not convert to bar"),
        (("duration = 0.4", "duration = -1"), "manoeuvre.duration", "must be > 0"),
        (('"idealized-brake"', '"idealised-brake"'), "brake.model", 'did you mean "idealized'),
        (("shaft.damping=2.5", "shaft.dampin=2.5"), "brake.model", 'did you mean "damping"'),
        (("speed = [0.02, 1.0, 6]", "speed = [1.0, 0.02, 6]"), "map.speed", "needs B > A"),
        (
            ("initial_speed = 0.05", "initial_speed = 0.05\ninitial = 'sticky'"),
            "manoeuvre",
            "stick",
        ),
    ],
)
def test_bad_manoeuvre_files_give_one_located_error(edit, where, what):
    text = _SMALL.replace(*edit)
    with pytest.raises(ParameterError) as info:
        loads_manoeuvre(text, source="small.toml")
    message = str(info.value)
    assert message.startswith(f"small.toml: {where}") and what in message, message
    assert "\n" not in message


def _cli(monkeypatch, argv):
    monkeypatch.setitem(creepgroan.cli.main.COMMANDS, "manoeuvre", "creepgroan.cli.manoeuvre")
    return creepgroan.cli.main.main(argv)


def test_cli_writes_netcdf_and_png_and_prints_both_groan_times(tmp_path, capsys, monkeypatch):
    src = tmp_path / "small.toml"
    src.write_text(_SMALL)
    out, png = tmp_path / "small.nc", tmp_path / "small.png"
    assert _cli(monkeypatch, ["manoeuvre", str(src), "--out", str(out), "--plot", str(png)]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("small: groan ") and "(map, region-II memory)" in line
    assert "(coupled)" in line and "tolerance" in line
    ds = cg.read_netcdf(out)
    assert ds.attrs["manoeuvre_file"] == _SMALL and ds.sizes["time"] == 401
    assert ds.attrs["shaft.damping"] == 2.5 and png.stat().st_size > 10_000
    # the map written by `creepgroan map` of another brake is refused before any output
    other = tmp_path / "map.nc"
    model = cg.load_preset("idealized-brake")
    grid = MapGrid.linspace((0.02, 1.0, 3), (0.0, 8.0, 5), "pressure")
    cg.write_netcdf(creep_groan_map(model, grid, workers=1), other)
    out2 = tmp_path / "again.nc"
    code = _cli(monkeypatch, ["manoeuvre", str(src), "--map", str(other), "--out", str(out2)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --map:")
    assert "shaft.damping" in err[0] and not out2.exists()


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    bad = tmp_path / "bad.toml"
    bad.write_text(_SMALL.replace("b_de", "x").replace("resistance = 118.0", "resistence = 1"))
    out = tmp_path / "bad.nc"
    assert _cli(monkeypatch, ["manoeuvre", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1 and "vehicle.resistence" in err[0] and 'did you mean "resistance"' in err[0]
    )
    assert not out.exists() and not list(tmp_path.glob("*.partial"))
    assert _cli(monkeypatch, ["manoeuvre", str(tmp_path / "missing.toml")]) == 2
    assert "cannot read the manoeuvre file" in capsys.readouterr().err
