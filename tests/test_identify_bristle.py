"""Bristle identification (thesis 4.2, Eq. 4.2-4.3): synthetic ground truth, closed forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import creepgroan as cg
import creepgroan.cli.main as cli_main
from creepgroan.errors import ParameterError
from creepgroan.identify.bristle import (
    CMAES,
    PARAMETERS,
    DifferentialEvolution,
    GeneticAlgorithm,
    GlobalResult,
    SearchSpace,
    autocorrelation_time,
    default_bounds,
    identify_bristle,
    prepare_record,
    record_initial_state,
)
from creepgroan.simulation import compile_model, initial_state

#: Table 4.3: X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1).
TRUTH = np.array([0.325, 0.009, 0.025, 3.97e8, 3.84e5])


def _model(**at):
    return cg.load_preset("idealized-brake").at(**({"speed": 0.2, "pressure": 9.0} | at))


def _noisy(ds, level=0.01, seed=1):
    """Seeded Gaussian noise, ``level`` of each channel's peak-to-peak."""
    rng = np.random.default_rng(seed)
    out = ds.copy(deep=True)
    sigma = {}
    for name in ("torsion_angle", "torsion_rate"):
        v = out[name].values
        sigma[name] = level * np.ptp(v)
        out[name].values = v + rng.normal(0.0, sigma[name], v.size)
    return out, sigma


@pytest.fixture(scope="module")
def record_015():
    """0.15 s (5 stick-slip cycles) of the idealized rig at 0.2 rad/s, 9 bar, from stick."""
    model = _model()
    clean = cg.simulate(model, 0.15)
    noisy, sigma = _noisy(clean)
    return model, clean, noisy, sigma


@dataclasses.dataclass(frozen=True)
class StartAt:
    """A 'global method' that proposes one point (to test the polish and the uncertainty)."""

    x: tuple
    space: SearchSpace
    name = "start"

    def budget(self, dim):
        return 1

    def minimize(self, evaluate, dim, rng):
        u = self.space.to_unit(np.array(self.x))
        f = float(evaluate(u[None])[0])
        return GlobalResult(u, f, 1, np.array([[1.0, f]]))


# ---------------------------------------------------------------------------------------------
# Eq. 4.3 and Eq. 4.2


def test_initial_state_is_eq_4_3_for_the_two_dof_model():
    """x0 = dtheta0 k_theta / (r k_x) (errata 6: k_r is k_x), z0 = dtheta0 k_theta / (r sigma0)."""
    model = _model()
    mech = model.structure.mechanics()
    k, r = model.structure.shaft.stiffness, model.structure.shaft.radius
    kx, s0 = model.structure.pad.stiffness, model.friction.bristle_stiffness
    a0, w0 = 0.0121, 0.2
    y = record_initial_state(mech, model.friction, a0, w0, 2500.0, shaft_damping=False)
    np.testing.assert_allclose(y, [a0, a0 * k / (r * kx), w0, 0.0, a0 * k / (r * s0)], rtol=1e-12)


def test_initial_state_with_shaft_damping_is_the_simulators_stick_state():
    model = _model()
    system = compile_model(model)
    stick = initial_state(system, "stick").state
    y = record_initial_state(
        system.mechanics, model.friction, stick[0], stick[2], system.normal_force(0.0)
    )
    np.testing.assert_allclose(y, stick, rtol=1e-12, atol=1e-18)


def test_objective_at_the_truth_is_the_noise_floor(record_015):
    """W(X_true)^2 = sum of omega0^2 noise_angle^2 + noise_rate^2 (a chi-square, n = 2 x 3001)."""
    model, clean, noisy, sigma = record_015
    from creepgroan.identify.bristle import BristleObjective

    w0 = math.sqrt(model.structure.shaft.stiffness / model.structure.shaft.inertia)
    exact = BristleObjective(model, prepare_record(clean, model), rtol=1e-10, initial_fit=1)
    scale = math.sqrt(clean.sizes["time"]) * w0 * sigma["torsion_angle"]
    assert exact(TRUTH) < 1e-4 * scale  # noise-free record, exact start: W = 0
    obj = BristleObjective(model, prepare_record(noisy, model), rtol=1e-8)
    n = noisy.sizes["time"]
    expected = math.sqrt(n * ((w0 * sigma["torsion_angle"]) ** 2 + sigma["torsion_rate"] ** 2))
    w = obj(TRUTH, initial=(clean.torsion_angle.values[0], clean.torsion_rate.values[0]))
    assert abs(w / expected - 1.0) < 0.03  # 3 % >> 1/sqrt(2 n) = 0.9 %


def test_search_space_log_scale():
    space = SearchSpace((0.2, 0.0, 1e-3, 1e6, 1e2), (0.4, 0.05, 1e-1, 1e10, 1e6))
    mid = space.to_physical(np.full(5, 0.5))
    np.testing.assert_allclose(mid, [0.3, 0.025, 1e-2, 1e8, 1e4], rtol=1e-12)  # geometric means
    np.testing.assert_allclose(space.to_physical(space.to_unit(TRUTH)), TRUTH, rtol=1e-12)
    with pytest.raises(ParameterError, match="log scale"):
        space.with_bounds({"bristle_stiffness": (0.0, 1e9)})
    with pytest.raises(ParameterError, match="unknown parameter"):
        space.with_bounds({"sigma0": (1.0, 2.0)})


def test_default_bounds_hold_the_truth(record_015):
    model, _, noisy, _ = record_015
    space = default_bounds(prepare_record(noisy, model), model)
    u = space.to_unit(TRUTH)
    assert np.all((u > 0.05) & (u < 0.95)), u


def test_autocorrelation_time_closed_forms():
    """White noise: 1; AR(1) with coefficient phi: (1 + phi) / (1 - phi)."""
    rng = np.random.default_rng(3)
    assert autocorrelation_time(rng.normal(size=50_000)) == pytest.approx(1.0, abs=0.05)
    phi = 0.8
    e = rng.normal(size=200_000)
    x = np.empty_like(e)
    x[0] = e[0]
    for i in range(1, e.size):
        x[i] = phi * x[i - 1] + e[i]
    assert autocorrelation_time(x) == pytest.approx((1 + phi) / (1 - phi), rel=0.08)


# ---------------------------------------------------------------------------------------------
# the global methods on closed-form problems


def _sphere(u):
    return np.sum((np.atleast_2d(u) - 0.3) ** 2, axis=1)


@pytest.mark.parametrize(
    "method",
    [
        GeneticAlgorithm(generations=150),
        DifferentialEvolution(popsize=8, maxiter=60),
        CMAES(max_evaluations=1200),
    ],
    ids=["ga", "de", "cma"],
)
def test_global_methods_find_a_known_minimum_reproducibly(method):
    res = method.minimize(_sphere, 5, np.random.default_rng(7))
    again = method.minimize(_sphere, 5, np.random.default_rng(7))
    tol = 0.1 if method.name == "ga" else 0.01
    np.testing.assert_allclose(res.u, 0.3, atol=tol)
    np.testing.assert_array_equal(res.u, again.u)
    assert res.n_evaluations <= method.budget(5)
    assert np.all(np.diff(res.history[:, 1]) <= 0)  # best-so-far never gets worse


def test_genetic_algorithm_settings_of_table_4_2():
    ga = GeneticAlgorithm()
    assert (ga.generations, ga.individuals, ga.generation_gap, ga.mutation_probability) == (
        200,
        10,
        0.8,
        0.7,
    )
    assert ga.offspring == 8 and ga.budget(5) == 10 + 200 * 8
    ones = np.ones((1, 5 * ga.bits), dtype=np.int8)
    np.testing.assert_allclose(ga._decode(ones, 5), 1.0)
    np.testing.assert_allclose(ga._decode(0 * ones, 5), 0.0)
    # Stochastic universal sampling: each individual is picked floor or ceil of its share.
    fit = np.array([2.0, 1.0, 0.5, 0.5])
    picks = GeneticAlgorithm._sus(fit, 8, np.random.default_rng(0))
    counts = np.bincount(picks, minlength=4)
    expected = 8 * fit / fit.sum()
    assert np.all(np.abs(counts - expected) < 1.0)


# ---------------------------------------------------------------------------------------------
# recovery of known parameters


def test_recovers_table_4_3_from_a_short_noisy_record(record_015):
    """Acceptance (unit version): 0.15 s, 1 % noise; DE with a small budget, then the polish."""
    model, _, noisy, sigma = record_015
    res = identify_bristle(
        noisy, model, method=DifferentialEvolution(popsize=6, maxiter=25), seed=0
    )
    err = np.abs(res.x - TRUTH) / TRUTH
    assert err[0] < 0.01, res.report()
    assert err[1] < 0.05, res.report()
    assert err[2] < 0.15, res.report()
    for i in (3, 4):
        assert err[i] < 0.30 or res.estimates[i].weakly_determined, res.report()
    # The reported 95 % intervals are honest: the truth lies within twice their half-width.
    for e, true in zip(res.estimates, TRUTH, strict=True):
        if not e.weakly_determined:
            assert abs(e.value - true) / true < 2.0 * e.relative_halfwidth + 1e-3, res.report()
    # At the optimum the residuals are the measurement noise: white, of the noise's size.
    assert res.objective <= res.objective_global
    assert res.autocorrelation < 1.3
    assert res.residual_rms[0] == pytest.approx(sigma["torsion_angle"], rel=0.05)
    assert res.residual_rms[1] == pytest.approx(sigma["torsion_rate"], rel=0.05)
    # The identified model is complete: it round-trips through a model file and simulates.
    ident = res.to_model()
    assert ident.operating.pressure.values == (9.0,)
    np.testing.assert_allclose(ident.pressure_area, model.pressure_area, rtol=1e-9)
    again = cg.loads_model(cg.dump_model(ident), ident.name)
    assert again.friction == ident.friction and again.structure == ident.structure
    sim = cg.simulate(again, 0.15)
    ref = noisy.torsion_angle.values
    assert np.sqrt(np.mean((sim.torsion_angle.values - ref) ** 2)) < 3 * 0.01 * np.ptp(ref)


def test_a_record_without_stick_phases_leaves_the_contact_parameters_weak():
    """Pure slip oscillation (1 rad/s, 2 bar): sigma0, sigma1 barely act; the flag says so."""
    model = _model(speed=1.0, pressure=2.0)
    clean = cg.simulate(model, 0.1)
    assert float(clean.stick.mean()) < 0.01
    noisy, _ = _noisy(clean)
    record = prepare_record(noisy, model)
    space = default_bounds(record, model)
    res = identify_bristle(record, model, method=StartAt(tuple(TRUTH), space), bounds=space)
    weak = res.weakly_determined
    assert weak["bristle_stiffness"] and weak["bristle_damping"], res.report()
    assert not weak["mu_dynamic"], res.report()
    assert abs(res.x[0] / TRUTH[0] - 1) < 0.01


def test_same_seed_same_result_whatever_the_workers():
    model = _model()
    noisy, _ = _noisy(cg.simulate(model, 0.03))
    ga = GeneticAlgorithm(generations=2, individuals=6)
    kw = {"method": ga, "polish": False}
    one = identify_bristle(noisy, model, seed=11, workers=1, **kw)
    two = identify_bristle(noisy, model, seed=11, workers=2, **kw)
    other = identify_bristle(noisy, model, seed=12, workers=1, **kw)
    np.testing.assert_array_equal(one.x, two.x)
    np.testing.assert_array_equal(one.history, two.history)
    assert not np.array_equal(one.x, other.x)


# ---------------------------------------------------------------------------------------------
# bad records


def test_bad_records_are_one_line_errors(record_015):
    model, _, noisy, _ = record_015
    with pytest.raises(ParameterError, match="missing channel 'torsion_rate'"):
        prepare_record(noisy.drop_vars("torsion_rate"), model)
    bad = noisy.copy(deep=True)
    bad["torsion_angle"].values[100] = np.nan
    with pytest.raises(ParameterError, match="NaN"):
        prepare_record(bad, model)
    bad = noisy.copy(deep=True)
    bad["torsion_angle"].attrs["units"] = "N"
    with pytest.raises(ParameterError, match="does not convert"):
        prepare_record(bad, model)
    t = noisy.time.values.copy()
    t[50] = t[49]
    with pytest.raises(ParameterError, match="increase strictly"):
        prepare_record(noisy.assign_coords(time=t), model)
    with pytest.raises(ParameterError, match="window"):
        prepare_record(noisy, model, window="0.2:0.3")
    ramp = noisy.copy(deep=True)
    ramp["speed"].values = np.linspace(0.1, 0.3, ramp.sizes["time"])
    with pytest.raises(ParameterError, match="constant operating point"):
        prepare_record(ramp, model)
    deg = noisy.copy(deep=True)
    deg["torsion_angle"] = deg.torsion_angle * (180 / np.pi)
    deg["torsion_angle"].attrs["units"] = "deg"
    rec = prepare_record(deg, model)
    np.testing.assert_allclose(rec.angle, noisy.torsion_angle.values, rtol=1e-12)
    with pytest.raises(ParameterError, match="method"):
        identify_bristle(noisy, model, method="pso")
    # Eq. 4.3 starts in stick: a window starting mid-slip is refused, with a stick time to use.
    with pytest.raises(ParameterError, match=r"starts sliding.*stick phase holds t = 0\.02"):
        identify_bristle(noisy, model, window="0.01:0.15")
    assert len(PARAMETERS) == 5


# ---------------------------------------------------------------------------------------------
# command line


def _one_error_line(capsys, where):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and where in err[0], err
    return err[0]


def test_cli_identify_friction_writes_a_model_file_simulate_takes(
    tmp_path, capsys, monkeypatch, record_015
):
    monkeypatch.setitem(cli_main.COMMANDS, "identify", "creepgroan.cli.identify")
    _, _, noisy, _ = record_015
    data = tmp_path / "rec.nc"
    cg.write_netcdf(noisy, data)
    out = tmp_path / "identified.toml"
    png = tmp_path / "fit.png"
    args = ["identify", "friction", str(data), "--model", "idealized-brake", "--method", "ga"]
    args += ["--max-evaluations", "60", "--workers", "1", "--seed", "3", "--window", "0:0.05"]
    args += ["--no-progress", "--plot", str(png), "--out", str(out)]
    assert cli_main.main(args) == 0
    report = capsys.readouterr().out
    assert "W = " in report and "sigma0" in report
    model = cg.load_model(out)
    assert model.friction.name == "bristle" and model.structure.kind == "two-dof"
    assert png.stat().st_size > 10_000
    assert cli_main.main(["simulate", str(out), "--duration", "0.05"]) == 0


@pytest.mark.parametrize(
    ("extra", "where"),
    [
        (["--method", "pso"], "--method"),
        (["--seed", "x"], "--seed"),
        (["--bound", "sigma9=1:2"], "bounds"),
        (["--window", "5:6"], "window"),
    ],
)
def test_cli_identify_bad_input_exits_2_without_output(
    tmp_path, capsys, monkeypatch, record_015, extra, where
):
    monkeypatch.setitem(cli_main.COMMANDS, "identify", "creepgroan.cli.identify")
    _, _, noisy, _ = record_015
    data = tmp_path / "rec.nc"
    cg.write_netcdf(noisy, data)
    out = tmp_path / "identified.toml"
    args = ["identify", "friction", str(data), "--model", "idealized-brake", "--workers", "1"]
    assert cli_main.main([*args, "--no-progress", *extra, "--out", str(out)]) == 2
    _one_error_line(capsys, where)
    assert not out.exists()


def test_cli_identify_missing_channel(tmp_path, capsys, monkeypatch, record_015):
    monkeypatch.setitem(cli_main.COMMANDS, "identify", "creepgroan.cli.identify")
    _, _, noisy, _ = record_015
    data = tmp_path / "rec.nc"
    cg.write_netcdf(noisy.drop_vars("torsion_angle"), data)
    out = tmp_path / "identified.toml"
    args = ["identify", "friction", str(data), "--model", "idealized-brake", "--out", str(out)]
    assert cli_main.main(args) == 2
    assert "torsion_angle" in _one_error_line(capsys, "record")
    assert not out.exists()
