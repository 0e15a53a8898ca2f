"""Synthetic rig recordings: a simulation written as a test rig's files, with seeded noise.

The test data of the identification chapter (thesis Ch. 4, 5.3): a simulation Dataset
(``docs/dataset-schema.md``) is written as CSV, HDF5, NI TDMS, UFF 58/58b or NetCDF with the
channel names and units a rig would use, and with white Gaussian noise of a known level added,
so that every reader, signal tool and identification can be checked against the noise-free
truth.

Noise model (:func:`add_noise`): on each channel ``x`` an independent white Gaussian sequence
of standard deviation ``noise * std(x)`` (the standard deviation of the noise-free channel over
the record), or ``noise * rms(x)`` for a constant channel (a pressure or a motor speed held
fixed). "1 % noise" is ``noise=0.01``. The sequence of a channel depends only on ``seed`` and
the channel's name, not on which other channels are written.

The rig-like dataset (:func:`write_rig_recording`, :data:`RIG_LAYOUT`) is what a rig delivers:
no torsion rate (it is derived from the angle), the torsion as a strain gauge signal in
micro-strain with a strain-to-angle factor (:data:`RIG_STRAIN_FACTOR`), the pad acceleration in
``g``, the motor speed in ``rpm``, the pressure in bar; in TDMS the strain is stored as int16
ADC counts with an NI linear scaling, as a DAQ writes it. A channel map
(``channels.toml``) beside the files says which channel is what.
"""

from __future__ import annotations

import gc
import os
import uuid
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError
from creepgroan.io._uff import write_datasets
from creepgroan.io.channels import (
    CANONICAL,
    STRAIN,
    ChannelMap,
    ChannelSpec,
    TimeSpec,
    dumps_channel_map,
)
from creepgroan.io.measurements import convert_values, detect_format
from creepgroan.io.netcdf import check_writable, write_netcdf

__all__ = [
    "DEFAULT_CHANNELS",
    "RIG_LAYOUT",
    "RIG_STRAIN_FACTOR",
    "Recorded",
    "RigRecording",
    "add_noise",
    "noise_level",
    "rig_channel_map",
    "write_frf_uff",
    "write_recording",
    "write_rig_recording",
]

#: Channels written by default (those present in the Dataset), as in docs/measurements.md.
DEFAULT_CHANNELS = ("torsion_angle", "torsion_rate", "pad_acceleration", "pressure", "speed")

#: Strain-to-angle factor of the synthetic rig [rad per unit strain]: a 45 deg strain gauge
#: rosette on a shaft of length L = 0.3 m and radius r_s = 10 mm reads half the surface shear
#: strain gamma = r_s dtheta / L, so dtheta = (2 L / r_s) * strain = 60 * strain.
RIG_STRAIN_FACTOR = 60.0


@dataclass(frozen=True)
class Recorded:
    """How one quantity is recorded: the file's channel name and unit.

    Parameters
    ----------
    channel : str
        Channel name in the file (``"Pad acc"``).
    unit : str
        Unit of the stored values (pint expression; ``"g"`` on accelerations is g_n).
    """

    channel: str
    unit: str


#: The rig-like layout: canonical quantity -> recorded channel (``time`` is the time column).
RIG_LAYOUT: dict[str, Recorded] = {
    "time": Recorded("Time", "s"),
    STRAIN: Recorded("Shaft strain", "um/m"),
    "pad_acceleration": Recorded("Pad acc", "g"),
    "pressure": Recorded("Brake pressure", "bar"),
    "speed": Recorded("Motor speed", "rpm"),
}

#: TDMS group of the rig-like recording.
RIG_GROUP = "Rig"


def noise_level(values, noise: float) -> float:
    """Standard deviation of the noise added to one channel [its unit].

    Parameters
    ----------
    values : array_like
        The noise-free channel.
    noise : float
        Relative level (0.01 for 1 %).

    Returns
    -------
    float
        ``noise * std(values)``, or ``noise * rms(values)`` when the channel is constant
        (std below 1e-9 of its largest magnitude).
    """
    x = np.asarray(values, dtype=float)
    std = float(np.std(x))
    scale = float(np.max(np.abs(x))) if x.size else 0.0
    if std <= 1e-9 * scale:
        return noise * float(np.sqrt(np.mean(x**2)))
    return noise * std


def _rng(seed: int, name: str) -> np.random.Generator:
    key = [int.from_bytes(name.encode("utf-8")[:16].ljust(16, b"\0"), "little") % (2**63)]
    return np.random.default_rng([int(seed), *key])


def _check_noise(noise: float) -> float:
    x = float(noise)
    if not (np.isfinite(x) and 0.0 <= x < 1.0):
        raise ParameterError("noise", f"must lie in [0, 1) (0.01 = 1 %), got {noise!r}")
    return x


def add_noise(ds: xr.Dataset, noise: float = 0.01, seed: int = 0, channels=None) -> xr.Dataset:
    """A copy of ``ds`` with seeded white Gaussian noise on its channels.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation (or measurement) on ``time``.
    noise : float, default 0.01
        Relative noise level (module docstring), in [0, 1).
    seed : int, default 0
    channels : iterable of str, optional
        Which variables get noise; default every canonical channel present.

    Returns
    -------
    xarray.Dataset
        Same variables and attributes; attribute ``noise`` and per variable ``noise_std``
        (the standard deviation added, in its units).
    """
    level = _check_noise(noise)
    names = [n for n in CANONICAL if n in ds] if channels is None else list(channels)
    out = ds.copy()
    for name in names:
        if name not in ds:
            raise ParameterError("channels", f"the Dataset has no {name!r}")
        x = np.asarray(ds[name].values, dtype=float)
        sigma = noise_level(x, level)
        noisy = x + sigma * _rng(seed, name).standard_normal(x.shape)
        attrs = dict(ds[name].attrs)
        attrs["noise_std"] = sigma
        out[name] = (ds[name].dims, noisy, attrs)
    out.attrs["noise"] = level
    out.attrs["noise_seed"] = int(seed)
    return out


def rig_channel_map(
    layout: Mapping[str, Recorded] | None = None, strain_factor: float = RIG_STRAIN_FACTOR
) -> ChannelMap:
    """The channel map that reads a recording written with ``layout`` back.

    Parameters
    ----------
    layout : mapping, optional
        Default :data:`RIG_LAYOUT`.
    strain_factor : float
        [rad per unit strain] for a ``torsion_strain`` channel.

    Returns
    -------
    ChannelMap
    """
    layout = RIG_LAYOUT if layout is None else layout
    channels = {}
    for name, rec in layout.items():
        if name == "time":
            continue
        channels[name] = ChannelSpec(rec.channel, factor=strain_factor if name == STRAIN else None)

    time = TimeSpec(channel=layout["time"].channel) if "time" in layout else TimeSpec()
    return ChannelMap(channels, time, "synthetic rig channel map")


# ---------------------------------------------------------------------------------------------
# the recorded values


def _default_layout(ds: xr.Dataset) -> dict[str, Recorded]:
    layout = {"time": Recorded("time", "s")}
    for name in DEFAULT_CHANNELS:
        if name in ds:
            layout[name] = Recorded(name, CANONICAL[name].unit or "1")
    return layout


def _recorded_values(
    ds: xr.Dataset, layout: Mapping[str, Recorded], strain_factor: float
) -> tuple[np.ndarray, list[tuple[str, str, str, np.ndarray]]]:
    """Time [s] and (canonical, file channel, unit, values in that unit) per channel."""
    if "time" not in ds.coords:
        raise ParameterError("dataset", "has no time coordinate")
    t = np.asarray(ds["time"].values, dtype=float)
    out = []
    for name, rec in layout.items():
        if name == "time":
            continue
        if name not in CANONICAL:
            raise ParameterError(
                "layout", f"unknown quantity {name!r}; allowed: {', '.join(CANONICAL)}"
            )
        source = "torsion_angle" if name == STRAIN else name
        if source not in ds:
            raise ParameterError("layout", f"the Dataset has no {source!r} to record as {name}")
        x = np.asarray(ds[source].values, dtype=float)
        target = CANONICAL[name].unit
        if name == STRAIN:
            if not (np.isfinite(strain_factor) and strain_factor > 0):
                raise ParameterError("strain_factor", f"must be > 0, got {strain_factor!r}")
            x = x / strain_factor
        per_unit = convert_values(1.0, rec.unit, target, f"layout: {rec.channel}", name)
        out.append((name, rec.channel, rec.unit, x / float(per_unit)))
    return t, out


def _time_column(layout: Mapping[str, Recorded], t: np.ndarray) -> tuple[str, str, np.ndarray]:
    rec = layout.get("time", Recorded("time", "s"))
    per_unit = convert_values(1.0, rec.unit, "s", f"layout: {rec.channel}", "a time")
    return rec.channel, rec.unit, t / float(per_unit)


def _temp_beside(path: Path) -> Path:
    return path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.partial"


def _atomic(path: Path, write) -> Path:
    tmp = _temp_beside(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    return path


# ---------------------------------------------------------------------------------------------
# writers


def _write_csv(tmp: Path, time_col, columns) -> None:
    tname, tunit, tvals = time_col
    header = ",".join([f"{tname} [{tunit}]", *(f"{ch} [{unit}]" for _, ch, unit, _ in columns)])
    data = np.column_stack([tvals, *(v for *_, v in columns)])
    np.savetxt(tmp, data, delimiter=",", header=header, comments="", fmt="%.10g")


def _write_hdf5(tmp: Path, time_col, columns, fs: float) -> None:
    import h5py

    tname, tunit, tvals = time_col
    with h5py.File(tmp, "w") as fh:
        fh.attrs["sample_rate"] = fs
        fh.attrs["creator"] = "creepgroan.io.synthetic"
        d = fh.create_dataset(tname, data=tvals)
        d.attrs["units"] = tunit
        for _, ch, unit, values in columns:
            d = fh.create_dataset(ch, data=values)
            d.attrs["units"] = unit


def _counts(values: np.ndarray) -> tuple[np.ndarray, float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    centre = 0.5 * (lo + hi)
    slope = max(hi - lo, 1e-30 * max(abs(hi), 1.0)) / 60000.0
    counts = np.round((values - centre) / slope).astype(np.int16)
    return counts, slope, centre


def _write_tdms(tmp: Path, t, columns, group: str, counts: set, scaling: bool) -> None:
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    dt = float((t[-1] - t[0]) / (t.size - 1))
    objects = [
        RootObject({"name": "creepgroan synthetic recording"}),
        GroupObject(group, {}),
    ]
    for name, ch, unit, values in columns:
        props = {"unit_string": unit, "wf_increment": dt, "wf_start_offset": float(t[0])}
        data = values
        if name in counts:
            data, slope, centre = _counts(values)
            if scaling:
                props.update(
                    {
                        "NI_Scaling_Status": "unscaled",
                        "NI_Number_Of_Scales": 1,
                        "NI_Scale[0]_Scale_Type": "Linear",
                        "NI_Scale[0]_Linear_Slope": slope,
                        "NI_Scale[0]_Linear_Y_Intercept": centre,
                        "NI_Scale[0]_Linear_Input_Source": 0xFFFFFFFF,
                    }
                )
        objects.append(ChannelObject(group, ch, data, properties=props))
    with TdmsWriter(str(tmp)) as writer:
        writer.write_segment(objects)


def _uff58(name, unit, x, data, *, binary: bool, abscissa_unit: str, func_type: int, **extra):
    import pyuff

    spec = 17 if func_type == 1 else 18
    fields = {
        "binary": int(binary),
        "id1": name,
        "id2": "creepgroan synthetic",
        "id3": "",
        "id4": "",
        "id5": "",
        "func_type": func_type,
        "ver_num": 0,
        "load_case_id": 0,
        "rsp_ent_name": "rig",
        "rsp_node": extra.get("rsp_node", 1),
        "rsp_dir": extra.get("rsp_dir", 1),
        "ref_ent_name": "rig",
        "ref_node": extra.get("ref_node", 0),
        "ref_dir": extra.get("ref_dir", 0),
        "ord_data_type": 6 if np.iscomplexobj(data) else 4,
        "num_pts": int(x.size),
        "abscissa_spacing": 1,
        "abscissa_min": float(x[0]),
        "abscissa_inc": float((x[-1] - x[0]) / (x.size - 1)),
        "z_axis_value": 0.0,
        "abscissa_spec_data_type": spec,
        "abscissa_len_unit_exp": 0,
        "abscissa_force_unit_exp": 0,
        "abscissa_temp_unit_exp": 0,
        "abscissa_axis_units_lab": abscissa_unit,
        "ordinate_spec_data_type": 0,
        "ordinate_len_unit_exp": 0,
        "ordinate_force_unit_exp": 0,
        "ordinate_temp_unit_exp": 0,
        "ordinate_axis_units_lab": unit,
        "orddenom_spec_data_type": 0,
        "orddenom_len_unit_exp": 0,
        "orddenom_force_unit_exp": 0,
        "orddenom_temp_unit_exp": 0,
        "orddenom_axis_units_lab": extra.get("denominator_unit", ""),
        "z_axis_spec_data_type": 0,
        "z_axis_len_unit_exp": 0,
        "z_axis_force_unit_exp": 0,
        "z_axis_temp_unit_exp": 0,
        "z_axis_axis_units_lab": "",
        "data": data,
        "x": x,
        "spec_data_type": None,
    }
    return pyuff.prepare_58(**fields)


def _write_uff_sets(tmp: Path, sets: list[dict]) -> None:
    import pyuff

    # pyuff leaves a file handle of binary (58b) writes to the garbage collector; collect it
    # here, with its ResourceWarning silenced, so nothing leaks out of this call.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        uff = pyuff.UFF(str(tmp))
        write_datasets(uff, sets, mode="add")
        del uff
        gc.collect()


def _write_uff(tmp: Path, t, columns, binary: bool) -> None:
    sets = [
        _uff58(ch, unit, t, values, binary=binary, abscissa_unit="s", func_type=1, rsp_node=k + 1)
        for k, (_, ch, unit, values) in enumerate(columns)
    ]
    _write_uff_sets(tmp, sets)


def write_recording(
    ds: xr.Dataset,
    path: str | Path,
    format: str | None = None,
    *,
    noise: float = 0.01,
    seed: int = 0,
    layout: Mapping[str, Recorded] | None = None,
    strain_factor: float = RIG_STRAIN_FACTOR,
    binary: bool = False,
    tdms_group: str = "measurement",
    tdms_counts=(),
    tdms_scaling: bool = True,
) -> Path:
    """Write a simulation as a rig recording, with seeded noise.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation result (canonical names and units, ``docs/dataset-schema.md``).
    path : str or Path
        The file to write (atomically: a temporary file beside it, then renamed).
    format : {"csv", "hdf5", "tdms", "uff", "uff58b", "netcdf"}, optional
        Default from the suffix (``.uff`` is ASCII dataset 58; ``format="uff58b"`` or
        ``binary=True`` the binary 58b).
    noise : float, default 0.01
        Relative noise level (:func:`add_noise`); 0 for the exact simulation.
    seed : int, default 0
    layout : mapping of str to Recorded, optional
        Canonical quantity -> file channel name and unit; ``"time"`` names the time column
        (CSV, HDF5; TDMS and UFF carry the time base of each channel in seconds);
        ``"torsion_strain"`` records the torsion angle as a strain ``angle / strain_factor``.
        Default: the :data:`DEFAULT_CHANNELS` present, under their canonical names and units.
    strain_factor : float, default :data:`RIG_STRAIN_FACTOR`
        [rad per unit strain].
    binary : bool, default False
        UFF: write dataset 58b.
    tdms_group : str, default "measurement"
        TDMS group of the channels.
    tdms_counts : iterable of str
        TDMS: quantities stored as int16 ADC counts (with an NI linear scaling when
        ``tdms_scaling``; without one they read back as raw counts and warn).
    tdms_scaling : bool, default True

    Returns
    -------
    Path
        ``path``.
    """

    binary = binary or (format is not None and format.lower() == "uff58b")
    fmt = detect_format(path, format)
    path = check_writable(path, str(path))
    layout = _default_layout(ds) if layout is None else dict(layout)
    noisy = add_noise(ds, noise, seed) if noise > 0 else ds
    t, columns = _recorded_values(noisy, layout, strain_factor)
    if t.size < 2:
        raise ParameterError("dataset", "needs at least two samples")
    fs = float((t.size - 1) / (t[-1] - t[0]))
    time_col = _time_column(layout, t)
    if fmt == "csv":
        return _atomic(path, lambda tmp: _write_csv(tmp, time_col, columns))
    if fmt == "hdf5":
        return _atomic(path, lambda tmp: _write_hdf5(tmp, time_col, columns, fs))
    if fmt == "tdms":
        counts = set(tdms_counts)
        return _atomic(
            path, lambda tmp: _write_tdms(tmp, t, columns, tdms_group, counts, tdms_scaling)
        )
    if fmt == "uff":
        return _atomic(path, lambda tmp: _write_uff(tmp, t, columns, binary))
    # netcdf: the recorded channels under their file names, with units
    _, tunit, tvals = time_col
    out = xr.Dataset(
        {ch: ("time", values, {"units": unit}) for _, ch, unit, values in columns},
        coords={"time": ("time", tvals, {"units": tunit})},
        attrs={"creator": "creepgroan.io.synthetic", "noise": float(noise), "noise_seed": seed},
    )
    return write_netcdf(out, path)


@dataclass(frozen=True)
class RigRecording:
    """The files of :func:`write_rig_recording`.

    Attributes
    ----------
    files : dict of str to Path
        Format -> file (``"csv"``, ``"tdms"``, ...).
    channel_map : Path
        The channel map TOML beside them.
    layout : dict
        The layout used (:data:`RIG_LAYOUT`).
    strain_factor : float
        [rad per unit strain].
    noise : float
    seed : int
    """

    files: dict
    channel_map: Path
    layout: dict
    strain_factor: float
    noise: float
    seed: int


def write_rig_recording(
    ds: xr.Dataset,
    directory: str | Path,
    *,
    formats=("csv", "tdms"),
    noise: float = 0.01,
    seed: int = 0,
    stem: str = "rig",
    strain_factor: float = RIG_STRAIN_FACTOR,
) -> RigRecording:
    """The rig-like dataset: a simulation written as the idealized rig records it.

    Channels (:data:`RIG_LAYOUT`): ``Time [s]``, ``Shaft strain [um/m]`` (the torsion angle
    over ``strain_factor``), ``Pad acc [g]``, ``Brake pressure [bar]`` (if the simulation has a
    pressure), ``Motor speed [rpm]``; no torsion rate. In TDMS (group ``Rig``, time from
    ``wf_increment``) the strain is stored as int16 counts with an NI linear scaling. Both
    files carry the same noise (same seed). ``channels.toml`` maps them.

    Parameters
    ----------
    ds : xarray.Dataset
        A simulation with ``torsion_angle``, ``pad_acceleration`` and ``speed``.
    directory : str or Path
        An existing directory.
    formats : iterable of str, default ("csv", "tdms")
    noise : float, default 0.01
    seed : int, default 0
    stem : str, default "rig"
        File names ``<stem>.csv``, ``<stem>.tdms``, ...
    strain_factor : float, default :data:`RIG_STRAIN_FACTOR`

    Returns
    -------
    RigRecording
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ParameterError(str(directory), "is not a directory")
    layout = {k: v for k, v in RIG_LAYOUT.items() if k in ("time", STRAIN) or k in ds}
    suffix = {"csv": ".csv", "hdf5": ".h5", "tdms": ".tdms", "uff": ".uff", "netcdf": ".nc"}
    files = {}
    for fmt in formats:
        key = detect_format("x", fmt)
        path = directory / f"{stem}{suffix[key]}"
        files[fmt] = write_recording(
            ds,
            path,
            fmt,
            noise=noise,
            seed=seed,
            layout=layout,
            strain_factor=strain_factor,
            tdms_group=RIG_GROUP,
            tdms_counts=(STRAIN,),
        )
    cmap = rig_channel_map({k: v for k, v in layout.items() if k != "time"}, strain_factor)
    text = dumps_channel_map(cmap)
    text = text.replace(
        "# creepgroan channel map (docs/measurements.md)",
        "# creepgroan channel map of the synthetic rig recording (docs/measurements.md)\n"
        f"# torsion_angle = {strain_factor:g} * strain (45 deg gauges, 2 L / r_s)",
    )
    map_path = directory / "channels.toml"
    _atomic(map_path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return RigRecording(files, map_path, layout, float(strain_factor), float(noise), int(seed))


def write_frf_uff(path: str | Path, frf: xr.Dataset, *, binary: bool = False) -> Path:
    """Write frequency-domain functions as UFF dataset 58 (FRFs, function type 4).

    Parameters
    ----------
    path : str or Path
        A ``.uff``/``.unv`` file (written atomically).
    frf : xarray.Dataset
        Dim ``frequency`` [Hz]; one complex variable per function with ``units`` (e.g.
        ``"(m/s^2)/(N)"``) and optional ``response_node``, ``response_direction``,
        ``reference_node``, ``reference_direction`` attributes (as read by
        :func:`creepgroan.io.measurements.read_frf`).
    binary : bool, default False
        Dataset 58b.

    Returns
    -------
    Path

    Notes
    -----
    Dataset 58 stores an even abscissa as its start and increment with 6 significant digits
    (format E13.5, also in 58b): give a frequency step that has at most 6 (1.25 Hz, not
    499/399 Hz), or the axis read back is off by up to 5e-6 relative per step.
    """

    path = check_writable(path, str(path))
    if "frequency" not in frf.coords:
        raise ParameterError("frf", "needs a frequency coordinate [Hz]")
    f = np.asarray(frf["frequency"].values, dtype=float)
    sets = []
    for name, var in frf.data_vars.items():
        units = str(var.attrs.get("units", ""))
        num, den = units, ""
        if units.startswith("(") and ")/(" in units and units.endswith(")"):
            num, den = units[1:-1].split(")/(", 1)
        sets.append(
            _uff58(
                str(name),
                num,
                f,
                np.asarray(var.values, dtype=complex),
                binary=binary,
                abscissa_unit="Hz",
                func_type=4,
                rsp_node=int(var.attrs.get("response_node", 1)),
                rsp_dir=int(var.attrs.get("response_direction", 1)),
                ref_node=int(var.attrs.get("reference_node", 0)),
                ref_dir=int(var.attrs.get("reference_direction", 0)),
                denominator_unit=den,
            )
        )
    return _atomic(path, lambda tmp: _write_uff_sets(tmp, sets))
