"""Compiled right-hand side and Jacobian of every brake model with every smooth law.

One layout covers all structures: the mechanical state ``x`` (n_m entries,
:class:`~creepgroan.models.LinearMechanics`) followed by the friction law's
internal states ``z``::

    dx/dt = A x + b_F F_R(z, v, N) + b_a dOmega0/dt
    dz/dt = h(z, v, N)
    v     = r Omega0(t) + c . x

The system travels as a tuple ``(A, b_F, b_a, c, r, law, params, speed_t,
speed_v, force_t, force_v)``; ``law`` is the friction law's ``kernel_id``:

0. none: ``F = 0``.
1. kinetic branch of a set-valued law (Coulomb/Stribeck while sliding):
   ``F = N mu(|v|) sgn(v)``, params ``[mu_s, mu_d, v_s, alpha, mu_static]``.
2. Dahl: ``h = v - sigma0 |v| z / (mu_d N)``, ``F = sigma0 z``; params ``[mu_d, sigma0]``.
3. LuGre/bristle (Eq. 3.21-3.23): ``g = N mu(v)``, ``h = v - sigma0 |v| z / g``,
   ``F = sigma0 z + sigma1 h + sigma2 v``; params ``[mu_s, mu_d, v_s, alpha, s0, s1, s2]``.
4. Prandtl-Tomlinson (overdamped tip, see :mod:`creepgroan.friction.tomlinson`):
   states ``(e, s)``, params ``[mu_s, a, k_t, gamma]``.

All functions are allocation-free over caller-provided arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
G_FLOOR = 1e-12  # [N] floor of the Stribeck force g = N mu(v), keeps N = 0 finite


@njit(cache=True)
def schedule_value(t, ts, vs):
    """Value and slope of a piecewise-linear schedule held constant outside its knots."""
    n = ts.shape[0]
    if n == 1 or t <= ts[0]:
        return vs[0], 0.0
    if t >= ts[n - 1]:
        return vs[n - 1], 0.0
    k = np.searchsorted(ts, t, side="right") - 1
    slope = (vs[k + 1] - vs[k]) / (ts[k + 1] - ts[k])
    return vs[k] + slope * (t - ts[k]), slope


@njit(cache=True)
def stribeck(v_abs, mu_s, mu_d, v_s, alpha):
    """``mu(|v|)`` and its derivative with respect to ``|v|``."""
    u = v_abs / v_s
    if u == 0.0:
        e = 1.0
        dmu = -(mu_s - mu_d) / v_s if alpha == 1.0 else 0.0
        return mu_s, dmu
    ua = u**alpha
    e = math.exp(-ua)
    mu = mu_d + (mu_s - mu_d) * e
    dmu = -(mu_s - mu_d) * e * alpha * ua / v_abs
    return mu, dmu


@njit(cache=True)
def friction(law, p, z, v, normal_force, dz, jac, dF_dz, dF_dv_out, dh_dz, dh_dv):
    """Friction force, internal-state rates and (if ``jac``) their derivatives.

    Returns ``(F, dF/dv)``; writes ``dz`` (rates), and with ``jac`` also
    ``dF_dz[j]``, ``dh_dz[i, j]``, ``dh_dv[i]``. ``dF_dv_out`` is unused
    (kept for a uniform signature) and may be any length-1 array.
    """
    sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    va = abs(v)
    if law == 0:
        return 0.0, 0.0
    if law == 1:
        mu, dmu = stribeck(va, p[0], p[1], p[2], p[3])
        return normal_force * mu * sgn, normal_force * dmu
    if law == 2:
        s0 = p[1]
        fc = max(p[0] * normal_force, G_FLOOR)
        h = v - s0 * va * z[0] / fc
        dz[0] = h
        if jac:
            dF_dz[0] = s0
            dh_dz[0, 0] = -s0 * va / fc
            dh_dv[0] = 1.0 - s0 * sgn * z[0] / fc
        return s0 * z[0], 0.0
    if law == 3:
        s0 = p[4]
        s1 = p[5]
        s2 = p[6]
        mu, dmu = stribeck(va, p[0], p[1], p[2], p[3])
        g = max(normal_force * mu, G_FLOOR)
        h = v - s0 * va * z[0] / g
        dz[0] = h
        dhdv = 1.0 - s0 * z[0] * sgn * (g - va * normal_force * dmu) / (g * g)
        if jac:
            dhdz = -s0 * va / g
            dF_dz[0] = s0 + s1 * dhdz
            dh_dz[0, 0] = dhdz
            dh_dv[0] = dhdv
        return s0 * z[0] + s1 * h + s2 * v, s1 * dhdv + s2
    if law == 4:
        a = p[1]
        kt = p[2]
        gam = p[3]
        f0 = p[0] * normal_force
        ph = TWO_PI * (z[0] - z[1]) / a
        sn = math.sin(ph)
        dz[0] = v - (kt * z[0] + f0 * sn) / gam
        dz[1] = v
        if jac:
            c = f0 * math.cos(ph) * TWO_PI / a / gam
            dF_dz[0] = kt
            dF_dz[1] = 0.0
            dh_dz[0, 0] = -kt / gam - c
            dh_dz[0, 1] = c
            dh_dz[1, 0] = 0.0
            dh_dz[1, 1] = 0.0
            dh_dv[0] = 1.0
            dh_dv[1] = 1.0
        return kt * z[0], 0.0
    return 0.0, 0.0


@njit(cache=True)
def inputs(t, sys):
    """Motor speed, its rate, and normal force at time ``t``."""
    speed, accel = schedule_value(t, sys[7], sys[8])
    force, _ = schedule_value(t, sys[9], sys[10])
    return speed, accel, force


@njit(cache=True)
def sliding_velocity(t, y, sys):
    c = sys[3]
    speed, _, _ = inputs(t, sys)
    v = sys[4] * speed
    for i in range(c.shape[0]):
        v += c[i] * y[i]
    return v


@njit(cache=True)
def rhs(t, y, sys, dy, work, work_mat):
    """``dy = f(t, y)``; returns the friction force.

    ``work`` (length >= 1) and ``work_mat`` (shape >= (1, 1)) are scratch.
    """
    a, b_f, b_a, c, r, law, p = sys[0], sys[1], sys[2], sys[3], sys[4], sys[5], sys[6]
    nm = a.shape[0]
    speed, accel, force = inputs(t, sys)
    v = r * speed
    for i in range(nm):
        v += c[i] * y[i]
    z = y[nm:]
    dz = dy[nm:]
    f, _ = friction(law, p, z, v, force, dz, False, work, work, work_mat, work)
    for i in range(nm):
        acc = b_f[i] * f + b_a[i] * accel
        for j in range(nm):
            acc += a[i, j] * y[j]
        dy[i] = acc
    return f


@njit(cache=True)
def jacobian(t, y, sys, jac_out):
    """Analytic Jacobian ``df/dy`` into ``jac_out`` (n, n)."""
    a, b_f, c, r, law, p = sys[0], sys[1], sys[3], sys[4], sys[5], sys[6]
    nm = a.shape[0]
    n = y.shape[0]
    nz = n - nm
    speed, _, force = inputs(t, sys)
    v = r * speed
    for i in range(nm):
        v += c[i] * y[i]
    dz = np.empty(max(nz, 1))
    df_dz = np.zeros(max(nz, 1))
    dh_dz = np.zeros((max(nz, 1), max(nz, 1)))
    dh_dv = np.zeros(max(nz, 1))
    one = np.zeros(1)
    _, df_dv = friction(law, p, y[nm:], v, force, dz, True, df_dz, one, dh_dz, dh_dv)
    for i in range(nm):
        for j in range(nm):
            jac_out[i, j] = a[i, j] + b_f[i] * df_dv * c[j]
        for k in range(nz):
            jac_out[i, nm + k] = b_f[i] * df_dz[k]
    for k in range(nz):
        for j in range(nm):
            jac_out[nm + k, j] = dh_dv[k] * c[j]
        for m in range(nz):
            jac_out[nm + k, nm + m] = dh_dz[k, m]


@njit(cache=True)
def outputs(ts, ys, sys, friction_out, velocity_out, speed_out, force_out, accel_out):
    """Friction force, sliding velocity, inputs and ``dx/dt`` at sample rows."""
    n = ys.shape[1]
    dy = np.empty(n)
    work = np.empty(4)
    work_mat = np.empty((2, 2))
    for k in range(ts.shape[0]):
        y = ys[k]
        friction_out[k] = rhs(ts[k], y, sys, dy, work, work_mat)
        velocity_out[k] = sliding_velocity(ts[k], y, sys)
        speed, _, force = inputs(ts[k], sys)
        speed_out[k] = speed
        force_out[k] = force
        for i in range(n):
            accel_out[k, i] = dy[i]


@njit(cache=True)
def jacobians_at(sys, speeds, forces, states, out):
    """Jacobians at states ``states[k]`` with constant inputs ``speeds[k]``, ``forces[k]``."""
    zero = np.zeros(1)
    for k in range(states.shape[0]):
        s2 = (
            sys[0],
            sys[1],
            sys[2],
            sys[3],
            sys[4],
            sys[5],
            sys[6],
            zero,
            np.array([speeds[k]]),
            zero,
            np.array([forces[k]]),
        )
        jacobian(0.0, states[k], s2, out[k])
