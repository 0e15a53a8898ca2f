"""Calibration on critical points: recovery of hidden parameters, intervals, CLI, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.cli.main import main
from creepgroan.identify.boundaries import model_boundary
from creepgroan.identify.calibration import ParameterSpace, calibrate, predict_points
from creepgroan.io.calibration_points import CalibrationPoint, read_calibration_points

PRESET = cg.load_preset("idealized-brake")
#: The hidden truth: a rig whose area and Stribeck velocity differ from the preset's.
TRUTH = {"brake.pressure_area": 2.826e-3 * 1.25, "friction.stribeck_velocity": 0.025 * 0.8}


def _truth_model():
    space = ParameterSpace(PRESET, list(TRUTH))
    return space.model_at(list(TRUTH.values()))


def _points(model, specs):
    out = []
    for k, (boundary, speed, load, ramp) in enumerate(specs):
        probe = CalibrationPoint(boundary, speed, load, "pressure", ramp, label=f"row {k}")
        value = model_boundary(model, probe, rel_tol=1e-7)
        if ramp == "speed":
            speed = value
        else:
            load = value
        out.append(CalibrationPoint(boundary, speed, load, "pressure", ramp, label=f"row {k}"))
    return out


def test_recovers_hidden_parameters_and_predicts_held_out_points():
    """Points from the tool's own boundary solvers at a hidden parameter set: the fit from
    the preset's values recovers it within 2 % and predicts points it was not fitted on."""
    truth = _truth_model()
    fit_specs = [
        ("II/III", 0.1, 3.0, "load"),
        ("II/III", 0.2, 3.0, "load"),
        ("II/III", 0.3, 3.0, "load"),
        ("II/III", 0.5, 8.0, "speed"),
    ]
    points = _points(truth, fit_specs)
    result = calibrate(PRESET, points, list(TRUTH))
    for key, value in TRUTH.items():
        i = result.keys.index(key)
        assert result.estimate[i] == pytest.approx(value, rel=0.02), key
        assert result.start[i] != pytest.approx(value, rel=0.1)  # it had to move
    assert np.max(np.abs(result.residuals)) < 1e-4
    assert np.all(np.abs(result.loo_error) < 0.03)
    held_out = _points(truth, [("II/III", 0.4, 3.0, "load"), ("I/II", 0.2, 3.0, "load")])
    pred = predict_points(result.model, held_out)
    meas = np.array([p.measured for p in held_out])
    np.testing.assert_allclose(pred, meas, rtol=0.03)


def test_intervals_cover_the_truth_with_noisy_points():
    """Gauss-Newton intervals from noisy points contain the hidden values; correlated
    parameters are flagged."""
    truth = _truth_model()
    specs = [("II/III", w, 3.0, "load") for w in (0.08, 0.12, 0.2, 0.3, 0.45)]
    points = _points(truth, specs)
    rng = np.random.default_rng(3)
    noisy = [
        CalibrationPoint(p.boundary, p.speed, p.load * (1 + 0.01 * rng.standard_normal()),
                         label=p.label)
        for p in points
    ]  # fmt: skip
    result = calibrate(PRESET, noisy, list(TRUTH), leave_one_out=False)
    for key, value in TRUTH.items():
        i = result.keys.index(key)
        assert result.lower[i] < value < result.upper[i], key
    assert result.correlation.shape == (2, 2)
    assert result.correlation[0, 0] == pytest.approx(1.0)


def test_calibrated_file_loads_and_keeps_its_record(tmp_path, capsys):
    csv = tmp_path / "points.csv"
    csv.write_text(
        "boundary,speed [rad/s],pressure [bar],source\n"
        "II/III,0.2,2.9,thesis 4.2\nII/III,0.1,3.4,made up\n"
    )
    out = tmp_path / "cal.toml"
    code = main(["calibrate", "idealized-brake", str(csv), "--free", "brake.pressure_area",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "p_c23 at 0.2 rad/s" in text and "brake.pressure_area" in text
    model = cg.load_model(out)
    assert model.calibration["free"] == ["brake.pressure_area"]
    assert len(model.calibration["points"]) == 2
    again = cg.loads_model(cg.dump_model(model))
    assert again.calibration == model.calibration
    assert cg.stability(model, speed=0.2, pressure=9.0).max_real_eigenvalue > 0


def test_points_csv_units_and_overrides(tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text(
        "boundary,speed [rpm],pressure [MPa],ramp,set\n"
        "II/III,1.9098593171,0.29,pressure,\n"
        "I/II,6,0.8,speed,shaft.damping=2.5\n"
    )
    pts = read_calibration_points(csv)
    assert pts[0].speed == pytest.approx(0.2) and pts[0].load == pytest.approx(2.9)
    assert pts[1].ramp == "speed" and pts[1].overrides == ("shaft.damping=2.5",)
    assert pts[1].quantity == "Omega_c12"


@pytest.mark.parametrize(
    ("rows", "args", "where"),
    [
        ("II/III,0.2,2.9\n", ["--free", "friction.mu_statik"], "--free friction.mu_statik"),
        ("II/III,0.2,2.9\n", ["--free", "model.type"], "--free model.type"),
        ("II/III,-0.2,2.9\n", ["--free", "brake.pressure_area"], "row 2: speed"),
        ("II/III,0.2,2.9\n", [], "POINTS"),
        ("II/III,0.2,2.9\nII/III,0.3,3\n", ["--model-coulomb"], "row 2"),
    ],
)
def test_bad_input_is_one_error_line(tmp_path, capsys, rows, args, where):
    csv = tmp_path / "p.csv"
    csv.write_text("boundary,speed [rad/s],pressure [bar]\n" + rows)
    model = "idealized-brake"
    if args == ["--model-coulomb"]:
        model, args = "idealized-brake-coulomb", ["--free", "friction.mu_static"]
    out = tmp_path / "o.toml"
    code = main(["calibrate", model, str(csv), *args, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("error: ") and where in err[0]
    assert not out.exists()


def test_points_from_a_ramp_result(tmp_path):
    """`--from-ramps` reads the critical values that `creepgroan ramp --out` stores."""
    import xarray as xr

    from creepgroan.io.calibration_points import points_from_ramps

    ds = xr.Dataset(
        {"p_c23": ((), 2.9), "p_c12": ((), 2.3), "hysteresis": ((), 0.6)},
        attrs={"ramp.quantity": "pressure", "ramp.fixed": 0.2, "ramp.fixed_quantity": "speed"},
    )
    path = tmp_path / "ramp.nc"
    cg.write_netcdf(ds, path)
    pts = sorted(points_from_ramps([str(path)]), key=lambda p: p.boundary)
    assert [(p.boundary, p.speed, p.load, p.ramp) for p in pts] == [
        ("I/II", 0.2, 2.3, "load"),
        ("II/III", 0.2, 2.9, "load"),
    ]


def test_one_step_leave_one_out_agrees_with_full_refits():
    """The default leave-one-out (one Gauss-Newton step from the full fit) against the full
    Levenberg-Marquardt refit without each point, on noisy synthetic points."""
    truth = _truth_model()
    specs = [("II/III", w, 3.0, "load") for w in (0.08, 0.15, 0.3, 0.45)]
    points = _points(truth, specs)
    noisy = [
        CalibrationPoint(p.boundary, p.speed, p.load * (1 + 0.02 * e), label=p.label)
        for p, e in zip(points, (1.0, -0.7, 0.4, -1.2), strict=True)
    ]
    step = calibrate(PRESET, noisy, list(TRUTH), loo_refit=False)
    refit = calibrate(PRESET, noisy, list(TRUTH), loo_refit=True)
    assert np.all(np.isfinite(step.loo_error))
    # left-out errors of a few per cent, alike to a small fraction of themselves
    np.testing.assert_allclose(step.loo_error, refit.loo_error, atol=0.003)


def test_a_predicted_bracket_never_changes_the_i_ii_boundary():
    """A warm start with a tight spread that misses the boundary widens its bracket and
    finds the same boundary as the cold search (to the tolerance)."""
    point = CalibrationPoint("I/II", 0.2, 2.3, "pressure", "load", label="row 1")
    cold = model_boundary(PRESET, point, rel_tol=1e-4)
    for guess in (cold * 1.03, cold / 1.02, cold * (1 + 2e-4)):
        warm = model_boundary(PRESET, point, guess, rel_tol=1e-4, spread=1e-4)
        assert warm == pytest.approx(cold, rel=2.5e-4)
