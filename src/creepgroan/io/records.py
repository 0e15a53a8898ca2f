"""Records and output files at the edges: a measured or simulated record from any supported
file, an output path checked before a long run, a text file written atomically."""

from __future__ import annotations

import os
from pathlib import Path

import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io.measurements import read_measurement
from creepgroan.io.netcdf import read_netcdf
from creepgroan.signals.derivative import torsion_rate

__all__ = ["check_target", "read_record", "write_text_atomic"]


def read_record(path: str | Path, option: str = "DATA", channels: str | None = None) -> xr.Dataset:
    """A record Dataset from a NetCDF result or a rig file (CSV, HDF5, TDMS, UFF).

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
        ds["torsion_rate"] = torsion_rate(ds)
    return ds


def check_target(path: str | Path, option: str, suffixes: tuple[str, ...]) -> Path:
    """``path`` as an output file: the right suffix, in an existing writable directory."""
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    if target.suffix.lower() not in suffixes:
        raise ParameterError(option, f"expected a file name ending in {' or '.join(suffixes)}")
    if not parent.is_dir():
        raise ParameterError(option, f"directory {str(parent)!r} does not exist")
    if target.is_dir():
        raise ParameterError(option, f"{str(path)!r} is a directory")
    if not os.access(parent, os.W_OK):
        raise ParameterError(option, f"directory {str(parent)!r} is not writable")
    return target


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file beside it (no half-written file)."""
    path = Path(path)
    tmp = path.parent / f".{path.name}.{os.getpid()}.partial"
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
