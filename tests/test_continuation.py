"""Continuation of periodic orbits checked against independent truth.

The one-dof idealized brake (thesis 3.2.1 structure, Table 4.1/4.3 values) at 0.2 rad/s:
the branch born at the subcritical Hopf point of steady sliding, through the fold
(the I/II boundary) onto the stable stick-slip branch. Truths: the eigenvalue root of
the Jacobian (Hopf point), bisected simulations from stick (I/II boundary), the
simulated limit cycle, first-order averaging (Eq. 3.34-3.35), the matrix exponential
of a linear system (monodromy), the group property of the Floquet multipliers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from creepgroan.analysis.averaging import SlipOscillator, hopf_normal_force, slip_cycle_amplitude
from creepgroan.analysis.continuation import (
    ContinuationSettings,
    Family,
    boundary_curve,
    continuation,
)
from creepgroan.analysis.continuation.orbit import flow
from creepgroan.analysis.limit_cycle import CycleSettings, cycle_boundary, find_stick_slip_cycle
from creepgroan.analysis.stability import critical_normal_force, stability
from creepgroan.errors import ParameterError
from creepgroan.friction import Frictionless
from creepgroan.io.presets import resolve_model
from creepgroan.models import BAR

SPEED = 0.2


@pytest.fixture(scope="module")
def one_dof():
    return resolve_model("idealized-brake", ["model.type=one-dof"])


@pytest.fixture(scope="module")
def branch(one_dof):
    return continuation(one_dof, "pressure", 1.0, 4.0, speed=SPEED)


def test_monodromy_of_a_linear_system_is_the_matrix_exponential(one_dof):
    # no friction: y' = A y, so y(T) = expm(A T) y0 and dy(T)/dT = A y(T)
    model = one_dof.replace(friction=Frictionless())
    fam = Family.of(model, "pressure", speed=SPEED)
    sysc = fam.system(3.0)
    a = sysc.jacobian(0.0, np.zeros(2))
    y0 = np.array([1e-3, 0.05])
    period = 0.03
    phi = scipy.linalg.expm(a * period)
    scale = np.array([1e-3, 0.2])
    errors = []
    for m in (10, 20, 200):
        fl = flow(sysc, y0, period, np.linspace(0, 1, m + 1), scale)
        errors.append(np.abs(fl.sensitivity[:, :2] - phi).max() / np.abs(phi).max())
    assert errors[-1] < 1e-10
    assert 20 < errors[0] / errors[1] < 45  # fifth order at the mesh points (2^5 = 32)
    assert np.allclose(fl.end, phi @ y0, rtol=1e-10, atol=1e-16)
    assert np.allclose(fl.sensitivity[:, 2], a @ fl.end, rtol=1e-9)


def test_hopf_point_from_the_vanishing_orbits_is_the_eigenvalue_root(one_dof, branch):
    # the orbits' parameter against amplitude^2 extrapolated to zero amplitude
    n_c = critical_normal_force(one_dof, SPEED)
    p_c = n_c / (BAR * one_dof.pressure_area)
    a2 = branch.amplitude[1:4] ** 2
    p = branch.parameter[1:4]
    coef = np.polyfit(a2, p, 2)
    assert abs(coef[-1] - p_c) / p_c < 1e-6
    assert abs(branch.hopf - p_c) / p_c < 1e-9
    omega = stability(one_dof, speed=SPEED, normal_force=n_c).eigenvalues[0].imag
    t_coef = np.polyfit(a2, branch.period[1:4], 2)
    assert abs(t_coef[-1] * omega / (2 * math.pi) - 1) < 1e-6


def test_fold_is_the_bisected_i_ii_boundary_of_simulations_from_stick(one_dof, branch):
    fold = branch.first("fold")
    bisected = cycle_boundary(one_dof, (2.3, 2.6), speed=SPEED, rel_tol=1e-3)
    assert abs(fold - bisected) / bisected < 5e-3
    # the subcritical picture: the fold lies below the Hopf point, the orbits between
    # the Hopf point and the fold are unstable, those above the fold stable
    assert fold < branch.hopf
    k = branch.events["fold"][0]["index"]
    assert not branch.stable[1 : k + 1].any()
    assert branch.stable[k + 2 :].all()


def test_stable_branch_is_the_simulated_limit_cycle(one_dof, branch):
    p = 3.5
    cycle = find_stick_slip_cycle(
        one_dof, speed=SPEED, pressure=p, settings=CycleSettings(rtol=1e-8, tol=1e-7)
    )
    st = branch.stable
    amp = np.interp(p, branch.parameter[st], branch.amplitude[st])
    period = np.interp(p, branch.parameter[st], branch.period[st])
    assert abs(amp / cycle.amplitude - 1) < 5e-3
    assert abs(period / cycle.period - 1) < 5e-3


def test_floquet_multipliers_of_the_stable_branch(branch):
    st = branch.stable
    assert st.sum() >= 5
    for mu, err in zip(branch.multipliers[st], branch.trivial_error[st], strict=True):
        k = int(np.argmin(np.abs(mu - 1)))
        assert err < 1e-6
        assert np.all(np.abs(np.delete(mu, k)) < 1.0)
    # the unstable branch has exactly one multiplier outside the unit circle
    unstable = ~st
    unstable[0] = False
    for mu in branch.multipliers[unstable]:
        assert np.count_nonzero(np.abs(mu) > 1 + 1e-9) == 1


@pytest.mark.parametrize("damping", [2.0, 0.5])
def test_orbits_near_the_hopf_point_follow_the_averaging(one_dof, damping):
    # First-order averaging (Eq. 3.34, full exponential) is exact to leading order in the
    # damping ratio D: the error near the Hopf point falls as the amplitude falls and its
    # limit scales with D (compare at the same load ratio N / N_hopf).
    model = resolve_model("idealized-brake", ["model.type=one-dof", f"shaft.damping={damping}"])
    n_c = critical_normal_force(model, SPEED)
    settings = ContinuationSettings(max_points=7, start_amplitude=0.02, max_step=0.05)
    b = continuation(model, "normal_force", 0.9 * n_c, 1.1 * n_c, speed=SPEED, settings=settings)
    osc = SlipOscillator.from_model(model)
    kappa = b.parameter[1:6] / n_c
    a_avg = slip_cycle_amplitude(osc, SPEED, kappa * hopf_normal_force(osc, SPEED))
    err = np.abs(b.amplitude[1:6] / 2 / a_avg - 1)
    assert np.all(np.diff(err) > 0), err  # amplitude grows along the branch
    assert err[0] < 0.75 * osc.damping_ratio, (err, osc.damping_ratio)


def test_no_hopf_point_in_the_range_is_an_error(one_dof):
    with pytest.raises(ParameterError, match="no Hopf point"):
        continuation(one_dof, "pressure", 3.5, 4.0, speed=SPEED)


def test_set_valued_law_is_refused_by_the_boundary_curves():
    # (one-parameter branches of set-valued laws: tests/test_continuation_switch.py)
    from creepgroan.analysis.continuation import boundary_curve

    model = resolve_model("idealized-brake-coulomb")
    with pytest.raises(ParameterError, match="smooth friction law"):
        boundary_curve(model, "I/II", 0.1, 0.3, points=2)


def test_dataset_and_summary(branch):
    ds = branch.to_dataset()
    assert ds.attrs["fold"] == branch.first("fold")
    assert math.isfinite(ds.attrs["grazing"])
    assert ds.attrs["hopf"] == branch.hopf
    assert ds["pressure"].attrs["units"] == "bar"
    assert ds.multiplier_real.shape == (ds.sizes["point"], 3)
    text = branch.summary()
    for head in ("hopf: ", "grazing: ", "fold: "):
        assert any(line.startswith(head) for line in text.splitlines())


def test_boundary_curves_are_the_hopf_roots_and_the_bisected_cycle_boundary(one_dof):
    speeds = (0.15, 0.3)
    i_ii = boundary_curve(one_dof, "I/II", *speeds, points=2)
    ii_iii = boundary_curve(one_dof, "II/III", *speeds, points=2)
    area = BAR * one_dof.pressure_area
    for w, p23 in zip(ii_iii.speed, ii_iii.load, strict=True):
        assert abs(p23 * area / critical_normal_force(one_dof, w) - 1) < 1e-9
    p12 = i_ii.load[-1]
    bisected = cycle_boundary(one_dof, (0.97 * p12, 1.03 * p12), speed=0.3, rel_tol=1e-3)
    assert abs(p12 / bisected - 1) < 5e-3
    assert np.all(i_ii.load < ii_iii.load)  # region II lies between them
    ds = i_ii.to_dataset()
    assert ds.boundary_12.attrs["units"] == "bar" and ds.attrs["method"] == "continuation"


def test_sensitivities_are_the_derivatives_of_the_discrete_flow(one_dof):
    # internal numerical differentiation: the kernel's columns against central differences
    # of the same discrete map (mesh fixed) on the nonlinear bristle system
    fam = Family.of(one_dof, "pressure", speed=SPEED)
    p, dp = 2.7, 1e-5
    sysc = fam.system(p)
    y_eq = fam.equilibrium(p)
    y0 = y_eq + np.array([4e-4, 0.0, 0.0])
    scale = sysc.typical_scales()
    tau = np.linspace(0, 1, 161)
    fl = flow(sysc, y0, 0.0276, tau, scale, shifted=fam.system(p + 1e-7), dp=1e-7)
    n = y0.size
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-6 * scale[j]
        fd = (flow(sysc, y0 + e, 0.0276, tau, scale, False).end
              - flow(sysc, y0 - e, 0.0276, tau, scale, False).end) / (2 * e[j])  # fmt: skip
        assert np.allclose(fl.sensitivity[:, j], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())
    up = flow(fam.system(p + dp), y0, 0.0276, tau, scale, False).end
    down = flow(fam.system(p - dp), y0, 0.0276, tau, scale, False).end
    fd = (up - down) / (2 * dp)
    assert np.allclose(fl.sensitivity[:, n + 1], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_a_model_file_key_as_the_parameter(one_dof):
    # continue in the shaft damping at 2.5 bar: the Hopf damping is the one whose
    # critical normal force (eigenvalue root along the load) is 2.5 bar
    settings = ContinuationSettings(max_points=4)
    b = continuation(
        one_dof, "shaft.damping", 1.0, 3.0, speed=SPEED, pressure=2.5, settings=settings
    )
    assert b.fixed == {"speed": SPEED, "pressure": 2.5} and b.unit == "SI"
    model = resolve_model("idealized-brake", ["model.type=one-dof", f"shaft.damping={b.hopf!r}"])
    n_c = critical_normal_force(model, SPEED)
    assert abs(n_c / (2.5 * BAR * one_dof.pressure_area) - 1) < 1e-8
    # less damping than at the Hopf point: steady sliding is unstable, the cycle born
    # there is unstable and lives on the stable (more damped) side
    assert np.all(b.parameter[1:] > b.hopf) and not b.stable[1:].any()
