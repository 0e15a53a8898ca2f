"""Friction laws behind one interface (:class:`FrictionLaw`).

``FRICTION_LAWS`` maps the model-file name of each law to its class: a new law is a
module with a :class:`FrictionLaw` subclass (the rules are in :mod:`creepgroan.friction._base`)
and one entry here.
"""

from creepgroan.friction._base import (
    KERNEL_BRISTLE,
    KERNEL_DAHL,
    KERNEL_KINETIC,
    KERNEL_NONE,
    KERNEL_TOMLINSON,
    FrictionLaw,
    stribeck_curve,
)
from creepgroan.friction.coulomb import Coulomb
from creepgroan.friction.dahl import Dahl
from creepgroan.friction.lugre import Bristle
from creepgroan.friction.none import Frictionless
from creepgroan.friction.stribeck import Stribeck
from creepgroan.friction.tomlinson import Tomlinson

FRICTION_LAWS: dict[str, type[FrictionLaw]] = {
    law.name: law for law in (Coulomb, Stribeck, Dahl, Bristle, Tomlinson, Frictionless)
}

__all__ = [
    "FRICTION_LAWS",
    "KERNEL_BRISTLE",
    "KERNEL_DAHL",
    "KERNEL_KINETIC",
    "KERNEL_NONE",
    "KERNEL_TOMLINSON",
    "Bristle",
    "Coulomb",
    "Dahl",
    "FrictionLaw",
    "Frictionless",
    "Stribeck",
    "Tomlinson",
    "stribeck_curve",
]
