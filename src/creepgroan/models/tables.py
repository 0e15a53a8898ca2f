"""The model-file tables a structure declares (the structure half of the model-file contract).

A structure names the model-file sections it reads beside ``[shaft]`` as :class:`Table`
objects, each key with its SI unit (:class:`TableKey`); the model-file reader
(:mod:`creepgroan.io.model_file`) checks and converts the values with these declarations
and hands the structure plain SI numbers (:meth:`Structure.from_tables`); the writer asks
the structure for its tables (:meth:`Structure.to_tables`). Units are pint expressions
(``"kg"``, ``"N*s/m"``, ``""`` for dimensionless); this module only declares them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["SHAFT_TABLE", "Table", "TableKey"]


@dataclass(frozen=True)
class TableKey:
    """One key of a model-file table.

    Parameters
    ----------
    unit : str
        The SI unit the value is given in (a pint expression, ``""``: dimensionless).
    what : str
        What the quantity is, for messages (``"a mass"``).
    required : bool
        The key must be present.
    kind : {"number", "numbers", "integer"}
        A number (converted to ``unit``), an array of numbers, or an integer (an index:
        passed on unconverted, the structure checks it).
    """

    unit: str
    what: str
    required: bool = True
    kind: str = "number"


@dataclass(frozen=True)
class Table:
    """A model-file section a structure reads.

    Parameters
    ----------
    section : str
        The section's name (``"pad"``).
    keys : mapping of str to TableKey
        Its keys, in the order the writer writes them.
    many : bool
        An array of tables (``[[modes]]``, one per entry) instead of one table.
    """

    section: str
    keys: Mapping[str, TableKey] = field(default_factory=dict)
    many: bool = False

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.keys)

    @property
    def required(self) -> tuple[str, ...]:
        return tuple(k for k, spec in self.keys.items() if spec.required)


#: ``[shaft]``, read by every structure.
SHAFT_TABLE = Table(
    "shaft",
    {
        "inertia": TableKey("kg*m^2", "a moment of inertia"),
        "stiffness": TableKey("N*m", "a torsional stiffness"),
        "damping": TableKey("N*m*s", "a torsional damping"),
        "radius": TableKey("m", "a friction radius"),
    },
)
