"""Files: model files, presets, NetCDF results, measurements, FRFs."""

from .channels import ChannelMap as ChannelMap
from .channels import load_channel_map as load_channel_map
from .frf_files import (
    read_frf as read_frf,
)
from .measurements import (
    read_measurement as read_measurement,
)
from .model_file import dump_model as dump_model
from .model_file import load_model as load_model
from .model_file import loads_model as loads_model
from .netcdf import read_netcdf as read_netcdf
from .netcdf import write_netcdf as write_netcdf
from .presets import list_presets as list_presets
from .presets import load_preset as load_preset
from .presets import resolve_model as resolve_model
