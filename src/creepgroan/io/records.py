"""A record (measured or simulated) from any supported file, as the commands read it."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io.measurements import read_measurement
from creepgroan.io.netcdf import read_netcdf
from creepgroan.signals.derivative import DEFAULT_CUTOFF, torsion_rate

__all__ = ["read_record"]


def read_record(path: str | Path, option: str = "DATA", channels: str | None = None) -> xr.Dataset:
    """A record Dataset from a NetCDF result or a rig file (CSV, HDF5, TDMS, UFF, MATLAB).

    Rig files go through :func:`creepgroan.io.measurements.read_measurement` with the
    channel map ``channels``; a missing ``torsion_rate`` is derived from the angle by the
    filtered derivative of :mod:`creepgroan.signals.derivative`.

    Parameters
    ----------
    path : str or Path
    option : str
        What to call the file in messages (the command-line argument).
    channels : str, optional
        Path of a channel map (TOML) for a rig file.

    Raises
    ------
    ParameterError
        No such file, or what the reader finds wrong.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(option, f"{str(path)!r}: no such file")
    if p.suffix.lower() in (".nc", ".netcdf") and channels is None:
        return read_netcdf(p)
    ds = read_measurement(p, channels)
    if "torsion_rate" not in ds and "torsion_angle" in ds:
        # the derivative's low-pass: its default, at most a quarter of the sample rate
        # (as ``creepgroan detect`` chooses it)
        fs = (ds.sizes["time"] - 1) / float(ds["time"].values[-1] - ds["time"].values[0])
        ds["torsion_rate"] = torsion_rate(ds, cutoff=min(DEFAULT_CUTOFF, 0.25 * fs))
    return ds
