"""The analytic Jacobian of every structure with every smooth friction law vs finite differences.

The guide (errata 8) warns that the printed Jacobians are easy to
mis-transcribe; the kernel's ``jacobian`` is derived from the model code, so
here it is checked against central differences of the kernel's right-hand
side at many states: sliding forwards and backwards, close to stick
(``|v|`` tiny but nonzero), bristles nearly at their break-away deflection.

Perturbations are scaled per state (``delta * max(typical, |y_j|)``) and never
flip the sign of the sliding velocity (``|v|`` has a kink at 0, where the
Jacobian is one-sided). The error of column ``j`` in row ``i`` is measured
against the row's scaled magnitude ``R_i = sum_k |J_ik| s_k``:
``|J_fd - J|_ij s_j / R_i < 1e-6``.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from creepgroan.friction import Bristle, Dahl, Frictionless, Stribeck, Tomlinson
from creepgroan.models import Chain, Modal, Mode, OneDof, Pad, Schedule, Shaft, TwoDof
from creepgroan.solvers.smooth import CompiledSystem

NORMAL_FORCE = 2520.0
SPEED = 0.2

IDEAL_SHAFT = Shaft(0.2025, 1.036e4, 2.0, 0.15)
REAL_SHAFT = Shaft(0.225, 9.38e3, 1.8, 0.15)  # Eq. 5.23: 0.15 s / (0.225 s^2 + 1.8 s + 9.38e3)
REAL_MODES = tuple(
    Mode(a, d, k)
    for a, d, k in (
        (0.01028, 150.0, 3.234e5),
        (0.07617, 359.3, 6.434e6),
        (0.1334, 144.9, 1.432e7),
        (0.06125, 543.7, 1.475e8),
    )
)

STRUCTURES = {
    "one-dof": OneDof(IDEAL_SHAFT),
    "two-dof": TwoDof(IDEAL_SHAFT, Pad(0.3, 9.87e6, 3e3)),
    "chain-3": Chain(REAL_SHAFT, (0.4, 2.0, 6.0), (8e6, 4e6, 2e7), 2e-5, 0, 1),
    "chain-4": Chain(REAL_SHAFT, (0.4, 1.5, 3.0, 8.0), (9e6, 5e6, 1.2e7, 3e7), 1e-5, 1, 3),
    "modal": Modal(REAL_SHAFT, REAL_MODES),
}

LAWS = {
    "bristle-alpha1": Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5),
    "bristle-alpha2": Bristle(0.365, 0.335, 0.0547, 2.0, 8.88e8, 8.88e5, 15.0),
    "dahl": Dahl(0.325, 3.97e8),
    "tomlinson": Tomlinson(0.334, 2e-6, 4e8, 4e5),
    "stribeck-kinetic": Stribeck(0.334, 0.325, 0.025, 1.0),
    "stribeck-kinetic-alpha2": Stribeck(0.365, 0.335, 0.0547, 2.0),
    "none": Frictionless(),
}

DELTA = 1e-6
TOL = 1e-6


def compiled(structure, law, speed=SPEED, force=NORMAL_FORCE) -> CompiledSystem:
    return CompiledSystem.from_parts(
        structure.mechanics(), law, Schedule.constant(speed), Schedule.constant(force)
    )


def make_state(
    cs: CompiledSystem,
    v: float,
    load: float,
    wiggle: np.ndarray,
    speed: float = SPEED,
    force: float = NORMAL_FORCE,
) -> np.ndarray:
    """A state with sliding velocity ``v``, contact load ``load * F_s`` and perturbed structure.

    Positions: static deflection under ``load * F_s`` plus ``wiggle`` times the
    typical scales; rates: ``wiggle`` times typical rates, then the shaft rate
    set so that ``v = r Omega0 + c . x`` holds exactly.
    """
    mech, law = cs.mechanics, cs.law
    m = mech.n_positions
    fs = max(law.break_away_force(force), 1.0)
    scales = cs.typical_scales()
    q = mech.static_positions(load * fs, 0.0)
    x = np.concatenate([q, np.zeros(m)])
    x += wiggle[: 2 * m] * 0.1 * scales[: 2 * m]
    c = mech.velocity_output
    r = mech.radius
    rest = r * speed + c @ x - c[m] * x[m]
    x[m] = (v - rest) / c[m]
    if law.n_states == 0:
        z = np.zeros(0)
    elif law.name == "tomlinson":
        e = load * fs / law.contact_stiffness
        z = np.array([e, e - law.corrugation_length * (0.1 + 0.3 * wiggle[-1])])
    else:
        z = np.array([load * fs / law.bristle_stiffness])
    y = np.concatenate([x, z])
    assert np.isclose(cs.sliding_velocity(0.0, y), v, rtol=1e-9, atol=1e-15)
    return y


def fd_jacobian(cs: CompiledSystem, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences with per-state steps that keep the sign of ``v``."""
    n = y.size
    v = cs.sliding_velocity(0.0, y)
    c = np.concatenate([cs.mechanics.velocity_output, np.zeros(cs.law.n_states)])
    s = np.maximum(cs.typical_scales(), np.abs(y))
    h = DELTA * s
    if cs.law.name != "tomlinson":  # Tomlinson is linear in v: no kink to avoid
        # Keep v + dv on the same side of 0. The laws are smooth in |v| on the
        # scale v_s >> |v|, so even dv = |v|/4 leaves a negligible truncation error.
        nz = c != 0
        h[nz] = np.minimum(h[nz], 0.25 * abs(v) / np.abs(c[nz]))
    jac = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h[j]
        jac[:, j] = (cs.rhs(0.0, y + e) - cs.rhs(0.0, y - e)) / (2.0 * h[j])
    return jac, s


def scaled_error(jac: np.ndarray, jac_fd: np.ndarray, s: np.ndarray) -> float:
    row = np.abs(jac) @ s
    row = np.where(row > 0, row, 1.0)
    return float(np.max(np.abs(jac_fd - jac) * s[None, :] / row[:, None]))


# (v [m/s], load as fraction of break-away): forwards, backwards, near stick both ways
STATES = [(0.03, 0.9), (-0.02, -0.7), (2e-4, 0.995), (-1e-6, -0.999), (1e-7, 0.3), (0.25, 0.5)]


@pytest.mark.parametrize("law_name", sorted(LAWS))
@pytest.mark.parametrize("structure_name", sorted(STRUCTURES))
def test_jacobian_matches_finite_differences(structure_name, law_name):
    cs = compiled(STRUCTURES[structure_name], LAWS[law_name])
    rng = np.random.default_rng(zlib.crc32(f"{structure_name}/{law_name}".encode()))
    worst = 0.0
    for v, load in STATES:
        y = make_state(cs, v, load, rng.uniform(-1.0, 1.0, cs.n_states))
        jac = cs.jacobian(0.0, y)
        jac_fd, s = fd_jacobian(cs, y)
        err = scaled_error(jac, jac_fd, s)
        worst = max(worst, err)
        assert err < TOL, (v, load, err)
    assert worst < TOL


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    structure_name=st.sampled_from(sorted(STRUCTURES)),
    law_name=st.sampled_from(sorted(LAWS)),
    log_v=st.floats(-7.0, -0.5),
    sign=st.sampled_from([-1.0, 1.0]),
    load=st.floats(-1.0, 1.0),
    seed=st.integers(0, 2**31),
    force=st.floats(50.0, 5000.0),
    speed=st.floats(0.01, 2.0),
)
def test_jacobian_random_states(structure_name, law_name, log_v, sign, load, seed, force, speed):
    """Random sliding states, operating points and structure wiggles."""
    cs = compiled(STRUCTURES[structure_name], LAWS[law_name], speed=speed, force=force)
    rng = np.random.default_rng(seed)
    wiggle = rng.uniform(-1.0, 1.0, cs.n_states)
    y = make_state(cs, sign * 10.0**log_v, 0.999 * load, wiggle, speed, force)
    jac = cs.jacobian(0.0, y)
    jac_fd, s = fd_jacobian(cs, y)
    assert scaled_error(jac, jac_fd, s) < TOL


def test_fd_check_detects_a_wrong_jacobian():
    """The metric is sharp: dropping the Stribeck slope term of the bristle law is caught."""
    cs = compiled(STRUCTURES["two-dof"], LAWS["bristle-alpha1"])
    y = make_state(cs, 0.01, 0.9, np.zeros(cs.n_states))
    jac = cs.jacobian(0.0, y)
    jac_fd, s = fd_jacobian(cs, y)
    assert scaled_error(jac, jac_fd, s) < TOL
    # Recompute the bristle dh/dv without the g'(v) term: a plausible transcription slip.
    law = cs.law
    v = cs.sliding_velocity(0.0, y)
    g = NORMAL_FORCE * float(law.kinetic_coefficient(v))
    z = y[-1]
    wrong_dh_dv = 1.0 - law.bristle_stiffness * z * np.sign(v) / g
    c = cs.mechanics.velocity_output
    bad = jac.copy()
    bad[-1, :-1] = wrong_dh_dv * c
    assert scaled_error(bad, jac_fd, s) > 100 * TOL
