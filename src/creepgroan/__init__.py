"""creepgroan: predict, diagnose and suppress creep groan of disk brakes.

The public API; everything else lives in the subpackages (``friction``,
``models``, ``solvers``, ``analysis``, ``signals``, ``io``, ``plot``).
"""

from importlib.metadata import PackageNotFoundError, version

from creepgroan.analysis.limit_cycle import classify, find_stick_slip_cycle
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map
from creepgroan.analysis.stability import Stability, calibrate_pressure_area, stability
from creepgroan.errors import (
    CreepgroanError,
    ParameterError,
    SolverError,
    SuspiciousParameterWarning,
)
from creepgroan.io.model_file import dump_model, load_model, loads_model
from creepgroan.io.netcdf import read_netcdf, write_netcdf
from creepgroan.io.presets import list_presets, load_preset, resolve_model
from creepgroan.models import BrakeModel, Operating, Schedule
from creepgroan.simulation import INITIAL_STATES, initial_state, simulate

try:
    __version__ = version("creepgroan")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "INITIAL_STATES",
    "BrakeModel",
    "CreepgroanError",
    "MapGrid",
    "MapOptions",
    "Operating",
    "ParameterError",
    "Schedule",
    "SolverError",
    "Stability",
    "SuspiciousParameterWarning",
    "__version__",
    "calibrate_pressure_area",
    "classify",
    "creep_groan_map",
    "dump_model",
    "find_stick_slip_cycle",
    "initial_state",
    "list_presets",
    "load_model",
    "load_preset",
    "loads_model",
    "read_netcdf",
    "resolve_model",
    "simulate",
    "stability",
    "write_netcdf",
]
