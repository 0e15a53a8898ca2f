"""Compiled flow of an autonomous brake system over one period, with its exact sensitivities.

The periodic orbits of :mod:`creepgroan.analysis.continuation` are boundary-value
problems in the scaled time ``tau = t / T`` in ``[0, 1]``: ``dy/dtau = T f(y)``.
:func:`flow_kernel` integrates them over a *given* mesh ``0 = tau_0 < ... < tau_M = 1``
with one step of Radau IIA (order 5, three stages, L-stable) per interval, its
collocation system solved by full Newton iterations to round-off. Because the mesh
is fixed in ``tau``, the discrete map ``(y0, T) -> y(1)`` is a smooth function of
its arguments, and the kernel returns its exact derivatives (internal numerical
differentiation): with the converged stages ``Z`` of a step of size ``h = T dtau``,

    (I - h (A x I) J) dZ = h (A x I) J (1 x dy_n) + dtau (A x I) F,

where ``J`` is the block diagonal of the Jacobians at the stages and ``F`` the
stacked stage rates; ``dy_(n+1) = dy_n + dZ_3`` (the method is stiffly accurate).
The columns are the monodromy matrix (``dy_n`` = the identity at ``tau = 0``), the
derivative with respect to the period and the one with respect to a parameter of the
system (its ``F`` term is then ``h (A x I) df/dp``, ``df/dp`` from a second packed
system at ``p + dp``). Per interval it also returns the
embedded third-order error estimate of Hairer & Wanner (the one of
:mod:`scipy.integrate.Radau`), scaled by ``scale``, so the caller can refine the
mesh where it exceeds one.

Status: 0 done; ``k + 1``: the Newton iterations of interval ``k`` did not converge
(the interval is too long); ``-1``: non-finite state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from creepgroan.solvers._stepping import lu_factor
from creepgroan.solvers._system import jacobian, rhs

S6 = 6.0**0.5
#: Radau IIA nodes and coefficients (Hairer & Wanner, Table IV.5.6).
RADAU_C = np.array([(4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0])
RADAU_A = np.array(
    [
        [(88.0 - 7.0 * S6) / 360.0, (296.0 - 169.0 * S6) / 1800.0, (-2.0 + 3.0 * S6) / 225.0],
        [(296.0 + 169.0 * S6) / 1800.0, (88.0 + 7.0 * S6) / 360.0, (-2.0 - 3.0 * S6) / 225.0],
        [(16.0 - S6) / 36.0, (16.0 + S6) / 36.0, 1.0 / 9.0],
    ]
)
#: The embedded error estimate (``scipy.integrate.Radau``).
ERR_E = np.array([-13.0 - 7.0 * S6, -13.0 + 7.0 * S6, -1.0]) / 3.0
ERR_MU = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
NEWTON_MAXITER = 16


@njit(cache=True, error_model="numpy")
def _apply_pivots(piv, b):
    """The row interchanges of an LU factorisation (LAPACK order) applied to ``b`` (n, m)."""
    for k in range(piv.shape[0]):
        p = piv[k]
        if p != k:
            for c in range(b.shape[1]):
                tmp = b[k, c]
                b[k, c] = b[p, c]
                b[p, c] = tmp


@njit(cache=True, error_model="numpy")
def _lu_solve(lu, piv, b):
    """Solve in place for the columns of ``b`` (n, m), one after the other."""
    n = lu.shape[0]
    m = b.shape[1]
    _apply_pivots(piv, b)
    for c in range(m):
        for i in range(1, n):
            acc = b[i, c]
            for j in range(i):
                acc -= lu[i, j] * b[j, c]
            b[i, c] = acc
        for i in range(n - 1, -1, -1):
            acc = b[i, c]
            for j in range(i + 1, n):
                acc -= lu[i, j] * b[j, c]
            b[i, c] = acc / lu[i, i]


@njit(cache=True, error_model="numpy")
def _lu_solve_rows(lu, piv, b):
    """Solve in place for the columns of ``b`` (n, m), all at once.

    Row by row over all columns (contiguous), skipping the zeros of the factors (the
    stage Jacobians of a mechanical system are sparse): for many columns.
    """
    n = lu.shape[0]
    m = b.shape[1]
    _apply_pivots(piv, b)
    for i in range(1, n):
        for j in range(i):
            lij = lu[i, j]
            if lij != 0.0:
                for c in range(m):
                    b[i, c] -= lij * b[j, c]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            uij = lu[i, j]
            if uij != 0.0:
                for c in range(m):
                    b[i, c] -= uij * b[j, c]
        inv = 1.0 / lu[i, i]
        for c in range(m):
            b[i, c] *= inv


@njit(cache=True, error_model="numpy")
def flow_kernel(
    sf, si, y0, period, tau, scale, sensitivities, sf_dp, dp, nodes_out, stages_out, sens_out,
    err_out,
):  # fmt: skip
    """Integrate ``dy/dtau = T f(y)`` over the mesh ``tau`` (see the module docstring).

    Parameters
    ----------
    sf, si : ndarray
        The packed system (constant inputs; the time argument is not used).
    y0 : ndarray (n,)
    period : float
        ``T`` [s].
    tau : ndarray (M + 1,)
        Mesh, increasing from 0 to 1.
    scale : ndarray (n,)
        Magnitude of each state: the Newton iterations stop at ``1e-13`` of it
        (or where they stall at round-off), the error estimate is measured in it.
    sensitivities : bool
        Propagate the derivatives (False: the orbit only).
    sf_dp : ndarray
        The packed data of the system at the parameter plus ``dp`` (same layout ``si``):
        the derivative of ``f`` with respect to the parameter is the difference quotient
        of the two right-hand sides at each stage.
    dp : float
        That parameter step.
    nodes_out : ndarray (M + 1, n)
        States at the mesh points.
    stages_out : ndarray (M, 3, n)
        States at the stages (``tau_k + c_i dtau_k``).
    sens_out : ndarray (n, n + 2)
        ``[dy(1)/dy0 | dy(1)/dT | dy(1)/dp]``.
    err_out : ndarray (M,) or (2 M,)
        Scaled error estimate of each interval; with ``2 M`` entries (and
        ``sensitivities``), entries ``M + k`` get the same estimate for the variational
        equation (the monodromy columns, in the scaled states, relative to the larger of
        one and the column's size).

    Returns
    -------
    int
        Status (0 ok, see the module docstring).
    """
    n = y0.shape[0]
    ns = 3 * n
    ncol = n + 2
    fp = np.zeros((3, n))
    m_int = tau.shape[0] - 1
    y = y0.copy()
    z = np.zeros((3, n))
    fz = np.zeros((3, n))
    jz = np.zeros((3, n, n))
    ytmp = np.empty(n)
    mat = np.empty((ns, ns))
    piv = np.empty(ns, dtype=np.int64)
    res = np.empty((ns, 1))
    sens = np.zeros((n, ncol))
    for i in range(n):
        sens[i, i] = 1.0
    rhs_s = np.empty((ns, ncol))
    js = np.empty((3, n, ncol))
    f0 = np.empty(n)
    j0 = np.empty((n, n))
    emat = np.empty((n, n))
    # with 2 M entries, the second half of err_out gets the variational equation's estimate
    sens_err = err_out.shape[0] == 2 * m_int
    svec = np.empty((n, n))
    epiv = np.empty(n, dtype=np.int64)
    evec = np.empty((n, 1))
    for j in range(n):
        nodes_out[0, j] = y[j]
    have_prev = False
    h_old = 1.0
    # the step size for which ``mat`` holds a factorised iteration matrix (0: none)
    h_lu = 0.0
    y_prev = y.copy()
    zp = np.zeros((3, n))
    for k in range(m_int):
        dtau = tau[k + 1] - tau[k]
        h = period * dtau
        rhs(0.0, y, sf, si, f0)
        if have_prev:
            # predictor: the previous interval's collocation polynomial, extrapolated
            r = h / h_old
            for i in range(3):
                x = 1.0 + RADAU_C[i] * r
                w0 = (
                    (x - RADAU_C[0])
                    * (x - RADAU_C[1])
                    * (x - 1.0)
                    / ((-RADAU_C[0]) * (-RADAU_C[1]) * (-1.0))
                )
                w1 = (
                    x
                    * (x - RADAU_C[1])
                    * (x - 1.0)
                    / (RADAU_C[0] * (RADAU_C[0] - RADAU_C[1]) * (RADAU_C[0] - 1.0))
                )
                w2 = (
                    x
                    * (x - RADAU_C[0])
                    * (x - 1.0)
                    / (RADAU_C[1] * (RADAU_C[1] - RADAU_C[0]) * (RADAU_C[1] - 1.0))
                )
                w3 = (
                    x
                    * (x - RADAU_C[0])
                    * (x - RADAU_C[1])
                    / ((1.0 - RADAU_C[0]) * (1.0 - RADAU_C[1]))
                )
                for j in range(n):
                    z[i, j] = w0 * y_prev[j] + w1 * zp[0, j] + w2 * zp[1, j] + w3 * y[j] - y[j]
        else:
            for i in range(3):
                for j in range(n):
                    z[i, j] = RADAU_C[i] * h * f0[j]
        # simplified Newton: the iteration matrix from the Jacobians at the predicted stages
        converged = False
        for attempt in range(8):
            # with the sensitivities, the previous interval's matrix where it has the same
            # step (equal intervals are most of a graded mesh): its Jacobians are those at
            # the neighbouring converged stages (without, a fresh one converges faster)
            reused = sensitivities and attempt == 0 and h_lu == h
            if not reused:
                for i in range(3):
                    for j in range(n):
                        ytmp[j] = y[j] + z[i, j]
                    jacobian(0.0, ytmp, sf, si, jz[i])
                for i in range(3):
                    for a in range(n):
                        for q in range(3):
                            coef = h * RADAU_A[i, q]
                            for b in range(n):
                                mat[i * n + a, q * n + b] = -coef * jz[q, a, b]
                        mat[i * n + a, i * n + a] += 1.0
                h_lu = 0.0
                if not lu_factor(mat, piv):
                    return k + 1
                h_lu = h
            d_old = np.inf
            for _ in range(NEWTON_MAXITER if attempt == 0 else 5):
                for i in range(3):
                    for j in range(n):
                        ytmp[j] = y[j] + z[i, j]
                    rhs(0.0, ytmp, sf, si, fz[i])
                for i in range(3):
                    for a in range(n):
                        acc = z[i, a]
                        for q in range(3):
                            acc -= h * RADAU_A[i, q] * fz[q, a]
                        res[i * n + a, 0] = -acc
                _lu_solve(mat, piv, res)
                dnorm = 0.0
                for i in range(3):
                    for a in range(n):
                        d = res[i * n + a, 0]
                        z[i, a] += d
                        dnorm = max(dnorm, abs(d / scale[a]))
                if not math.isfinite(dnorm):
                    return -1
                # converged, or stalled at round-off (with a fresh matrix: a reused one
                # that stalls is refreshed, so the stages are converged as far)
                if dnorm < 1e-13 or (dnorm < 1e-11 and dnorm > 0.5 * d_old):
                    converged = dnorm < 1e-13 or not reused
                    break
                if dnorm > 2.0 * d_old:
                    break
                d_old = dnorm
            if converged:
                break
        if not converged:
            return k + 1
        if sensitivities:
            # Jacobians at the converged stages (the last iterate moved them by < 1e-13)
            for i in range(3):
                for j in range(n):
                    ytmp[j] = y[j] + z[i, j]
                rhs(0.0, ytmp, sf, si, fz[i])
                jacobian(0.0, ytmp, sf, si, jz[i])
                rhs(0.0, ytmp, sf_dp, si, fp[i])
                for a in range(n):
                    fp[i, a] = (fp[i, a] - fz[i, a]) / dp
            # (the rows of stage i couple to the Jacobians of all three stages: all first)
            for i in range(3):
                for a in range(n):
                    for q in range(3):
                        coef = h * RADAU_A[i, q]
                        for b in range(n):
                            mat[i * n + a, q * n + b] = -coef * jz[q, a, b]
                    mat[i * n + a, i * n + a] += 1.0
            # J_q S once per stage, then combined with the coefficients
            for q in range(3):
                for a in range(n):
                    for c in range(ncol):
                        js[q, a, c] = 0.0
                    for b in range(n):
                        jab = jz[q, a, b]
                        if jab != 0.0:
                            for c in range(ncol):
                                js[q, a, c] += jab * sens[b, c]
            for i in range(3):
                for a in range(n):
                    for c in range(ncol):
                        rhs_s[i * n + a, c] = h * (
                            RADAU_A[i, 0] * js[0, a, c] + RADAU_A[i, 1] * js[1, a, c]
                            + RADAU_A[i, 2] * js[2, a, c]
                        )  # fmt: skip
                    tcol = 0.0
                    pcol = 0.0
                    for q in range(3):
                        tcol += dtau * RADAU_A[i, q] * fz[q, a]
                        pcol += h * RADAU_A[i, q] * fp[q, a]
                    rhs_s[i * n + a, n] += tcol
                    rhs_s[i * n + a, n + 1] += pcol
            h_lu = 0.0
            if not lu_factor(mat, piv):
                return k + 1
            h_lu = h
            _lu_solve_rows(mat, piv, rhs_s)
        # embedded error estimate, filtered through (mu/h I - J(y_n))^-1
        jacobian(0.0, y, sf, si, j0)
        if sensitivities and sens_err:
            # the same estimate for the variational equation dS/dt = J S (monodromy columns)
            for c in range(n):
                for a in range(n):
                    acc = 0.0
                    for b in range(n):
                        acc += j0[a, b] * sens[b, c]
                    svec[a, c] = acc + (
                        rhs_s[a, c] * ERR_E[0] + rhs_s[n + a, c] * ERR_E[1]
                        + rhs_s[2 * n + a, c] * ERR_E[2]
                    ) / h  # fmt: skip
        if sensitivities:
            for a in range(n):
                for c in range(ncol):
                    sens[a, c] += rhs_s[2 * n + a, c]
        for a in range(n):
            for b in range(n):
                emat[a, b] = -j0[a, b]
            emat[a, a] += ERR_MU / h
            evec[a, 0] = f0[a] + (z[0, a] * ERR_E[0] + z[1, a] * ERR_E[1] + z[2, a] * ERR_E[2]) / h
        enorm = 0.0
        snorm = 0.0
        if lu_factor(emat, epiv):
            _lu_solve(emat, epiv, evec)
            for a in range(n):
                q2 = evec[a, 0] / scale[a]
                enorm += q2 * q2
            enorm = math.sqrt(enorm / n)
            if sensitivities and sens_err:
                _lu_solve_rows(emat, epiv, svec)
                for c in range(n):
                    col = 0.0
                    size = 0.0
                    for a in range(n):
                        q2 = svec[a, c] * scale[c] / scale[a]
                        col += q2 * q2
                        q3 = sens[a, c] * scale[c] / scale[a]
                        size += q3 * q3
                    snorm = max(snorm, math.sqrt(col / n) / max(1.0, math.sqrt(size / n)))
        else:
            enorm = np.inf
            snorm = np.inf
        err_out[k] = enorm
        if sens_err:
            err_out[m_int + k] = snorm
        for i in range(3):
            for a in range(n):
                stages_out[k, i, a] = y[a] + z[i, a]
                zp[i, a] = y[a] + z[i, a]
        for a in range(n):
            y_prev[a] = y[a]
        h_old = h
        have_prev = True
        for a in range(n):
            y[a] += z[2, a]
            nodes_out[k + 1, a] = y[a]
            if not math.isfinite(y[a]):
                return -1
    for a in range(n):
        for c in range(ncol):
            sens_out[a, c] = sens[a, c]
    return 0
