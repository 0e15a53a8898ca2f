"""Stability of steady sliding against the thesis' own linearization (Eq. 3.24-3.25)."""

from __future__ import annotations

import numpy as np
import pytest

from creepgroan import calibrate_pressure_area, load_preset, stability
from creepgroan.friction import Bristle
from creepgroan.models import BrakeModel, OneDof, Operating, Pad, Shaft, TwoDof

SHAFT = Shaft(inertia=0.2025, stiffness=1.036e4, damping=2.0, radius=0.15)


def thesis_matrix_1dof(law: Bristle, speed: float, normal_force: float) -> np.ndarray:
    """Eq. 3.25 with the printed partial derivatives of phi (alpha = 1 and alpha = 2)."""
    i, k, d, r = SHAFT.inertia, SHAFT.stiffness, SHAFT.damping, SHAFT.radius
    ms, md, vs, s0, s1 = (
        law.mu_static,
        law.mu_dynamic,
        law.stribeck_velocity,
        law.bristle_stiffness,
        law.bristle_damping,
    )
    n, w = normal_force, speed
    if law.stribeck_exponent == 1.0:
        dphi_dtheta = (ms - md) * r**2 * w / (vs * (ms - md + md * np.exp(w * r / vs)))
        dphi_dz = -r * s0 * w / (n * md + n * (ms - md) * np.exp(-w * r / vs))
    else:
        dphi_dtheta = (
            2 * (ms - md) * r**3 * w**2 / (vs**2 * (ms - md + md * np.exp(r**2 * w**2 / vs**2)))
        )
        dphi_dz = -r * s0 * w / (n * md + n * (ms - md) * np.exp(-(r**2) * w**2 / vs**2))
    return np.array(
        [
            [0.0, 1.0, 0.0],
            [-k / i, -d / i + r * s1 / i * dphi_dtheta, r * s0 / i + r * s1 / i * dphi_dz],
            [0.0, dphi_dtheta, dphi_dz],
        ]
    )


@pytest.mark.parametrize("alpha", [1.0, 2.0])
@pytest.mark.parametrize(("speed", "force"), [(0.2, 800.0), (0.1, 2500.0), (0.5, 300.0)])
def test_one_dof_eigenvalues_match_thesis_linearization(alpha, speed, force):
    law = Bristle(0.334, 0.325, 0.025, alpha, 3.97e8, 3.84e5)
    model = BrakeModel(OneDof(SHAFT), law, Operating(speed=speed, normal_force=force))
    ours = np.sort_complex(stability(model).eigenvalues)
    theirs = np.sort_complex(np.linalg.eigvals(thesis_matrix_1dof(law, speed, force)))
    np.testing.assert_allclose(ours, theirs, rtol=1e-9)


def test_equilibrium_is_thesis_eq_3_44():
    law = Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5)
    pad = Pad(6.25, 9.87e6, 3e3)
    model = BrakeModel(TwoDof(SHAFT, pad), law, Operating(speed=0.2, normal_force=2000.0))
    eq = stability(model).equilibrium
    f = 2000.0 * (0.325 + 0.009 * np.exp(-0.2 * 0.15 / 0.025))
    np.testing.assert_allclose(eq, [0.15 * f / 1.036e4, f / 9.87e6, 0, 0, f / 3.97e8], rtol=1e-12)


def test_stability_changes_sign_with_load():
    model = load_preset("idealized-brake")
    low = stability(model, speed=0.2, pressure=1.0)
    high = stability(model, speed=0.2, pressure=9.0)
    assert low.stable and not high.stable
    # The unstable pair is the shaft torsion mode near 36 Hz.
    lam = high.eigenvalues[0]
    assert abs(lam.imag) / (2 * np.pi) == pytest.approx(36.0, rel=0.03)


@pytest.mark.parametrize(
    ("preset", "speed", "critical_pressure"),
    [("idealized-brake", 0.2, 2.9), ("real-brake", 0.31, 2.0)],
)
def test_preset_pressure_area_is_the_documented_calibration(preset, speed, critical_pressure):
    """Regression guard of the one-point calibration (docs/calibration.md): each rig's area
    puts its Hopf point at the one measured p_c23 it was fitted on. It checks the
    calibration was done as documented, not the model against a measurement."""
    model = load_preset(preset)
    area = calibrate_pressure_area(model, speed, critical_pressure)
    assert model.pressure_area == pytest.approx(area, rel=2e-3)
    at_crit = stability(model, speed=speed, pressure=critical_pressure).max_real_eigenvalue
    assert abs(at_crit) < 0.05  # 1/s: within a hair of the boundary at the rounded area
