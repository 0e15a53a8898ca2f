"""Analysis of brake models: stability, stick-slip cycles, maps, ramps, approximations."""

from creepgroan.analysis.basin import basin_boundary
from creepgroan.analysis.bifurcation import bifurcation
from creepgroan.analysis.limit_cycle import (
    REGION_NAMES,
    Classification,
    CycleSettings,
    StickSlipCycle,
    classify,
    cycle_boundary,
    find_stick_slip_cycle,
)
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.analysis.ramps import ramp_experiment
from creepgroan.analysis.stability import (
    Stability,
    calibrate_pressure_area,
    critical_normal_force,
    critical_speed,
    stability,
)

__all__ = [
    "REGION_NAMES",
    "Classification",
    "CycleSettings",
    "MapGrid",
    "MapOptions",
    "Stability",
    "StickSlipCycle",
    "basin_boundary",
    "bifurcation",
    "calibrate_pressure_area",
    "classify",
    "creep_groan_map",
    "critical_normal_force",
    "critical_speed",
    "cycle_boundary",
    "find_stick_slip_cycle",
    "ramp_experiment",
    "stability",
]
