"""The four brake structures: 1-DOF, 2-DOF, N-DOF chain and reduced modal model.

State vectors (positions, then their rates):

* one-dof: ``[dtheta, dtheta_dot]`` (thesis Eq. 3.2);
* two-dof: ``[dtheta, x, dtheta_dot, x_dot]`` (Eq. 3.14, 3.43);
* chain: ``[dtheta, x_0..x_{N-1}, rates]`` (Eq. 5.1-5.7);
* modal: ``[dtheta, xi_1..xi_L, rates]`` (Eq. 5.9, 5.12, 5.24).

Sliding velocity ``v = (Omega0 - dtheta_dot) r - xdot`` with ``xdot`` the pad
velocity entering the contact: ``x_dot`` (two-dof), ``x_pad_dot -
x_suspension_dot`` (chain, errata 7) or the sum of modal velocities.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from creepgroan._validate import finite_array, nonnegative, positive
from creepgroan.errors import ParameterError
from creepgroan.models._base import LinearMechanics, Shaft
from creepgroan.models.tables import SHAFT_TABLE, Table, TableKey


class Structure(ABC):
    """A mechanical model of the brake; ``kind`` is its model-file name.

    Rules for implementers (a new structure is this subclass plus one entry in
    :data:`STRUCTURES`; the model file, the solvers and every analysis then take it):

    * be a frozen dataclass with a ``shaft: Shaft`` field and validate in
      ``__post_init__`` (raise :class:`~creepgroan.errors.ParameterError` located
      ``section.key``);
    * set ``kind`` (the model file's ``[model] type``) and ``tables``, the sections it
      reads beside ``[shaft]`` with each key's unit (:class:`~creepgroan.models.tables.Table`);
    * :meth:`mechanics` returns the first-order form the compiled kernels consume: state
      ``[dtheta, pad coordinates, their rates]``, the friction force entering through
      ``B_F``, the sliding velocity ``v = r Omega0 + c . x``, ``position_names`` naming the
      positions (the first is ``torsion_angle``), ``pad_row`` the pad displacement entering
      the contact (None without a pad);
    * :meth:`from_tables` builds it from SI numbers (the reader has converted them) and
      :meth:`to_tables` gives them back, so that a model file round-trips.
    """

    kind: ClassVar[str]
    #: Model-file sections read beside ``[shaft]``.
    tables: ClassVar[tuple[Table, ...]] = ()
    shaft: Shaft

    @abstractmethod
    def mechanics(self) -> LinearMechanics:
        """The structure in first-order form."""

    @classmethod
    def from_tables(cls, shaft: Shaft, tables: Mapping[str, Any]) -> Structure:
        """Build from the converted values of :attr:`tables` (a dict per section, a list of
        dicts for a ``many`` table); the default passes one table's keys as fields."""
        values: dict[str, Any] = {}
        for table in cls.tables:
            values.update(tables[table.section])
        return cls(shaft, **values)  # type: ignore[call-arg]

    def shaft_table(self) -> dict[str, Any]:
        """``{"shaft": {...}}``: the table every structure writes first."""
        return {"shaft": {k: float(getattr(self.shaft, k)) for k in SHAFT_TABLE.names}}

    def to_tables(self) -> dict[str, Any]:
        """The model-file tables of this structure, ``[shaft]`` first (SI numbers)."""
        out = self.shaft_table()
        for table in self.tables:
            out[table.section] = {k: getattr(self, k) for k in table.names}
        return out


@dataclass(frozen=True)
class OneDof(Structure):
    """Disk on a torsional shaft, pads rigid (thesis 3.1.1, 3.2.1)."""

    shaft: Shaft
    kind: ClassVar[str] = "one-dof"

    def mechanics(self) -> LinearMechanics:
        s = self.shaft
        return LinearMechanics.from_second_order(
            mass=np.array([[s.inertia]]),
            damping=np.array([[s.damping]]),
            stiffness=np.array([[s.stiffness]]),
            force_vector=np.array([s.radius]),
            velocity_row=np.array([-s.radius]),
            radius=s.radius,
            inertia=s.inertia,
            pad_row=None,
            position_names=("torsion_angle",),
        )


@dataclass(frozen=True)
class Pad:
    """Pad on its carrier (the non-rotating part of the 2-DOF model).

    Parameters
    ----------
    mass : float
        ``m`` [kg].
    stiffness : float
        Carrier stiffness ``k_x`` [N/m].
    damping : float
        Carrier damping ``d_x`` [N s/m].
    """

    mass: float
    stiffness: float
    damping: float

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "mass", positive("pad.mass", self.mass, " kg"))
        s(self, "stiffness", positive("pad.stiffness", self.stiffness, " N/m"))
        s(self, "damping", nonnegative("pad.damping", self.damping, " N s/m"))


@dataclass(frozen=True)
class TwoDof(Structure):
    """Disk-shaft plus pad-carrier, coupled by friction (thesis 3.1.2, 3.2.2)."""

    shaft: Shaft
    pad: Pad
    kind: ClassVar[str] = "two-dof"
    tables: ClassVar[tuple[Table, ...]] = (
        Table(
            "pad",
            {
                "mass": TableKey("kg", "a mass"),
                "stiffness": TableKey("N/m", "a stiffness"),
                "damping": TableKey("N*s/m", "a damping"),
            },
        ),
    )

    @classmethod
    def from_tables(cls, shaft: Shaft, tables: Mapping[str, Any]) -> TwoDof:
        return cls(shaft, Pad(**tables["pad"]))

    def to_tables(self) -> dict[str, Any]:
        out = self.shaft_table()
        out["pad"] = {k: float(getattr(self.pad, k)) for k in self.tables[0].names}
        return out

    def mechanics(self) -> LinearMechanics:
        s, p = self.shaft, self.pad
        return LinearMechanics.from_second_order(
            mass=np.diag([s.inertia, p.mass]),
            damping=np.diag([s.damping, p.damping]),
            stiffness=np.diag([s.stiffness, p.stiffness]),
            force_vector=np.array([s.radius, 1.0]),
            velocity_row=np.array([-s.radius, -1.0]),
            radius=s.radius,
            inertia=s.inertia,
            pad_row=np.array([0.0, 1.0]),
            position_names=("torsion_angle", "pad_displacement"),
        )


@dataclass(frozen=True)
class Chain(Structure):
    """N-DOF chain of the non-rotating parts (thesis Eq. 5.1-5.7), ``D = beta K``.

    Spring ``stiffnesses[i]`` joins mass ``i`` to mass ``i+1``; the last one
    grounds the last mass (the frame) — so ``K[i, i] = k_{i-1} + k_i``.
    Indices are 0-based: ``pad_index`` is the mass the friction force acts on,
    ``suspension_index`` the mass carrying the disk's bearing.

    Parameters
    ----------
    shaft : Shaft
    masses : tuple of float
        ``m_i`` [kg].
    stiffnesses : tuple of float
        ``k_i`` [N/m], as many as masses.
    beta : float
        Stiffness-proportional damping factor [s].
    pad_index, suspension_index : int
    """

    shaft: Shaft
    masses: tuple[float, ...]
    stiffnesses: tuple[float, ...]
    beta: float
    pad_index: int = 0
    suspension_index: int = 1
    kind: ClassVar[str] = "chain"
    tables: ClassVar[tuple[Table, ...]] = (
        Table(
            "chain",
            {
                "masses": TableKey("kg", "a mass", kind="numbers"),
                "stiffnesses": TableKey("N/m", "a stiffness", kind="numbers"),
                "beta": TableKey("s", "a stiffness-proportional damping factor"),
                "pad_index": TableKey("", "an index", required=False, kind="integer"),
                "suspension_index": TableKey("", "an index", required=False, kind="integer"),
            },
        ),
    )

    def to_tables(self) -> dict[str, Any]:
        out = self.shaft_table()
        out["chain"] = {
            "masses": [float(x) for x in self.masses],
            "stiffnesses": [float(x) for x in self.stiffnesses],
            "beta": float(self.beta),
            "pad_index": int(self.pad_index),
            "suspension_index": int(self.suspension_index),
        }
        return out

    def __post_init__(self) -> None:
        s = object.__setattr__
        m = finite_array("chain.masses", self.masses)
        k = finite_array("chain.stiffnesses", self.stiffnesses)
        if m.size < 2:
            raise ParameterError("chain.masses", "a chain needs at least 2 masses")
        if k.size != m.size:
            raise ParameterError(
                "chain.stiffnesses",
                f"needs one stiffness per mass ({m.size}), got {k.size}",
            )
        if np.any(m <= 0):
            raise ParameterError("chain.masses", "every mass must be > 0 kg")
        if np.any(k <= 0):
            raise ParameterError("chain.stiffnesses", "every stiffness must be > 0 N/m")
        s(self, "masses", tuple(float(x) for x in m))
        s(self, "stiffnesses", tuple(float(x) for x in k))
        s(self, "beta", nonnegative("chain.beta", self.beta, " s"))
        for key in ("pad_index", "suspension_index"):
            idx = getattr(self, key)
            if not isinstance(idx, int | np.integer) or isinstance(idx, bool):
                raise ParameterError(f"chain.{key}", f"must be an integer index, got {idx!r}")
            if not 0 <= idx < m.size:
                raise ParameterError(
                    f"chain.{key}", f"must lie in 0..{m.size - 1} (0-based), got {idx}"
                )
        if self.pad_index == self.suspension_index:
            raise ParameterError("chain.suspension_index", "must differ from pad_index")

    def chain_stiffness(self) -> np.ndarray:
        k = np.asarray(self.stiffnesses)
        n = k.size
        kk = np.zeros((n, n))
        for i in range(n):
            kk[i, i] += k[i]
            if i + 1 < n:
                kk[i + 1, i + 1] += k[i]
                kk[i, i + 1] -= k[i]
                kk[i + 1, i] -= k[i]
        return kk

    def mechanics(self) -> LinearMechanics:
        s = self.shaft
        n = len(self.masses)
        kp = self.chain_stiffness()
        m = np.zeros((n + 1, n + 1))
        k = np.zeros((n + 1, n + 1))
        d = np.zeros((n + 1, n + 1))
        m[0, 0], k[0, 0], d[0, 0] = s.inertia, s.stiffness, s.damping
        m[1:, 1:] = np.diag(self.masses)
        k[1:, 1:] = kp
        d[1:, 1:] = self.beta * kp
        f = np.zeros(n + 1)
        f[0] = s.radius
        f[1 + self.pad_index] = 1.0
        pad = np.zeros(n + 1)
        pad[1 + self.pad_index] = 1.0
        pad[1 + self.suspension_index] = -1.0
        return LinearMechanics.from_second_order(
            mass=m,
            damping=d,
            stiffness=k,
            force_vector=f,
            velocity_row=np.concatenate([[-s.radius], -pad[1:]]),
            radius=s.radius,
            inertia=s.inertia,
            pad_row=pad,
            position_names=("torsion_angle", *tuple(f"x{i}" for i in range(n))),
        )


@dataclass(frozen=True)
class Mode:
    """One pad mode ``alpha s / (s^2 + d s + k)`` from friction force to pad velocity (Eq. 5.9).

    Parameters
    ----------
    alpha : float
        Modal gain [1/kg] (the thesis writes s/kg for the velocity FRF).
    damping : float
        ``d_i`` [1/s].
    stiffness : float
        ``k_i`` [1/s^2] (``sqrt(k_i)`` is the natural angular frequency).
    """

    alpha: float
    damping: float
    stiffness: float

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "alpha", positive("modes.alpha", self.alpha, " 1/kg"))
        s(self, "damping", nonnegative("modes.damping", self.damping, " 1/s"))
        s(self, "stiffness", positive("modes.stiffness", self.stiffness, " 1/s^2"))

    @property
    def natural_frequency_hz(self) -> float:
        return float(np.sqrt(self.stiffness) / (2 * np.pi))


@dataclass(frozen=True)
class Modal(Structure):
    """Shaft plus pad modes: the reduced-order model of the real brake (Eq. 5.12, 5.24)."""

    shaft: Shaft
    modes: tuple[Mode, ...]
    kind: ClassVar[str] = "modal"
    tables: ClassVar[tuple[Table, ...]] = (
        Table(
            "modes",
            {
                "alpha": TableKey("1/kg", "a modal gain"),
                "damping": TableKey("1/s", "a modal damping"),
                "stiffness": TableKey("1/s^2", "a modal stiffness"),
            },
            many=True,
        ),
    )

    @classmethod
    def from_tables(cls, shaft: Shaft, tables: Mapping[str, Any]) -> Modal:
        modes = []
        for i, values in enumerate(tables["modes"]):
            try:
                modes.append(Mode(**values))
            except ParameterError as exc:
                raise ParameterError(
                    exc.where.replace("modes", f"modes[{i}]", 1), exc.what
                ) from None
        return cls(shaft, tuple(modes))

    def to_tables(self) -> dict[str, Any]:
        out = self.shaft_table()
        names = self.tables[0].names
        out["modes"] = [{k: float(getattr(m, k)) for k in names} for m in self.modes]
        return out

    def __post_init__(self) -> None:
        if len(self.modes) == 0:
            raise ParameterError("modes", "a modal model needs at least one [[modes]] table")
        object.__setattr__(self, "modes", tuple(self.modes))

    def mechanics(self) -> LinearMechanics:
        s = self.shaft
        n = len(self.modes)
        alpha = np.array([md.alpha for md in self.modes])
        m = np.diag(np.concatenate([[s.inertia], 1.0 / alpha]))
        d = np.diag(np.concatenate([[s.damping], [md.damping / md.alpha for md in self.modes]]))
        k = np.diag(np.concatenate([[s.stiffness], [md.stiffness / md.alpha for md in self.modes]]))
        f = np.concatenate([[s.radius], np.ones(n)])
        pad = np.concatenate([[0.0], np.ones(n)])
        return LinearMechanics.from_second_order(
            mass=m,
            damping=d,
            stiffness=k,
            force_vector=f,
            velocity_row=np.concatenate([[-s.radius], -np.ones(n)]),
            radius=s.radius,
            inertia=s.inertia,
            pad_row=pad,
            position_names=("torsion_angle", *tuple(f"mode{i + 1}" for i in range(n))),
        )


STRUCTURES: dict[str, type[Structure]] = {cls.kind: cls for cls in (OneDof, TwoDof, Chain, Modal)}
