"""Mechanical models of the brake and the brake model that bundles them."""

from creepgroan.models._base import LinearMechanics, Shaft
from creepgroan.models.brake import BAR, BrakeModel, Operating
from creepgroan.models.schedule import Schedule
from creepgroan.models.structures import (
    STRUCTURES,
    Chain,
    Modal,
    Mode,
    OneDof,
    Pad,
    Structure,
    TwoDof,
)

__all__ = [
    "BAR",
    "STRUCTURES",
    "BrakeModel",
    "Chain",
    "LinearMechanics",
    "Modal",
    "Mode",
    "OneDof",
    "Operating",
    "Pad",
    "Schedule",
    "Shaft",
    "Structure",
    "TwoDof",
]
