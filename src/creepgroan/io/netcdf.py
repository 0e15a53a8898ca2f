"""Results as NetCDF, written atomically (temporary file, then rename)."""

from __future__ import annotations

import contextlib
import gc
import os
import sys
import uuid
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan import _xarray  # noqa: F401 - xarray without probes for unloaded array libraries
from creepgroan.errors import ParameterError

ENGINE = "h5netcdf"


def check_writable(path: str | Path, where: str = "out") -> Path:
    """Fail early (before any work) if ``path`` cannot be written.

    The check creates (and removes) a file beside ``path``: asking ``os.access``
    is not enough, it says yes to root for ``/proc`` and ``/sys``.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise ParameterError(where, f"directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ParameterError(where, f"{str(parent)!r} is not a directory")
    if path.is_dir():
        raise ParameterError(where, f"{str(path)!r} is a directory; give a file name")
    probe = parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.probe"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
    except OSError as exc:
        raise ParameterError(
            where, f"cannot write {str(path)!r}: {exc.strerror or type(exc).__name__}"
        ) from None
    os.unlink(probe)
    return path


def _encodable(ds: xr.Dataset) -> xr.Dataset:
    out = ds.copy()
    for name, var in ds.variables.items():
        if var.dtype == bool:
            attrs = dict(var.attrs)
            attrs.update(
                {"flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "false true"}
            )
            attrs["creepgroan_dtype"] = "bool"
            out[name] = (var.dims, var.values.astype(np.int8), attrs)
    for key, value in list(out.attrs.items()):
        if isinstance(value, bool):
            out.attrs[key] = int(value)
        elif value is None:
            del out.attrs[key]
    return out


def write_netcdf(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` to ``path`` atomically: a reader never sees a half-written file."""
    path = check_writable(path)
    # A fresh name beside the target, created with the usual permissions (umask applies).
    tmp = str(path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial")
    try:
        os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        try:
            _encodable(ds).to_netcdf(tmp, engine=ENGINE)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError as exc:
        raise ParameterError(
            str(path), f"cannot write: {exc.strerror or type(exc).__name__}"
        ) from None
    return path


@contextlib.contextmanager
def _quiet_half_open_files():
    """Drop the ``__del__`` noise of a file that h5netcdf failed to open.

    An ``h5netcdf.File`` whose constructor failed raises AttributeError in its
    ``__del__``/``close``; Python would print that as "Exception ignored in ..." after
    the error line.
    """
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        where = (
            str(getattr(unraisable.object, "__module__", "")) + type(unraisable.object).__module__
        )
        if "h5netcdf" not in where:
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Read a result written by :func:`write_netcdf` (flags back to bool)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(str(path), "no such file")
    import h5py

    try:
        hdf5 = h5py.is_hdf5(path)
    except OSError:
        hdf5 = False
    if not hdf5:
        raise ParameterError(str(path), "not a NetCDF-4 file (no HDF5 signature)")
    reason = None
    with _quiet_half_open_files():
        try:
            ds = xr.load_dataset(path, engine=ENGINE)
        except Exception as exc:  # h5py and h5netcdf raise many kinds on a damaged file
            reason = " ".join(str(exc).split()) or type(exc).__name__
        if reason is not None:
            gc.collect()  # outside the except block, whose traceback held the half-open file
    if reason is not None:
        raise ParameterError(str(path), f"not a readable NetCDF file ({reason})")
    for name, var in list(ds.variables.items()):
        if var.attrs.get("creepgroan_dtype") == "bool":
            attrs = {
                k: v
                for k, v in var.attrs.items()
                if k not in ("flag_values", "flag_meanings", "creepgroan_dtype")
            }
            ds[name] = (var.dims, var.values.astype(bool), attrs)
    return ds
