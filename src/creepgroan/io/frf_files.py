"""FRF files: universal file format dataset 58 / 58b (pyuff) and the thesis' CSV.

UFF 58 ("function at nodal DOF"), as written here: function type 4 (frequency response
function), complex double-precision ordinate, abscissa in Hz (specific data type 18, evenly
spaced when the frequencies are), ordinate numerator of specific data type 8 / 11 / 12
(displacement / velocity / acceleration) with its units label (``m``, ``m/s``, ``m/s^2``),
denominator 13 (excitation force, ``N``). When reading, the response kind comes from the
ordinate's specific data type (or, failing that, from the dimension of its units label), and
labelled units are converted to SI with pint (``g`` as an acceleration unit is the standard
gravity, not the gram); an FRF of unknown kind is taken as a velocity FRF unless ``response``
says otherwise.

CSV (the thesis' style): one header row ``frequency [Hz],real,imag`` (the frequency also in
``rad/s``; ``real`` and ``imag`` may carry the FRF unit, e.g. ``real [m/s^2/N]``, which sets
the response kind; a ``coherence`` column is optional), then one row per frequency.

Both readers return the FRF Dataset of :mod:`creepgroan.identify.frf`; every problem is a
:class:`~creepgroan.errors.ParameterError` located in the file. Writers are atomic (a
temporary file beside the target, then a rename).
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import re
import uuid
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io._uff import dataset_types, read_datasets, write_datasets
from creepgroan.io.frf_dataset import FRF_UNITS, RESPONSES, frf_dataset
from creepgroan.io.units import unit_registry

__all__ = [
    "UFF_SUFFIXES",
    "list_uff58",
    "read_frf",
    "read_frf_csv",
    "read_uff58",
    "write_frf_csv",
    "write_uff58",
]

#: File name endings read as universal files.
UFF_SUFFIXES = (".uff", ".unv", ".uf", ".58")

_SPEC_TYPE = {"displacement": 8, "velocity": 11, "acceleration": 12}
_KIND_OF_SPEC = {v: k for k, v in _SPEC_TYPE.items()}
_RESPONSE_UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}


def _atomic_write(path: Path, write) -> Path:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(str(path), f"directory {str(parent)!r} does not exist")
    if path.is_dir():
        raise ParameterError(str(path), "is a directory; give a file name")
    tmp = parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial{path.suffix}"
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return path


def _frf_kind(ds: xr.Dataset) -> str:
    kind = ds.attrs.get("response", "velocity")
    if kind not in FRF_UNITS:
        raise ParameterError(
            "response", f"unknown response {kind!r} (allowed: {', '.join(RESPONSES)})"
        )
    return kind


# --------------------------------------------------------------------------- UFF 58


def write_uff58(
    path,
    ds: xr.Dataset,
    *,
    description: str = "creepgroan FRF",
    response_node: int = 1,
    response_direction: int = 3,
    reference_node: int = 1,
    reference_direction: int = 3,
    binary: bool = False,
    append: bool = False,
) -> Path:
    """Write an FRF Dataset as one UFF dataset 58 (function type 4, complex, Hz).

    Parameters
    ----------
    path : str or Path
        Target file (``.uff``).
    ds : xarray.Dataset
        An FRF Dataset (:func:`creepgroan.io.frf_dataset.frf_dataset`).
    description : str
        ID line 1 (at most 80 characters).
    response_node, response_direction, reference_node, reference_direction : int
        DOF identification (record 6; direction 3 = +Z translation).
    binary : bool
        Write the binary variant 58b.
    append : bool
        Add to an existing file instead of replacing it (not atomic then).

    Returns
    -------
    Path
    """
    import pyuff

    path = Path(path)
    kind = _frf_kind(ds)
    f = np.asarray(ds.frequency.values, dtype=float)
    h = np.asarray(ds.frf.values, dtype=complex)
    if f.size < 2:
        raise ParameterError("frf", "needs at least 2 frequencies")
    steps = np.diff(f)
    even = bool(np.allclose(steps, steps[0], rtol=1e-9, atol=0.0))
    dset = {
        "type": 58,
        "binary": int(bool(binary)),
        "id1": (description or "NONE")[:80],
        "id2": f"{kind} per force"[:80],
        "id3": "NONE",
        "id4": "NONE",
        "id5": "NONE",
        "func_type": 4,
        "func_id": 1,
        "ver_num": 0,
        "load_case_id": 0,
        "rsp_ent_name": "pad",
        "rsp_node": int(response_node),
        "rsp_dir": int(response_direction),
        "ref_ent_name": "hammer",
        "ref_node": int(reference_node),
        "ref_dir": int(reference_direction),
        "abscissa_spacing": int(even),
        "abscissa_spec_data_type": 18,
        "abscissa_axis_lab": "frequency",
        "abscissa_axis_units_lab": "Hz",
        "ordinate_spec_data_type": _SPEC_TYPE[kind],
        "ordinate_axis_lab": kind,
        "ordinate_axis_units_lab": _RESPONSE_UNIT[kind],
        "orddenom_spec_data_type": 13,
        "orddenom_axis_lab": "force",
        "orddenom_axis_units_lab": "N",
        "z_axis_spec_data_type": 0,
        "x": f,
        "data": h,
    }

    def write(target: Path, mode: str = "new") -> None:
        if mode == "new":
            # pyuff 2.5's binary writer reopens the file with "wb" in overwrite mode and
            # loses the header it has just written: start from an empty file and add.
            target.write_bytes(b"")
            mode = "add"
        # pyuff leaves a file handle to the garbage collector in binary mode (ResourceWarning).
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)
            try:
                write_datasets(pyuff.UFF(str(target)), dset, mode=mode)
            except Exception as exc:  # pyuff raises bare Exceptions
                raise ParameterError(
                    str(path), f"cannot write the universal file ({exc})"
                ) from None

    if append and path.exists():
        write(path, "add")
        return path
    return _atomic_write(path, write)


def check_uff_complete(path, sets: list[dict]) -> None:
    """Refuse a universal file that ends inside a dataset or lost values of one.

    pyuff reads what it can: a dataset cut off before its closing ``-1`` line
    disappears, one with missing value lines comes back shorter than its header's
    number of points. Both are truncated files, not data.
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ParameterError(str(path), f"cannot read ({exc.strerror})") from None
    body = raw.rstrip()
    if body and not body.endswith(b"-1"):
        raise ParameterError(
            str(path),
            "ends inside a dataset (no closing -1 line at its end): the file is truncated",
        )
    for i, d in enumerate(sets):
        n = d.get("num_pts")
        have = np.size(d.get("data", ()))
        if n is not None and int(n) != have:
            raise ParameterError(
                f"{path}: dataset {d.get('type', '?')} [{i}]",
                f"holds {have} of the {int(n)} values its header announces: the file is "
                "truncated or damaged",
            )


def _uff_sets(path: Path) -> list[dict]:
    import pyuff

    if not path.is_file():
        raise ParameterError(str(path), "no such file")
    check_uff_complete(path, [])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            uff = pyuff.UFF(str(path))
            types = list(dataset_types(uff))
            idx = [i for i, t in enumerate(types) if int(t) == 58]
            if not idx:
                raise ParameterError(
                    str(path), f"no dataset 58 (FRF) in this universal file (datasets: {types})"
                )
            sets = read_datasets(uff, idx)
    except ParameterError:
        raise
    except Exception as exc:  # pyuff raises bare Exceptions
        raise ParameterError(str(path), f"not a readable universal file ({exc})") from None
    sets = sets if isinstance(sets, list) else [sets]
    check_uff_complete(path, sets)
    return sets


def _label(value) -> str:
    text = str(value or "").strip()
    return "" if text.upper() == "NONE" else text


def _describe(i: int, dset: dict) -> str:
    name = _label(dset.get("id1")) or "?"
    return (
        f"[{i}] {name} (function type {dset.get('func_type')}, response node "
        f"{dset.get('rsp_node')} dir {dset.get('rsp_dir')}, reference node {dset.get('ref_node')})"
    )


def list_uff58(path) -> list[str]:
    """One line per dataset 58 of a universal file (index, ID line 1, function type, DOFs)."""
    return [_describe(i, d) for i, d in enumerate(_uff_sets(Path(path)))]


def _unit_factor(where: str, unit: str, target: str) -> float:

    ureg = unit_registry()
    text = re.sub(r"(?<![A-Za-z_])g(?![A-Za-z_0-9])", "g0", unit)  # accelerometer g
    try:
        return float(ureg.Quantity(1.0, text).to(target).magnitude)
    except Exception as exc:
        raise ParameterError(where, f"unit {unit!r} does not convert to {target} ({exc})") from None


def _kind_from_unit(unit: str) -> str | None:
    for kind in ("acceleration", "velocity", "displacement"):
        try:
            _unit_factor("", unit, FRF_UNITS[kind])
        except ParameterError:
            continue
        return kind
    return None


def read_uff58(path, index: int | None = None, *, response: str | None = None) -> xr.Dataset:
    """Read one FRF (dataset 58, function type 4) from a universal file.

    Parameters
    ----------
    path : str or Path
    index : int, optional
        Which dataset 58 (0-based, in file order; see :func:`list_uff58`). Needed when the
        file holds several FRFs.
    response : {"displacement", "velocity", "acceleration"}, optional
        Response kind when the file does not say (or to override it).

    Returns
    -------
    xarray.Dataset
        FRF in SI units per newton, frequency in Hz.
    """
    path = Path(path)
    sets = _uff_sets(path)
    frfs = [i for i, d in enumerate(sets) if int(d.get("func_type", -1)) == 4]
    if index is None:
        if len(frfs) != 1:
            listing = "; ".join(_describe(i, sets[i]) for i in range(len(sets)))
            raise ParameterError(
                str(path),
                f"{len(frfs)} FRFs (function type 4) in the file; choose one by index: {listing}",
            )
        index = frfs[0]
    if not 0 <= index < len(sets):
        raise ParameterError(f"{path}: index", f"must lie in [0, {len(sets) - 1}], got {index}")
    d = sets[index]
    where = f"{path}: dataset 58 [{index}]"
    if int(d.get("func_type", -1)) != 4:
        raise ParameterError(where, f"function type {d.get('func_type')} is not an FRF (4)")
    x = np.asarray(d.get("x"), dtype=float)
    h = np.asarray(d.get("data"))
    if not np.iscomplexobj(h):
        raise ParameterError(where, "real ordinate data; an FRF needs complex values")
    h = h.astype(complex)
    xunit = _label(d.get("abscissa_axis_units_lab"))
    if xunit and xunit.lower() not in ("hz", "1/s"):
        x = (
            x
            * _unit_factor(f"{where}: abscissa", xunit, "1/s")
            / (2 * math.pi if "rad" in xunit.lower() else 1.0)
        )
    kind = _KIND_OF_SPEC.get(int(d.get("ordinate_spec_data_type", 0) or 0))
    num = _label(d.get("ordinate_axis_units_lab"))
    den = _label(d.get("orddenom_axis_units_lab")) or "N"
    unit = f"({num})/({den})" if num else ""
    if unit and kind is None:
        kind = _kind_from_unit(unit)
    if response is not None:
        kind = response
    kind = kind or "velocity"
    if kind not in FRF_UNITS:
        raise ParameterError(
            "response", f"unknown response {kind!r} (allowed: {', '.join(RESPONSES)})"
        )
    if unit:
        h = h * _unit_factor(f"{where}: ordinate", unit, FRF_UNITS[kind])
    try:
        return frf_dataset(x, h, response=kind, estimator="from UFF 58", source=f"{path} [{index}]")
    except ParameterError as exc:
        raise exc.within(where) from None


# --------------------------------------------------------------------------- CSV

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z_0-9]*)\s*(?:\[([^\]]*)\])?\s*$")


def write_frf_csv(path, ds: xr.Dataset) -> Path:
    """Write an FRF Dataset as ``frequency [Hz],real [unit],imag [unit][,coherence]``."""
    path = Path(path)
    kind = _frf_kind(ds)
    unit = FRF_UNITS[kind]
    f = ds.frequency.values
    h = ds.frf.values
    coh = ds.coherence.values if "coherence" in ds else None
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "frequency [Hz]",
            f"real [{unit}]",
            f"imag [{unit}]",
            *(["coherence"] if coh is not None else []),
        ]
    )
    for i in range(f.size):
        row = [repr(float(f[i])), repr(float(h[i].real)), repr(float(h[i].imag))]
        if coh is not None:
            row.append(repr(float(coh[i])))
        w.writerow(row)

    def write(target: Path) -> None:
        target.write_text(buf.getvalue())

    return _atomic_write(path, write)


def read_frf_csv(path, *, response: str | None = None) -> xr.Dataset:
    """Read the thesis-style CSV ``frequency [Hz], real, imag`` (see the module docstring).

    Parameters
    ----------
    path : str or Path
    response : {"displacement", "velocity", "acceleration"}, optional
        Response kind when the columns carry no unit (default then: velocity, s/kg).

    Returns
    -------
    xarray.Dataset
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(str(path), "no such file")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(str(path), f"cannot read ({exc})") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    if len(rows) < 2:
        raise ParameterError(str(path), "needs a header row and at least one data row")
    cols: dict[str, tuple[int, str]] = {}
    for j, head in enumerate(rows[0]):
        m = _HEADER.match(head)
        if not m:
            raise ParameterError(f"{path}: header", f"column {j + 1} {head!r} is not 'name [unit]'")
        cols[m.group(1).lower()] = (j, (m.group(2) or "").strip())
    aliases = {
        "frequency": ("frequency", "freq", "f"),
        "real": ("real", "re"),
        "imag": ("imag", "im", "imaginary"),
    }
    found = {}
    for key, names in aliases.items():
        hit = next((cols[n] for n in names if n in cols), None)
        if hit is None:
            raise ParameterError(
                f"{path}: header", f"missing column {key!r} (expected 'frequency [Hz],real,imag')"
            )
        found[key] = hit
    ncol = len(rows[0])
    try:
        data = np.array([[float(c) for c in r] for r in rows[1:]], dtype=float)
    except ValueError as exc:
        raise ParameterError(str(path), f"non-numeric value ({exc})") from None
    if data.shape[1:] != (ncol,):
        raise ParameterError(str(path), f"every row needs {ncol} values")
    bad = ~np.all(np.isfinite(data), axis=1)
    if bad.any():
        raise ParameterError(str(path), f"NaN or inf in data row {int(np.flatnonzero(bad)[0]) + 1}")
    j, funit = found["frequency"]
    f = data[:, j]
    if funit and funit.lower() != "hz":
        f = (
            f
            * _unit_factor(f"{path}: frequency", funit, "1/s")
            / (2 * math.pi if "rad" in funit.lower() else 1.0)
        )
    (jr, ur), (ji, ui) = found["real"], found["imag"]
    if ur != ui:
        raise ParameterError(f"{path}: header", f"real [{ur}] and imag [{ui}] need the same unit")
    kind = _kind_from_unit(ur) if ur else None
    if ur and kind is None:
        raise ParameterError(
            f"{path}: header",
            f"unit {ur!r} is not an FRF per force ({', '.join(FRF_UNITS.values())})",
        )
    kind = response or kind or "velocity"
    h = data[:, jr] + 1j * data[:, ji]
    if ur:
        h = h * _unit_factor(f"{path}: real", ur, FRF_UNITS[kind])
    coh = data[:, cols["coherence"][0]] if "coherence" in cols else None
    try:
        return frf_dataset(
            f, h, response=kind, coherence=coh, estimator="from CSV", source=str(path)
        )
    except ParameterError as exc:
        raise exc.within(str(path)) from None


def read_frf(path, *, index: int | None = None, response: str | None = None) -> xr.Dataset:
    """Read an FRF from a universal file (``.uff``, ``.unv``, ``.uf``, ``.58``) or a CSV.

    Parameters
    ----------
    path : str or Path
    index : int, optional
        Which dataset 58 of a universal file.
    response : str, optional
        Response kind if the file does not say.

    Returns
    -------
    xarray.Dataset
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in UFF_SUFFIXES:
        return read_uff58(path, index, response=response)
    if suffix in (".csv", ".txt"):
        if index is not None:
            raise ParameterError("index", "a CSV file holds one FRF; no index")
        return read_frf_csv(path, response=response)
    raise ParameterError(
        str(path), f"unknown FRF file type {suffix!r} (allowed: {', '.join(UFF_SUFFIXES)}, .csv)"
    )
