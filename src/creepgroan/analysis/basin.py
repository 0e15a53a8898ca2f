"""Basin boundary of region II for the 1-DOF Coulomb model (thesis 3.1.1, Eq. 3.13, Fig. 3.5).

In region II the stable equilibrium and the stick-slip cycle coexist. A slip
trajectory that stays below the *critical point* ``(dtheta_e, Omega0)`` — the
slip equilibrium at the stick velocity — can never reach the stick line
``dtheta_dot = Omega0`` again and spirals into the equilibrium. The slip motion
is linear, so exactly one trajectory passes through the critical point; it is
found by integrating the slip solution (Eq. 3.6) backwards in time from the
critical point until the rate returns to ``Omega0``. That curve, closed by the
stick line, bounds the basin of the equilibrium.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.linalg import expm
from scipy.optimize import brentq

from creepgroan.analysis.limit_cycle import find_stick_slip_cycle
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel, OneDof
from creepgroan.simulation import simulate


def basin_boundary(model: BrakeModel, n_points: int = 400) -> xr.Dataset:
    """The critical trajectory (Eq. 3.13) and the stick-slip cycle, in the phase plane.

    Parameters
    ----------
    model : BrakeModel
        A one-dof model with Coulomb friction at its operating point (constant speed and load).
    n_points : int
        Points along the boundary.

    Returns
    -------
    xarray.Dataset
        ``boundary_angle`` [rad], ``boundary_rate`` [rad/s] along dim ``point``
        (from the critical point backwards in time, ``time_before`` [s]);
        ``cycle_angle``, ``cycle_rate`` along ``cycle_sample`` (the stick-slip cycle
        from a stick start, empty outside region II); attributes
        ``critical_angle``, ``speed``, ``normal_force``, ``region``.
    """

    if not isinstance(model.structure, OneDof) or model.friction.name != "coulomb":
        raise ParameterError(
            "basin",
            "the phase-plane basin boundary is drawn for the one-dof model with Coulomb friction "
            "(--set model.type=one-dof --set model.friction=coulomb)",
        )
    op = model.operating
    if not op.speed.is_constant or not model.normal_force_schedule().is_constant:
        raise ParameterError("basin", "needs a constant speed and load")
    w = float(op.speed(0.0))
    n = float(model.normal_force_schedule()(0.0))
    if w <= 0:
        raise ParameterError("speed", "must be > 0 rad/s")
    s = model.structure.shaft
    law = model.friction
    theta_e = n * s.radius * law.mu_dynamic / s.stiffness
    a = np.array([[0.0, 1.0], [-s.stiffness / s.inertia, -s.damping / s.inertia]])
    # Backwards in time: x(-tau) - x_e = expm(-A tau) (x_c - x_e), x_c = (theta_e, Omega0).
    x0 = np.array([0.0, w])

    def rate_at(tau: float) -> float:
        return float((expm(-a * tau) @ x0)[1]) - w

    omega_d = np.sqrt(max(s.stiffness / s.inertia - (s.damping / (2 * s.inertia)) ** 2, 1e-300))
    period = 2 * np.pi / omega_d
    # The backward solution leaves the stick line at tau = 0 (rate decreasing backwards)
    # and returns to it within one damped period.
    grid = np.linspace(1e-9 * period, period, 2001)
    vals = np.array([rate_at(tau) for tau in grid])
    crossing = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0]
    if crossing.size == 0:  # pragma: no cover - an undamped oscillator returns after a period
        tau_end = period
    else:
        k = crossing[0]
        tau_end = brentq(rate_at, grid[k], grid[k + 1], xtol=1e-15)
    taus = np.linspace(0.0, tau_end, n_points)
    pts = np.array([expm(-a * tau) @ x0 for tau in taus])
    cycle = find_stick_slip_cycle(model)
    region = 2 if cycle.exists else 1
    cyc_angle, cyc_rate = _cycle_curve(model) if cycle.exists else (np.empty(0), np.empty(0))
    ds = xr.Dataset(
        {
            "boundary_angle": ("point", pts[:, 0] + theta_e, {"units": "rad"}),
            "boundary_rate": ("point", pts[:, 1], {"units": "rad/s"}),
            "time_before": ("point", taus, {"units": "s"}),
            "cycle_angle": ("cycle_sample", cyc_angle, {"units": "rad"}),
            "cycle_rate": ("cycle_sample", cyc_rate, {"units": "rad/s"}),
        }
    )
    ds.attrs.update(
        {
            "model_name": model.name,
            "critical_angle": theta_e,
            "speed": w,
            "normal_force": n,
            "region": region,
            "stick_angle_max": (law.mu_static * n * s.radius - s.damping * w) / s.stiffness,
        }
    )
    return ds


def _cycle_curve(model: BrakeModel) -> tuple[np.ndarray, np.ndarray]:

    shaft = model.structure.shaft
    t_n = 2 * np.pi / shaft.natural_frequency
    law = model.friction
    w = float(model.operating.speed(0.0))
    n = float(model.normal_force_schedule()(0.0))
    t_stick = 2 * n * abs(law.mu_static - law.mu_dynamic) * shaft.radius / (shaft.stiffness * w)
    span = t_n + t_stick
    ds = simulate(model, 6 * span, sample_rate=2000 / span)
    last = ds.time.values >= 4 * span
    return ds.torsion_angle.values[last], ds.torsion_rate.values[last]
