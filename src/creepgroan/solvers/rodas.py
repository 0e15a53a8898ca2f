"""Compiled Rosenbrock methods of the Rodas class: Rodas4 and Rodas5P.

Linearly implicit (Rosenbrock-Wanner) one-step methods in the transformed form
of Hairer & Wanner (Solving ODEs II, IV.7, Eq. 7.25 and their code ``rodas.f``):
every stage solves one linear system with the same matrix

    (I / (gamma h) - J) u_i = f(t + c_i h, y + sum_j a_ij u_j)
                              + sum_j (C_ij / h) u_j + d_i h f_t(t, y),

and ``y1 = y + sum_i m_i u_i``. Both methods are stiffly accurate (the last
stage's argument plus ``u_s`` is the solution, ``R(inf) = 0``: L-stable) and
carry an embedded solution, the last stage's argument, so that the error
estimate is simply ``u_s``. One real LU factorisation per step attempt, no
Newton iteration; the exact (analytic) Jacobian of
:mod:`creepgroan.solvers._system` at the start of every step, as the order of
a Rosenbrock method requires.

* ``RODAS4`` (Hairer & Wanner, order 4, embedded 3, 6 stages, continuous
  extension of order 3).
* ``RODAS5P`` (Steinebach 2023, "Construction of Rosenbrock-Wanner method
  Rodas5P and numerical benchmarks within the Julia Differential Equations
  package", BIT 63:27; order 5, embedded 4, 8 stages, continuous extension of
  order 4).

Tableau source: the coefficients are those of SciML/OrdinaryDiffEq.jl,
``lib/OrdinaryDiffEqRosenbrock/src/rosenbrock_tableaus.jl`` (functions
``Rodas4Tableau`` and ``Rodas5PTableau``; the matrix form ``A, C, c, d, H`` of
commit 1d7f56b and the scalar form ``a21 .. h48`` of the older
``src/tableaus/rosenbrock_tableaus.jl`` agree digit for digit). The Rodas4 set
is also Hairer's ``rodas.f`` (METH = 1; the same digits appear in Numerical
Recipes' ``StepperRoss``), whose ``d4 = -0.03620000000000023`` is kept here
where the matrix form rounds it. ``tests/test_rodas.py`` verifies them: the
consistency ``c_i = sum_j alpha_ij``, ``d_i = sum_j gamma_ij`` of the
untransformed method, every order condition (rooted trees) of the method,
of the embedded method and of the dense output, ``R(inf) = 0``, and the
observed orders on linear and nonlinear problems.

Non-autonomous terms (``f_t``). The inputs are piecewise-linear schedules
(motor speed, normal force). Inside one piece ``f`` depends on ``t`` only
through ``Omega0(t)`` (in ``v``) and ``N(t)``, both linear, while
``dOmega0/dt`` is constant; across a knot ``f_t`` jumps. ``f_t`` is therefore
taken by a forward difference inside the current piece, ``(f(t + delta, y) -
f(t, y)) / delta`` with ``delta = sqrt(eps max(1e-5, |t|))`` (the choice of
``rodas.f``) capped at half the distance to the next knot, so that it never
straddles a kink (a central difference would, at a step starting on a knot).
Where both schedules are flat at ``t`` and there is no high-frequency
excitation (the usual case) ``f_t`` is exactly zero and costs nothing. Not
analytic: that would need ``dF/dN`` of every friction law, which
:mod:`creepgroan.solvers._system` does not provide, and the difference's
``O(delta)`` error enters a step only as ``h^2 d_i`` times it.

Kinks at ``v = 0``. The friction laws with a kink or jump at zero sliding
velocity (``|v|``, ``sgn v``: kernel laws 1-3) change their Jacobian there, by
up to ``sigma1 / m ~ 1e6 1/s`` for the bristle law; a Rosenbrock step that
straddles the kink uses the Jacobian of the wrong side and is rejected, often
several times. With error control, a step moving towards ``v = 0`` is
therefore cut to end ``KINK_OVERSHOOT`` (1 %) past the crossing predicted from
``v`` and ``dv/dt`` at its start, so the next step starts on the far side
with that side's Jacobian (the approach converges like Newton's iteration on
``v(t) = 0``). This halves the rejections on the idealized-brake stick-slip.

The rest is as in :mod:`creepgroan.solvers.radau`, with the same kernel
signature, ``stats`` layout and status codes: steps end on schedule knots (the
stages with ``c_i = 1`` of a step ending on a knot see the slope of the piece
they belong to; ``f``, ``J`` and ``f_t`` at a step's start are evaluated one ulp
right of it, since the schedules give their first knot the left-hand slope),
samples on a fixed grid from the dense output, events where the sliding
velocity crosses a level (located on the dense output by Illinois regula
falsi, not armed when starting on the surface), a fixed-step mode for order
tests (a knot within ``1e-9 h`` of the grid ends a step there and the next
step is again ``fixed_step``). Step size control: Hairer's ``rodas.f``
(``fac`` in [0.2, 6], safety 0.9, Gustafsson's predictive controller), with
the exponent ``1 / (q + 1)`` of the embedded order ``q``. ``stats[3]``
(``njev``) is one per accepted step, ``stats[4]`` (``nlu``) one per attempt.

Known limitation (measured, ``tests/test_rodas.py``): on the stiffest bristle
setting (``sigma0 = 8.88e8`` N/m, Stribeck exponent 2, 2-DOF, 0.05 rad/s,
1500 N) Rodas5P at rtol 1e-6 .. 1e-7 accepts a slip solution that drifts away
(7 % of the state scales after 20 ms, with 14x the steps it needs at 1e-8);
its fixed steps converge, so it is the embedded estimate that fails there.
Rodas4 and Radau IIA stay within ~30 tolerances on the same run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from creepgroan.friction import KERNEL_BRISTLE, KERNEL_DAHL, KERNEL_KINETIC
from creepgroan.solvers import _system
from creepgroan.solvers._stepping import (
    DENSE_ROSENBROCK,
    after_step,
    event_start,
    lu_factor,
    lu_solve,
    pack_stats,
    start_integration,
)
from creepgroan.solvers._system import (
    LAW,
    N_FT,
    N_ST,
    NM,
    OFF_C,
    OFF_FT,
    OFF_FV,
    OFF_ST,
    OFF_SV,
    jacobian,
    rhs,
    rhs_inline,
    schedule_value,
)
from creepgroan.solvers._system import _velocity as velocity_inputs
from creepgroan.solvers.radau import STATUS_MESSAGES

__all__ = [
    "RODAS4",
    "RODAS5P",
    "STATUS_MESSAGES",
    "rodas4_kernel",
    "rodas5p_kernel",
    "rodas_kernel",
]

EPS = np.finfo(float).eps
MIN_FACTOR = 0.2
MAX_FACTOR = 6.0
SAFETY = 0.9
KINK_OVERSHOOT = 1.01  # a step towards v = 0 ends this far past the predicted crossing
#: Index in ``si`` of the excitation block where the layout has one (-1: none).
_OFF_EX = getattr(_system, "OFF_EX", -1)

# ---------------------------------------------------------------------------
# Tableaus (transformed form): A (stage arguments, incl. the stiffly accurate
# rows), C (strictly lower), c, d (= gamma_i), H (3 rows of the dense output).
# ---------------------------------------------------------------------------

_R4_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.544, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0, 0.0],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0, 0.0],
        [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0.0, 0.0],
        [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0, 0.0],
    ]
)
_R4_C = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-5.6688, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0, 0.0],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0, 0.0],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0, 0.0],
        [
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
            0.0,
        ],
    ]
)
_R4_c = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
_R4_d = np.array([0.25, -0.1043, 0.1035, -0.03620000000000023, 0.0, 0.0])
_R4_H = np.array(
    [
        [
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        [
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
)

_R5P_A = np.zeros((8, 8))
_R5P_A[1, :1] = [3.0]
_R5P_A[2, :2] = [2.849394379747939, 0.45842242204463923]
_R5P_A[3, :3] = [-6.954028509809101, 2.489845061869568, -10.358996098473584]
_R5P_A[4, :4] = [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641]
_R5P_A[5, :5] = [
    -7.502846399306121,
    2.561846144803919,
    -11.627539656261098,
    -0.18268767659942256,
    0.030198172008377946,
]
_R5P_A[6, :6] = [*_R5P_A[5, :5], 1.0]
_R5P_A[7, :7] = [*_R5P_A[5, :5], 1.0, 1.0]
_R5P_C = np.zeros((8, 8))
_R5P_C[1, :1] = [-14.155112264123755]
_R5P_C[2, :2] = [-17.97296035885952, -2.859693295451294]
_R5P_C[3, :3] = [147.12150275711716, -1.41221402718213, 71.68940251302358]
_R5P_C[4, :4] = [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306]
_R5P_C[5, :5] = [
    24.854864614690072,
    -3.0009227002832186,
    47.4931110020768,
    5.5814197821558125,
    -0.6610691825249471,
]
_R5P_C[6, :6] = [
    30.91273214028599,
    -3.1208243349937974,
    77.79954646070892,
    34.28646028294783,
    -19.097331116725623,
    -28.087943162872662,
]
_R5P_C[7, :7] = [
    37.80277123390563,
    -3.2571969029072276,
    112.26918849496327,
    66.9347231244047,
    -40.06618937091002,
    -54.66780262877968,
    -9.48861652309627,
]
_R5P_c = np.array(
    [
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ]
)
_R5P_d = np.array(
    [
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ]
)
_R5P_H = np.array(
    [
        [
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        [
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        [
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ]
)

#: ``(gamma, A, C, c, d, H, order, embedded order, dense-output order)`` of each method.
RODAS4 = (0.25, _R4_A, _R4_C, _R4_c, _R4_d, _R4_H, 4, 3, 3)
RODAS5P = (0.21193756319429014, _R5P_A, _R5P_C, _R5P_c, _R5P_d, _R5P_H, 5, 4, 4)


@njit(cache=True, error_model="numpy")
def _depends_on_time(t, sf, si):
    """Whether ``f`` depends on ``t`` explicitly on the schedule piece at ``t``.

    Through the schedules where one has a slope there; through the excitation
    block (sinusoidal ``N(t)``, in-plane ``u(t)``) wherever the layout has one
    with a nonzero amplitude.
    """
    _, ds = schedule_value(t, sf, si[OFF_ST], si[OFF_SV], si[N_ST])
    _, dn = schedule_value(t, sf, si[OFF_FT], si[OFF_FV], si[N_FT])
    if ds != 0.0 or dn != 0.0:
        return True
    if _OFF_EX >= 0:
        oe = si[_OFF_EX]
        return sf[oe] != 0.0 or sf[oe + 2] != 0.0
    return False


@njit(cache=True, error_model="numpy")
def _difference_step(t, t_bound):
    """The forward difference's increment in ``t``: ``rodas.f``'s, inside ``[t, t_bound)``."""
    delt = min(math.sqrt(EPS * max(1e-5, abs(t))), 0.5 * (t_bound - t))
    return (t + delt) - t


@njit(cache=True, error_model="numpy")
def _time_to_kink(t, y, f, sf, si, delt):
    """Time until the sliding velocity reaches zero at its present rate (inf: moving away).

    ``dv/dt = c . dx/dt + dv/dt|_x``, the explicit part by the same forward
    difference as ``f_t`` (``delt`` > 0) or zero.
    """
    v, _, _ = velocity_inputs(t, y, sf, si)
    vdot = 0.0
    oc = si[OFF_C]
    for i in range(si[NM]):
        vdot += sf[oc + i] * f[i]
    if delt > 0.0:
        v2, _, _ = velocity_inputs(t + delt, y, sf, si)
        vdot += (v2 - v) / delt
    if v * vdot < 0.0:
        return -v / vdot
    return math.inf


@njit(cache=True, error_model="numpy")
def rodas_kernel(
    gamma, a, cc, c, d, hd, err_exp,
    sf, si, y0, t0, t1, breaks, sample_t, k_sample, rtol, atol, first_step, max_steps,
    fixed_step, event_direction, event_level, samples_out, y_out, err_out, stats,
):  # fmt: skip
    """The Rosenbrock integrator for the tableau ``(gamma, a, cc, c, d, hd)``.

    ``err_exp`` is ``1 / (q + 1)`` for the embedded order ``q``. The other
    arguments and the result are those of :func:`creepgroan.solvers.radau.integrate_kernel`.
    The method is data: every tableau runs through this one compiled kernel (one compile
    for Rodas4 and Rodas5P alike), see :func:`rodas4_kernel` and :func:`rodas5p_kernel`.
    """
    n = y0.shape[0]
    s = c.shape[0]
    y = y0.copy()
    f = np.empty(n)
    # Everything at a step's start is evaluated a hair right of it, in the piece the
    # step belongs to (the schedules take their left-hand slope at their first knot).
    # The calls outside the stage loop are not inlined: each inlined copy of the
    # right-hand side costs compile time, and these run at most once a step.
    rhs(np.nextafter(t0, np.inf), y, sf, si, f)
    nfev = 1
    jac = np.empty((n, n))
    njev = 0
    nlu = 0
    nrej = 0
    lu = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    k = np.zeros((s, n))
    fs = np.empty(n)
    ft = np.zeros(n)
    rb = np.empty(n)
    ytmp = np.empty(n)
    y_new = np.empty(n)
    err = np.zeros(n)
    q = np.zeros((3, n))
    y_old = y.copy()
    y_end = y.copy()
    t_old = t0

    t = t0
    k_sample, ib, t_bound, h_abs, nfev_start = start_integration(
        sf, si, t0, t1, y, f, breaks, sample_t, k_sample, samples_out, fixed_step, first_step,
        rtol, atol,
    )  # fmt: skip
    nfev += nfev_start
    h_acc = -1.0
    err_acc = 1.0
    status = 0
    steps = 0
    event = 0.0
    v_old = event_start(t, y, sf, si, event_level)
    err_norm = 0.0
    law = si[LAW]
    guard = fixed_step <= 0.0 and (
        law == KERNEL_KINETIC or law == KERNEL_DAHL or law == KERNEL_BRISTLE
    )

    f_valid = True
    while t < t1:
        # f, the Jacobian and f_t at the step's start, kept through its rejections.
        t_right = np.nextafter(t, np.inf)
        if not f_valid:
            rhs(t_right, y, sf, si, f)  # also the first stage
            nfev += 1
        f_valid = False
        jacobian(t_right, y, sf, si, jac)
        njev += 1
        delt = 0.0
        if _depends_on_time(t_right, sf, si):
            delt = _difference_step(t_right, t_bound)
        if delt > 0.0:
            rhs(t_right + delt, y, sf, si, fs)
            nfev += 1
            for j in range(n):
                ft[j] = (fs[j] - f[j]) / delt
        else:
            for j in range(n):
                ft[j] = 0.0
        tau_kink = math.inf
        if guard:
            tau_kink = _time_to_kink(t_right, y, f, sf, si, delt)
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
            h_acc = -1.0
        rejected = False
        accepted = False
        h = h_abs
        t_new = t
        while not accepted:
            if h_abs < min_step:
                status = 1
                break
            h = h_abs
            if h > KINK_OVERSHOOT * tau_kink:
                h = max(KINK_OVERSHOOT * tau_kink, min_step)
            t_new = t + h
            if fixed_step > 0.0:
                # The fixed grid: a knot within round-off of the grid ends the step there,
                # and the next step is again ``fixed_step`` (not the shortened one).
                if t_new > t_bound - 1e-9 * h:
                    t_new = t_bound
                h = t_new - t
            else:
                if t_new >= t_bound:
                    t_new = t_bound
                h = t_new - t
                h_abs = h
            # A step ending on a knot (a break or t1) takes its c = 1 stages from the left.
            t_last = np.nextafter(t_new, -np.inf) if t_new == t_bound else t_new
            inv_h = 1.0 / h
            diag = inv_h / gamma
            for i in range(n):
                for j in range(n):
                    lu[i, j] = -jac[i, j]
                lu[i, i] += diag
            if not lu_factor(lu, piv):
                status = 4
                break
            nlu += 1
            for st in range(s):
                if st == 0:
                    for j in range(n):
                        fs[j] = f[j]
                else:
                    for j in range(n):
                        acc = y[j]
                        for m in range(st):
                            acc += a[st, m] * k[m, j]
                        ytmp[j] = acc
                    ts = t_last if c[st] == 1.0 else t + c[st] * h
                    rhs_inline(ts, ytmp, sf, si, fs)
                    nfev += 1
                hdi = h * d[st]
                for j in range(n):
                    acc = fs[j] + hdi * ft[j]
                    for m in range(st):
                        acc += cc[st, m] * inv_h * k[m, j]
                    rb[j] = acc
                lu_solve(lu, piv, rb)
                for j in range(n):
                    k[st, j] = rb[j]
            finite = True
            acc = 0.0
            for j in range(n):
                y_new[j] = ytmp[j] + k[s - 1, j]
                err[j] = k[s - 1, j]
                if not math.isfinite(y_new[j]):
                    finite = False
                sc = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
                qj = err[j] / sc
                acc += qj * qj
            err_norm = math.sqrt(acc / n) if finite else math.inf
            if fixed_step > 0.0 or err_norm <= 1.0:
                accepted = True
            else:
                if math.isfinite(err_norm):
                    fac = max(MIN_FACTOR, SAFETY * err_norm**-err_exp)
                else:
                    fac = MIN_FACTOR
                h_abs *= fac
                rejected = True
                nrej += 1
        if status != 0:
            break
        if not math.isfinite(err_norm):
            status = 2
            break

        if fixed_step <= 0.0:
            if err_norm == 0.0:
                fac = MAX_FACTOR
            else:
                fac = SAFETY * err_norm**-err_exp
                if h_acc > 0.0:
                    # Gustafsson's predictive controller (rodas.f, PRED = true).
                    fac_gus = SAFETY * (h / h_acc) * (err_acc / (err_norm * err_norm)) ** err_exp
                    fac = min(fac, fac_gus)
            fac = min(MAX_FACTOR, max(MIN_FACTOR, fac))
            if rejected:
                fac = min(fac, 1.0)
            h_acc = h
            err_acc = max(1e-2, err_norm)
            h_abs = h * fac
        for j in range(n):
            err_out[j] = err[j]
            y_old[j] = y[j]
            y_end[j] = y_new[j]
            y[j] = y_new[j]
            for m in range(3):
                acc = 0.0
                for st in range(s):
                    acc += hd[m, st] * k[st, j]
                q[m, j] = acc
        steps += 1
        t_old = t
        t, v_old, event, k_sample, ib, t_bound, status = after_step(
            DENSE_ROSENBROCK, t_old, t_new, y_old, y_end, y, q, sf, si, event_direction,
            event_level, v_old, ytmp, sample_t, k_sample, samples_out, breaks, ib, t_bound, t1,
            steps, max_steps,
        )  # fmt: skip
        if event > 0.0 or status != 0:
            break

    pack_stats(stats, y, y_out, steps, nrej, nfev, njev, nlu, t, h_abs, event)
    return status, k_sample


def _kernel_args(method):
    """The leading arguments of :func:`rodas_kernel` for ``(gamma, A, C, c, d, H, ...)``."""
    gamma, a, cc, c, d, hd, _, q, _ = method
    return (gamma, a, cc, c, d, hd, 1.0 / (q + 1))


_R4_ARGS = _kernel_args(RODAS4)
_R5P_ARGS = _kernel_args(RODAS5P)


def rodas4_kernel(
    sf, si, y0, t0, t1, breaks, sample_t, k_sample, rtol, atol, first_step, max_steps,
    fixed_step, event_direction, event_level, samples_out, y_out, err_out, stats,
):  # fmt: skip
    """Rodas4: :func:`creepgroan.solvers.radau.integrate_kernel`'s signature and semantics."""
    return rodas_kernel(
        *_R4_ARGS, sf, si, y0, t0, t1, breaks, sample_t, k_sample, rtol, atol, first_step,
        max_steps, fixed_step, event_direction, event_level, samples_out, y_out, err_out, stats,
    )  # fmt: skip


def rodas5p_kernel(
    sf, si, y0, t0, t1, breaks, sample_t, k_sample, rtol, atol, first_step, max_steps,
    fixed_step, event_direction, event_level, samples_out, y_out, err_out, stats,
):  # fmt: skip
    """Rodas5P: :func:`creepgroan.solvers.radau.integrate_kernel`'s signature and semantics."""
    return rodas_kernel(
        *_R5P_ARGS, sf, si, y0, t0, t1, breaks, sample_t, k_sample, rtol, atol, first_step,
        max_steps, fixed_step, event_direction, event_level, samples_out, y_out, err_out, stats,
    )  # fmt: skip
