"""Coulomb identification (thesis 4.1, Eq. 4.1) on simulated stick-slip with 1 % noise.

References: the true coefficients of the simulated model, and the closed-form 1-DOF Coulomb
cycle (thesis Eq. 3.4-3.7 with damping), which gives the bias of Eq. 4.1's small-damping
assumption independently of the identification.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

import creepgroan
from creepgroan.errors import ParameterError
from creepgroan.identify.coulomb import coulomb_cycle_1dof, eq41_prediction, identify_coulomb
from creepgroan.io.presets import resolve_model
from creepgroan.io.synthetic import add_noise
from creepgroan.plot.measurements import plot_coulomb_identification
from creepgroan.signals.stickslip import stick_segments

# The Coulomb preset now has its own area (calibrated on its I/II boundary); these checks
# were written for the bristle rig's area and keep it.
BRISTLE_AREA = ["brake.pressure_area=2.826e-3"]

SPEED, PRESSURE = 0.1, 9.0  # rad/s, bar: the idealized rig groans (Coulomb, region II/III)
MU_S, MU_D = 0.3375, 0.325  # idealized-brake-coulomb (thesis 4.1: mu_s - mu_d = 0.0125)


@pytest.fixture(scope="module")
def one_dof():
    model = resolve_model("idealized-brake-coulomb", ["model.type=one-dof", *BRISTLE_AREA])
    return model, creepgroan.simulate(model, 0.5, speed=SPEED, pressure=PRESSURE)


@pytest.fixture(scope="module")
def two_dof():
    model = resolve_model("idealized-brake-coulomb", BRISTLE_AREA)
    return model, creepgroan.simulate(model, 0.5, speed=SPEED, pressure=PRESSURE)


def test_closed_form_cycle_matches_the_switch_simulation(one_dof):
    """Stick and slip durations of Eq. 3.6-3.7 against the simulated 1-DOF stick flag."""
    model, sim = one_dof
    sh = model.structure.shaft
    normal = float(sim.normal_force.values[0])
    cyc = coulomb_cycle_1dof(
        sh.inertia, sh.stiffness, sh.damping, sh.radius, normal, SPEED, MU_S, MU_D
    )
    phases = stick_segments(sim.stick.values, sim.time.values, min_samples=5)[1:-1]
    dt = 1 / 20_000
    assert np.median(np.diff(phases, axis=1)) == pytest.approx(cyc["stick_time"], abs=dt)
    assert np.median(np.diff(phases[:, 0])) == pytest.approx(cyc["period"], abs=dt)
    # exit angle: the stick ends where k dtheta + d Omega0 reaches mu_s N r
    assert cyc["exit_angle"] * sh.stiffness + sh.damping * SPEED == pytest.approx(
        MU_S * normal * sh.radius, rel=1e-12
    )


def test_eq41_reproduces_its_closed_form_bias_on_the_1dof_model(one_dof):
    model, sim = one_dof
    normal = float(sim.normal_force.values[0])
    pred = eq41_prediction(model, SPEED, normal, MU_S, MU_D)
    # the small-damping bias at 0.1 rad/s, 9 bar (damping ratio 2.2 %)
    assert pred["mu_dynamic_bias"] == pytest.approx(0.0031, abs=2e-4)
    assert pred["delta_mu_bias"] == pytest.approx(-0.122, abs=0.005)
    res = identify_coulomb(add_noise(sim, 0.01, seed=1), model)
    assert res.n_cycles >= 12
    assert res.mu_dynamic == pytest.approx(pred["mu_dynamic"], rel=5e-4)
    assert res.delta_mu == pytest.approx(pred["delta_mu"], rel=0.02)
    assert np.mean(res.entry_angle) == pytest.approx(pred["entry_angle"], rel=1e-4)
    assert np.mean(res.exit_angle) == pytest.approx(pred["exit_angle"], rel=1e-4)
    assert res.mu_dynamic == pytest.approx(MU_D, rel=0.01)  # acceptance: mu_d within 1 %


def test_slip_arc_estimate_is_exact_on_the_1dof_model(one_dof):
    model, sim = one_dof
    res = identify_coulomb(add_noise(sim, 0.01, seed=2), model, method="slip-arc")
    assert res.mu_dynamic == pytest.approx(MU_D, rel=1e-3)
    assert res.delta_mu == pytest.approx(MU_S - MU_D, rel=0.02)
    assert res.mu_static == pytest.approx(MU_S, rel=1e-3)
    # the fitted slip arcs are the shaft's damped oscillation
    sh = model.structure.shaft
    omega0, delta = np.sqrt(sh.stiffness / sh.inertia), sh.damping / (2 * sh.inertia)
    assert res.slip_frequency == pytest.approx(
        np.sqrt(omega0**2 - delta**2) / (2 * np.pi), rel=1e-3
    )
    assert res.slip_decay == pytest.approx(delta, rel=0.1)


def test_two_dof_rig_model(two_dof):
    """The preset (pads on a carrier): mu_d within 1 %; mu_s - mu_d as far as Eq. 4.1 allows."""
    model, sim = two_dof
    noisy = add_noise(sim, 0.01, seed=3)
    normal = float(sim.normal_force.values[0])
    pred = eq41_prediction(model, SPEED, normal, MU_S, MU_D)
    eq41 = identify_coulomb(noisy, model)
    arc = identify_coulomb(noisy, model, method="slip-arc", segmentation=eq41.segmentation)
    for res in (eq41, arc):
        assert res.mu_dynamic == pytest.approx(MU_D, rel=0.01)
    assert arc.mu_dynamic == pytest.approx(MU_D, rel=1e-3)
    # Eq. 4.1 loses the 12 % of its damping bias and more: disk and pads vibrate together on
    # the carrier while sticking, which moves the break-away angle (docs/measurements.md)
    assert eq41.delta_mu < pred["delta_mu"] < MU_S - MU_D
    assert eq41.delta_mu == pytest.approx(MU_S - MU_D, rel=0.4)
    # with the inertia torque read off the pad acceleration the slip-arc estimate gets close
    assert arc.delta_mu == pytest.approx(MU_S - MU_D, rel=0.1)
    without_pad = identify_coulomb(noisy.drop_vars("pad_acceleration"), model, method="slip-arc")
    assert abs(arc.delta_mu - (MU_S - MU_D)) < abs(without_pad.delta_mu - (MU_S - MU_D))
    ds = arc.to_dataset()
    assert ds.sizes["cycle"] == arc.n_cycles and float(ds.mu_dynamic) == arc.mu_dynamic
    assert arc.friction().mu_static == pytest.approx(arc.mu_static)
    fig = plot_coulomb_identification(noisy, eq41)
    assert isinstance(fig, Figure)
    assert any("mu_d" in line for line in eq41.lines())


def test_identification_needs_stick_slip():
    model = resolve_model("idealized-brake-coulomb", BRISTLE_AREA)
    sim = creepgroan.simulate(model, 0.3, speed=0.3, pressure=9.0)  # slides steadily
    with pytest.raises(ParameterError, match=r"slip arc|cycle"):
        identify_coulomb(sim, model)
    with pytest.raises(ParameterError, match="torsion_angle"):
        identify_coulomb(sim.drop_vars("torsion_angle"), model)
    with pytest.raises(ParameterError, match="method"):
        identify_coulomb(sim, model, method="genetic")
    with pytest.raises(ParameterError, match="does not return to stick"):
        sh = model.structure.shaft
        coulomb_cycle_1dof(sh.inertia, sh.stiffness, 60.0, sh.radius, 2500.0, 0.3, MU_S, MU_D)
