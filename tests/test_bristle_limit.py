"""Bristle law to its rigid-contact limit: as sigma0 grows the stick-slip cycle of the bristle
law approaches that of the set-valued law with the same friction curve (switch method)."""

from __future__ import annotations

import itertools

import numpy as np

from creepgroan.analysis import find_stick_slip_cycle
from creepgroan.friction import Bristle, Coulomb, Stribeck
from creepgroan.models import BrakeModel, OneDof, Operating, Shaft

SHAFT = Shaft(inertia=1.0, stiffness=100.0, damping=1.0, radius=1.0)  # Table 3.1/3.2
OP = Operating(speed=0.01, normal_force=5.0)
MU_S, MU_D = 0.35, 0.30  # Table 3.2 with errata 1


def _bristle(sigma0: float, v_s: float) -> Bristle:
    # keep the bristle mode's damping ratio of Table 3.2 (sigma1 = 100 at sigma0 = 5e4)
    sigma1 = 100.0 * np.sqrt(sigma0 / 5e4)
    return Bristle(MU_S, MU_D, v_s, 1.0, sigma0, sigma1)


def _cycle(law):
    c = find_stick_slip_cycle(BrakeModel(OneDof(SHAFT), law, OP))
    assert c.exists and c.converged
    return c


def test_bristle_cycle_tends_to_the_stribeck_switch_cycle():
    v_s = 0.005
    ref = _cycle(Stribeck(MU_S, MU_D, v_s, 1.0))
    errors = []
    for sigma0 in (5e4, 5e5, 5e6, 5e7):
        c = _cycle(_bristle(sigma0, v_s))
        errors.append(max(abs(c.period / ref.period - 1), abs(c.amplitude / ref.amplitude - 1)))
    assert all(b < a for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < 0.01, errors
    assert errors[0] > 5 * errors[-1]


def test_small_stribeck_velocity_and_stiff_bristles_give_the_coulomb_cycle():
    """Coulomb's cycle of Eq. 3.9-3.12 as the double limit v_s -> 0, sigma0 -> inf.

    The bristles must stiffen faster than the Stribeck velocity shrinks (here sigma0 ~ v_s^-2):
    the presliding displacement mu N / sigma0 must stay small against v_s times the time the
    contact takes to break away.
    """
    ref = _cycle(Coulomb(MU_S, MU_D))
    errors = []
    for v_s in (1e-4, 3e-5, 1e-5):
        c = _cycle(_bristle(5e4 * (5e-3 / v_s) ** 2, v_s))
        errors.append(max(abs(c.period / ref.period - 1), abs(c.amplitude / ref.amplitude - 1)))
    assert all(b < a for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < 0.01, errors
