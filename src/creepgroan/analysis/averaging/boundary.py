"""The stick-slip amplitude, the analytic I/II boundary and the sweep over speed (thesis
3.2.1).

Part of :mod:`creepgroan.analysis.averaging` (the derivation: its docstring).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from creepgroan.analysis.averaging.cycles import slip_cycle_amplitude, slip_limit_cycles
from creepgroan.analysis.averaging.oscillator import (
    ORDERS,
    SlipOscillator,
    _force,
    _order,
    _speed,
    hopf_normal_force,
    nondimensional_form,
)
from creepgroan.analysis.averaging.series import averaged_friction
from creepgroan.errors import ParameterError

# --------------------------------------------------------------------------- stick-slip, I/II


def stick_boundary_amplitude(osc: SlipOscillator, speed) -> np.ndarray:
    """Amplitude ``Omega0/omega0`` [rad] where a slip oscillation about ``dtheta_eq`` touches stick.

    ``x' = A omega0 cos(phi)`` reaches ``Omega0`` (``v = 0``); in ``a``: ``a = w``.
    """
    return _speed(speed) / osc.omega0


def stick_slip_amplitude(
    osc: SlipOscillator, speed, normal_force, center: str = "kinetic"
) -> np.ndarray:
    """Amplitude [rad] of the stick-slip limit cycle for low damping (Eq. 3.36, corrected).

    The stick phase (``dtheta_dot = Omega0``) ends when the torque reaches
    ``N mu_s r`` (errata 2): ``k dtheta_s + d Omega0 = N mu_s r``. From there
    the slip phase is, for low damping, a circle in ``(dtheta, dtheta_dot/omega0)``
    around ``r N mu_c / k`` through ``(dtheta_s, Omega0/omega0)``:

        R_ss = sqrt((Omega0/omega0)^2 + ((N (mu_s - mu_c) r - d Omega0)/k)^2).

    The maximum of ``dtheta - r N mu_c/k`` in the cycle is ``R_ss``
    (``Delta theta~_max`` of Eq. 3.36). The printed Eq. 3.36 lacks the
    ``1/k_theta`` of the second term (errata 3); errata 3 also drops
    ``d Omega0``, its ``d -> 0`` limit.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    normal_force : array_like
        ``N`` [N].
    center : {"kinetic", "equilibrium"}
        ``mu_c = mu_d`` (the thesis: Coulomb-like slip with kinetic friction) or
        ``mu_c = mu(r Omega0)`` (about the steady-sliding angle, the centre of
        the slip limit cycle, used for the I/II boundary).

    Returns
    -------
    ndarray
        ``R_ss`` [rad].
    """
    s, n = np.broadcast_arrays(_speed(speed), _force(normal_force))
    if center == "kinetic":
        mu_c = np.full_like(s, osc.mu_dynamic)
    elif center == "equilibrium":
        mu_c = osc.friction_coefficient(osc.radius * s)
    else:
        raise ParameterError("center", f"must be 'kinetic' or 'equilibrium', got {center!r}")
    offset = (n * (osc.mu_static - mu_c) * osc.radius - osc.damping * s) / osc.stiffness
    return np.hypot(s / osc.omega0, offset)


def boundary_normal_force(
    osc: SlipOscillator,
    speed,
    order: int | None = None,
    criterion: str = "crossing",
    center: str = "equilibrium",
) -> np.ndarray:
    """Analytic I/II boundary of the map of creep groan: normal force [N] vs speed (Eq. 3.38).

    ``criterion="crossing"`` (Eq. 3.38, corrected): the slip cycle's amplitude
    equals the stick-slip amplitude, ``A_slip(Omega0, N) = R_ss(Omega0, N)``,
    i.e. ``2 (N/N_hopf) j(a_ss) = a_ss`` with ``a_ss = beta omega0 R_ss(N)``,
    solved for ``N`` by Brent's method. Above it (larger ``N``) a stick-slip
    cycle started from stick survives (region II), below it decays (region I).
    With ``order=5, center="kinetic"`` this is the thesis' Eq. 3.38 with the
    ``1/k_theta^2`` of errata 3 and the ``omega0^6`` of errata 5.

    ``criterion="grazing"``: the slip cycle touches the stick line,
    ``A_slip omega0 = Omega0`` (``a = w``): closed form ``N = N_hopf w / (2 j(w))``.
    Since ``R_ss >= Omega0/omega0`` it lies at a slightly larger ``N`` than the
    crossing (by 0.01-0.4 % for the thesis' idealized brake).

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like
        ``Omega0`` [rad/s].
    order : int or None
        Truncation order (Eq. 3.37 is order 5); None: full exponential.
    criterion : {"crossing", "grazing"}
    center : {"equilibrium", "kinetic"}
        Centre of ``R_ss`` (see :func:`stick_slip_amplitude`): ``"equilibrium"``
        (derived: the slip phase of the stick-slip cycle obeys Eq. 3.27 about
        ``dtheta_eq`` like the slip cycle) or ``"kinetic"`` (the thesis).

    Returns
    -------
    ndarray
        Normal force [N]; NaN where the equation has no root in ``(0, 4 N_hopf]``.
    """
    order = _order(order)
    s = _speed(speed)
    w = osc.beta * s
    n_hopf = hopf_normal_force(osc, s)
    if criterion == "grazing":
        j = averaged_friction(osc, w, s, order)
        kappa = np.where(j > 0.0, w / np.where(j > 0.0, 2.0 * j, 1.0), np.nan)
        return kappa * n_hopf
    if criterion != "crossing":
        raise ParameterError("criterion", f"must be 'crossing' or 'grazing', got {criterion!r}")
    if center not in ("equilibrium", "kinetic"):
        raise ParameterError("center", f"must be 'equilibrium' or 'kinetic', got {center!r}")
    scale = osc.beta * osc.omega0

    def residual(n, si, nh):
        a_ss = scale * stick_slip_amplitude(osc, si, n, center=center)
        return 2.0 * (n / nh) * averaged_friction(osc, a_ss, si, order) - a_ss

    result = []
    for si, nh in zip(s.ravel(), n_hopf.ravel(), strict=True):
        grid = nh * np.concatenate([[1e-9], np.linspace(0.02, 4.0, 200)])
        vals = residual(grid, si, nh)
        change = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
        if change.size == 0:
            result.append(np.nan)
            continue
        k = change[0]
        result.append(
            brentq(
                lambda n, si=si, nh=nh: float(residual(n, si, nh)),
                grid[k],
                grid[k + 1],
                xtol=1e-12,
                rtol=1e-13,
            )
        )
    return np.asarray(result, dtype=float).reshape(s.shape)


# --------------------------------------------------------------------------- sweep


def averaging_sweep(
    osc: SlipOscillator,
    speed,
    normal_force,
    orders: tuple[int, ...] = ORDERS,
) -> xr.Dataset:
    """Everything of Fig. 3.17/3.19 on a grid of speed and normal force.

    Parameters
    ----------
    osc : SlipOscillator
    speed : array_like, 1-d
        ``Omega0`` [rad/s].
    normal_force : array_like, 1-d
        ``N`` [N].
    orders : tuple of int
        Truncation orders to evaluate (besides the full exponential).

    Returns
    -------
    xarray.Dataset
        Dims ``speed`` [rad/s], ``normal_force`` [N], ``order`` [-]; variables
        ``slip_amplitude`` (order, speed, normal_force) [rad] and
        ``slip_amplitude_exact`` (full exponential), ``slip_cycle_stable``,
        ``stick_slip_amplitude``, ``stick_boundary_amplitude``,
        ``load_ratio``, ``gamma``, ``hopf_normal_force``,
        ``boundary_normal_force`` (order, speed) and
        ``boundary_normal_force_exact`` [N]; the constants of Eq. 3.28 as
        attributes.
    """
    s = np.atleast_1d(_speed(speed)).astype(float)
    n = np.atleast_1d(_force(normal_force)).astype(float)
    if s.ndim != 1 or n.ndim != 1:
        raise ParameterError("averaging_sweep", "speed and normal_force must be 1-d")
    orders = tuple(_order(o) for o in orders)
    ss, nn = np.meshgrid(s, n, indexing="ij")
    form = nondimensional_form(osc, ss, nn)
    exact = slip_limit_cycles(osc, ss, nn, None)
    by_order = (
        np.stack([slip_cycle_amplitude(osc, ss, nn, o) for o in orders])
        if orders
        else np.empty((0, *ss.shape))
    )
    b_order = (
        np.stack([boundary_normal_force(osc, s, o) for o in orders])
        if orders
        else np.empty((0, s.size))
    )
    sn = ("speed", "normal_force")
    ds = xr.Dataset(
        {
            "slip_amplitude": (
                ("order", *sn),
                by_order,
                {"units": "rad", "long_name": "slip limit cycle amplitude, truncated series"},
            ),
            "slip_amplitude_exact": (
                sn,
                exact.amplitude[..., 0],
                {"units": "rad", "long_name": "slip limit cycle amplitude, full exponential"},
            ),
            "slip_cycle_stable": (
                sn,
                exact.stable[..., 0],
                {"long_name": "the Hopf-born slip cycle is stable (full exponential)"},
            ),
            "stick_slip_amplitude": (
                sn,
                stick_slip_amplitude(osc, ss, nn),
                {"units": "rad", "long_name": "stick-slip cycle amplitude (Eq. 3.36 corrected)"},
            ),
            "stick_boundary_amplitude": (
                ("speed",),
                stick_boundary_amplitude(osc, s),
                {"units": "rad", "long_name": "Omega0/omega0: slip cycle touches stick"},
            ),
            "load_ratio": (sn, form.load_ratio, {"units": "1", "long_name": "N / N_hopf"}),
            "gamma": (sn, form.gamma, {"units": "rad/s^2", "long_name": "gamma of Eq. 3.28"}),
            "hopf_normal_force": (
                ("speed",),
                hopf_normal_force(osc, s),
                {"units": "N", "long_name": "Hopf point, II/III boundary"},
            ),
            "boundary_normal_force": (
                ("order", "speed"),
                b_order,
                {"units": "N", "long_name": "analytic I/II boundary, truncated series"},
            ),
            "boundary_normal_force_exact": (
                ("speed",),
                boundary_normal_force(osc, s, None),
                {"units": "N", "long_name": "analytic I/II boundary, full exponential"},
            ),
        },
        coords={
            "speed": ("speed", s, {"units": "rad/s", "long_name": "motor speed Omega0"}),
            "normal_force": ("normal_force", n, {"units": "N", "long_name": "normal force N"}),
            "order": (
                "order",
                np.array(orders, dtype=int),
                {"units": "1", "long_name": "truncation order"},
            ),
        },
    )
    ds.attrs.update(
        {
            "omega0": osc.omega0,
            "damping_ratio": osc.damping_ratio,
            "beta": osc.beta,
            "stribeck_exponent": osc.stribeck_exponent,
            "inertia": osc.inertia,
            "stiffness": osc.stiffness,
            "damping": osc.damping,
            "radius": osc.radius,
            "mu_static": osc.mu_static,
            "mu_dynamic": osc.mu_dynamic,
            "stribeck_velocity": osc.stribeck_velocity,
        }
    )
    return ds
