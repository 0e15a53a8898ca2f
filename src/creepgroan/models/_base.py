"""Linear mechanics of the brake structures in first-order form.

Every structure (1-DOF, 2-DOF, chain, modal) is linear; friction couples in
through one force ``F_R``. With positions ``q = [dtheta, pad coordinates]``
and the state ``x = [q, dq/dt]``::

    M q'' + D q' + K q = B_F F_R + B_a dOmega0/dt
    v = r Omega0(t) + c . x          (relative sliding velocity of pad on disk)

which is ``dx/dt = A x + b_F F_R + b_a dOmega0/dt``. The shaft row is
``I dtheta'' + d dtheta' + k dtheta = r F_R + I dOmega0/dt`` (thesis Eq. 3.2;
the last term appears only while the motor speed changes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from creepgroan._validate import nonnegative, positive


@dataclass(frozen=True)
class Shaft:
    """Disk on its drive shaft (the rotating part).

    Parameters
    ----------
    inertia : float
        Moment of inertia of the disk ``I`` [kg m^2].
    stiffness : float
        Torsional stiffness of the shaft ``k_theta`` [N m/rad].
    damping : float
        Torsional damping of the shaft ``d_theta`` [N m s/rad].
    radius : float
        Friction radius ``r`` [m], where the pad acts.
    """

    inertia: float
    stiffness: float
    damping: float
    radius: float

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "inertia", positive("shaft.inertia", self.inertia, " kg m^2"))
        s(self, "stiffness", positive("shaft.stiffness", self.stiffness, " N m/rad"))
        s(self, "damping", nonnegative("shaft.damping", self.damping, " N m s/rad"))
        s(self, "radius", positive("shaft.radius", self.radius, " m"))

    @property
    def natural_frequency(self) -> float:
        """Undamped angular frequency ``omega0 = sqrt(k/I)`` [rad/s]."""
        return float(np.sqrt(self.stiffness / self.inertia))


@dataclass(frozen=True)
class LinearMechanics:
    """First-order form of a structure, the layout the compiled kernels consume.

    Attributes
    ----------
    state_matrix : ndarray (n, n)
        ``A``.
    force_input : ndarray (n,)
        ``b_F``, multiplies the friction force [N].
    acceleration_input : ndarray (n,)
        ``b_a``, multiplies the motor's angular acceleration [rad/s^2].
    velocity_output : ndarray (n,)
        ``c``: ``v = r Omega0 + c . x``.
    radius : float
        Friction radius ``r`` [m].
    stiffness, damping, mass : ndarray (m, m)
        ``K``, ``D``, ``M`` of the second-order form (energy checks, statics).
    force_vector : ndarray (m,)
        ``B_F`` of the second-order form.
    pad_row : ndarray (m,) or None
        Pad displacement entering the contact as ``pad_row . q``; None for 1-DOF.
    state_names : tuple of str
    """

    state_matrix: np.ndarray
    force_input: np.ndarray
    acceleration_input: np.ndarray
    velocity_output: np.ndarray
    radius: float
    stiffness: np.ndarray
    damping: np.ndarray
    mass: np.ndarray
    force_vector: np.ndarray
    pad_row: np.ndarray | None
    state_names: tuple[str, ...] = field(default=())

    @property
    def n_states(self) -> int:
        return self.state_matrix.shape[0]

    @property
    def n_positions(self) -> int:
        return self.stiffness.shape[0]

    @classmethod
    def from_second_order(
        cls,
        mass: np.ndarray,
        damping: np.ndarray,
        stiffness: np.ndarray,
        force_vector: np.ndarray,
        velocity_row: np.ndarray,
        radius: float,
        inertia: float,
        pad_row: np.ndarray | None,
        position_names: tuple[str, ...],
    ) -> LinearMechanics:
        """Build the first-order form from ``M, D, K``; ``v = r Omega0 + velocity_row . q'``."""
        m = mass.shape[0]
        minv = np.linalg.inv(mass)
        a = np.zeros((2 * m, 2 * m))
        a[:m, m:] = np.eye(m)
        a[m:, :m] = -minv @ stiffness
        a[m:, m:] = -minv @ damping
        b_f = np.concatenate([np.zeros(m), minv @ force_vector])
        accel = np.zeros(m)
        accel[0] = inertia  # I dOmega0/dt on the shaft row
        b_a = np.concatenate([np.zeros(m), minv @ accel])
        c = np.concatenate([np.zeros(m), velocity_row])
        rate_names = {"torsion_angle": "torsion_rate", "pad_displacement": "pad_velocity"}
        names = position_names + tuple(rate_names.get(p, f"{p}_rate") for p in position_names)
        return cls(
            state_matrix=a,
            force_input=b_f,
            acceleration_input=b_a,
            velocity_output=c,
            radius=float(radius),
            stiffness=stiffness,
            damping=damping,
            mass=mass,
            force_vector=force_vector,
            pad_row=pad_row,
            state_names=names,
        )

    def static_positions(self, friction_force: float, torsion_rate: float) -> np.ndarray:
        """Positions ``q`` in equilibrium with a constant ``F_R`` and shaft rate.

        Solves ``K q = B_F F_R - D qdot`` with ``qdot = [torsion_rate, 0, ...]``
        (the stuck disk turns with the motor while the pads stand still).
        """
        qdot = np.zeros(self.n_positions)
        qdot[0] = torsion_rate
        rhs = self.force_vector * friction_force - self.damping @ qdot
        return np.linalg.solve(self.stiffness, rhs)
