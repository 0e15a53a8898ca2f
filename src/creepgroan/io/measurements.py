"""Reading test-rig measurements into one container: an xarray Dataset on ``time``.

Formats (chosen by the file's suffix, or ``format=``):

* ``csv`` (``.csv``, ``.txt``): one header row, each column ``name [unit]`` (e.g.
  ``time [s],torsion_angle [rad],pad_acceleration [m/s^2],pressure [bar],speed [rad/s]``);
  comma, semicolon or tab separated; lines starting with ``#`` before the header are skipped.
* ``hdf5`` (``.h5``, ``.hdf5``, ``.hdf``): every 1-d numeric dataset is a channel named by its
  path without the leading ``/`` (``rig/pad_acc``), its unit in the attribute ``units`` (or
  ``unit``). The time axis is a dataset named ``time`` (with ``units``), or the root attributes
  ``sample_rate`` [Hz] and optionally ``start_time`` [s].
* ``tdms`` (``.tdms``, NI TDMS through npTDMS): channels ``group/channel``, the unit in the
  channel property ``unit_string``, the time from ``wf_increment``/``wf_start_offset`` or a
  time channel. NI scalings stored with the data are applied. Raw integer data (ADC counts)
  without a scaling raises the loud :class:`UnscaledDataWarning` unless the channel map
  calibrates it (``scale``/``offset``).
* ``uff`` (``.uff``, ``.unv``; universal file dataset 58 and 58b, through pyuff): every
  time-response function (function type 1) is a channel named by its ID line 1, unit from the
  ordinate units label, time from the abscissa. Frequency-domain functions (FRFs) are read by
  :func:`read_frf` into a Dataset on ``frequency``.
* ``mat`` (``.mat``, MATLAB through scipy.io; v7.3 files are HDF5 and read as such): every
  numeric vector is a channel named by its variable; units from a struct variable ``units``
  (one text field per channel, as :func:`creepgroan.io.netcdf.write_mat` writes them) or
  from a ``name_units`` text variable; the time axis is a ``time`` vector or a scalar
  ``sample_rate`` [Hz] (and optionally ``start_time`` [s]).
* ``netcdf`` (``.nc``): the project's own files (:func:`creepgroan.io.netcdf.read_netcdf`),
  every numeric variable on ``time`` with a ``units`` attribute.

A channel map (:mod:`creepgroan.io.channels`) names the quantities; the result carries the
canonical names and units of :data:`creepgroan.io.channels.CANONICAL`, each variable with
``units``, ``long_name``, ``file_channel`` and ``file_units``. Units are converted with pint
(:func:`creepgroan.io.units.convert`): ``mrad``, ``deg``, ``rpm``, ``MPa``, ``kN``; ``g`` on an
acceleration channel is the standard gravity ``g_n`` (pint's ``g`` is the gram), and ``1/min``
(``U/min``) on a speed channel is revolutions per minute (pint would read radians per minute).

Checks, each a one-line :class:`~creepgroan.errors.ParameterError` (exit code 2 in the CLI):
unreadable file, a channel the map names that the file lacks, a unit that does not convert,
a time axis that is missing, not strictly increasing or not uniformly sampled, NaN or inf
samples, channels of unequal length.

This module reads the formats (:func:`read_raw`); applying the channel map, converting
units and the checks live in :mod:`creepgroan.io.canonical`, whose names this module
re-exports.
"""

from __future__ import annotations

import contextlib
import csv
import gc
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io._hdf5 import truncation
from creepgroan.io._uff import dataset_types, read_datasets
from creepgroan.io.canonical import (
    UNIFORM_TOLERANCE,
    UnscaledDataWarning,
    _check_finite,
    convert_values,
    require_channels,
    sample_rate,
    to_measurement,
)
from creepgroan.io.channels import ChannelMap, load_channel_map
from creepgroan.io.frf_files import check_uff_complete
from creepgroan.io.netcdf import read_netcdf

__all__ = [
    "FORMATS",
    "UNIFORM_TOLERANCE",
    "RawChannel",
    "RawFile",
    "UnscaledDataWarning",
    "convert_values",
    "detect_format",
    "read_frf",
    "read_measurement",
    "read_raw",
    "require_channels",
    "sample_rate",
    "to_measurement",
]

#: Known formats and their file suffixes.
FORMATS: dict[str, tuple[str, ...]] = {
    "csv": (".csv", ".txt"),
    "hdf5": (".h5", ".hdf5", ".hdf"),
    "tdms": (".tdms",),
    "uff": (".uff", ".unv"),
    "mat": (".mat",),
    "netcdf": (".nc", ".nc4"),
}


@dataclass
class RawChannel:
    """One channel as stored in a file, before the channel map.

    Attributes
    ----------
    name : str
        The file's name of the channel (``group/channel`` in grouped formats).
    values : numpy.ndarray
        Samples as stored (scaled by the file's own scaling where it has one).
    unit : str or None
        Unit as stored (None when the file gives none).
    time : numpy.ndarray or None
        The channel's own time base (TDMS waveform, UFF abscissa), in ``time_unit``.
    time_unit : str
        Unit of ``time``.
    unscaled : bool
        Raw integer data without a scaling (TDMS ADC counts).
    """

    name: str
    values: np.ndarray
    unit: str | None
    time: np.ndarray | None = None
    time_unit: str = "s"
    unscaled: bool = False


@dataclass
class RawFile:
    """The channels of one file, before the channel map.

    Attributes
    ----------
    path : str
    format : str
        One of :data:`FORMATS`.
    channels : dict of str to RawChannel
        In file order.
    attrs : dict
        File-level metadata (``sample_rate`` and ``start_time`` of HDF5 files).
    """

    path: str
    format: str
    channels: dict[str, RawChannel] = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)

    def find(self, name: str) -> RawChannel | None:
        """The channel called ``name``: exact match, else a unique last path component."""
        if name in self.channels:
            return self.channels[name]
        hits = [c for key, c in self.channels.items() if key.rsplit("/", 1)[-1] == name]
        return hits[0] if len(hits) == 1 else None


# ---------------------------------------------------------------------------------------------
# file readers


def detect_format(path: str | Path, format: str | None = None) -> str:
    """The format of ``path`` from ``format`` or the file suffix (see :data:`FORMATS`)."""
    if format is not None:
        fmt = format.lower()
        if fmt in ("uff58", "uff58b", "unv"):
            fmt = "uff"
        if fmt in ("h5", "hdf"):
            fmt = "hdf5"
        if fmt in ("nc",):
            fmt = "netcdf"
        if fmt not in FORMATS:
            raise ParameterError(
                "format", f"unknown format {format!r}; allowed: {', '.join(FORMATS)}"
            )
        return fmt
    suffix = Path(path).suffix.lower()
    for fmt, suffixes in FORMATS.items():
        if suffix in suffixes:
            return fmt
    known = ", ".join(s for ss in FORMATS.values() for s in ss)
    raise ParameterError(str(path), f"unknown file type {suffix!r}; known suffixes: {known}")


_HEADER = re.compile(r"^\s*(.*?)\s*\[(.*)\]\s*$")


def _parse_header(path: str, cells: list[str]) -> list[tuple[str, str | None]]:
    out = []
    seen = set()
    for k, cell in enumerate(cells):
        m = _HEADER.match(cell)
        name, unit = (m.group(1), m.group(2).strip()) if m else (cell.strip(), None)
        if not name:
            raise ParameterError(
                path, f"header column {k + 1} has no name (expected 'name [unit]')"
            )
        if name in seen:
            raise ParameterError(path, f"header: column name {name!r} appears twice")
        seen.add(name)
        out.append((name, unit))
    return out


def _read_csv(path: str) -> RawFile:
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            skipped = 0
            header_line = None
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    header_line = line
                    break
                skipped += 1
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(path, f"cannot read the file ({exc})") from None
    if header_line is None:
        raise ParameterError(path, "empty file (expected a header row 'name [unit],...')")
    delimiter = ","
    if "," not in header_line:
        if ";" in header_line:
            delimiter = ";"
        elif "\t" in header_line:
            delimiter = "\t"
    cells = next(csv.reader([header_line.rstrip("\r\n")], delimiter=delimiter))
    columns = _parse_header(path, cells)
    try:
        with warnings.catch_warnings():
            # an empty body is reported below, as an error
            warnings.filterwarnings("ignore", "loadtxt: input contained no data", UserWarning)
            data = np.loadtxt(
                path,
                delimiter=delimiter,
                skiprows=skipped + 1,
                ndmin=2,
                comments="#",
                encoding="utf-8-sig",
            )
    except ValueError as exc:
        raise ParameterError(path, f"bad data row: {exc}") from None
    if data.shape[0] == 0:
        raise ParameterError(path, "no data rows after the header")
    if data.shape[1] != len(columns):
        raise ParameterError(
            path, f"the header has {len(columns)} columns but the data rows {data.shape[1]}"
        )
    raw = RawFile(path, "csv")
    for k, (name, unit) in enumerate(columns):
        raw.channels[name] = RawChannel(name, data[:, k].copy(), unit)
    return raw


def _attr_text(value) -> str | None:
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        return _attr_text(value.item())
    return str(value)


def _read_hdf5(path: str) -> RawFile:
    import h5py

    raw = RawFile(path, "hdf5")
    cut = truncation(path)
    if cut is not None:
        raise ParameterError(path, f"not a readable HDF5 file ({cut})")
    try:
        with h5py.File(path, "r") as fh:
            for key in ("sample_rate", "start_time"):
                if key in fh.attrs:
                    raw.attrs[key] = float(np.asarray(fh.attrs[key]).ravel()[0])

            def visit(name, obj):
                if not isinstance(obj, h5py.Dataset) or obj.ndim != 1:
                    return
                if obj.dtype.kind not in "fiub":
                    return
                unit = _attr_text(obj.attrs.get("units", obj.attrs.get("unit")))
                raw.channels[name] = RawChannel(name, np.asarray(obj[()], dtype=float), unit)

            fh.visititems(visit)
    except (OSError, KeyError, RuntimeError, ValueError, TypeError) as exc:
        # a damaged file: h5py raises KeyError/RuntimeError for broken objects inside it
        raise ParameterError(path, f"not a readable HDF5 file ({exc})") from None
    if not raw.channels:
        raise ParameterError(path, "no 1-d numeric datasets (channels) in the HDF5 file")
    return raw


def _tdms_unscaled(channel, group, tdms_file, data: np.ndarray) -> bool:
    from nptdms.scaling import get_scaling

    if data.dtype.kind in "iu":
        return True
    props = channel.properties
    declared = any(k.startswith("NI_Scale[") for k in props) or bool(
        props.get("NI_Number_Of_Scales", 0)
    )
    if declared and props.get("NI_Scaling_Status", "unscaled") == "unscaled":
        return get_scaling(props, group.properties, tdms_file.properties) is None
    return False


def _read_tdms(path: str) -> RawFile:
    with _nptdms_logs_to_caller():
        return _tdms_channels(path)


@contextlib.contextmanager
def _nptdms_logs_to_caller():
    """npTDMS's console handler is detached while a file is read.

    npTDMS logs the damage it reads past (a short last segment, ...) through a handler of
    its own, bound to the ``sys.stderr`` of the moment it was imported; its lines would
    stand beside the command's one error line (and, where that stream has been replaced
    and closed since, as a logging traceback). Detached, the records reach the caller's
    logging like any library's: the command line folds them into its error line, or shows
    them after a successful run.
    """
    from nptdms import log

    manager = getattr(log, "log_manager", None)
    handler = getattr(manager, "console_handler", None)
    loggers = [lg for lg in getattr(manager, "loggers", {}).values() if handler in lg.handlers]
    for logger in loggers:
        logger.removeHandler(handler)
    try:
        yield
    finally:
        for logger in loggers:
            logger.addHandler(handler)


def _tdms_channels(path: str) -> RawFile:
    from nptdms import TdmsFile

    raw = RawFile(path, "tdms")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)
            tdms = TdmsFile.read(path)
    except Exception as exc:  # npTDMS raises plain ValueError/KeyError/struct errors
        raise ParameterError(path, f"not a readable TDMS file ({exc})") from None
    for group in tdms.groups():
        for channel in group.channels():
            data = channel[:]
            if not isinstance(data, np.ndarray) or data.ndim != 1 or data.dtype.kind not in "fiu":
                continue  # strings, timestamps, DAQmx multi-scaler dictionaries
            props = channel.properties
            unit = _attr_text(props.get("unit_string"))
            try:
                time = np.asarray(channel.time_track(), dtype=float)
            except (KeyError, ValueError):
                time = None
            name = f"{group.name}/{channel.name}"
            raw.channels[name] = RawChannel(
                name,
                data.astype(float),
                unit if unit else None,
                time=time,
                unscaled=_tdms_unscaled(channel, group, tdms, data),
            )
    if not raw.channels:
        raise ParameterError(path, "no numeric channels in the TDMS file")
    return raw


def _uff_sets(path: str) -> list[dict]:
    import pyuff

    check_uff_complete(path, [])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)
            uff = pyuff.UFF(path)
            types = list(np.atleast_1d(dataset_types(uff)))
            sets = read_datasets(uff) if types else []
            del uff
            gc.collect()
    except Exception as exc:  # pyuff raises bare Exception
        raise ParameterError(path, f"not a readable universal file ({exc})") from None
    if isinstance(sets, dict):
        sets = [sets]
    check_uff_complete(path, [s for s in sets if s.get("type") == 58])
    out = [s for s in sets if s.get("type") == 58]
    if not out:
        raise ParameterError(path, "no dataset 58 (function at nodal DOF) in the universal file")
    return out


def _uff_label(value) -> str | None:
    text = _attr_text(value)
    if text is None:
        return None
    text = text.strip()
    return None if text in ("", "NONE") else text


def _uff_name(s: dict, k: int) -> str:
    name = _uff_label(s.get("id1"))
    if name is None:
        name = f"node{s.get('rsp_node', k)}_dir{s.get('rsp_dir', 0)}"
    return name


#: UFF 58 function types on a time abscissa (1 time response, 0 general/unknown).
_UFF_TIME_TYPES = (0, 1)


def _uff_is_time(s: dict) -> bool:
    spec = int(s.get("abscissa_spec_data_type", 0))
    if spec == 17:
        return True
    if spec == 18:
        return False
    return int(s.get("func_type", 0)) in _UFF_TIME_TYPES


def _read_uff(path: str) -> RawFile:
    sets = _uff_sets(path)
    raw = RawFile(path, "uff")
    n_freq = 0
    for k, s in enumerate(sets):
        if not _uff_is_time(s):
            n_freq += 1
            continue
        name = _uff_name(s, k)
        if name in raw.channels:
            name = f"{name} ({k + 1})"
        data = np.asarray(s["data"])
        if np.iscomplexobj(data):
            raise ParameterError(path, f"{name}: complex data on a time abscissa")
        raw.channels[name] = RawChannel(
            name,
            data.astype(float),
            _uff_label(s.get("ordinate_axis_units_lab")),
            time=np.asarray(s["x"], dtype=float),
            time_unit=_uff_label(s.get("abscissa_axis_units_lab")) or "s",
        )
    if not raw.channels:
        raise ParameterError(
            path,
            f"holds {n_freq} frequency-domain function(s) (FRFs) and no time series; "
            "read FRFs with creepgroan.io.measurements.read_frf",
        )
    return raw


def _mat_text(value) -> str | None:
    value = np.asarray(value)
    if value.dtype.kind in "US" and value.size == 1:
        return str(value.ravel()[0]).strip()
    if value.dtype.kind == "O" and value.size == 1:
        return _mat_text(value.ravel()[0])
    return None


def _read_mat(path: str) -> RawFile:
    try:
        data = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    except NotImplementedError:  # a v7.3 file: HDF5 inside
        raw = _read_hdf5(path)
        raw.format = "mat"
        return raw
    except Exception as exc:  # scipy.io raises many kinds on a damaged file
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ParameterError(path, f"not a readable MATLAB file ({reason})") from None
    units = {}
    table = data.get("units")
    if table is not None and hasattr(table, "_fieldnames"):
        units = {f: _mat_text(getattr(table, f)) for f in table._fieldnames}
    raw = RawFile(path, "mat")
    for key in ("sample_rate", "start_time"):
        value = np.asarray(data.get(key, np.array([])))
        if value.size == 1 and value.dtype.kind in "fiu":
            raw.attrs[key] = float(value.ravel()[0])
    for name, value in data.items():
        if name.startswith("__") or name in ("units", "sample_rate", "start_time"):
            continue
        arr = np.asarray(value)
        if arr.ndim != 1 or arr.size < 2 or arr.dtype.kind not in "fiub":
            continue
        unit = units.get(name) or _mat_text(data.get(f"{name}_units", np.array([])))
        raw.channels[name] = RawChannel(name, arr.astype(float), unit)
    if not raw.channels:
        raise ParameterError(path, "no numeric vectors (channels) in the MATLAB file")
    return raw


def _read_netcdf(path: str) -> RawFile:

    ds = read_netcdf(path)
    if "time" not in ds.dims:
        raise ParameterError(path, "the NetCDF file has no time dimension")
    raw = RawFile(path, "netcdf")
    t = ds["time"]
    raw.channels["time"] = RawChannel(
        "time", np.asarray(t.values, dtype=float), _attr_text(t.attrs.get("units")) or "s"
    )
    for name, var in ds.data_vars.items():
        if var.dims != ("time",) or var.dtype.kind not in "fiu":
            continue
        raw.channels[str(name)] = RawChannel(
            str(name), np.asarray(var.values, dtype=float), _attr_text(var.attrs.get("units"))
        )
    return raw


_READERS = {
    "csv": _read_csv,
    "hdf5": _read_hdf5,
    "tdms": _read_tdms,
    "uff": _read_uff,
    "mat": _read_mat,
    "netcdf": _read_netcdf,
}


def read_raw(path: str | Path, format: str | None = None) -> RawFile:
    """Read every channel of a measurement file as stored (no channel map, no conversion).

    Parameters
    ----------
    path : str or Path
    format : str, optional
        One of :data:`FORMATS`; default from the suffix.

    Returns
    -------
    RawFile
    """
    fmt = detect_format(path, format)
    p = Path(path)
    if not p.is_file():
        raise ParameterError(str(path), "no such file")
    return _READERS[fmt](str(path))


def read_measurement(
    path: str | Path,
    channels: ChannelMap | str | Path | None = None,
    *,
    format: str | None = None,
    require: tuple[str, ...] | list[str] = (),
) -> xr.Dataset:
    """Read a measurement file into the canonical container.

    Parameters
    ----------
    path : str or Path
        A CSV, HDF5, TDMS, UFF 58/58b or NetCDF file (see the module docstring).
    channels : ChannelMap, str or Path, optional
        The channel map or its TOML file; default: canonical names as they are.
    format : str, optional
        Override the format guessed from the suffix.
    require : sequence of str, optional
        Canonical quantities that must be present (e.g. ``("torsion_angle",)``).

    Returns
    -------
    xarray.Dataset
        See :func:`to_measurement`.

    Raises
    ------
    ParameterError
        Any of the checks in the module docstring.
    """
    cmap = load_channel_map(channels) if isinstance(channels, str | Path) else channels
    ds = to_measurement(read_raw(path, format), cmap)
    if require:
        require_channels(ds, require)
    return ds


# ---------------------------------------------------------------------------------------------
# frequency-domain functions


def read_frf(path: str | Path) -> xr.Dataset:
    """Frequency-domain functions (FRFs, spectra) of a UFF 58/58b file on one frequency axis.

    Parameters
    ----------
    path : str or Path
        A universal file (``.uff``, ``.unv``).

    Returns
    -------
    xarray.Dataset
        Dim ``frequency`` [Hz]; one complex variable per function, named by its ID line 1,
        with ``units`` (ordinate over denominator label, e.g. ``"m/s^2/N"``), ``function_type``,
        ``response_node``, ``response_direction``, ``reference_node``, ``reference_direction``.

    Raises
    ------
    ParameterError
        Unreadable file, no frequency-domain function, functions on different frequency
        axes, NaN values, a non-increasing axis.
    """
    path = str(path)
    if not Path(path).is_file():
        raise ParameterError(path, "no such file")
    sets = [s for s in _uff_sets(path) if not _uff_is_time(s)]
    if not sets:
        raise ParameterError(path, "no frequency-domain function (FRF) in the universal file")
    f = np.asarray(sets[0]["x"], dtype=float)
    unit = _uff_label(sets[0].get("abscissa_axis_units_lab")) or "Hz"
    f = convert_values(f, unit, "Hz", f"{path}: frequency", "a frequency")
    if f.size < 2 or np.any(np.diff(f) <= 0):
        raise ParameterError(path, "the frequency axis is not strictly increasing")
    data_vars = {}
    for k, s in enumerate(sets):
        name = _uff_name(s, k)
        if name in data_vars:
            name = f"{name} ({k + 1})"
        fk = convert_values(
            np.asarray(s["x"], dtype=float),
            _uff_label(s.get("abscissa_axis_units_lab")) or "Hz",
            "Hz",
            f"{path}: {name}",
            "a frequency",
        )
        if fk.shape != f.shape or not np.allclose(fk, f, rtol=1e-9, atol=0):
            raise ParameterError(f"{path}: {name}", "is on a different frequency axis")
        values = np.asarray(s["data"])
        _check_finite(f"{path}: {name}", values.real + values.imag, f)
        num = _uff_label(s.get("ordinate_axis_units_lab")) or ""
        den = _uff_label(s.get("orddenom_axis_units_lab"))
        units = f"({num})/({den})" if den and num else (num or "1")
        data_vars[name] = (
            "frequency",
            values.astype(complex),
            {
                "units": units,
                "function_type": int(s.get("func_type", 0)),
                "response_node": int(s.get("rsp_node", 0)),
                "response_direction": int(s.get("rsp_dir", 0)),
                "reference_node": int(s.get("ref_node", 0)),
                "reference_direction": int(s.get("ref_dir", 0)),
            },
        )
    return xr.Dataset(
        data_vars,
        coords={"frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"})},
        attrs={"source": path, "format": "uff", "creepgroan_kind": "frf"},
    )
