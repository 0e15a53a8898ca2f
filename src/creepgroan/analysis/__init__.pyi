"""Analysis of brake models: stability, stick-slip cycles, maps, ramps, approximations."""

from .basin import (
    basin_boundary as basin_boundary,
)
from .bifurcation import (
    bifurcation as bifurcation,
)
from .limit_cycle import REGION_NAMES as REGION_NAMES
from .limit_cycle import Classification as Classification
from .limit_cycle import CycleSettings as CycleSettings
from .limit_cycle import StickSlipCycle as StickSlipCycle
from .limit_cycle import classify as classify
from .limit_cycle import cycle_boundary as cycle_boundary
from .limit_cycle import find_stick_slip_cycle as find_stick_slip_cycle
from .maps import MapGrid as MapGrid
from .maps import MapOptions as MapOptions
from .maps import creep_groan_map as creep_groan_map
from .ramps import (
    ramp_experiment as ramp_experiment,
)
from .robustness import Distribution as Distribution
from .robustness import RobustnessResult as RobustnessResult
from .robustness import Scatter as Scatter
from .robustness import groan_robustness as groan_robustness
from .stability import Stability as Stability
from .stability import calibrate_pressure_area as calibrate_pressure_area
from .stability import critical_normal_force as critical_normal_force
from .stability import critical_speed as critical_speed
from .stability import stability as stability
