r"""Energy balance of the 2-DOF brake with the bristle law, and two properties of the contact.

Model (thesis Eq. 3.39-3.43, guide conventions). The motor turns the shaft end
at ``Omega0(t)`` (angle ``phi``, ``phi' = Omega0``), the disk has angle
``theta``, and the state holds the *twist* ``dtheta = phi - theta`` (motor
angle minus disk angle), not a rotation: ``dtheta`` is the elongation of the
torsion spring whatever the disk's absolute angle, so the spring stores
``1/2 k dtheta^2``, while the disk's kinetic energy needs its absolute rate
``theta' = Omega0 - dtheta'``. The friction force ``F_R`` acts ``+`` on the
pad and ``-`` on the disk surface, at radius ``r``; ``v = r theta' - x'`` is the
speed of the disk surface relative to the pad. Equations of motion:

    disk:  I theta''  = k dtheta + d dtheta' - r F_R
           (the same as I dtheta'' + d dtheta' + k dtheta = r F_R + I Omega0')
    pad:   m x''      = -k_x x - d_x x' + F_R

Inertial frame. With ``E = 1/2 I (Omega0 - dtheta')^2 + 1/2 k dtheta^2
+ 1/2 m x'^2 + 1/2 k_x x^2``:

    dE/dt = theta' (k dtheta + d dtheta' - r F_R) + k dtheta dtheta'
            + x' (F_R - k_x x - d_x x') + k_x x x'
          = Omega0 (k dtheta + d dtheta')        <- motor power: shaft torque x motor speed
            - d dtheta'^2 - d_x x'^2             <- dissipation in the shaft and carrier dampers
            - F_R (r theta' - x')                <- power into the contact, F_R v

(using ``theta' = Omega0 - dtheta'`` in the first bracket: ``theta' d dtheta'
+ k dtheta (theta' + dtheta') = Omega0 (k dtheta + d dtheta') - d dtheta'^2``).
Integrated over ``[t_a, t_b]``:

    E(t_b) - E(t_a) = W_motor - D_shaft - D_pad - W_friction,
    W_motor = int Omega0 (k dtheta + d dtheta') dt,   W_friction = int F_R v dt.

This holds for any ``Omega0(t)`` (speed ramps included). The shaft damper
acts on the twist rate, so it dissipates ``d dtheta'^2`` (not ``d theta'^2``).

Frame turning with the motor. ``E_r = 1/2 I dtheta'^2 + 1/2 k dtheta^2 + ...``
(the disk's kinetic energy relative to the motor frame) gives

    dE_r/dt = Omega0 r F_R + I Omega0' dtheta' - d dtheta'^2 - d_x x'^2 - F_R v,

the brake torque times the frame speed as input, plus the power of the
inertial torque ``I Omega0'`` of the accelerating frame. At constant speed
both bookkeepings agree over a full stick-to-stick cycle; over a window that
starts and ends in slip, or under a speed ramp, only the right one balances
(``E`` with ``dtheta'`` for the disk's speed and no inertial term would be off
by ``I Omega0 [dtheta']`` and more).

The contact itself is not passive at every instant (the bristles give back
stored elastic energy, ``F_R v < 0`` for a moment after break-away), but over a
full stick-slip cycle it can only dissipate: ``W_friction >= 0``.

Parameters: the idealized brake rig (Tables 4.1 + 4.3, pad mass 0.3 kg),
``N = 2520 N`` (9 bar), ``Omega0 = 0.2 rad/s``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson

from creepgroan.friction import Bristle
from creepgroan.models import BrakeModel, Operating, Pad, Schedule, Shaft, TwoDof
from creepgroan.simulation import compile_model, initial_state, simulate
from creepgroan.solvers.smooth import integrate

INERTIA, K_THETA, D_THETA, RADIUS = 0.2025, 1.036e4, 2.0, 0.15
MASS, K_X, D_X = 0.3, 9.87e6, 3e3
MU_S, MU_D, V_S, SIGMA0, SIGMA1 = 0.334, 0.325, 0.025, 3.97e8, 3.84e5
NORMAL_FORCE, SPEED = 2520.0, 0.2
SAMPLE_RATE = 1e6  # Hz: resolves the pad mode (913 Hz) and the contact for the quadrature


def brake(speed=SPEED, normal_force=NORMAL_FORCE, alpha=1.0) -> BrakeModel:
    structure = TwoDof(Shaft(INERTIA, K_THETA, D_THETA, RADIUS), Pad(MASS, K_X, D_X))
    law = Bristle(MU_S, MU_D, V_S, alpha, SIGMA0, SIGMA1)
    return BrakeModel(structure, law, Operating(speed=speed, normal_force=normal_force))


def stick_onsets(ds, min_slip=2e-3) -> np.ndarray:
    """Sample indices where the contact sticks again after slipping for at least ``min_slip``."""
    stick = ds.stick.values
    t = ds.time.values
    onsets = np.flatnonzero(~stick[:-1] & stick[1:]) + 1
    ends = np.flatnonzero(stick[:-1] & ~stick[1:]) + 1  # slip starts
    keep = []
    for i in onsets:
        started = ends[ends < i]
        if started.size and t[i] - t[started[-1]] >= min_slip:
            keep.append(i)
    return np.asarray(keep, dtype=int)


def energy_terms(ds, sl: slice, speed_rate=None) -> dict[str, float]:
    """Every term of both balances over the samples ``sl`` (Simpson's rule)."""
    t = ds.time.values[sl]

    def g(name):
        return ds[name].values[sl]

    dth, dthd = g("torsion_angle"), g("torsion_rate")
    x, xd = g("pad_displacement"), g("pad_velocity")
    fr, v, w = g("friction_force"), g("relative_velocity"), g("speed")
    wd = np.zeros_like(t) if speed_rate is None else speed_rate(t)
    e_in = (
        0.5 * INERTIA * (w - dthd) ** 2
        + 0.5 * K_THETA * dth**2
        + 0.5 * MASS * xd**2
        + 0.5 * K_X * x**2
    )
    e_rot = 0.5 * INERTIA * dthd**2 + 0.5 * K_THETA * dth**2 + 0.5 * MASS * xd**2 + 0.5 * K_X * x**2

    def integral(p):
        return float(simpson(p, x=t))

    return {
        "dE": float(e_in[-1] - e_in[0]),
        "dE_rot": float(e_rot[-1] - e_rot[0]),
        "W_motor": integral(w * (K_THETA * dth + D_THETA * dthd)),
        "D_shaft": integral(D_THETA * dthd**2),
        "D_pad": integral(D_X * xd**2),
        "W_friction": integral(fr * v),
        "W_brake_torque": integral(w * RADIUS * fr),
        "W_inertial": integral(INERTIA * wd * dthd),
    }


def inertial_residual(e) -> float:
    return e["dE"] - (e["W_motor"] - e["D_shaft"] - e["D_pad"] - e["W_friction"])


def rotating_residual(e) -> float:
    return e["dE_rot"] - (
        e["W_brake_torque"] + e["W_inertial"] - e["D_shaft"] - e["D_pad"] - e["W_friction"]
    )


@pytest.fixture(scope="module")
def constant_speed_run():
    return simulate(brake(), 0.09, rtol=1e-10, sample_rate=SAMPLE_RATE)


def test_energy_balance_over_a_stick_slip_cycle(constant_speed_run):
    ds = constant_speed_run
    onsets = stick_onsets(ds)
    assert onsets.size >= 2, "expected at least two stick-slip cycles in 0.09 s"
    # The last full cycle, stick onset to stick onset; an odd sample count keeps
    # Simpson's rule without its end correction (the balance holds on any window).
    i0, i1 = onsets[-2], onsets[-1]
    i1 += (i1 - i0) % 2
    e = energy_terms(ds, slice(i0, i1 + 1))
    # Every term matters: the motor feeds the contact, the dampers take a little.
    assert e["W_motor"] > 0.5 and e["W_friction"] > 0.5 and e["D_shaft"] > 1e-4
    assert e["D_pad"] > 0.0
    # measured: |residual| / W_motor ~ 1e-10 (W_motor ~ 0.68 J per cycle)
    assert abs(inertial_residual(e)) < 1e-6 * e["W_motor"], e
    assert abs(rotating_residual(e)) < 1e-6 * e["W_motor"], e


def test_energy_balance_over_a_window_in_slip(constant_speed_run):
    """Any window balances, and only with the disk's absolute speed in the kinetic energy."""
    ds = constant_speed_run
    t = ds.time.values
    i0, i1 = np.searchsorted(t, [0.0031, 0.0437])
    i1 += (i1 - i0) % 2  # odd number of samples
    assert not ds.stick.values[i0] and not ds.stick.values[i1]
    e = energy_terms(ds, slice(i0, i1 + 1))
    assert abs(inertial_residual(e)) < 1e-6 * e["W_motor"], e
    assert abs(rotating_residual(e)) < 1e-6 * e["W_motor"], e
    # Mixing the frames (disk kinetic energy from the twist rate, motor work from the
    # shaft torque) is off by I Omega0 [dtheta'] here: the check is sharp enough to tell.
    naive = e["dE_rot"] - (e["W_motor"] - e["D_shaft"] - e["D_pad"] - e["W_friction"])
    assert abs(naive) > 1e-4 * e["W_motor"], naive


def test_energy_balance_under_speed_and_force_ramps():
    """Ramps: ``Omega0(t) (k dtheta + d dtheta')`` balances; so does the ``I dOmega0/dt`` term."""
    speed = Schedule((0.0, 0.05, 0.1), (0.2, 0.35, 0.25))
    model = brake().at(speed=speed, normal_force=Schedule((0.0, 0.1), (2520.0, 3000.0)))
    ds = simulate(model, 0.1, rtol=1e-10, sample_rate=SAMPLE_RATE)
    assert ds.time.size % 2 == 1
    e = energy_terms(ds, slice(0, ds.time.size), speed_rate=speed.rate)
    # measured: ~7e-12 relative
    assert abs(inertial_residual(e)) < 1e-6 * e["W_motor"], e
    assert abs(rotating_residual(e)) < 1e-6 * e["W_motor"], e
    # Without the inertial torque of the accelerating frame the rotating balance fails.
    assert abs(rotating_residual(e) + e["W_inertial"]) > 1e-5 * e["W_motor"]


# ----------------------------------------------------------------------------
# Properties of the contact
# ----------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    normal_force=st.floats(300.0, 4000.0),
    speed=st.floats(0.02, 0.5),
    alpha=st.sampled_from([1.0, 2.0]),
    fraction=st.one_of(st.sampled_from([-1.0, 1.0]), st.floats(-1.0, 1.0)),
    rate_kick=st.floats(-1.0, 1.0),
    pad_kick=st.floats(-0.01, 0.01),
)
def test_bristle_deflection_stays_within_static_bound(
    normal_force, speed, alpha, fraction, rate_kick, pad_kick
):
    """Started with ``|z| <= mu_s N / sigma0``, the deflection never leaves that band.

    At ``z = g(v)/sigma0 <= mu_s N/sigma0`` the rate ``v (1 - sigma0 z sgn(v)/g)``
    points inwards, so the band is invariant (for ``mu_s >= mu_d``).
    """
    model = brake(speed, normal_force, alpha)
    cs = compile_model(model)
    y0 = initial_state(cs, "stick").state.copy()
    z_max = MU_S * normal_force / SIGMA0
    y0[-1] = fraction * z_max
    y0[2] += rate_kick * speed
    y0[3] += pad_kick
    times = np.arange(0.0, 0.06, 5e-6)
    seg = integrate(cs, y0, 0.0, 0.06, times, rtol=1e-8)
    assert seg.status == 0, seg.message
    assert np.max(np.abs(seg.samples[: seg.n_samples, -1])) <= z_max * (1.0 + 1e-9)


@pytest.mark.parametrize(
    ("normal_force", "speed", "alpha"),
    [(2520.0, 0.2, 1.0), (3500.0, 0.1, 1.0), (1500.0, 0.3, 2.0), (4000.0, 0.4, 2.0)],
)
def test_friction_work_per_cycle_is_positive(normal_force, speed, alpha):
    """``int F_R v dt`` over every full stick-slip cycle is > 0, though ``F_R v`` dips below 0."""
    ds = simulate(brake(speed, normal_force, alpha), 0.2, rtol=1e-9, sample_rate=5e5)
    onsets = stick_onsets(ds)
    assert onsets.size >= 4
    t = ds.time.values
    power = ds.friction_force.values * ds.relative_velocity.values
    work = [simpson(power[a : b + 1], x=t[a : b + 1]) for a, b in itertools.pairwise(onsets)]
    # measured: 0.18 .. 2.15 J per cycle
    assert np.all(np.asarray(work) > 0.0), work
