"""The robustness study: the map of creep groan under scattered parameters.

:func:`groan_robustness` draws Saltelli's design (:func:`.distributions.saltelli_design`),
computes one map per distinct sample (:mod:`.samples`) and reduces them to probabilities,
boundary spreads and sensitivity indices (:mod:`.estimators`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan._validate import instance, optional_count, positive
from creepgroan._version import __version__
from creepgroan.analysis.limit_cycle import REGION_NAMES
from creepgroan.analysis.maps import (
    LOAD_UNITS,
    MapGrid,
    MapOptions,
    check_map_size,
    fingerprint,
)
from creepgroan.analysis.robustness.distributions import METHODS, Scatter, saltelli_design
from creepgroan.analysis.robustness.estimators import (
    binomial_interval,
    sobol_indices,
    sobol_interval,
)
from creepgroan.analysis.robustness.result import RobustnessResult, sample_variable
from creepgroan.analysis.robustness.samples import (
    SampleTask,
    nominal_value,
    run_samples,
    with_values,
)
from creepgroan.errors import ParameterError, SuspiciousParameterWarning
from creepgroan.models import BrakeModel
from creepgroan.simulation import model_attributes

__all__ = ["MAX_SAMPLE_CELLS", "QUANTILES", "groan_robustness"]

#: Quantiles of the boundary curves' spread.
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
#: Largest number of sample maps times cells computed without ``force=True``.
MAX_SAMPLE_CELLS = 20_000_000
#: Regions that groan: II (reached from a stick start) and III.
GROAN_REGIONS = (2, 3)


def groan_robustness(
    model: BrakeModel,
    scatter: Sequence[Scatter],
    grid: MapGrid,
    samples: int = 64,
    *,
    method: str = "sobol",
    seed: int = 0,
    options: MapOptions | None = None,
    confidence: float = 0.95,
    interval: str = "wilson",
    reference_load: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    cluster_timeout: float = 60.0,
    notify: Callable[[str], None] | None = None,
    force: bool = False,
) -> RobustnessResult:
    """The probability of creep groan over speed and load when parameters scatter.

    Parameters
    ----------
    model : BrakeModel
        The nominal brake (its operating point is ignored).
    scatter : sequence of Scatter
        The scattered model-file keys and their distributions (model-file units).
    grid : MapGrid
    samples : int
        Base sample size ``n`` (>= 2): ``A`` and ``B`` hold ``n`` samples each, and the
        sensitivity indices need one more matrix per parameter, so ``n (d + 2)`` maps
        (fewer where samples coincide: each distinct sample is computed once).
    method : {"sobol", "lhs", "mc"}
        Scrambled Sobol sequence, Latin hypercube, or plain Monte Carlo.
    seed : int
        The result is bitwise the same for a seed, however it was scheduled or resumed.
    options : MapOptions, optional
        Of every map (the plain map's defaults).
    confidence : float
        Level of the binomial intervals of the probabilities and of the bootstrap
        intervals of the scalar indices.
    interval : {"wilson", "clopper-pearson"}
    reference_load : float, optional
        The load line [bar or N] whose critical speeds enter the summary and the bar chart
        (the grid's nearest; default its middle line).
    workers, scheduler, checkpoint_dir, resume, progress, cluster_timeout, notify, force
        As for :func:`~creepgroan.analysis.maps.creep_groan_map` (``progress`` counts
        sample maps, ``force`` lifts :data:`MAX_SAMPLE_CELLS`).

    Returns
    -------
    RobustnessResult
        The probabilities come from the ``2 n`` independent samples of ``A`` and ``B``.
    """
    instance("model", model, BrakeModel, "a BrakeModel (creepgroan.load_model or load_preset)")
    instance("grid", grid, MapGrid, "a MapGrid")
    options = options or MapOptions()
    instance("options", options, MapOptions, "a MapOptions")
    scatter = tuple(scatter)
    for s in scatter:
        instance("scatter", s, Scatter, "Scatter(key, Distribution(...)) items")
    keys = tuple(s.key for s in scatter)
    if len(set(keys)) != len(keys) or len({sample_variable(k) for k in keys}) != len(keys):
        raise ParameterError("scatter", "each key may be scattered once")
    if method not in METHODS:
        raise ParameterError("method", f"unknown {method!r}; allowed: {', '.join(METHODS)}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ParameterError("seed", f"needs an integer >= 0, got {seed!r}")
    workers = optional_count("workers", workers) or os.cpu_count() or 1
    cluster_timeout = positive("cluster_timeout", cluster_timeout, " s")
    if grid.load_kind == "pressure" and model.pressure_area is None:
        raise ParameterError("brake.pressure_area", "a map over pressure needs the pressure area")
    check_map_size(*grid.shape, exhaustive=options.exhaustive, force=force)
    with_values(model, keys, [nominal_value(model, k) for k in keys])  # the keys exist
    binomial_interval(0, 1, confidence, interval)  # checks confidence and interval
    design = saltelli_design(scatter, samples, method, int(seed))
    rows = design.rows()
    unique, inverse = np.unique(rows, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    cells = unique.shape[0] * grid.shape[0] * grid.shape[1]
    if cells > MAX_SAMPLE_CELLS and not force:
        raise ParameterError(
            "samples",
            f"{unique.shape[0]} sample maps of {grid.shape[0]} x {grid.shape[1]} cells are "
            f"more than the {MAX_SAMPLE_CELLS:,} sample cells computed without --force "
            "(force=True); use fewer samples, a coarser grid, or add --force",
        )
    _check_samples(model, keys, unique)
    tasks = [SampleTask(i, tuple(float(v) for v in row)) for i, row in enumerate(unique)]
    digest = _digest(model, grid, options, scatter, samples, method, int(seed))
    results = run_samples(
        model,
        grid,
        options,
        keys,
        tasks,
        digest=digest,
        workers=workers,
        scheduler=scheduler,
        checkpoint_dir=checkpoint_dir,
        resume=resume,
        progress=progress,
        cluster_timeout=cluster_timeout,
        notify=notify,
    )
    ds = _dataset(
        model, scatter, grid, options, design, inverse, results, unique.shape[0],
        method=method, seed=int(seed), confidence=confidence, interval=interval,
        reference_load=reference_load,
    )  # fmt: skip
    return RobustnessResult(ds)


def _check_samples(model, keys, unique) -> None:
    """Build every sample's model before any work (a refused value fails here, located)."""
    suspicious = set()
    for row in unique:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SuspiciousParameterWarning)
            try:
                with_values(model, keys, row)
            except ParameterError as exc:
                shown = ", ".join(f"{k} = {v:.6g}" for k, v in zip(keys, row, strict=True))
                raise ParameterError(
                    f"scatter ({shown})",
                    f"{exc.where}: {exc.what}; keep each distribution inside the allowed "
                    "range (a truncnormal or uniform distribution)",
                ) from None
        for w in caught:
            if issubclass(w.category, SuspiciousParameterWarning):
                suspicious.add((w.category, str(w.message)))
            else:
                warnings.warn(w.message, w.category, stacklevel=3)
    for category, text in sorted(suspicious, key=lambda x: x[1])[:3]:
        warnings.warn(f"some samples: {text}", category, stacklevel=3)


def _digest(model, grid, options, scatter, samples, method, seed) -> str:
    payload = {
        "map": fingerprint(model, grid, options),
        "scatter": [[s.key, s.distribution.text] for s in scatter],
        "design": [int(samples), method, seed],
        "version": __version__,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _stack(results, inverse, name) -> np.ndarray:
    return np.stack([results[int(i)][name] for i in inverse])


def _spread(x: np.ndarray, qs) -> tuple[np.ndarray, np.ndarray]:
    """Quantiles over the finite samples of each column, and their count."""
    out = np.full((len(qs), x.shape[1]), np.nan)
    count = np.isfinite(x).sum(axis=0)
    for j in range(x.shape[1]):
        col = x[:, j][np.isfinite(x[:, j])]
        if col.size:
            out[:, j] = np.quantile(col, qs)
    return out, count


def _split(f: np.ndarray, n: int, d: int):
    return f[:n], f[n : 2 * n], f[2 * n :].reshape(d, n, *f.shape[1:])


def _dataset(
    model, scatter, grid, options, design, inverse, results, n_maps, *, method, seed,
    confidence, interval, reference_load,
) -> xr.Dataset:  # fmt: skip
    n, d = design.n, len(scatter)
    load = grid.load_kind
    unit = LOAD_UNITS[load]
    dims = ("speed", load)
    keys = [s.key for s in scatter]
    region = _stack(results, inverse[: 2 * n], "region")  # (2n, speeds, loads)
    valid = region > 0
    n_valid = valid.sum(axis=0)
    data: dict[str, tuple] = {}

    def probability(name: str, hit: np.ndarray, long_name: str) -> None:
        k = (hit & valid).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            p = np.where(n_valid > 0, k / np.maximum(n_valid, 1), np.nan)
        lo, hi = binomial_interval(k, n_valid, confidence, interval)
        data[name] = (dims, p, {"units": "1", "long_name": long_name})
        data[f"{name}_ci"] = (
            (*dims, "bound"),
            np.stack([lo, hi], axis=-1),
            {"units": "1", "long_name": f"{confidence:g} {interval} interval of {name}"},
        )

    for k in (1, 2, 3, 4):
        probability(f"p_region_{k}", region == k, f"probability of region {REGION_NAMES[k]}")
    groan_rows = np.isin(region, GROAN_REGIONS)
    probability("p_groan", groan_rows, "probability of creep groan (III, or II from stick)")
    probability("p_history", region == 2, "probability of history-dependent groan (II)")
    data["n_valid"] = (dims, n_valid.astype(np.int32), {"units": "1", "long_name": "samples"})
    data["n_failed"] = (dims, (~valid).sum(axis=0).astype(np.int32), {"units": "1"})

    # boundary spread over the 2n samples of A and B
    curves = {
        "omega_c23": ("load", "rad/s", "II/III critical speed (steady sliding stable above)"),
        "omega_c12": ("load", "rad/s", "I/II critical speed (no stick-slip cycle above)"),
        "p_c23": ("speed", unit, "II/III boundary load (Hopf), lowest crossing"),
        "p_c12": ("speed", unit, "I/II boundary load (the stick-slip cycle appears)"),
    }
    all_rows = {name: _stack(results, inverse, name) for name in curves}
    for name, (along, cunit, long_name) in curves.items():
        dim = load if along == "load" else "speed"
        q, count = _spread(all_rows[name][: 2 * n], QUANTILES)
        data[f"{name}_quantiles"] = (
            ("quantile", dim), q, {"units": cunit, "long_name": f"quantiles of the {long_name}"}
        )  # fmt: skip
        data[f"{name}_count"] = ((dim,), count.astype(np.int32), {"units": "1"})
        data[f"{name}_samples"] = (("sample", dim), all_rows[name][: 2 * n], {"units": cunit})

    # sensitivity: groan area, critical curves, groan indicator per cell (all n (d+2) rows)
    area = np.empty(inverse.size)
    for r, i in enumerate(inverse):
        reg = results[int(i)]["region"]
        ok = reg > 0
        area[r] = np.isin(reg, GROAN_REGIONS)[ok].mean() if ok.any() else np.nan
    s1, st = sobol_indices(*_split(area, n, d))
    c1, ct = sobol_interval(*_split(area, n, d), confidence=confidence, seed=seed)
    data["s1_groan_area"] = (("parameter",), s1, {"units": "1", "long_name": "first-order index"})
    data["st_groan_area"] = (("parameter",), st, {"units": "1", "long_name": "total index"})
    data["s1_groan_area_ci"] = (("parameter", "bound"), c1, {"units": "1"})
    data["st_groan_area_ci"] = (("parameter", "bound"), ct, {"units": "1"})
    data["groan_area"] = (("sample",), area[: 2 * n], {"units": "1", "long_name": "groan share"})
    for name, (along, _, _) in curves.items():
        dim = load if along == "load" else "speed"
        a1, at = sobol_indices(*_split(all_rows[name], n, d))
        data[f"s1_{name}"] = (("parameter", dim), a1, {"units": "1"})
        data[f"st_{name}"] = (("parameter", dim), at, {"units": "1"})
    cell_s1 = np.full((d, *grid.shape), np.nan)
    cell_st = np.full((d, *grid.shape), np.nan)
    for j in range(grid.shape[0]):  # line by line: n (d + 2) rows of one speed line
        all_region = np.stack([results[int(i)]["region"][j] for i in inverse])
        f = np.where(all_region > 0, np.isin(all_region, GROAN_REGIONS), np.nan)
        cell_s1[:, j], cell_st[:, j] = sobol_indices(*_split(f, n, d))
    data["s1_groan"] = (("parameter", *dims), cell_s1, {"units": "1"})
    data["st_groan"] = (("parameter", *dims), cell_st, {"units": "1"})

    # reference line for the summary and the bar chart
    loads = np.asarray(grid.loads)
    ref = loads.size // 2 if reference_load is None else int(np.argmin(abs(loads - reference_load)))
    for name in ("omega_c23", "omega_c12"):
        x = all_rows[name][:, ref]
        i1, it = sobol_indices(*_split(x, n, d))
        data[f"s1_{name}_ref"] = (("parameter",), i1, {"units": "1"})
        data[f"st_{name}_ref"] = (("parameter",), it, {"units": "1"})
    # One variable per parameter: each in its own units (CF: one unit per variable).
    values = np.concatenate([design.a, design.b])
    for i, s in enumerate(scatter):
        attrs = {
            "long_name": f"sampled {s.key}" + (f", {s.what}" if s.what else ""),
            "parameter": s.key,
            "distribution": s.distribution.text,
            "nominal_value": nominal_value(model, s.key),
        }
        if s.units is not None:
            attrs["units"] = s.units
        data[sample_variable(s.key)] = (("sample",), values[:, i], attrs)
    data["distribution"] = (
        ("parameter",),
        np.array([s.distribution.text for s in scatter]),
        {"units": "1", "long_name": "distribution of each parameter (in its units)"},
    )
    failures = sorted(
        {str(x) for r in results.values() for x in np.asarray(r["failure"]).ravel() if str(x)}
    )
    ds = xr.Dataset(
        data,
        coords={
            "speed": ("speed", np.asarray(grid.speeds), {"units": "rad/s"}),
            load: (load, loads, {"units": unit, "long_name": load.replace("_", " ")}),
            "parameter": (
                "parameter",
                np.array(keys),
                {"units": "1", "long_name": "scattered model-file key"},
            ),
            "parameter_units": (
                "parameter",
                np.array([s.units or "" for s in scatter]),
                {"units": "1", "long_name": "units of each parameter's values"},
            ),
            "parameter_variable": (
                "parameter",
                np.array([sample_variable(k) for k in keys]),
                {"units": "1", "long_name": "the variable holding each parameter's samples"},
            ),
            "quantile": ("quantile", np.asarray(QUANTILES), {"units": "1"}),
            "bound": ("bound", np.array(["lower", "upper"])),
            "sample": ("sample", np.arange(2 * n)),
        },
    )  # fmt: skip
    ds.attrs.update(model_attributes(model))
    ds.attrs.update(
        {
            "creepgroan_version": __version__,
            "title": "probability of creep groan under scattered parameters",
            "method": method,
            "seed": seed,
            "base_samples": n,
            "sample_maps": int(n_maps),
            "design": "Saltelli: A, B and A_B(i); probabilities from the 2n samples of A and B",
            "sobol_estimators": "first order Saltelli (2010), total Jansen (1999)",
            "confidence": confidence,
            "interval": interval,
            "reference_load": float(loads[ref]),
            "mode": "exhaustive" if options.exhaustive else "fast",
            "cycle_rtol": options.cycle.rtol,
            "map_options": json.dumps(dataclasses.asdict(options), sort_keys=True),
            "failures": "; ".join(failures[:5]),
        }
    )
    return ds
