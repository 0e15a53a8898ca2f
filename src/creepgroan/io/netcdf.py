"""Results as files, written atomically (temporary file, then rename).

:func:`write_netcdf` chooses the format by the file's suffix:

* ``.nc``, ``.nc4`` (and any other): NetCDF-4 following the CF conventions 1.10: the global
  attributes ``Conventions``, ``title``, ``history`` (when and by which command line the file
  was made), ``date_created``, ``source`` (the creepgroan version) and the model as TOML
  (``model_toml``) where the result has a model; ``units`` and ``long_name`` on every
  variable; every numeric variable of more than :data:`COMPRESS_MIN` values compressed
  (the shuffle filter, then gzip at :data:`GZIP_LEVEL`), losslessly unless
  :data:`SIGNIFICANT_DIGITS` is set (``--significant-digits N``): then the compressed float
  data variables keep N significant decimal digits (BitRound, with the quantization
  attributes of CF 1.11, section 8.4; coordinates stay exact).
* ``.csv``: one table, one column ``name [unit]`` per variable: a time series one row per
  sample, a map in long form (one row per grid point, the coordinates as columns);
  variables on other dimensions are left out and named in the ``#`` header lines, which also
  hold the attributes. The rig-file reader (:mod:`creepgroan.io.measurements`) reads it back.
* ``.mat``: MATLAB (scipy.io, format 5, compressed): every variable and coordinate as a
  MATLAB variable (names made valid identifiers), with the structs ``units``,
  ``long_names``, ``dims`` and ``attrs``.

Every NetCDF file is written by one code path: the result is taken apart into a
:class:`~creepgroan._dataset.DatasetDescription` (a simulation hands one over directly),
which gets the attributes above (:func:`netcdf_ready`); a description of numbers is then
written through h5netcdf's own API, the same calls xarray's writer makes with that engine
(without importing xarray and pandas, which would take most of the start-up time of
``creepgroan simulate --out x.nc``), anything else (text, times, a re-written file's
encodings) by xarray's writer.

The command line and the model of the running command come from :data:`PROVENANCE`
(set by the CLI); outside the CLI ``history`` is the interpreter's ``sys.argv``.
"""

from __future__ import annotations

import contextlib
import contextvars
import datetime
import gc
import math
import os
import re
import shlex
import sys
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from creepgroan._dataset import DatasetDescription, Variable
from creepgroan._version import __version__
from creepgroan.errors import ParameterError
from creepgroan.io._hdf5 import truncation

if TYPE_CHECKING:
    import xarray as xr

ENGINE = "h5netcdf"

#: The conventions the NetCDF files follow.
CONVENTIONS = "CF-1.10"

#: Numeric variables with more values than this are compressed.
COMPRESS_MIN = 1024

#: What the running command knows of itself: ``{"history": command line, "model_toml":
#: callable returning the model's TOML or None}`` (set by the CLI for one command).
PROVENANCE: contextvars.ContextVar[dict | None] = contextvars.ContextVar(
    "creepgroan_provenance", default=None
)

#: Units and long names of variables that do not say them themselves (by name).
KNOWN: dict[str, tuple[str, str]] = {
    "time": ("s", "time"),
    "speed": ("rad/s", "motor speed Omega_0"),
    "pressure": ("bar", "brake pressure"),
    "normal_force": ("N", "normal force"),
    "frequency": ("Hz", "frequency"),
    "region": ("1", "region of the map of creep groan (1: I, 2: II, 3: III, 4: slip oscillation)"),
    "mode": ("1", "mode number"),
    "case": ("1", "case"),
    "variant": ("1", "variant"),
}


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


def _model_toml(attrs: dict) -> str | None:
    for key in ("model_toml", "model"):
        if isinstance(attrs.get(key), str) and "[" in attrs[key]:
            return None  # the result carries it already
    if any(str(k).startswith("model_toml.") for k in attrs):
        return None
    source = (PROVENANCE.get() or {}).get("model_toml")
    return source() if callable(source) else source


def _history() -> str:
    line = (PROVENANCE.get() or {}).get("history")
    if line is None:
        line = " ".join(shlex.quote(a) for a in sys.argv)
    return line


_MAP_AXES = ("speed", "pressure", "normal_force")


def _described(ds: xr.Dataset | DatasetDescription) -> DatasetDescription:
    """``ds`` as a :class:`~creepgroan._dataset.DatasetDescription` of its own (a copy)."""
    if isinstance(ds, DatasetDescription):
        return ds.copy()
    return DatasetDescription.from_xarray(ds)


def with_provenance(ds: xr.Dataset | DatasetDescription):
    """``ds`` with the CF attributes of the module docstring added (a copy; values kept).

    Variables without ``units`` get them from :data:`KNOWN`; ``"1"`` when they hold flags,
    integers, text or a fraction; the units their long name states in brackets (variables
    of mixed units: an envelope's corners, polynomial coefficients). Without ``long_name``,
    their name in words. The map loads
    (``pressure`` or ``normal_force`` beside the other) are made coordinates.

    An ``xarray.Dataset`` gives a Dataset, a
    :class:`~creepgroan._dataset.DatasetDescription` a description: every writer takes its
    attributes from here.
    """
    out = _provenance(_described(ds))
    return out if isinstance(ds, DatasetDescription) else out.to_xarray()


def _provenance(out: DatasetDescription) -> DatasetDescription:
    """:func:`with_provenance` on a description of its own (changed in place, returned)."""
    original = dict(out.attrs)
    data_vars = out.data_vars
    for load in ("pressure", "normal_force"):
        # on a map's axes (normal_force over pressure): a coordinate of the other load
        var = data_vars.get(load)
        if var is not None and var.ndim >= 1 and set(var.dims) <= set(_MAP_AXES):
            out.set_coords([load])
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0)
    stamp = now.isoformat().replace("+00:00", "Z")
    history = f"{stamp} {_history()}"
    if original.get("history"):
        history = f"{original['history']}\n{history}"
    out.attrs.update(
        {
            "Conventions": CONVENTIONS,
            "history": history,
            "date_created": original.get("date_created", stamp),
            "source": f"creepgroan {__version__}",
        }
    )
    out.attrs.setdefault("title", str(original.get("model_name", "")) or "creepgroan result")
    toml = _model_toml(original)
    if toml:
        out.attrs["model_toml"] = toml
    for name, var in out.variables.items():
        known = KNOWN.get(str(name))
        if "units" not in var.attrs and not _has_time_encoding(var):
            stated = re.findall(r"\[([^\]]+)\]", str(var.attrs.get("long_name", "")))
            if known is not None:
                var.attrs["units"] = known[0]
            elif var.dtype.kind in "biuUSO" or str(name).endswith(("_fraction", "_ratio")):
                var.attrs["units"] = "1"
            elif stated:  # mixed units, as its long name states them (polynomial coefficients)
                var.attrs["units"] = "; ".join(stated)
        if "long_name" not in var.attrs:
            var.attrs["long_name"] = known[1] if known else str(name).replace("_", " ")
    return out


def _has_time_encoding(var) -> bool:
    return var.dtype.kind in "mM"


def _encodable(out: DatasetDescription) -> DatasetDescription:
    """Flags (bool) as int8 with CF flag attributes; bool attributes as int, None dropped
    (in place, returned)."""
    for name, var in out.variables.items():
        if var.dtype == bool:
            attrs = dict(var.attrs)
            attrs.update(
                {"flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "false true"}
            )
            attrs["creepgroan_dtype"] = "bool"
            out.variables[name] = Variable(var.dims, var.values.astype(np.int8), attrs)
    for key, value in list(out.attrs.items()):
        if isinstance(value, bool):
            out.attrs[key] = int(value)
        elif value is None:
            del out.attrs[key]
    return out


#: Significant decimal digits the NetCDF writer keeps of every compressed float variable
#: (``None``: all, losslessly); set by ``--significant-digits`` for one command.
SIGNIFICANT_DIGITS: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "creepgroan_significant_digits", default=None
)

#: gzip level of the NetCDF variables (after the shuffle filter; higher levels gain < 1 %).
GZIP_LEVEL = 6

#: The quantization container variable (CF 1.11, section 8.4).
QUANTIZATION_VARIABLE = "quantization_info"


def significant_bits(digits: int) -> int:
    """Mantissa bits that keep ``digits`` significant decimal digits under BitRound.

    Rounding to ``nsb`` bits errs by at most ``2^-(nsb+1)`` relatively, which stays below
    half a unit of the ``digits``-th digit, ``0.5 10^-digits``, for ``nsb >= digits log2 10``.
    """
    if isinstance(digits, bool) or not isinstance(digits, int) or not 1 <= digits <= 15:
        raise ParameterError(
            "--significant-digits", f"expected an integer from 1 to 15, got {digits!r}"
        )
    return min(52, math.ceil(digits * math.log2(10)))


def bitround(values: np.ndarray, nsb: int) -> np.ndarray:
    """BitRound (Kloewer et al. 2021): round the mantissa to ``nsb`` bits, ties to even.

    The dropped bits become zeros, which the shuffle filter and gzip then store in almost
    nothing. NaN and infinities pass unchanged; float32 and float64 only.
    """
    a = np.array(values, copy=True)
    kind = {np.dtype(np.float64): (np.uint64, 52), np.dtype(np.float32): (np.uint32, 23)}
    utype, mbits = kind[a.dtype]
    drop = mbits - min(nsb, mbits)
    if drop <= 0:
        return a
    bits = a.view(utype)
    one = utype(1)
    half_minus_one = utype((1 << (drop - 1)) - 1)
    mask = ~utype((1 << drop) - 1)
    keep = np.isfinite(a)
    odd = (bits >> utype(drop)) & one
    rounded = (bits + half_minus_one + odd) & mask
    bits[keep] = rounded[keep]
    return a


def _compressible(var) -> bool:
    return var.dtype.kind in "fiub" and var.size > COMPRESS_MIN


def _quantized(out: DatasetDescription, digits: int) -> DatasetDescription:
    """The compressed float data variables (not coordinates) BitRounded, with the CF 1.11
    quantization attributes (in place, returned)."""
    nsb = significant_bits(digits)
    done = False
    for name, var in out.data_vars.items():
        if var.dtype.kind == "f" and var.dtype.itemsize in (4, 8) and _compressible(var):
            attrs = dict(var.attrs)
            attrs.update({"quantization": QUANTIZATION_VARIABLE, "quantization_nsb": nsb})
            out.variables[name] = Variable(var.dims, bitround(var.values, nsb), attrs)
            done = True
    if done:
        out.variables[QUANTIZATION_VARIABLE] = Variable(
            (),
            np.int8(0),
            {
                "algorithm": "bitround",
                "implementation": f"creepgroan {__version__}",
                "long_name": f"quantization: {digits} significant decimal digits kept",
            },
        )
        out.attrs["Conventions"] = "CF-1.11"
    return out


def _compression(ds: DatasetDescription) -> dict:
    return {
        name: {"compression": "gzip", "compression_opts": GZIP_LEVEL, "shuffle": True}
        for name, var in ds.variables.items()
        if _compressible(var)
    }


def netcdf_ready(ds: xr.Dataset | DatasetDescription) -> DatasetDescription:
    """What the NetCDF writer stores of ``ds``: its provenance and CF attributes
    (:func:`with_provenance`), flags as int8, and with ``--significant-digits`` the
    quantized float variables (a description of its own; values shared where unchanged)."""
    out = _encodable(_provenance(_described(ds)))
    digits = SIGNIFICANT_DIGITS.get()
    if digits is not None:
        out = _quantized(out, digits)
    return out


def _write_nc(ds: xr.Dataset | DatasetDescription, tmp: str) -> None:
    ready = netcdf_ready(ds)
    if _h5netcdf_writable(ready):
        _write_h5netcdf(ready, tmp)
    else:
        _write_xarray(ready, tmp)


def _write_xarray(ready: DatasetDescription, tmp: str) -> None:
    """xarray's NetCDF writer: for what :func:`_write_h5netcdf` does not write (text, times,
    encodings a file was read with, CF cell bounds)."""
    ready.to_xarray().to_netcdf(tmp, engine=ENGINE, encoding=_compression(ready))


#: Variable attributes that xarray's writer reads as instructions (masks, scaling, cell
#: bounds, coordinates): a dataset holding one goes through :func:`_write_xarray`.
_ENCODING_ATTRIBUTES = frozenset(
    {
        "_FillValue",
        "missing_value",
        "scale_factor",
        "add_offset",
        "dtype",
        "calendar",
        "coordinates",
        "bounds",
        "grid_mapping",
        "climatology",
        "_Unsigned",
    }
)


def _plain_attribute(value) -> bool:
    if isinstance(value, str | int | float | np.integer | np.floating):
        return not isinstance(value, bool | np.bool_)
    return isinstance(value, np.ndarray) and value.ndim <= 1 and value.dtype.kind in "iuf"


def _plain_name(name) -> bool:
    return isinstance(name, str) and name != "" and not any(c in name for c in "/ ")


def _h5netcdf_writable(ds: DatasetDescription) -> bool:
    """Whether :func:`_write_h5netcdf` writes ``ds`` as xarray's writer would: numbers
    only (flags are int8 by now), no encoding a file was read with, no attribute that
    xarray's writer would act on, plain attribute values and names."""
    if ds.encoding or "coordinates" in ds.attrs:
        return False
    if not all(_plain_name(k) and _plain_attribute(v) for k, v in ds.attrs.items()):
        return False
    for name, var in ds.variables.items():
        if var.encoding or var.dtype.kind not in "iuf" or not _plain_name(name):
            return False
        if not all(map(_plain_name, var.dims)):
            return False
        if _ENCODING_ATTRIBUTES & set(var.attrs):
            return False
        if not all(_plain_name(k) and _plain_attribute(v) for k, v in var.attrs.items()):
            return False
    return True


def _coordinates_attributes(ds: DatasetDescription) -> tuple[dict[str, str], str | None]:
    """The CF ``coordinates`` attributes of the variables, and the global one, as xarray's
    writer makes them: each variable (not a coordinate itself) names the non-dimension
    coordinates whose dimensions it has, in sorted order; those no variable names go into
    the global attribute."""
    sizes = ds.sizes
    auxiliary = {k for k in ds.coord_names if k not in sizes}
    named: dict[str, str] = {}
    written: set[str] = set()
    for name, var in ds.variables.items():
        if name in auxiliary or name in var.dims:
            continue
        mine = sorted(c for c in auxiliary if set(ds.variables[c].dims) <= set(var.dims))
        if mine:
            named[name] = " ".join(mine)
            written.update(mine)
    rest = auxiliary - written
    return named, (" ".join(sorted(rest)) if rest else None)


def _write_h5netcdf(ds: DatasetDescription, tmp: str) -> None:
    """Write a description that :func:`_h5netcdf_writable` accepts through h5netcdf, as
    xarray's writer does with the same library (engine ``h5netcdf``): global attributes,
    dimensions in order of first use, then each variable (NaN as the fill value of float
    variables, the shuffle filter and gzip on the compressed ones, none on scalars), its
    attributes and its values. xarray is not imported: this is the path that keeps
    ``creepgroan simulate --out x.nc`` quick."""
    import h5netcdf

    compression = _compression(ds)
    coordinates, global_coordinates = _coordinates_attributes(ds)
    attrs = dict(ds.attrs)
    if global_coordinates is not None:
        attrs["coordinates"] = global_coordinates
    with h5netcdf.File(tmp, "w", format="NETCDF4") as nc:
        for key, value in attrs.items():
            nc.attrs[key] = value
        for dim, n in ds.sizes.items():
            nc.dimensions[dim] = n
        for name, var in ds.variables.items():
            fill = var.dtype.type(np.nan) if var.dtype.kind == "f" else None
            kwargs = compression.get(name, {}) if var.shape else {}
            target = nc.create_variable(
                name, dimensions=var.dims, dtype=var.dtype, fillvalue=fill, **kwargs
            )
            var_attrs = dict(var.attrs)
            if name in coordinates:
                var_attrs["coordinates"] = coordinates[name]
            for key, value in var_attrs.items():
                target.attrs[key] = value
            target[...] = var.values


def _column(name, var) -> str:
    unit = var.attrs.get("units")
    return f"{name} [{unit}]" if unit not in (None, "", "1") else str(name)


def _attribute_lines(ds) -> list[str]:
    lines = []
    for key, value in ds.attrs.items():
        text = str(value).replace("\r", "")
        if "\n" in text:
            lines.append(f"# {key}:")
            lines.extend(f"#   {row}" for row in text.split("\n"))
        else:
            lines.append(f"# {key}: {text}")
    return lines


def _write_csv(ds: xr.Dataset | DatasetDescription, tmp: str) -> None:
    ds = _provenance(_described(ds)).to_xarray()  # the table is pandas' (xarray's)
    data = [n for n, v in ds.data_vars.items() if v.ndim >= 1 and v.dtype.kind in "fiub"]
    if not data:
        raise ParameterError(tmp, "nothing to write as CSV: the result has no array variables")
    dims: tuple = ("time",) if "time" in ds.dims else ds[max(data, key=lambda n: ds[n].size)].dims
    kept = [n for n in data if set(ds[n].dims) <= set(dims)]
    left = [n for n in ds.data_vars if n not in kept]
    table = ds[kept].to_dataframe().reset_index()
    header = [_column(c, ds[c]) for c in table.columns]
    lines = _attribute_lines(ds)
    if left:
        lines.append(f"# not in this table (other dimensions or text): {', '.join(map(str, left))}")
    for col in table.columns:
        if table[col].dtype == bool:
            table[col] = table[col].astype(np.int8)
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines) + "\n")
        table.to_csv(fh, index=False, header=header, float_format="%.10g", lineterminator="\n")


def _matlab_name(name: str, taken: set) -> str:
    base = re.sub(r"\W", "_", str(name)).strip("_") or "x"
    if not base[0].isalpha():
        base = "x_" + base
    base = base[:60]
    out, k = base, 1
    while out in taken:
        k += 1
        out = f"{base[:56]}_{k}"
    taken.add(out)
    return out


def _matlab_value(values):
    values = np.asarray(values)
    if values.dtype == bool:
        return values.astype(np.uint8)
    if values.dtype.kind in "mM":
        return values.astype(str)
    if values.dtype.kind == "O":
        return values.astype(str)
    return values


def _write_mat(ds: xr.Dataset | DatasetDescription, tmp: str) -> None:
    ds = _provenance(_described(ds))
    taken = {"units", "long_names", "dims", "attrs"}
    out: dict = {}
    units, long_names, dims = {}, {}, {}
    for name, var in ds.variables.items():
        key = _matlab_name(name, taken)
        out[key] = _matlab_value(var.values)
        units[key] = str(var.attrs.get("units", ""))
        long_names[key] = str(var.attrs.get("long_name", ""))
        dims[key] = ",".join(map(str, var.dims))
    attrs, names = {}, set()
    for k, v in ds.attrs.items():
        value = v.item() if isinstance(v, np.generic) else v
        if not isinstance(value, str | int | float | np.ndarray):
            value = str(value)
        attrs[_matlab_name(k, names)] = value
    out.update(units=units, long_names=long_names, dims=dims, attrs=attrs)
    import scipy.io  # only for .mat files: it loads scipy.sparse, which NetCDF does not need

    with open(tmp, "wb") as fh:
        scipy.io.savemat(fh, out, do_compression=True, long_field_names=True, oned_as="column")


#: File suffix -> writer (anything else is NetCDF-4).
WRITERS = {".csv": _write_csv, ".mat": _write_mat}


def write_netcdf(ds: xr.Dataset | DatasetDescription, path: str | Path) -> Path:
    """Write ``ds`` to ``path`` atomically: a reader never sees a half-written file.

    The format follows the suffix (``.nc``, ``.csv``, ``.mat``; see the module docstring).
    ``ds`` is an ``xarray.Dataset`` or its plain parts
    (:class:`~creepgroan._dataset.DatasetDescription`); a NetCDF file of numbers is written
    through h5netcdf without xarray (:func:`_write_h5netcdf`), the same file xarray's
    writer makes of it (which writes text, times and re-written files).
    """
    path = check_writable(path)
    write = WRITERS.get(path.suffix.lower(), _write_nc)
    # A fresh name beside the target, created with the usual permissions (umask applies).
    tmp = str(path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial")
    try:
        os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        try:
            write(ds, tmp)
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
    import xarray as xr

    try:
        hdf5 = h5py.is_hdf5(path)
    except OSError:
        hdf5 = False
    if not hdf5:
        raise ParameterError(str(path), "not a NetCDF-4 file (no HDF5 signature)")
    cut = truncation(path)
    if cut is not None:
        raise ParameterError(str(path), f"not a readable NetCDF file ({cut})")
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
