"""The interface every friction law implements.

A friction law maps the relative sliding velocity ``v`` [m/s] of pad on disk,
the normal force ``N`` [N] and the law's internal states ``z`` to the friction
force ``F_R`` [N] that drags the pad along with the disk surface (sign of
``v``) and brakes the disk (``+F_R*r`` in the shaft equation, thesis Eq. 3.2).

Rules for implementers
----------------------
* A law is a frozen dataclass; ``__post_init__`` validates every field once
  (finite, in range) and raises :class:`~creepgroan.errors.ParameterError`
  with ``where = "friction.<key>"``; suspicious but legal combinations warn
  with :class:`~creepgroan.errors.SuspiciousParameterWarning`.
* The fields are the law's ``[friction]`` keys in the model file (floats, SI); their
  units, where the model file should accept a value with a unit, go into
  :data:`creepgroan.io.units.KEY_UNITS` (a key without an entry reads plain numbers).
* ``name`` is the key used in model files (``[model] friction = ...``);
  ``kernel_id`` (one of the ``KERNEL_*`` constants below) selects the compiled
  evaluation in :mod:`creepgroan.solvers._system`, ``kernel_params()`` packs the
  fields in the layout that kernel expects. A law with new force equations adds a
  branch there (and its Jacobian); a law that is a new parameterisation of an
  existing kernel only maps its fields in ``kernel_params()``.
* ``n_states`` internal states live in the state vector of the model, never on
  ``self`` (the bristle deflection of LuGre, the tip of Prandtl-Tomlinson). Each
  has a name (``state_names``: the simulation Dataset's variable), a unit
  (``state_units``), a long name (``state_long_names``) and a typical magnitude
  under a given force (``state_scales``: the integrators' absolute tolerances).
* ``set_valued`` laws (Coulomb, Stribeck) have an undetermined force while
  sticking and are integrated by the switch method (kernel ``KERNEL_KINETIC`` for
  the sliding phases); they declare ``mu_static`` and ``kinetic_coefficient``.
  All others are smooth and go through the stiff integrators.
* ``steady_friction(v, N)`` is the force at steady sliding with velocity ``v``
  (the friction curve of thesis Fig. 3.12); ``friction_curve(v)`` the
  coefficient ``F/N`` there; ``steady_states`` the internal states there;
  ``stick_states(F, N)`` the internal states holding force ``F`` at rest;
  ``break_away_force(N)`` the largest force the contact holds at rest (the
  default, ``steady_friction(0, N)``, is 0 for a law whose force carries
  ``sgn(v)``: such a law must override it, the ``stick`` start depends on it).
* A new law is registered by one line in ``creepgroan.friction.FRICTION_LAWS``.
"""

from __future__ import annotations

import dataclasses
import warnings
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from creepgroan.errors import SuspiciousParameterWarning

#: Kernel ids of :mod:`creepgroan.solvers._system` (a law's ``kernel_id``).
KERNEL_NONE = 0
#: The kinetic branch of a set-valued law (sliding phases of the switch method).
KERNEL_KINETIC = 1
KERNEL_DAHL = 2
KERNEL_BRISTLE = 3
KERNEL_TOMLINSON = 4


def stribeck_curve(v, mu_static: float, mu_dynamic: float, velocity: float, exponent: float):
    """Friction coefficient of the Stribeck curve (thesis Eq. 3.23).

    ``mu(v) = mu_d + (mu_s - mu_d) * exp(-|v/v_s|**alpha)``.

    Parameters
    ----------
    v : array_like
        Relative sliding velocity [m/s].
    mu_static, mu_dynamic : float
        Static and kinetic friction coefficient [-].
    velocity : float
        Stribeck velocity ``v_s`` [m/s].
    exponent : float
        Stribeck exponent ``alpha`` [-] (1 dry, 2 lubricated contact).
    """
    v = np.asarray(v, dtype=float)
    return mu_dynamic + (mu_static - mu_dynamic) * np.exp(-(np.abs(v / velocity) ** exponent))


def warn_if_swapped(mu_static: float, mu_dynamic: float) -> None:
    """Warn that ``mu_s < mu_d`` is legal physics but most likely a swap (errata 1)."""
    if mu_static < mu_dynamic:
        warnings.warn(
            f"friction: mu_static = {mu_static} < mu_dynamic = {mu_dynamic}: no velocity "
            "weakening, so no stick-slip; the two values are most likely swapped "
            "(the thesis' Tables 3.1/3.2 print them swapped)",
            SuspiciousParameterWarning,
            stacklevel=3,
        )


class FrictionLaw(ABC):
    """Base class of the friction laws (see the module docstring for the rules)."""

    #: Model-file name (``[model] friction``).
    name: ClassVar[str]
    #: Compiled evaluation (one of the ``KERNEL_*`` constants).
    kernel_id: ClassVar[int]
    #: Undetermined force while sticking (switch method) instead of a smooth law.
    set_valued: ClassVar[bool] = False

    @property
    def n_states(self) -> int:
        """Number of internal states the law adds to the model's state vector."""
        return len(self.state_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the internal states (variables of the simulation Dataset)."""
        return ()

    @property
    def state_units(self) -> tuple[str, ...]:
        """Units of the internal states."""
        return ("m",) * len(self.state_names)

    @property
    def state_long_names(self) -> tuple[str, ...]:
        """Long names of the internal states (the Datasets' ``long_name``)."""
        return tuple(n.replace("_", " ") for n in self.state_names)

    def state_scales(self, friction_force: float) -> np.ndarray:
        """Typical magnitude of each internal state while the contact carries
        ``friction_force`` [N] (absolute tolerances of the integrators)."""
        return np.ones(self.n_states)

    def friction_curve(self, v):
        """Friction coefficient ``F/N`` at steady sliding with velocity ``v`` [m/s]
        (the Stribeck curve of thesis Fig. 3.12 where the law has one)."""
        return np.asarray(self.steady_friction(v, 1.0), dtype=float)

    @abstractmethod
    def kernel_params(self) -> np.ndarray:
        """The law's parameters as a float64 array in the compiled kernel's layout."""

    @abstractmethod
    def steady_friction(self, v, normal_force):
        """Friction force [N] at steady sliding with velocity ``v`` [m/s]."""

    def steady_states(self, v: float, normal_force: float) -> np.ndarray:
        """Internal states at steady sliding with velocity ``v``."""
        return np.zeros(self.n_states)

    def stick_states(self, friction_force: float, normal_force: float) -> np.ndarray:
        """Internal states that hold ``friction_force`` [N] at zero sliding velocity."""
        return np.zeros(self.n_states)

    def break_away_force(self, normal_force: float) -> float:
        """Largest friction force [N] the contact holds at rest (static friction)."""
        return float(self.steady_friction(0.0, normal_force))

    def to_dict(self) -> dict[str, float]:
        """The law's fields as model-file keys (``[friction]`` table)."""
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}
