"""Compiled kernels of the switch method (:mod:`creepgroan.solvers.switch`).

The matrix exponentials of the phase matrices (scaling and squaring of a degree-16
Taylor series on the balanced matrix, and its matrix-free form for ``expm(M ds) z``),
the bracketing scan of the event functions over exact propagator steps and the
sampling of a phase on a uniform grid. They replace scipy's ``expm`` in the hot loops
because that one calls threaded LAPACK: on a loaded machine a single 12x12 call was
measured to take up to 8 ms instead of 20 us. All loops are written out (no slice
assignment or array expression), which keeps Numba from compiling its broadcasting
and shape-error machinery into each kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _expmv(mb: np.ndarray, dt: float, zb: np.ndarray) -> np.ndarray:
    """``expm(mb dt) @ zb`` by substeps of a degree-16 Taylor series (no BLAS/LAPACK).

    ``mb`` is the balanced phase matrix; the substeps keep ``||mb h||_1 <= 1/2``, where
    the truncation error ``0.5**17 / 17!`` is ~1e-20. This evaluates the closed form
    inside one bracketing step (root finding, event states) in a few microseconds,
    immune to BLAS threading on a loaded machine.
    """
    n = zb.shape[0]
    nrm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(mb[i, j])
        nrm = max(nrm, col)
    nrm *= abs(dt)
    ns = max(1, math.ceil(nrm / 0.5))
    h = dt / ns
    cur = zb.copy()
    term = np.empty(n)
    nxt = np.empty(n)
    for _ in range(ns):
        for i in range(n):
            term[i] = cur[i]
        for k in range(1, 17):
            f = h / k
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += mb[i, j] * term[j]
                nxt[i] = acc * f
            for i in range(n):
                term[i] = nxt[i]
                cur[i] += nxt[i]
    return cur


@njit(cache=True)
def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n, m, p = a.shape[0], a.shape[1], b.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            aik = a[i, k]
            if aik != 0.0:
                for j in range(p):
                    out[i, j] += aik * b[k, j]
    return out


@njit(cache=True)
def _expm_table(mb: np.ndarray, scale: np.ndarray, dt: float, first: int, count: int):
    """``expm(M dt j)``, ``j = first .. first+count-1``, each by its own scaling and squaring.

    ``M = diag(scale) mb diag(1/scale)`` with ``mb`` balanced; degree-16 Taylor series
    after scaling to ``||mb dt j / 2^s||_1 <= 1/2`` (truncation ~1e-20), then ``s``
    squarings. No propagator is a power of another, so nothing drifts along a table.
    """
    n = mb.shape[0]
    out = np.empty((count, n, n))
    nrm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(mb[i, j])
        nrm = max(nrm, col)
    for c in range(count):
        tau = dt * (first + c)
        sq = 0
        x = nrm * abs(tau)
        while x > 0.5:
            x *= 0.5
            sq += 1
        a = mb * (tau / 2.0**sq)
        e = np.eye(n)
        for k in range(16, 0, -1):
            e = _matmul(a, e) / k
            for i in range(n):
                e[i, i] += 1.0
        for _ in range(sq):
            e = _matmul(e, e)
        for i in range(n):
            for j in range(n):
                out[c, i, j] = scale[i] * e[i, j] / scale[j]
    return out


@njit(cache=True)
def _step_flags(e_a, d_a, e_b, d_b, width, stick, first, flags) -> bool:
    """Classify one bracketing step per event function; True if any needs a look.

    ``flags[r]``: 1 the function crosses zero (``> 0`` in stick, ``>= 0`` in slip),
    2 it stays below zero at both ends but rises at the start and falls at the end
    and its cubic Hermite interpolant (end values and rates, 17 points) comes
    within 5 % of the local scale of zero: it may touch zero inside the step. Over a
    step of 1/16 of the shortest period the interpolation error is ~1e-4 of that
    scale, so no touch is dismissed. ``first``: the phase starts on the surface.
    """
    found = False
    for r in range(e_a.shape[0]):
        ep = -1.0 if first else e_a[r]
        dp = 0.0 if first else d_a[r]
        eb = e_b[r]
        db = d_b[r]
        f = 0
        if (eb > 0.0 and ep <= 0.0) if stick else (eb >= 0.0 and ep < 0.0):
            f = 1
        elif eb < 0.0 and ep < 0.0 and dp > 0.0 and db < 0.0:
            size = abs(ep) + abs(eb) + width * (abs(dp) + abs(db))
            pmax = -np.inf
            for q in range(17):
                th = q / 16.0
                th2 = th * th
                th3 = th2 * th
                p = (
                    (2.0 * th3 - 3.0 * th2 + 1.0) * ep
                    + (th3 - 2.0 * th2 + th) * width * dp
                    + (3.0 * th2 - 2.0 * th3) * eb
                    + (th3 - th2) * width * db
                )
                pmax = max(pmax, p)
            if pmax > -0.05 * size:
                f = 2
        flags[r] = f
        if f != 0:
            found = True
    return found


@njit(cache=True)
def _matvec(a: np.ndarray, x: np.ndarray, out: np.ndarray, rows: int) -> None:
    """``out[:rows] = a[:rows] @ x`` as a plain loop (small matrices; no BLAS)."""
    for i in range(rows):
        acc = 0.0
        for m in range(x.shape[0]):
            acc += a[i, m] * x[m]
        out[i] = acc


@njit(cache=True)
def _rows(g: np.ndarray, z: np.ndarray, out: np.ndarray) -> None:
    """``out = g @ z``: every row of ``g`` (switching functions, force rows) at ``z``."""
    _matvec(g, z, out, g.shape[0])


@njit(cache=True)
def _scan(powers, z0, g, dg, a0, h, n_max, anchor, stick, first):
    """Exact propagator steps of size ``h`` from ``(a0, z0)`` until a step needs a look.

    ``powers[j] = expm(M h (j+1))``; within a block of ``len(powers)`` steps every
    state comes from the block's first state by one product. Returns ``(steps,
    found, z_start, z_end, flags)`` of the last step taken.
    """
    blk = powers.shape[0]
    na = z0.shape[0]
    n = na - 2
    k = g.shape[0]
    zc = z0.copy()
    za = z0.copy()
    zb = np.empty(na)
    e_a = np.empty(k)
    d_a = np.empty(k)
    e_b = np.empty(k)
    d_b = np.empty(k)
    flags = np.zeros(k, dtype=np.int64)
    _rows(g, za, e_a)
    _rows(dg, za, d_a)
    j = 0
    steps = 0
    while steps < n_max:
        _matvec(powers[j], zc, zb, na)
        zb[n] = 1.0
        zb[n + 1] = a0 + h * (steps + 1) - anchor
        _rows(g, zb, e_b)
        _rows(dg, zb, d_b)
        found = _step_flags(e_a, d_a, e_b, d_b, h, stick, first and steps == 0, flags)
        steps += 1
        if found:
            return steps, True, za, zb, flags
        for i in range(na):
            za[i] = zb[i]
        for r in range(k):
            e_a[r] = e_b[r]
            d_a[r] = d_b[r]
        j += 1
        if j == blk:
            for i in range(na):
                zc[i] = zb[i]
            j = 0
    return steps, False, za, zb, flags


@njit(cache=True)
def _sample_chain(powers, jump, z_first, s_rel, force_row, states, force):
    """Samples ``z_k = expm(M dt k) z_first`` of a uniform grid (``s_rel``: ``t_k - anchor``).

    ``powers[j] = expm(M dt j)`` for ``j < len(powers)``, ``jump = expm(M dt len(powers))``.
    """
    blk = powers.shape[0]
    na = z_first.shape[0]
    n = na - 2
    zc = z_first.copy()
    z = np.empty(na)
    j = 0
    for k in range(s_rel.shape[0]):
        if j == blk:
            _matvec(jump, zc, z, na)
            for i in range(na):
                zc[i] = z[i]
            zc[n] = 1.0
            zc[n + 1] = s_rel[k]
            j = 0
        _matvec(powers[j], zc, z, n)
        z[n] = 1.0
        z[n + 1] = s_rel[k]
        acc = 0.0
        for i in range(na):
            acc += force_row[i] * z[i]
        force[k] = acc
        for i in range(n):
            states[k, i] = z[i]
        j += 1
