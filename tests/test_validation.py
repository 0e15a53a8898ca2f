"""Validation against measured numbers of the thesis that the presets were NOT fitted on.

Each tolerance stands next to its number. The numbers a preset was fitted on are checked
only through the leave-one-out predictions of its calibration. The whole measured-vs-model
table is docs/validation.md, regenerated here and compared with the committed file.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import creepgroan as cg
from creepgroan.analysis.limit_cycle import REGION_III, classify, find_stick_slip_cycle

ROOT = Path(__file__).resolve().parents[1]


def _validation_module():
    spec = importlib.util.spec_from_file_location(
        "validation_table", ROOT / "examples" / "validation_table.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_docs_validation_table_is_current():
    """docs/validation.md is what examples/validation_table.py computes now."""
    mod = _validation_module()
    committed = (ROOT / "docs" / "validation.md").read_text(encoding="utf-8")
    assert mod.build() == committed, "run: python examples/validation_table.py"


# --------------------------------------------------------------------------------------------
# idealized rig: calibrated on the five critical points of examples/data/


def test_idealized_calibrated_stick_slip_frequency_at_the_rig_point():
    """Thesis 2.1, Fig. 2.7: 36.25 Hz at 0.2 rad/s, 9 bar (not fitted on). Tolerance 3 %."""
    model = cg.load_preset("idealized-brake-calibrated")
    c = find_stick_slip_cycle(model, speed=0.2, pressure=9.0)
    assert c.exists
    assert c.frequency == pytest.approx(36.25, rel=0.03)


@pytest.mark.parametrize(
    ("speed", "pressure"),
    [(0.2, 6.0), (0.3, 10.0)],  # thesis 6.1, Figs. 6.4 and 6.6: groan without excitation
)
def test_idealized_calibrated_regions_of_chapter_6(speed, pressure):
    """Region III where chapter 6 measured groan from the start (not fitted on)."""
    model = cg.load_preset("idealized-brake-calibrated")
    assert classify(model, speed=speed, pressure=pressure).region == REGION_III


def test_idealized_calibrated_leave_one_out_errors():
    """Every measured critical point predicted by a fit that did not see it.

    Tolerance 11 %: the goal is 10 %; p_c12 at 0.2 rad/s misses it (+10.6 %, the best the
    model with area, mu_s and v_s free achieves, docs/calibration.md).
    """
    cal = cg.load_preset("idealized-brake-calibrated").calibration
    errors = [p["loo_error"] for p in cal["points"]]
    assert len(errors) == 5 and all(isinstance(e, float) for e in errors)
    assert max(abs(e) for e in errors) < 0.11
    assert sorted(abs(e) for e in errors)[-2] < 0.10  # all others within the 10 % goal


# --------------------------------------------------------------------------------------------
# real brake rig: calibrated on p_c23 and p_c12 at 0.31 rad/s


def test_real_calibrated_stick_slip_frequency_at_the_rig_point():
    """Thesis 2.2, Fig. 2.13 and 5.4, Fig. 5.8: 30 Hz at 0.31 rad/s, 8 bar (not fitted on).
    Tolerance 10 %."""
    model = cg.load_preset("real-brake-calibrated")
    c = find_stick_slip_cycle(model, speed=0.31, pressure=8.0)
    assert c.exists
    assert c.frequency == pytest.approx(30.0, rel=0.10)


def test_real_calibrated_region_of_chapter_6():
    """Thesis 6.1, Fig. 6.7: groan without excitation at 0.2 rad/s, 6 bar (not fitted on)."""
    model = cg.load_preset("real-brake-calibrated")
    assert classify(model, speed=0.2, pressure=6.0).region == REGION_III


# --------------------------------------------------------------------------------------------
# fidelity defects


def test_coulomb_preset_shows_stick_slip_at_its_own_point():
    """Thesis Figs. 4.2, 4.7 simulate creep groan with the Coulomb model at the rig's point
    (0.2 rad/s, 9 bar): the preset calibrated on its own (I/II) boundary does."""
    model = cg.load_preset("idealized-brake-coulomb")
    ds = cg.simulate(model, 0.6, sample_rate=4e3, rtol=1e-7)
    late = ds.time.values > 0.3
    assert 0.05 < float(ds.stick.values[late].mean()) < 0.95  # sticks and slips, repeatedly
    assert find_stick_slip_cycle(model).exists


def test_regression_guard_coulomb_area_is_its_documented_calibration():
    """Regression guard (the calibration, not a measurement): the area puts the Coulomb
    model's I/II boundary at the p_c12 = 2.3 bar at 0.2 rad/s it was fitted on."""
    from creepgroan.identify.boundaries import model_boundary
    from creepgroan.io.calibration_points import CalibrationPoint

    model = cg.load_preset("idealized-brake-coulomb")
    p = model_boundary(model, CalibrationPoint("I/II", 0.2, 2.3, label="p_c12"), rel_tol=1e-4)
    assert p == pytest.approx(2.3, rel=2e-3)


@pytest.mark.parametrize("law", ["bristle", "dahl"])
def test_zero_normal_force_is_free_sliding(law):
    """A load schedule ending at exactly N = 0 (the thesis' 0 -> 5 -> 0 bar protocol) runs
    to its end, and at N = 0 the contact transmits no force (free sliding)."""
    overrides = [] if law == "bristle" else ["model.friction=dahl"]
    model = cg.resolve_model("idealized-brake", overrides)
    ramp = cg.Schedule((0.0, 0.25, 0.5), (0.0, 5.0, 0.0))
    ds = cg.simulate(model, 0.5, pressure=ramp, sample_rate=4e3, rtol=1e-7)
    assert math.isclose(float(ds.time.values[-1]), 0.5, rel_tol=1e-9)
    f = ds.friction_force.values
    assert np.all(np.isfinite(f))
    assert abs(f[-1]) < 1e-2  # [N] at N = 0, against ~470 N at 5 bar
    assert abs(f[0]) < 1e-2
    assert np.max(np.abs(f)) > 100.0
