"""Compiled right-hand side and Jacobian of every brake model with every smooth law.

One layout covers all structures: the mechanical state ``x`` (n_m entries,
:class:`~creepgroan.models.LinearMechanics`) followed by the friction law's
internal states ``z``::

    dx/dt = A x + b_F F_R(z, v, N) + b_a dOmega0/dt
    dz/dt = h(z, v, N)
    v     = r Omega0(t) + c . x

The system travels as two flat arrays, ``sf`` (float64 data) and ``si``
(int64 layout), built by :func:`pack`: passing two arrays instead of a tuple of
eleven keeps the reference counting of each call small, which is most of the
cost of a right-hand side this size. ``si`` holds ``[n_m, law, off_A, off_bF,
off_ba, off_c, off_p, off_st, n_st, off_sv, off_ft, n_ft, off_fv, off_ex]``; ``sf[0]``
is the friction radius ``r``. ``law`` is the friction law's ``kernel_id`` (the
``KERNEL_*`` constants of :mod:`creepgroan.friction`):

0. none: ``F = 0``.
1. kinetic branch of a set-valued law (Coulomb/Stribeck while sliding):
   ``F = N mu(|v|) sgn(v)``, params ``[mu_s, mu_d, v_s, alpha, mu_static]``.
2. Dahl: ``h = v - sigma0 |v| z / (mu_d N)``, ``F = sigma0 z``; params ``[mu_d, sigma0]``.
3. LuGre/bristle (Eq. 3.21-3.23): ``g = N mu(v)``, ``h = v - sigma0 |v| z / g``,
   ``F = sigma0 z + sigma1 h + sigma2 v``; params ``[mu_s, mu_d, v_s, alpha, s0, s1, s2]``.
4. Prandtl-Tomlinson (overdamped tip, see :mod:`creepgroan.friction.tomlinson`):
   states ``(e, s)``, params ``[mu_s, a, k_t, gamma]``.

High-frequency excitation (the active pad or carrier of thesis 6.1, time domain). The
last block of ``sf``, at ``off_ex``, is ``[a_n, f_n, b_t, f_t]``, all zero unless
:func:`pack` is given ``excitation``:

* out-of-plane (normal) vibration: ``N(t) = N_sched(t) (1 + a_n sin(2 pi f_n t))``
  (``a_n`` relative amplitude [-], ``f_n`` [Hz]);
* in-plane vibration: the pad's contact surface is displaced along the sliding
  direction by ``u(t) = b_t sin(2 pi f_t t)`` (``b_t`` [m], ``f_t`` [Hz]), so
  ``v = r Omega0(t) + c . x - du/dt`` with ``du/dt = 2 pi f_t b_t cos(2 pi f_t t)``
  (the x_t shift of Eq. 6.9 seen by the contact law as a relative velocity).

A zero amplitude skips its term, so a system without excitation evaluates exactly
(bit for bit) what it did before the block existed. Neither term depends on the
state: the Jacobian keeps its form, evaluated at the modulated ``N`` and ``v``.

All functions are allocation-free over caller-provided arrays, except the
Jacobian's small scratch. The small helpers (schedules, Stribeck curve, inputs, sliding
velocity, friction rates) are ordinary compiled functions: Numba-level inlining
(``inline="always"``) would type and lower their bodies again at every call site, a large
share of the kernels' compile time, and LLVM inlines them anyway where that pays (the
measurements are in ``docs/solvers.md``). Only :data:`rhs_inline` is inlined at the Numba
level, into the integrators' stage loops.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
G_FLOOR = 1e-3  # [N] floor of the Stribeck force g = N mu(v): N = 0 (free sliding) stays solvable

# Indices into the layout array ``si``.
NM, LAW, OFF_A, OFF_BF, OFF_BA, OFF_C, OFF_P, OFF_ST, N_ST, OFF_SV, OFF_FT, N_FT, OFF_FV = range(13)
OFF_EX = 13
LAYOUT_SIZE = 14
#: Entries of the excitation block at ``si[OFF_EX]``: ``[a_n, f_n, b_t, f_t]``.
EXCITATION_SIZE = 4


def pack(a, b_f, b_a, c, radius, law, params, speed_t, speed_v, force_t, force_v, excitation=None):
    """The flat ``(sf, si)`` layout of a system (see the module docstring).

    ``excitation`` is ``None`` (no high-frequency excitation) or the four numbers
    ``[a_n, f_n, b_t, f_t]``: relative normal-force amplitude [-] at ``f_n`` [Hz] and
    in-plane displacement amplitude [m] at ``f_t`` [Hz].
    """
    nm = a.shape[0]
    if excitation is None:
        ex = np.zeros(EXCITATION_SIZE)
    else:
        ex = np.asarray(excitation, dtype=float).ravel()
        if ex.shape != (EXCITATION_SIZE,) or not np.all(np.isfinite(ex)):
            raise ValueError(f"excitation needs 4 finite numbers [a_n, f_n, b_t, f_t], got {ex}")
    blocks = [np.array([float(radius)]), a.ravel(), b_f, b_a, c, params, speed_t, speed_v]
    blocks += [force_t, force_v, ex]
    offsets = np.cumsum([0] + [b.size for b in blocks])
    si = np.array(
        [
            nm,
            int(law),
            offsets[1],
            offsets[2],
            offsets[3],
            offsets[4],
            offsets[5],
            offsets[6],
            speed_t.size,
            offsets[7],
            offsets[8],
            force_t.size,
            offsets[9],
            offsets[10],
        ],
        dtype=np.int64,
    )
    sf = np.ascontiguousarray(np.concatenate([np.asarray(b, dtype=float).ravel() for b in blocks]))
    return sf, si


def unpack_schedules(sf, si):
    """``(speed_t, speed_v, force_t, force_v)`` views of a packed system."""
    st = sf[si[OFF_ST] : si[OFF_ST] + si[N_ST]]
    sv = sf[si[OFF_SV] : si[OFF_SV] + si[N_ST]]
    ft = sf[si[OFF_FT] : si[OFF_FT] + si[N_FT]]
    fv = sf[si[OFF_FV] : si[OFF_FV] + si[N_FT]]
    return st, sv, ft, fv


@njit(cache=True, error_model="numpy")
def schedule_value(t, sf, off_t, off_v, n):
    """Value and slope of a piecewise-linear schedule held constant outside its knots."""
    if n == 1 or t <= sf[off_t]:
        return sf[off_v], 0.0
    if t >= sf[off_t + n - 1]:
        return sf[off_v + n - 1], 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if sf[off_t + mid] <= t:
            lo = mid
        else:
            hi = mid
    t0 = sf[off_t + lo]
    slope = (sf[off_v + lo + 1] - sf[off_v + lo]) / (sf[off_t + lo + 1] - t0)
    return sf[off_v + lo] + slope * (t - t0), slope


@njit(cache=True, error_model="numpy")
def stribeck(v_abs, mu_s, mu_d, v_s, alpha):
    """``mu(|v|)`` and its derivative with respect to ``|v|``."""
    u = v_abs / v_s
    if u == 0.0:
        dmu = -(mu_s - mu_d) / v_s if alpha == 1.0 else 0.0
        return mu_s, dmu
    ua = u if alpha == 1.0 else (u * u if alpha == 2.0 else u**alpha)
    e = math.exp(-ua)
    mu = mu_d + (mu_s - mu_d) * e
    dmu = -(mu_s - mu_d) * e * alpha * ua / v_abs
    return mu, dmu


@njit(cache=True, error_model="numpy")
def inputs(t, sf, si):
    """Motor speed, its rate, and normal force at time ``t`` (with its excitation)."""
    speed, accel = schedule_value(t, sf, si[OFF_ST], si[OFF_SV], si[N_ST])
    force, _ = schedule_value(t, sf, si[OFF_FT], si[OFF_FV], si[N_FT])
    a_n = sf[si[OFF_EX]]
    if a_n != 0.0:
        force *= 1.0 + a_n * math.sin(TWO_PI * sf[si[OFF_EX] + 1] * t)
    return speed, accel, force


@njit(cache=True, error_model="numpy")
def _velocity(t, y, sf, si):
    speed, accel, force = inputs(t, sf, si)
    oc = si[OFF_C]
    v = sf[0] * speed
    for i in range(si[NM]):
        v += sf[oc + i] * y[i]
    oe = si[OFF_EX]
    b_t = sf[oe + 2]
    if b_t != 0.0:
        w_t = TWO_PI * sf[oe + 3]
        v -= w_t * b_t * math.cos(w_t * t)
    return v, accel, force


@njit(cache=True, error_model="numpy")
def sliding_velocity(t, y, sf, si):
    v, _, _ = _velocity(t, y, sf, si)
    return v


@njit(cache=True, error_model="numpy")
def _friction_rates(law, sf, op, y, nm, v, normal_force, dy):
    """Friction force; writes the internal-state rates into ``dy[nm:]``."""
    va = abs(v)
    if law == 0:
        return 0.0
    sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    if law == 1:
        mu, _ = stribeck(va, sf[op], sf[op + 1], sf[op + 2], sf[op + 3])
        return normal_force * mu * sgn
    if law == 2:
        s0 = sf[op + 1]
        fc = max(sf[op] * normal_force, G_FLOOR)
        z = y[nm]
        dy[nm] = v - s0 * va * z / fc
        return s0 * z
    if law == 3:
        s0 = sf[op + 4]
        mu, _ = stribeck(va, sf[op], sf[op + 1], sf[op + 2], sf[op + 3])
        g = max(normal_force * mu, G_FLOOR)
        z = y[nm]
        h = v - s0 * va * z / g
        dy[nm] = h
        return s0 * z + sf[op + 5] * h + sf[op + 6] * v
    if law == 4:
        kt = sf[op + 2]
        e = y[nm]
        sn = math.sin(TWO_PI * (e - y[nm + 1]) / sf[op + 1])
        dy[nm] = v - (kt * e + sf[op] * normal_force * sn) / sf[op + 3]
        dy[nm + 1] = v
        return kt * e
    return 0.0


def _rhs(t, y, sf, si, dy):
    """``dy = f(t, y)``; returns the friction force."""
    nm = si[NM]
    v, accel, force = _velocity(t, y, sf, si)
    f = _friction_rates(si[LAW], sf, si[OFF_P], y, nm, v, force, dy)
    oa = si[OFF_A]
    ob = si[OFF_BF]
    oba = si[OFF_BA]
    for i in range(nm):
        acc = sf[ob + i] * f + sf[oba + i] * accel
        row = oa + i * nm
        for j in range(nm):
            acc += sf[row + j] * y[j]
        dy[i] = acc
    return f


#: ``rhs(t, y, sf, si, dy)``: the right-hand side, a compiled function of its own.
rhs = njit(cache=True, error_model="numpy")(_rhs)
#: The same, inlined into its callers' IR: the integrator's inner loops call this one,
#: which spares each call the reference counting of its array arguments.
rhs_inline = njit(cache=True, inline="always", error_model="numpy")(_rhs)


@njit(cache=True, error_model="numpy")
def friction_derivatives(law, sf, op, z, v, normal_force, dF_dz, dh_dz, dh_dv):
    """``dF/dv`` (returned), ``dF/dz``, ``dh/dz`` and ``dh/dv`` of the friction law."""
    sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    va = abs(v)
    if law == 1:
        _, dmu = stribeck(va, sf[op], sf[op + 1], sf[op + 2], sf[op + 3])
        return normal_force * dmu
    if law == 2:
        s0 = sf[op + 1]
        fc = max(sf[op] * normal_force, G_FLOOR)
        dF_dz[0] = s0
        dh_dz[0, 0] = -s0 * va / fc
        dh_dv[0] = 1.0 - s0 * sgn * z[0] / fc
        return 0.0
    if law == 3:
        s0 = sf[op + 4]
        s1 = sf[op + 5]
        mu, dmu = stribeck(va, sf[op], sf[op + 1], sf[op + 2], sf[op + 3])
        g = max(normal_force * mu, G_FLOOR)
        dhdv = 1.0 - s0 * z[0] * sgn * (g - va * normal_force * dmu) / (g * g)
        dhdz = -s0 * va / g
        dF_dz[0] = s0 + s1 * dhdz
        dh_dz[0, 0] = dhdz
        dh_dv[0] = dhdv
        return s1 * dhdv + sf[op + 6]
    if law == 4:
        a = sf[op + 1]
        kt = sf[op + 2]
        gam = sf[op + 3]
        ph = TWO_PI * (z[0] - z[1]) / a
        c = sf[op] * normal_force * math.cos(ph) * TWO_PI / a / gam
        dF_dz[0] = kt
        dF_dz[1] = 0.0
        dh_dz[0, 0] = -kt / gam - c
        dh_dz[0, 1] = c
        dh_dz[1, 0] = 0.0
        dh_dz[1, 1] = 0.0
        dh_dv[0] = 1.0
        dh_dv[1] = 1.0
        return 0.0
    return 0.0


def _jacobian(t, y, sf, si, jac_out):
    """Analytic Jacobian ``df/dy`` into ``jac_out`` (n, n)."""
    nm = si[NM]
    n = y.shape[0]
    nz = n - nm
    v, _, force = _velocity(t, y, sf, si)
    k = max(nz, 1)
    df_dz = np.zeros(k)
    dh_dz = np.zeros((k, k))
    dh_dv = np.zeros(k)
    df_dv = friction_derivatives(si[LAW], sf, si[OFF_P], y[nm:], v, force, df_dz, dh_dz, dh_dv)
    oa = si[OFF_A]
    ob = si[OFF_BF]
    oc = si[OFF_C]
    for i in range(nm):
        for j in range(nm):
            jac_out[i, j] = sf[oa + i * nm + j] + sf[ob + i] * df_dv * sf[oc + j]
        for m in range(nz):
            jac_out[i, nm + m] = sf[ob + i] * df_dz[m]
    for m in range(nz):
        for j in range(nm):
            jac_out[nm + m, j] = dh_dv[m] * sf[oc + j]
        for q in range(nz):
            jac_out[nm + m, nm + q] = dh_dz[m, q]


#: ``jacobian(t, y, sf, si, jac_out)``: the analytic ``df/dy``.
jacobian = njit(cache=True, error_model="numpy")(_jacobian)


@njit(cache=True, error_model="numpy")
def outputs(ts, ys, sf, si, friction_out, velocity_out, speed_out, force_out, accel_out):
    """Friction force, sliding velocity, inputs and ``dx/dt`` at sample rows."""
    n = ys.shape[1]
    dy = np.empty(n)
    for k in range(ts.shape[0]):
        y = ys[k]
        friction_out[k] = rhs(ts[k], y, sf, si, dy)
        velocity_out[k] = sliding_velocity(ts[k], y, sf, si)
        speed, _, force = inputs(ts[k], sf, si)
        speed_out[k] = speed
        force_out[k] = force
        for i in range(n):
            accel_out[k, i] = dy[i]


@njit(cache=True, error_model="numpy")
def jacobians_at(sf, si, speeds, forces, states, out):
    """Jacobians at ``states[k]`` with constant inputs ``speeds[k]``, ``forces[k]``.

    ``sf``/``si`` must have constant (one-knot) schedules; they are overwritten in a copy.
    """
    sf2 = sf.copy()
    for k in range(states.shape[0]):
        sf2[si[OFF_SV]] = speeds[k]
        sf2[si[OFF_FV]] = forces[k]
        jacobian(0.0, states[k], sf2, si, out[k])
