"""Stick and slip in an observed record, and the Table 4.4 statistics of a friction force.

:func:`stick_segmentation` applies the simulator's definition of stick
(``|v| < stick_tolerance r |Omega0|``) to an estimate of the sliding velocity, whose pad
part :func:`pad_velocity` obtains by filtering a friction-force history through the
structure's linear pad dynamics; :func:`friction_statistics` gives the mean force while
slipping and the mean largest and smallest force of the stick phases (thesis Table 4.4).
The observer itself: :mod:`creepgroan.identify.observer`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from creepgroan.errors import ParameterError

__all__ = ["friction_statistics", "pad_velocity", "stick_segmentation"]


def _clean_runs(flag: np.ndarray, min_samples: int) -> np.ndarray:
    """Absorb interior runs shorter than ``min_samples`` into their neighbours."""
    if flag.size == 0 or min_samples <= 1:
        return flag
    out = flag.copy()
    for _ in range(3):
        edges = np.flatnonzero(out[1:] != out[:-1]) + 1
        starts = np.concatenate(([0], edges))
        stops = np.concatenate((edges, [out.size]))
        changed = False
        for a, b in zip(starts[1:-1], stops[1:-1], strict=True):
            if b - a < min_samples:
                out[a:b] = out[a - 1]
                changed = True
        if not changed:
            break
    return out


def pad_velocity(mechanics, force: np.ndarray, sample_rate: float) -> np.ndarray:
    """Pad velocity entering the contact, driven by a friction-force history [m/s].

    The non-rotating part of a structure (two-dof pad, chain, pad modes) is
    linear and driven by ``F_R`` alone; filtering the observed force through it
    (zero-order hold at the sample rate, starting at rest in static
    equilibrium with the first force) gives the pad velocity ``xdot`` that the
    sliding velocity ``v = r (Omega0 - dtheta_dot) - xdot`` needs. One-dof: 0.

    Parameters
    ----------
    mechanics : LinearMechanics
    force : ndarray (n,)
        [N], uniformly sampled.
    sample_rate : float
        [Hz].
    """
    force = np.asarray(force, dtype=float)
    m = mechanics.n_positions
    if m == 1:
        return np.zeros_like(force)
    idx = np.r_[1:m, m + 1 : 2 * m]
    a = np.asarray(mechanics.state_matrix)
    shaft_idx = np.array([0, m])
    if np.any(a[np.ix_(idx, shaft_idx)] != 0.0):
        raise ParameterError(
            "model", "the pads' equations depend on the shaft's states: not a shaft + pad structure"
        )
    a_p = a[np.ix_(idx, idx)]
    b_p = np.asarray(mechanics.force_input)[idx][:, None]
    c_p = -np.asarray(mechanics.velocity_output)[idx][None, :]  # xdot = -(c . x) on the pads
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete(
        (a_p, b_p, c_p, np.zeros((1, 1))), 1.0 / sample_rate
    )
    # Start at rest in static equilibrium with the first force: A x + b F0 = 0.
    x0 = -np.linalg.solve(a_p, b_p[:, 0] * force[0])
    _, y, _ = scipy.signal.dlsim((ad, bd, cd, dd, 1.0 / sample_rate), force, x0=x0)
    return np.asarray(y, dtype=float)[:, 0]


def stick_segmentation(
    sliding_velocity: np.ndarray,
    reference: float,
    sample_rate: float,
    *,
    stick_tolerance: float = 0.1,
    min_run: float = 2e-4,
) -> np.ndarray:
    """Stick flag from an estimated sliding velocity: ``|v| < stick_tolerance * reference``.

    The simulator's definition (``docs/dataset-schema.md``, ``reference = r |Omega0|``)
    applied to the observer's estimate, with runs shorter than ``min_run``
    absorbed by their neighbours (chatter from noise near a transition).

    Parameters
    ----------
    sliding_velocity : ndarray (n,)
        ``v_hat`` [m/s].
    reference : float
        ``r |Omega0|`` [m/s].
    sample_rate : float
        [Hz].
    stick_tolerance : float
        In (0, 1).
    min_run : float
        [s].
    """
    if not 0 < stick_tolerance < 1:
        raise ParameterError("stick_tolerance", f"must lie in (0, 1), got {stick_tolerance}")
    flag = np.abs(np.asarray(sliding_velocity)) < stick_tolerance * abs(reference)
    return _clean_runs(flag, max(round(min_run * sample_rate), 1))


def _runs(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    edges = np.flatnonzero(flag[1:] != flag[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [flag.size]))
    keep = flag[starts]
    return starts[keep], stops[keep]


def friction_statistics(force: np.ndarray, stick: np.ndarray, valid: np.ndarray) -> dict:
    """Table 4.4 quantities of one friction-force history.

    Returns the mean force while slipping, the mean of the stick phases'
    largest force (the static friction force reached at break-away) and
    smallest force, over the ``valid`` samples [N].
    """
    force = np.asarray(force, dtype=float)
    slip = valid & ~stick
    starts, stops = _runs(stick & valid)
    peaks = [force[a:b].max() for a, b in zip(starts, stops, strict=True) if b - a > 1]
    lows = [force[a:b].min() for a, b in zip(starts, stops, strict=True) if b - a > 1]
    return {
        "slip_mean": float(force[slip].mean()) if slip.any() else math.nan,
        "stick_max": float(np.mean(peaks)) if peaks else math.nan,
        "stick_min": float(np.mean(lows)) if lows else math.nan,
    }
