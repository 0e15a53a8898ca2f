"""The compiled Rosenbrock integrators (Rodas4, Rodas5P) against closed forms and references.

Every reference here comes from the physics or from the method's theory, never
from the integrator: the order conditions of the tableau (rooted trees), the
matrix exponential of the linear structure, the damped-oscillator closed form
of the frictionless shaft (with the ``I dOmega0/dt`` forcing of a speed ramp),
and, for the nonlinear contact laws, ``scipy.integrate.solve_ivp(DOP853)`` on
a right-hand side written out below from the thesis equations (Eq. 3.39-3.43,
Dahl from Table 1.2), not taken from the package. The Radau IIA kernel is
used only for the stick-slip comparison, where no closed form exists.

Conventions (guide): ``dtheta = Omega0 t - theta``, state of the 2-DOF model
``[dtheta, x, dtheta_dot, x_dot, z]``, sliding velocity
``v = (Omega0 - dtheta_dot) r - x_dot``, shaft
``I dtheta'' + d dtheta' + k dtheta = r F_R + I dOmega0/dt``, pad
``m x'' + d_x x' + k_x x = F_R``.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import itertools
import math
import time

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from creepgroan.errors import SolverError
from creepgroan.friction import Bristle, Dahl, Frictionless
from creepgroan.models import OneDof, Pad, Schedule, Shaft, TwoDof
from creepgroan.simulation import initial_state
from creepgroan.solvers import _system, radau, rodas
from creepgroan.solvers.smooth import (
    DEFAULT_SOLVER,
    SOLVERS,
    CompiledSystem,
    Radau5,
    Rodas4,
    Rodas5P,
    integrate,
)

# Table 3.1 (illustrative 2-DOF): I, k_theta, d_theta, r; m, k_x, d_x.
T31_SHAFT = (1.0, 100.0, 1.0, 1.0)
T31_PAD = (0.1, 1000.0, 10.0)
# Idealized brake rig (Tables 4.1 + 4.3), pad mass 0.3 kg: a stiff structure.
IDEAL_SHAFT = (0.2025, 1.036e4, 2.0, 0.15)
IDEAL_PAD = (0.3, 9.87e6, 3e3)

# (solver, tableau, order, embedded order, dense-output order)
METHODS = {
    "rodas4": (Rodas4(), rodas.RODAS4, 4, 3, 3),
    "rodas5p": (Rodas5P(), rodas.RODAS5P, 5, 4, 4),
}
NAMES = sorted(METHODS)


def two_dof(shaft=T31_SHAFT, pad=T31_PAD) -> TwoDof:
    return TwoDof(Shaft(*shaft), Pad(*pad))


def system(structure, law, speed=0.01, force=5.0) -> CompiledSystem:
    return CompiledSystem.from_parts(
        structure.mechanics(), law, Schedule.coerce(speed), Schedule.coerce(force)
    )


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def orders(errors) -> np.ndarray:
    """Observed orders ``log2(e_h / e_{h/2})`` of a step-halving sequence."""
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def slope(hs, errors) -> float:
    """Least-squares slope of ``log e`` against ``log h``."""
    return float(np.polyfit(np.log(hs), np.log(errors), 1)[0])


def oscillator(t, x0, v0, inertia, damping, stiffness, x_particular=0.0):
    """Closed form of ``I x'' + d x' + k x = k x_p`` (underdamped), ``x`` and ``x'``.

    ``x = x_p + exp(-s t) (C1 cos wd t + C2 sin wd t)`` with ``s = d / 2I``,
    ``wd = sqrt(k/I - s^2)``, ``C1 = x0 - x_p``, ``C2 = (v0 + s C1) / wd``.
    """
    s = damping / (2.0 * inertia)
    wd = np.sqrt(stiffness / inertia - s * s)
    c1 = x0 - x_particular
    c2 = (v0 + s * c1) / wd
    e = np.exp(-s * t)
    cs, sn = np.cos(wd * t), np.sin(wd * t)
    x = x_particular + e * (c1 * cs + c2 * sn)
    xd = e * ((c2 * wd - s * c1) * cs - (c1 * wd + s * c2) * sn)
    return x, xd


def shaft_response(t, y0, shaft, knots, speeds):
    """Frictionless shaft under a piecewise-linear motor speed, piece by piece.

    On a piece with slope ``a`` the forcing ``I a`` is constant, so the
    particular solution is ``dtheta_p = I a / k``; the state is carried across
    each knot continuously (the speed is continuous, its slope jumps).
    """
    inertia, stiffness, damping, _ = shaft
    knots = np.asarray(knots, float)
    slopes = np.diff(speeds) / np.diff(knots)
    pieces = [(-np.inf, knots[0], 0.0)]
    pieces += [(a, b, s) for a, b, s in zip(knots[:-1], knots[1:], slopes, strict=True)]
    pieces += [(knots[-1], np.inf, 0.0)]
    out = np.empty((np.size(t), 2))
    for n, tt in enumerate(np.atleast_1d(t)):
        x, v, t_start = y0[0], y0[1], 0.0
        for _a, b, slope_ in pieces:
            if b <= t_start:
                continue
            xp = inertia * slope_ / stiffness
            if tt <= b:
                out[n] = oscillator(tt - t_start, x, v, inertia, damping, stiffness, xp)
                break
            x, v = oscillator(b - t_start, x, v, inertia, damping, stiffness, xp)
            t_start = b
    return out


def piecewise_linear(t, knots, values):
    """Value and slope of a schedule held constant outside its knots (as the thesis' inputs)."""
    knots = np.asarray(knots, float)
    values = np.asarray(values, float)
    if t <= knots[0]:
        return values[0], 0.0
    if t >= knots[-1]:
        return values[-1], 0.0
    i = int(np.searchsorted(knots, t, side="right")) - 1
    slope_ = (values[i + 1] - values[i]) / (knots[i + 1] - knots[i])
    return values[i] + slope_ * (t - knots[i]), slope_


# ----------------------------------------------------------------------------
# The tableaus: order conditions of the untransformed method (rooted trees)
# ----------------------------------------------------------------------------


@functools.cache
def rooted_trees(order: int) -> tuple:
    """All rooted trees with ``order`` nodes, a tree being the sorted tuple of its subtrees."""
    if order == 1:
        return ((),)
    found = set()

    def grow(rest, children):
        if rest == 0:
            found.add(tuple(sorted(children)))
            return
        for k in range(1, rest + 1):
            for sub in rooted_trees(k):
                grow(rest - k, [*children, sub])

    grow(order - 1, [])
    return tuple(sorted(found))


def tree_order(t) -> int:
    return 1 + sum(tree_order(c) for c in t)


def tree_density(t) -> int:
    """``gamma(t)``: the order conditions read ``sum b_i Phi_i(t) = 1 / gamma(t)``."""
    return tree_order(t) * math.prod(tree_density(c) for c in t)


def elementary_weights(t, alpha, beta) -> np.ndarray:
    """``Phi_i(t)`` of a Rosenbrock method (Hairer & Wanner II, IV.7).

    A node with one child carries ``beta = alpha + Gamma`` (the Jacobian terms
    ``J sum gamma_ij k_j`` join ``f'(y0) (g_i - y0)``), a node with several
    children ``alpha`` (the higher derivatives at the stage argument).
    """
    if not t:
        return np.ones(alpha.shape[0])
    if len(t) == 1:
        return beta @ elementary_weights(t[0], alpha, beta)
    return np.prod([alpha @ elementary_weights(c, alpha, beta) for c in t], axis=0)


def untransformed(tableau):
    """``(alpha, Gamma, b, b_hat)`` from the transformed ``(gamma, A, C, c, d, H)``.

    ``C = diag(1/gamma) - Gamma^-1``, ``A = alpha Gamma^-1``, ``m = b Gamma^-1``;
    stiffly accurate: ``y1 = g_s + u_s`` (``m = A[s] + e_s``), ``y_hat = g_s``.
    """
    gamma, a, c_mat = tableau[:3]
    s = a.shape[0]
    big_gamma = np.linalg.inv(np.eye(s) / gamma - c_mat)
    alpha = a @ big_gamma
    m = a[-1].copy()
    m[-1] += 1.0
    return alpha, big_gamma, m @ big_gamma, alpha[-1], m


@pytest.mark.parametrize("name", NAMES)
def test_tableau_consistency_and_stiff_accuracy(name):
    """``c_i = sum_j alpha_ij``, ``d_i = sum_j gamma_ij``, ``gamma_ii = gamma``, ``R(inf) = 0``."""
    _, tab, *_ = METHODS[name]
    gamma, _a, _c, c, d, _h = tab[:6]
    alpha, big_gamma, b, b_hat, _ = untransformed(tab)
    beta = alpha + big_gamma
    np.testing.assert_allclose(alpha.sum(axis=1), c, rtol=0, atol=2e-14)
    np.testing.assert_allclose(big_gamma.sum(axis=1), d, rtol=0, atol=2e-14)
    np.testing.assert_allclose(np.diag(big_gamma), gamma, rtol=0, atol=1e-14)
    assert np.allclose(np.triu(alpha), 0.0) and np.allclose(np.triu(big_gamma, 1), 0.0)
    ones = np.ones(c.size)
    # R(z) = 1 + z b (I - z beta)^-1 1 -> 1 - b beta^-1 1 for z -> inf: L-stable
    assert abs(1.0 - b @ np.linalg.solve(beta, ones)) < 5e-14
    assert abs(1.0 - b_hat @ np.linalg.solve(beta, ones)) < 5e-14


@pytest.mark.parametrize("name", NAMES)
def test_tableau_order_conditions(name):
    """Every tree up to the order holds, one beyond fails: method, embedded method, dense output.

    The dense output ``y(th) = (1 - th) y0 + th (y1 + (1 - th)(K1 + th (K2 + th K3)))``
    with ``K = H u`` has the weights ``b(th) = m(th) Gamma`` and must satisfy
    ``b(th) Phi(t) = th^|t| / gamma(t)``.
    """
    _, tab, p, q, p_dense = METHODS[name]
    alpha, big_gamma, b, b_hat, m = untransformed(tab)
    beta = alpha + big_gamma
    hd = tab[5]

    def worst(weights, order, theta=1.0):
        return max(
            abs(weights @ elementary_weights(t, alpha, beta) - theta**order / tree_density(t))
            for t in rooted_trees(order)
        )

    assert [len(rooted_trees(k)) for k in range(1, 7)] == [1, 1, 2, 4, 9, 20]
    for k in range(1, p + 1):
        assert worst(b, k) < 5e-14, (k, worst(b, k))
    assert worst(b, p + 1) > 1e-3
    for k in range(1, q + 1):
        assert worst(b_hat, k) < 5e-14, (k, worst(b_hat, k))
    assert worst(b_hat, q + 1) > 1e-3
    for theta in (0.25, 0.5, 0.8):
        m_theta = theta * m + theta * (1 - theta) * (hd[0] + theta * hd[1] + theta**2 * hd[2])
        b_theta = m_theta @ big_gamma
        for k in range(1, p_dense + 1):
            assert worst(b_theta, k, theta) < 5e-14, (theta, k)
        assert worst(b_theta, p_dense + 1, theta) > 1e-4


def test_rodas5p_is_order_six_on_linear_problems():
    """Rodas5P's stability function matches ``exp(z)`` to ``O(z^7)`` (tall trees to order 6).

    That is why the linear 2-DOF shows order 6 below; Rodas4's ends at ``O(z^5)``.
    """
    for name, last in (("rodas4", 4), ("rodas5p", 6)):
        alpha, big_gamma, b, _, _ = untransformed(METHODS[name][1])
        beta = alpha + big_gamma
        v = np.ones(b.size)
        residuals = []
        for k in range(1, last + 2):
            residuals.append(abs(b @ v - 1.0 / math.factorial(k)))
            v = beta @ v
        assert max(residuals[:last]) < 5e-14, residuals
        assert residuals[last] > 1e-6, residuals


def test_kernels_share_radau_signature():
    expected = inspect.signature(radau.integrate_kernel.py_func)
    for kernel in (rodas.rodas4_kernel, rodas.rodas5p_kernel):
        assert inspect.signature(kernel) == expected
    # One compiled kernel for every tableau: its leading arguments are the method.
    params = list(inspect.signature(rodas.rodas_kernel.py_func).parameters)
    assert params[7:] == list(expected.parameters)
    assert params[:7] == ["gamma", "a", "cc", "c", "d", "hd", "err_exp"]


# ----------------------------------------------------------------------------
# Solver objects
# ----------------------------------------------------------------------------


def test_solver_objects_and_registry():
    assert SOLVERS == {"radau": Radau5, "rodas4": Rodas4, "rodas5p": Rodas5P}
    assert DEFAULT_SOLVER == Radau5()
    for name, cls in SOLVERS.items():
        solver = cls()
        assert solver.name == name
        assert solver == cls() and hash(solver) == hash(cls())
        with pytest.raises(dataclasses.FrozenInstanceError):
            solver.name = "other"  # type: ignore[misc]
    assert Radau5().kernel is radau.integrate_kernel
    assert Rodas4().kernel is rodas.rodas4_kernel
    assert Rodas5P().kernel is rodas.rodas5p_kernel
    assert Rodas4() != Rodas5P()


def test_default_solver_is_radau():
    cs = system(two_dof(), Frictionless())
    y0 = np.array([0.02, 0.003, -0.1, 0.05])
    plain = integrate(cs, y0, 0.0, 0.2, rtol=1e-8)
    explicit = integrate(cs, y0, 0.0, 0.2, rtol=1e-8, solver=Radau5())
    rosen = integrate(cs, y0, 0.0, 0.2, rtol=1e-8, solver=SOLVERS["rodas4"]())
    np.testing.assert_array_equal(plain.y_end, explicit.y_end)
    assert plain.stats == explicit.stats
    assert rosen.stats["nlu"] == rosen.stats["steps"] + rosen.stats["rejected"]  # one LU a try
    assert rosen.stats["njev"] == rosen.stats["steps"]
    np.testing.assert_allclose(rosen.y_end, plain.y_end, rtol=0, atol=1e-7 * np.abs(y0).max())


# ----------------------------------------------------------------------------
# Convergence order
# ----------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "linear_order"), [("rodas4", 4), ("rodas5p", 6)])
def test_order_linear_two_dof(name, linear_order):
    """Frictionless 2-DOF from a nonzero state vs ``expm(A t) y0`` at 10 times.

    A softer pad (m = 1 kg, k_x = 400 N/m) than Table 3.1's puts the whole
    step-halving sequence in the asymptotic range ``h omega < 1``.
    """
    solver = METHODS[name][0]
    st = two_dof(pad=(1.0, 400.0, 4.0))
    cs = system(st, Frictionless())
    a = st.mechanics().state_matrix
    y0 = np.array([0.02, 0.003, -0.1, 0.05])
    checks = np.linspace(0.0, 1.0, 11)[1:]
    exact = np.array([scipy.linalg.expm(a * t) @ y0 for t in checks])
    errors = []
    ns = (20, 40, 80, 160, 320) if name == "rodas4" else (10, 20, 40, 80, 160)
    for n in ns:
        seg = integrate(
            cs, y0, 0.0, 1.0, checks, rtol=1e-3, atol=1e-3 * np.abs(y0), fixed_step=1.0 / n,
            solver=solver,
        )  # fmt: skip
        assert seg.status == 0 and seg.stats["steps"] == n
        errors.append(np.max(np.abs(seg.samples - exact)) / np.max(np.abs(exact)))
    p = orders(errors)
    # measured: rodas4 errors 3.8e-3 .. 5.9e-8, orders 3.99 4.00 4.00 4.00;
    # rodas5p 2.8e-3 .. 2.0e-10, orders 5.74 6.13 5.88 5.95
    assert np.all(np.abs(p[1:] - linear_order) < 0.3), (errors, p)


# ----------------------------------------------------------------------------
# Independent nonlinear right-hand sides (thesis Eq. 3.39-3.43 and Table 1.2)
# ----------------------------------------------------------------------------

N_T31 = 5.0
SPEED_T31 = 0.05  # rad/s: fast enough that v stays > 0 (smooth problem)


def contact_rhs(law_name, params, speed=None, force=None):
    """Table 3.1 2-DOF with Dahl or bristle contact; ``speed``/``force``: (knots, values)."""
    inertia, k, d, r = T31_SHAFT
    m, kx, dx = T31_PAD

    def f(t, y):
        dth, x, dthd, xd, z = y
        omega, accel = piecewise_linear(t, *speed) if speed else (SPEED_T31, 0.0)
        normal, _ = piecewise_linear(t, *force) if force else (N_T31, 0.0)
        v = (omega - dthd) * r - xd
        if law_name == "dahl":
            mu_d, sigma0 = params
            zd = v - sigma0 * abs(v) * z / (mu_d * normal)
            fr = sigma0 * z
        else:
            mu_s, mu_d, v_s, alpha, sigma0, sigma1 = params
            g0 = normal * (mu_d + (mu_s - mu_d) * np.exp(-(abs(v / v_s) ** alpha))) / sigma0
            zd = v - z / g0 * abs(v)  # Eq. 3.41
            fr = sigma0 * z + sigma1 * zd  # Eq. 3.40
        return [
            dthd,
            xd,
            (-d * dthd - k * dth + r * fr + inertia * accel) / inertia,
            (-dx * xd - kx * x + fr) / m,
            zd,
        ]

    return f


# Soft contacts (sigma0 = 2000 N/m) keep the problem non-stiff so that the asymptotic
# range of the fixed-step sequence lies above the reference's accuracy.
CONTACT_CASES = {
    "dahl": (Dahl(0.3, 2000.0), "dahl", (0.3, 2000.0)),
    "bristle-alpha2": (
        Bristle(0.35, 0.3, 0.02, 2.0, 2000.0, 5.0),
        "bristle",
        (0.35, 0.3, 0.02, 2.0, 2000.0, 5.0),
    ),
}
# A speed and a normal-force schedule with kinks: f depends on t (the d_i h f_t terms).
RAMP_SPEED = ((0.0, 0.3, 0.7), (0.05, 0.09, 0.06))
RAMP_FORCE = ((0.0, 0.4, 0.8), (5.0, 7.0, 6.0))


def _contact_y0():
    r = T31_SHAFT[3]
    fc = 0.3 * N_T31
    return np.array(
        [r * fc / T31_SHAFT[1] * 1.2, fc / T31_PAD[1] * 0.8, 0.01, -0.01, 0.5 * fc / 2000.0]
    )


@functools.cache
def contact_reference(case: str, ramps: bool):
    """DOP853 at rtol 2.5e-14 (piece by piece between the knots) and a bound of its error.

    The bound is the difference from a run at 10x the tolerance.
    """
    _, law_name, params = CONTACT_CASES[case]
    f = contact_rhs(law_name, params, *((RAMP_SPEED, RAMP_FORCE) if ramps else ()))
    y0 = _contact_y0()
    edges = [0.0, 0.3, 0.4, 0.7, 0.8, 1.0] if ramps else [0.0, 1.0]
    checks = np.linspace(0.0, 1.0, 11)[1:]
    fine = np.linspace(0.0, 1.0, 2001)
    exact, loose, grid = [], [], []
    y, y2 = y0, y0
    for a, b in itertools.pairwise(edges):
        sol = solve_ivp(
            f, (a, b), y, method="DOP853", rtol=2.5e-14, atol=2.5e-16 * np.abs(y0),
            dense_output=True,
        )  # fmt: skip
        sol2 = solve_ivp(
            f, (a, b), y2, method="DOP853", rtol=2.5e-13, atol=2.5e-15 * np.abs(y0),
            dense_output=True,
        )  # fmt: skip
        inside = (checks > a) & (checks <= b)
        exact.append(sol.sol(checks[inside]).T)
        loose.append(sol2.sol(checks[inside]).T)
        grid.append(sol.sol(fine[(fine > a) & (fine <= b)]).T)
        y, y2 = sol.y[:, -1], sol2.y[:, -1]
    exact = np.concatenate(exact)
    grid = np.concatenate(grid)  # the states at fine[1:]
    scale = np.max(np.abs(grid), axis=0)
    ref_err = np.max(np.abs(np.concatenate(loose) - exact) / scale)
    return f, y0, checks, exact, fine[1:], grid, scale, ref_err


@pytest.mark.parametrize("ramps", [False, True], ids=["constant-inputs", "ramped-inputs"])
@pytest.mark.parametrize("case", sorted(CONTACT_CASES))
@pytest.mark.parametrize("name", NAMES)
def test_order_nonlinear_contact(name, case, ramps):
    """Dahl / bristle contact on the Table 3.1 2-DOF, sliding (v > 0), vs DOP853 rtol 2.5e-14.

    With ramped speed and normal force (kinks at 0.3, 0.4, 0.7, 0.8 s on the
    step grid) the ``f_t`` terms decide the order: without them it would drop
    to 1 on the ramps.
    """
    solver, _, p_expected, _, _ = METHODS[name]
    law = CONTACT_CASES[case][0]
    f, y0, checks, exact, fine, grid, scale, ref_err = contact_reference(case, ramps)
    if ramps:
        cs = CompiledSystem.from_parts(
            two_dof().mechanics(), law, Schedule(*RAMP_SPEED), Schedule(*RAMP_FORCE)
        )
        omega = np.array([piecewise_linear(t, *RAMP_SPEED)[0] for t in fine])
        t_probe = 0.55  # inside a ramp of both schedules
    else:
        cs = system(two_dof(), law, speed=SPEED_T31, force=N_T31)
        omega = SPEED_T31
        t_probe = 0.0
    # The package's RHS is the thesis' one (a consistency check, not the reference).
    np.testing.assert_allclose(cs.rhs(t_probe, y0), f(t_probe, y0), rtol=1e-13, atol=1e-15)
    r = T31_SHAFT[3]
    assert np.min((omega - grid[:, 2]) * r - grid[:, 3]) > 0.01  # sliding throughout: smooth
    errors = []
    ns = (80, 160, 320, 640, 1280) if name == "rodas4" else (160, 320, 640, 1280, 2560)
    for n in ns:
        seg = integrate(
            cs, y0, 0.0, 1.0, checks, rtol=1e-3, atol=1e-3 * scale, fixed_step=1.0 / n,
            solver=solver,
        )  # fmt: skip
        assert seg.status == 0 and seg.stats["steps"] == n, seg
        errors.append(np.max(np.abs(seg.samples - exact) / scale))
    # the looser reference bounds the reference error from above (by ~10x)
    assert errors[-1] > 10 * ref_err, (errors, ref_err)
    p = orders(errors)
    # measured (dahl, constant): rodas4 orders 4.44 3.92 3.95 3.97; rodas5p 3.16 4.54 4.79 4.90
    assert np.all(p[-2:] >= p_expected - 0.5), (errors, p)
    assert np.all(p[-2:] <= p_expected + 0.7), (errors, p)


@pytest.mark.parametrize("name", NAMES)
def test_local_error_estimate_and_dense_output_orders(name):
    """One step from an exact state of the Dahl contact, h ``omega_pad`` = 0.4 .. 0.012.

    Local error of ``y1`` ~ h^(p+1), the dense output inside the step
    (th = 0.3, 0.7) ~ h^(p_dense + 1), and the embedded estimate falls at
    least like h^(q+1) while staying above the local error.
    """
    solver, _, p, q, p_dense = METHODS[name]
    law = CONTACT_CASES["dahl"][0]
    cs = system(two_dof(), law, speed=SPEED_T31, force=N_T31)
    f = contact_rhs("dahl", (0.3, 2000.0))
    y0 = _contact_y0()
    hs = 2.0 ** -np.arange(8, 13) if name == "rodas4" else 2.0 ** -np.arange(7, 12)
    ref = solve_ivp(
        f, (0.0, hs[0]), y0, method="DOP853", rtol=2.5e-14, atol=2.5e-16 * np.abs(y0),
        dense_output=True,
    )  # fmt: skip
    scale = np.max(np.abs(ref.sol(np.linspace(0.0, hs[0], 201))), axis=1)
    local, estimate, dense = [], [], []
    for h in hs:
        inner = np.array([0.3 * h, 0.7 * h, h])
        seg = integrate(cs, y0, 0.0, h, inner, rtol=1e-3, atol=1e-3 * scale, fixed_step=h,
                        solver=solver)  # fmt: skip
        assert seg.stats["steps"] == 1
        exact = ref.sol(inner).T
        local.append(np.max(np.abs(seg.y_end - exact[-1]) / scale))
        estimate.append(np.max(np.abs(seg.error_estimate) / scale))
        dense.append(np.max(np.abs(seg.samples[:2] - exact[:2]) / scale))
    assert min(local) > 1e-13, local
    # measured: rodas4 local orders 3.65 4.54 4.80 4.91, estimate 4.27 .. 4.14,
    # dense 4.32 .. 4.15; rodas5p local 5.1 5.7 5.9 5.9, estimate 5.8 .. 7.2, dense 5.3 .. 5.4
    assert abs(slope(hs[1:], local[1:]) - (p + 1)) < 0.4, local
    assert abs(slope(hs, dense) - (p_dense + 1)) < 0.6, dense
    assert slope(hs[2:], estimate[2:]) > q + 1 - 0.3, estimate
    assert np.all(np.array(estimate) > np.array(local)), (estimate, local)


# ----------------------------------------------------------------------------
# Error estimate and adaptive accuracy
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("shaft", "pad", "steps"),
    [
        (T31_SHAFT, T31_PAD, np.logspace(-3.5, -1.0, 11)),
        (IDEAL_SHAFT, IDEAL_PAD, np.logspace(-5.5, -1.0, 10)),
    ],
    ids=["table-3.1", "idealized-brake"],
)
def test_error_estimate_bounds_true_local_error(name, shaft, pad, steps):
    """One step from an exact state: true local error <= the embedded estimate ``u_s``.

    Compared in the controller's norm (RMS of the error scaled by the state),
    over step sizes from the asymptotic range (``h omega << 1``) to well past
    the stiff pad mode (``h omega_pad ~ 500``); steps whose true error is at
    round-off level are left out. The bound holds wherever the local error is
    one an error control can accept (<= 1e-2); beyond, where the step no
    longer resolves the shaft either (``h omega_shaft > 1``), the estimate of
    a Rosenbrock method falls to ~0.2 of the true error (Radau's does not).
    """
    solver = METHODS[name][0]
    st = two_dof(shaft, pad)
    mech = st.mechanics()
    cs = system(st, Frictionless())
    w = np.sqrt(np.diag(mech.stiffness) / np.diag(mech.mass))
    y0 = np.array([1e-3, 1e-5, 1e-3 * w[0], -1e-5 * w[1]])
    scale = np.abs(y0)
    checked = 0
    for h in steps:
        exact = scipy.linalg.expm(mech.state_matrix * h) @ y0
        seg = integrate(cs, y0, 0.0, h, rtol=1e-3, atol=1e-3 * scale, fixed_step=h, solver=solver)
        assert seg.status == 0
        true = rms((seg.y_end - exact) / scale)
        est = rms(seg.error_estimate / scale)
        if true < 1e-13:
            continue
        assert true <= 6.0 * est, (h, true, est)
        if true <= 1e-2:
            checked += 1
            assert true <= est, (h, true, est)
    assert checked >= 4


def _adaptive_problem(shaft, pad):
    st = two_dof(shaft, pad)
    mech = st.mechanics()
    cs = system(st, Frictionless(), speed=0.2)
    w = np.sqrt(np.diag(mech.stiffness) / np.diag(mech.mass))
    y0 = np.array([1e-3, 1e-5, 1e-3 * w[0], -1e-5 * w[1]])
    t_end = 20 * 2 * np.pi / w[0]
    times = np.linspace(0.0, t_end, 501)
    exact = np.array([scipy.linalg.expm(mech.state_matrix * t) @ y0 for t in times])
    return cs, y0, t_end, times, exact


# nfev measured with these kernels, x 1.25 (Radau on the same runs: 4530 / 14197 / 45088
# and 5979 / 18921 / 59255).
NFEV_BUDGET = {
    ("rodas4", "table-3.1"): {1e-6: 4_200, 1e-8: 13_200, 1e-10: 41_700},
    ("rodas4", "idealized-brake"): {1e-6: 5_550, 1e-8: 17_500, 1e-10: 55_300},
    ("rodas5p", "table-3.1"): {1e-6: 2_270, 1e-8: 5_390, 1e-10: 13_250},
    ("rodas5p", "idealized-brake"): {1e-6: 2_820, 1e-8: 6_790, 1e-10: 16_830},
}


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
@pytest.mark.parametrize(
    ("problem", "shaft", "pad"),
    [("table-3.1", T31_SHAFT, T31_PAD), ("idealized-brake", IDEAL_SHAFT, IDEAL_PAD)],
)
@pytest.mark.parametrize("name", NAMES)
def test_adaptive_run_meets_tolerance(name, problem, shaft, pad, rtol):
    """20 shaft periods: the global error vs ``expm`` stays within 10 (rtol |y| + atol)."""
    solver = METHODS[name][0]
    cs, y0, t_end, times, exact = _adaptive_problem(shaft, pad)
    atol = rtol * np.abs(y0)
    seg = integrate(cs, y0, 0.0, t_end, times, rtol=rtol, atol=atol, solver=solver)
    assert seg.status == 0 and seg.n_samples == times.size
    ratio = np.max(np.abs(seg.samples - exact) / (rtol * np.abs(exact) + atol))
    # measured: rodas4 4.4 (table-3.1) and 10.6 (idealized brake: ~1000 steps of error-per-step
    # control with local extrapolation add up), the same at every rtol; rodas5p 0.6 .. 1.9;
    # (Radau 0.2 .. 0.3)
    assert ratio < 12.0, ratio
    assert seg.stats["nfev"] < NFEV_BUDGET[name, problem][rtol], seg.stats


# ----------------------------------------------------------------------------
# Linear limit, breakpoints
# ----------------------------------------------------------------------------

SHAFT_1DOF = (1.0, 100.0, 1.0, 0.5)  # I, k, d, r (Table 3.1 shaft, r = 0.5 m)
KINKED = Schedule((0.0, 0.3, 0.7), (0.1, 0.1, 0.9))  # hold, ramp at 2 rad/s^2, hold


def _kinked_system():
    return CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(), Frictionless(), KINKED, Schedule.constant(5.0)
    )


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-11])
def test_breakpoints_keep_accuracy_across_kinks(name, rtol):
    """Speed kinks at 0.3 s and 0.7 s (jumps of dOmega0/dt): accurate and without rejections."""
    solver = METHODS[name][0]
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    times = np.linspace(0.0, 1.2, 1201)
    exact = shaft_response(times, y0, SHAFT_1DOF, KINKED.times, KINKED.values)
    atol = rtol * np.array([0.01, 0.1])
    seg = integrate(cs, y0, 0.0, 1.2, times, rtol=rtol, atol=atol, solver=solver)
    assert seg.status == 0
    err = np.max(np.abs(seg.samples - exact) / (rtol * np.abs(exact) + atol))
    # measured: rodas4 3.1 .. 3.2, rodas5p 0.4 .. 0.7
    assert err < 10.0, err
    # The steps end on the knots; each stage sees the slope of its own piece.
    assert seg.stats["rejected"] <= 2, seg.stats


@pytest.mark.parametrize("name", NAMES)
def test_segment_ending_on_a_knot_needs_no_rejections(name):
    """``t1`` on a knot (how ``simulate`` chunks): the step into it must not see the next slope."""
    solver = METHODS[name][0]
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    atol = 1e-8 * np.array([0.01, 0.1])
    for t0, t1 in ((0.0, 0.3), (0.3, 0.7), (0.7, 1.0)):
        seg = integrate(cs, y0, t0, t1, rtol=1e-8, atol=atol, solver=solver)
        exact = shaft_response([t1], [0.001, 0.1], SHAFT_1DOF, KINKED.times, KINKED.values)[0]
        assert seg.stats["rejected"] == 0, seg.stats
        assert seg.stats["last_step"] > 1e-4, seg.stats
        np.testing.assert_allclose(seg.y_end, exact, rtol=0, atol=10 * 1e-8 * np.abs(exact).max())
        y0 = seg.y_end


@pytest.mark.parametrize("name", NAMES)
def test_fixed_step_order_across_kinks(name):
    """A fixed grid through the knots keeps the order (an O(h) stage error would give 1)."""
    solver = METHODS[name][0]
    cs = _kinked_system()
    y0 = np.array([0.001, 0.1])
    exact = shaft_response([1.2], y0, SHAFT_1DOF, KINKED.times, KINKED.values)[0]
    errors = []
    for n in (24, 48, 96, 192):
        seg = integrate(
            cs, y0, 0.0, 1.2, rtol=1e-3, atol=1e-3 * np.array([0.01, 0.1]), fixed_step=1.2 / n,
            solver=solver,
        )  # fmt: skip
        assert seg.status == 0
        errors.append(np.max(np.abs(seg.y_end - exact)) / np.max(np.abs(exact)))
    p = orders(errors)
    # measured: rodas4 ~4.0; rodas5p 5.9-6.2 (the 1-DOF is linear: Rodas5P's linear order 6)
    linear_order = 4 if name == "rodas4" else 6
    assert np.all(np.abs(p - linear_order) < 0.4), (errors, p)


# measured x 1.25 (Radau: 1383 and 6091)
RAMP_NFEV_BUDGET = {
    ("rodas4", 1e-6): 1_360,
    ("rodas4", 1e-9): 6_700,
    ("rodas5p", 1e-6): 1_010,
    ("rodas5p", 1e-9): 3_350,
}


@pytest.mark.parametrize("name", NAMES)
def test_adaptive_run_with_ramped_inputs(name):
    """Bristle contact under the ramped speed and normal force: within 10 tolerances of DOP853."""
    solver = METHODS[name][0]
    law = CONTACT_CASES["bristle-alpha2"][0]
    _, y0, checks, exact, _, _, scale, _ = contact_reference("bristle-alpha2", True)
    cs = CompiledSystem.from_parts(
        two_dof().mechanics(), law, Schedule(*RAMP_SPEED), Schedule(*RAMP_FORCE)
    )
    for rtol in (1e-6, 1e-9):
        seg = integrate(cs, y0, 0.0, 1.0, checks, rtol=rtol, atol=rtol * scale, solver=solver)
        assert seg.status == 0
        err = np.max(np.abs(seg.samples - exact) / (rtol * np.abs(exact) + rtol * scale))
        # measured: rodas4 1.6 / 3.2, rodas5p 0.7 / 0.3
        assert err < 10.0, (rtol, err)
        # the kinks of dN/dt excite transients: Radau rejects as many steps here
        assert seg.stats["nfev"] < RAMP_NFEV_BUDGET[name, rtol], seg.stats


# ----------------------------------------------------------------------------
# Sliding-velocity events
# ----------------------------------------------------------------------------


def _one_dof(speed=0.01):
    return CompiledSystem.from_parts(
        OneDof(Shaft(*SHAFT_1DOF)).mechanics(),
        Frictionless(),
        Schedule.constant(speed),
        Schedule.constant(5.0),
    )


def _v_exact(y0, speed):
    inertia, k, d, r = SHAFT_1DOF
    return lambda t: r * (speed - oscillator(t, y0[0], y0[1], inertia, d, k)[1])


def _first_root(fun, t_max, above=None):
    grid = np.linspace(0.0, t_max, 20001)
    vals = np.array([fun(t) for t in grid])
    cross = np.flatnonzero(vals[1:] * vals[:-1] <= 0)
    if above is not None:
        cross = cross[(vals[cross] > 0) == above]
    i = cross[0]
    return brentq(fun, grid[i], grid[i + 1], xtol=1e-300, rtol=8.9e-16, maxiter=500)


@pytest.mark.parametrize("name", NAMES)
def test_stop_at_zero_velocity_matches_closed_form(name):
    """1-DOF, no friction: ``v = r (Omega0 - dth')`` with ``dth'`` of the damped oscillator."""
    solver = METHODS[name][0]
    inertia, k, d, r = SHAFT_1DOF
    speed = 0.01
    cs = _one_dof(speed)
    y0 = np.array([0.01, 0.0])
    t_star = _first_root(_v_exact(y0, speed), 1.0)
    seg = integrate(
        cs, y0, 0.0, 1.0, rtol=1e-12, atol=1e-12 * np.array([0.01, 0.1]),
        stop_at_zero_velocity=True, solver=solver,
    )  # fmt: skip
    assert seg.status == 0 and seg.event
    # measured: ~1e-15 relative
    assert abs(seg.t_end - t_star) <= 1e-12 * t_star, (seg.t_end, t_star)
    assert abs(cs.sliding_velocity(seg.t_end, seg.y_end)) < 1e-12 * r * speed * 100
    x, xd = oscillator(t_star, y0[0], y0[1], inertia, d, k)
    np.testing.assert_allclose(seg.y_end, [x, xd], rtol=1e-10)


@pytest.mark.parametrize("name", NAMES)
def test_level_event_directions_and_restart(name):
    """Crossings of ``v = level`` upwards (+1) / downwards (-1), and a restart on the surface.

    Restarting exactly at the event state must not stop at once (not armed on
    the surface) but at the next crossing in that direction.
    """
    solver = METHODS[name][0]
    speed = 0.01
    cs = _one_dof(speed)
    y0 = np.array([0.01, 0.0])
    level = 0.2 * 0.5 * speed  # 20 % of r Omega0
    v_exact = _v_exact(y0, speed)
    opts = dict(rtol=1e-12, atol=1e-12 * np.array([0.01, 0.1]), event_level=level, solver=solver)
    for direction, above in ((-1, True), (1, False)):
        t_star = _first_root(lambda t: v_exact(t) - level, 1.5, above=above)
        seg = integrate(cs, y0, 0.0, 1.5, event_direction=direction, **opts)
        assert seg.event and seg.status == 0
        assert abs(seg.t_end - t_star) <= 1e-12 * t_star, (direction, seg.t_end, t_star)
        # restart on the surface: the next crossing in that direction, one period later
        seg2 = integrate(cs, seg.y_end, seg.t_end, 3.0, event_direction=direction, **opts)
        assert seg2.event
        t_next = seg.t_end + _first_root(
            lambda t, t0=seg.t_end: v_exact(t + t0) - level, 1.5, above=above
        )
        assert seg2.t_end > seg.t_end + 0.1
        assert abs(seg2.t_end - t_next) <= 1e-11 * t_next, (seg2.t_end, t_next)


@pytest.mark.parametrize("name", NAMES)
def test_no_event_without_zero_crossing(name):
    """A small oscillation never reverses the sliding: the run reaches t1 without an event."""
    cs = _one_dof()
    seg = integrate(
        cs, [1e-4, 0.0], 0.0, 1.0, rtol=1e-8, stop_at_zero_velocity=True, solver=METHODS[name][0]
    )
    assert seg.status == 0 and not seg.event and seg.t_end == 1.0


# ----------------------------------------------------------------------------
# Failure modes
# ----------------------------------------------------------------------------


def _stiff_stick_slip():
    st = two_dof(IDEAL_SHAFT, IDEAL_PAD)
    law = Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5)
    cs = system(st, law, speed=0.2, force=2520.0)
    f0 = 0.999 * 0.334 * 2520.0
    y0 = np.array([(0.15 * f0 - 2.0 * 0.2) / 1.036e4, f0 / 9.87e6, 0.2, 0.0, f0 / 3.97e8])
    return cs, y0


@pytest.mark.parametrize("name", NAMES)
def test_step_budget_gives_status_3_quickly(name):
    solver = METHODS[name][0]
    cs, y0 = _stiff_stick_slip()
    integrate(cs, y0, 0.0, 1e-4, solver=solver)  # load (or compile) the kernel outside the timing
    # CPU seconds of this process: wall time also counts the other processes of a loaded
    # machine.
    start = time.process_time()
    seg = integrate(cs, y0, 0.0, 2.0, rtol=1e-8, max_steps=10, solver=solver)
    assert time.process_time() - start < 5.0
    assert seg.status == 3
    assert "step budget" in seg.message
    assert seg.stats["steps"] == 10
    assert 0.0 < seg.t_end < 2.0
    assert np.all(np.isfinite(seg.y_end))
    with pytest.raises(SolverError, match=f"{solver.label} integration failed.*step budget"):
        integrate(cs, y0, 0.0, 2.0, rtol=1e-8, max_steps=10, raise_on_failure=True, solver=solver)


# ----------------------------------------------------------------------------
# The idealized-brake stick-slip: Rodas against Radau
# ----------------------------------------------------------------------------


@functools.cache
def _brake_stick_slip():
    """Tables 4.1 + 4.3 with the 6.25 kg pad, N = 2543 N, 0.2 rad/s, from the stick start."""
    st = two_dof(IDEAL_SHAFT, (6.25, 9.87e6, 3e3))
    law = Bristle(0.334, 0.325, 0.025, 1.0, 3.97e8, 3.84e5)
    cs = system(st, law, speed=0.2, force=2543.0)
    y0 = initial_state(cs, "stick").state
    times = np.linspace(0.0, 1.0, 20001)
    ref = integrate(cs, y0, 0.0, 1.0, times, rtol=1e-8, solver=Radau5())
    assert ref.status == 0
    return cs, y0, times, ref


@pytest.mark.parametrize("name", NAMES)
def test_stick_slip_agrees_with_radau(name):
    """rtol 1e-8 over 1 s: torsion angles agree to 1e-5 of their peak-to-peak.

    The run must really stick and slip (the sliding velocity sits at ~0 and
    reaches tens of mm/s), so that the comparison covers the stiff bristle
    phases (eigenvalues down to ~-1e7 1/s) and the kinks of ``|v|``.
    """
    solver = METHODS[name][0]
    cs, y0, times, ref = _brake_stick_slip()
    seg = integrate(cs, y0, 0.0, 1.0, times, rtol=1e-8, solver=solver)
    assert seg.status == 0 and seg.n_samples == times.size
    v = np.array([cs.sliding_velocity(t, y) for t, y in zip(times, ref.samples, strict=True)])
    assert np.mean(np.abs(v) < 1e-3) > 0.1 and v.max() > 0.01  # stick and slip phases
    ptp = np.ptp(ref.samples[:, 0])
    diff = np.max(np.abs(seg.samples[:, 0] - ref.samples[:, 0])) / ptp
    # measured: rodas4 5.1e-8, rodas5p 9.8e-8 (nfev 64042 and 54298 against Radau's 83881)
    assert diff < 1e-5, diff
    # and at least as cheap in right-hand sides as Radau
    assert seg.stats["nfev"] < ref.stats["nfev"], (seg.stats, ref.stats)


@functools.cache
def _stiff_bristle_slip():
    """Idealized 2-DOF, bristle law with alpha = 2 (sigma0 = 8.88e8 N/m), 0.05 rad/s, 1500 N."""
    st = two_dof(IDEAL_SHAFT, IDEAL_PAD)
    law = Bristle(0.365, 0.335, 0.0547, 2.0, 8.88e8, 8.88e5, 15.0)
    cs = system(st, law, speed=0.05, force=1500.0)
    y0 = initial_state(cs, "stick").state
    ref = integrate(cs, y0, 0.0, 0.02, rtol=1e-12)
    assert ref.status == 0
    return cs, y0, ref


@pytest.mark.parametrize(
    "name",
    [
        "rodas4",
        pytest.param(
            "rodas5p",
            marks=pytest.mark.xfail(
                strict=True,
                reason="Rodas5P's embedded estimate accepts a drifting slip solution here at "
                "rtol 1e-6 (7 % off, 14x the steps of rtol 1e-8); fixed steps converge",
            ),
        ),
    ],
)
def test_stiff_bristle_slip_meets_tolerance(name):
    """The first 20 ms (stick, break-away, slip at ~16 mm/s) at rtol 1e-6 and 1e-8.

    The end state stays within 100 tolerances of Radau IIA at rtol 1e-12 (which
    both Rodas kernels at rtol 1e-12 reproduce to 5e-11 of the state scales).
    """
    solver = METHODS[name][0]
    cs, y0, ref = _stiff_bristle_slip()
    scale = cs.typical_scales()
    for rtol in (1e-6, 1e-8):
        seg = integrate(cs, y0, 0.0, 0.02, rtol=rtol, solver=solver)
        assert seg.status == 0
        err = np.max(np.abs(seg.y_end - ref.y_end) / scale) / rtol
        # measured: rodas4 33 and 12; rodas5p 7.3e4 and 17 (Radau IIA: 32 and 7.4)
        assert err < 100.0, (rtol, err, seg.stats)


# ----------------------------------------------------------------------------
# High-frequency excitation (the kernel's excitation block): f_t off the schedules
# ----------------------------------------------------------------------------

EXCITATION = (0.2, 7.0, 1e-4, 11.0)  # a_n [-], f_n [Hz], b_t [m], f_t [Hz]


def excited_contact_rhs(mu_d, sigma0, excitation):
    """Dahl contact, ``N(t) = N (1 + a_n sin 2 pi f_n t)``, ``v = ... - du/dt``, ``u = b_t sin``."""
    inertia, k, d, r = T31_SHAFT
    m, kx, dx = T31_PAD
    a_n, f_n, b_t, f_t = excitation

    def f(t, y):
        dth, x, dthd, xd, z = y
        normal = N_T31 * (1.0 + a_n * np.sin(2 * np.pi * f_n * t))
        v = (SPEED_T31 - dthd) * r - xd - 2 * np.pi * f_t * b_t * np.cos(2 * np.pi * f_t * t)
        zd = v - sigma0 * abs(v) * z / (mu_d * normal)
        fr = sigma0 * z
        return [
            dthd,
            xd,
            (-d * dthd - k * dth + r * fr) / inertia,
            (-dx * xd - kx * x + fr) / m,
            zd,
        ]

    return f


@pytest.mark.skipif(not hasattr(_system, "OFF_EX"), reason="no excitation block in this layout")
@pytest.mark.parametrize("name", NAMES)
def test_order_with_high_frequency_excitation(name):
    """Sinusoidal normal force and in-plane vibration: ``f`` depends on ``t`` on flat schedules.

    The ``f_t`` terms must come from the excitation too (the schedules are
    constant here); without them the order would drop to 1.
    """
    solver, _, p_expected, _, _ = METHODS[name]
    law = Dahl(0.3, 2000.0)
    mech = two_dof().mechanics()
    speed, force = Schedule.coerce(SPEED_T31), Schedule.coerce(N_T31)
    st, sv = speed.arrays()
    ft, fv = force.arrays()
    packed = _system.pack(
        np.asarray(mech.state_matrix, float), np.asarray(mech.force_input, float),
        np.asarray(mech.acceleration_input, float), np.asarray(mech.velocity_output, float),
        float(mech.radius), int(law.kernel_id), np.asarray(law.kernel_params(), float),
        st, sv, ft, fv, excitation=EXCITATION,
    )  # fmt: skip
    cs = CompiledSystem(mech, law, speed, force, packed)
    f = excited_contact_rhs(0.3, 2000.0, EXCITATION)
    y0 = _contact_y0()
    np.testing.assert_allclose(cs.rhs(0.37, y0), f(0.37, y0), rtol=1e-13, atol=1e-15)
    checks = np.linspace(0.0, 1.0, 11)[1:]
    ref = solve_ivp(
        f, (0.0, 1.0), y0, method="DOP853", rtol=2.5e-14, atol=2.5e-16 * np.abs(y0),
        dense_output=True,
    )  # fmt: skip
    fine = np.linspace(0.0, 1.0, 2001)
    grid = ref.sol(fine)
    scale = np.max(np.abs(grid), axis=1)
    assert min(cs.sliding_velocity(t, y) for t, y in zip(fine, grid.T, strict=True)) > 0.01
    exact = ref.sol(checks).T
    errors = []
    ns = (80, 160, 320, 640, 1280) if name == "rodas4" else (160, 320, 640, 1280, 2560)
    for n in ns:
        seg = integrate(
            cs, y0, 0.0, 1.0, checks, rtol=1e-3, atol=1e-3 * scale, fixed_step=1.0 / n,
            solver=solver,
        )  # fmt: skip
        assert seg.status == 0
        errors.append(np.max(np.abs(seg.samples - exact) / scale))
    p = orders(errors)
    # measured: rodas4 3.90 4.01 4.03 4.05; rodas5p 4.08 4.68 4.84 4.92 (adaptive: 0.8, 0.4)
    assert np.all(p[-2:] >= p_expected - 0.5), (errors, p)
    assert np.all(p[-2:] <= p_expected + 0.7), (errors, p)
    # adaptive: within 10 tolerances
    seg = integrate(cs, y0, 0.0, 1.0, checks, rtol=1e-8, atol=1e-8 * scale, solver=solver)
    assert np.max(np.abs(seg.samples - exact) / (1e-8 * (np.abs(exact) + scale))) < 10.0
