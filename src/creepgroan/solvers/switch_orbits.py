"""Phase flows of the switch method at constant inputs, for periodic stick-slip orbits.

At a constant motor speed ``Omega0`` and normal force ``N`` the two smooth phases of a
stick-slip cycle of a linear structure with a set-valued friction law (thesis 3.1.1-3.1.2,
:mod:`creepgroan.solvers.switch`) are

* **slip** with ``v > 0``: ``dx/dt = A x + b_F N mu_k(v)``; with Coulomb friction
  (``mu_k = mu_d``, Eq. 3.4, 3.14) an affine ODE whose flow is the matrix exponential of the
  augmented matrix ``[[A, b_F mu_d N], [0, 0]]`` acting on ``[x, 1]``;
* **stick** with ``v = 0``: ``dx/dt = (A + b_F f_x^T) x`` with the stick force
  ``F_stick = f_x . x``, ``f_x = -(c^T A) / (c . b_F)`` (Eq. 3.5, 3.7, 3.15); the sliding
  velocity ``v = r Omega0 + c . x`` is an invariant of this flow (``c^T (A + b_F f_x^T) =
  0``), so its Jacobian ``expm(M_stick t)`` has ``c`` as a left eigenvector of eigenvalue 1.

:class:`PhaseMatrices` holds these matrices and :func:`propagator` evaluates their
exponentials with the switch method's compiled kernel (scaling and squaring of a
degree-16 Taylor series on the balanced matrix), the same one the time simulation uses,
so continuation adds no compiled code of its own for Coulomb friction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import matrix_balance

from creepgroan.errors import ParameterError
from creepgroan.models import LinearMechanics
from creepgroan.solvers._switch_kernels import _expm_table
from creepgroan.solvers.kernels import ensure_compiled

__all__ = ["PhaseMatrices", "phase_matrices", "propagator", "propagators"]


@dataclass(frozen=True)
class PhaseMatrices:
    """The stick and slip phases of a linear structure at constant inputs.

    Attributes
    ----------
    a : ndarray (n, n)
        State matrix ``A``.
    force_input : ndarray (n,)
        ``b_F``: ``dx/dt = A x + b_F F_R``.
    velocity_output : ndarray (n,)
        ``c``: ``v = r Omega0 + c . x``.
    velocity_offset : float
        ``r Omega0`` [m/s].
    stick_force_row : ndarray (n,)
        ``f_x``: the force that holds ``v = 0`` is ``F_stick = f_x . x`` [N].
    stick_matrix : ndarray (n, n)
        ``A + b_F f_x^T`` (with ``c^T`` of it projected to zero).
    """

    a: np.ndarray
    force_input: np.ndarray
    velocity_output: np.ndarray
    velocity_offset: float
    stick_force_row: np.ndarray
    stick_matrix: np.ndarray

    @property
    def n(self) -> int:
        return self.a.shape[0]

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """Sliding velocity ``v`` [m/s] of state rows ``x`` (..., n)."""
        return self.velocity_offset + np.asarray(x) @ self.velocity_output

    def stick_force(self, x: np.ndarray) -> np.ndarray:
        """Friction force [N] that holds ``v = 0`` (Eq. 3.7, 3.15 generalised)."""
        return np.asarray(x) @ self.stick_force_row

    def slip_rate(self, x: np.ndarray, friction_force: float) -> np.ndarray:
        """``dx/dt`` in slip under the friction force ``F_R`` [N]."""
        return self.a @ x + self.force_input * friction_force

    def stick_rate(self, x: np.ndarray) -> np.ndarray:
        return self.stick_matrix @ x

    def slip_augmented(self, friction_force: float) -> np.ndarray:
        """``[[A, b_F F_R], [0, 0]]``: the slip phase with a constant friction force."""
        n = self.n
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = self.a
        m[:n, n] = self.force_input * friction_force
        return m

    def stick_augmented(self) -> np.ndarray:
        n = self.n
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = self.stick_matrix
        return m


def phase_matrices(mechanics: LinearMechanics, speed: float) -> PhaseMatrices:
    """The phases of ``mechanics`` at the constant motor speed ``speed`` [rad/s]."""
    if not isinstance(mechanics, LinearMechanics):
        raise ParameterError("mechanics", f"expected LinearMechanics, got {type(mechanics)}")
    a = np.asarray(mechanics.state_matrix, dtype=float)
    b_f = np.asarray(mechanics.force_input, dtype=float)
    c = np.asarray(mechanics.velocity_output, dtype=float)
    w = float(c @ b_f)
    if not w < 0.0:
        raise ParameterError("mechanics", f"c . b_F = {w:.6g}: needs c . b_F < 0")
    f_x = -(c @ a) / w
    m_st = a + np.outer(b_f, f_x)
    # rounding leaves c^T m_st ~ eps ||A||; remove it so that v stays exactly invariant
    m_st -= np.outer(b_f, c @ m_st) / w
    return PhaseMatrices(a, b_f, c, float(mechanics.radius) * float(speed), f_x, m_st)


def propagator(matrix: np.ndarray, t: float) -> np.ndarray:
    """``expm(matrix t)`` by the switch method's compiled kernel (balanced, no LAPACK)."""
    return propagators(matrix, t, 1, 1)[0]


def propagators(matrix: np.ndarray, dt: float, first: int, count: int) -> np.ndarray:
    """``expm(matrix dt j)`` for ``j = first .. first + count - 1`` (count, n, n).

    Each by its own scaling and squaring (no propagator is a power of another).
    """
    ensure_compiled(("switch",))
    balanced, (scale, _) = matrix_balance(np.asarray(matrix, float), permute=False, separate=True)
    return _expm_table(
        np.ascontiguousarray(balanced), np.ascontiguousarray(scale, dtype=float), float(dt),
        int(first), int(count),
    )  # fmt: skip
