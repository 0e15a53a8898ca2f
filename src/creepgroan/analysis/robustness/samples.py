"""The tasks of a robustness study: one map of creep groan per distinct parameter sample.

A task holds its sample's values; :func:`compute_sample` builds the model from them, runs
the map (:func:`creepgroan.analysis.maps.creep_groan_map`, one process) and returns its
regions and critical curves. Tasks run like map tiles
(:func:`creepgroan.analysis.maps.run_tasks`: local processes or a Dask cluster) and are
checkpointed like them (:class:`creepgroan.analysis.maps.Checkpoints`), so a study is
resumable and its result depends only on the tasks' inputs, however they were scheduled.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from creepgroan.analysis.maps import (
    Checkpoints,
    MapGrid,
    MapOptions,
    creep_groan_map,
    run_tasks,
)
from creepgroan.analysis.robustness.distributions import DERIVED_KEYS
from creepgroan.errors import ParameterError, WorkLost
from creepgroan.models import BrakeModel, Shaft

__all__ = [
    "SampleTask",
    "compute_sample",
    "critical_curves",
    "nominal_value",
    "run_samples",
    "with_values",
]

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?")


@dataclass(frozen=True)
class SampleTask:
    """One map to compute: the sample's ``values`` of the study's keys."""

    index: int
    values: tuple[float, ...]


def _table(tables: dict, section: str, key: str) -> dict:
    m = _PART.fullmatch(section)
    if m is None or m.group(1) not in tables:
        raise ParameterError(
            f"scatter {key}",
            f"the model has no [{section}] table; allowed sections: "
            f"{', '.join([*tables, 'friction', 'brake'])}",
        )
    body = tables[m.group(1)]
    if isinstance(body, list):
        if m.group(2) is None or int(m.group(2)) >= len(body):
            raise ParameterError(
                f"scatter {key}",
                f"[[{m.group(1)}]] has {len(body)} entries: address one as "
                f"{m.group(1)}[0] ... {m.group(1)}[{len(body) - 1}]",
            )
        return body[int(m.group(2))]
    if m.group(2) is not None:
        raise ParameterError(f"scatter {key}", f"[{m.group(1)}] is one table, not a list")
    return body


def with_values(model: BrakeModel, keys: Sequence[str], values: Sequence[float]) -> BrakeModel:
    """``model`` with the model-file ``keys`` set to ``values`` (SI, as the tables hold them).

    Plain keys first, then ``friction.mu_difference`` (``mu_static = mu_dynamic + value``).
    Every value is checked by the parts it builds, as in a model file.

    Raises
    ------
    ParameterError
        An unknown key, a value the part refuses.
    """
    tables = copy.deepcopy(model.structure.to_tables())
    friction = model.friction.to_dict()
    area = model.pressure_area
    structure_changed = False
    derived = {}
    for key, value in zip(keys, values, strict=True):
        value = float(value)
        if key in DERIVED_KEYS:
            derived[key] = value
            continue
        section, _, name = key.partition(".")
        if section == "friction":
            if name not in friction:
                raise ParameterError(
                    f"scatter {key}",
                    f"the {model.friction.name!r} law has no {name!r}; allowed: "
                    f"{', '.join(friction)}, and {DERIVED_KEYS[0]}",
                )
            friction[name] = value
        elif section == "brake":
            if name != "pressure_area":
                raise ParameterError(f"scatter {key}", "[brake] has only pressure_area")
            area = value
        else:
            body = _table(tables, section, key)
            if name not in body or not isinstance(body[name], float | int):
                raise ParameterError(
                    f"scatter {key}",
                    f"no number {name!r} in [{section}]; allowed: "
                    f"{', '.join(k for k, v in body.items() if isinstance(v, float))}",
                )
            body[name] = value
            structure_changed = True
    if "friction.mu_difference" in derived:
        if "mu_static" not in friction or "mu_dynamic" not in friction:
            raise ParameterError(
                "scatter friction.mu_difference", f"the {model.friction.name!r} law has no mu_s"
            )
        friction["mu_static"] = friction["mu_dynamic"] + derived["friction.mu_difference"]
    law = dataclasses.replace(model.friction, **friction)
    structure = model.structure
    if structure_changed:
        shaft = Shaft(**tables["shaft"])
        structure = type(structure).from_tables(shaft, tables)
    return model.replace(structure=structure, friction=law, pressure_area=area)


def nominal_value(model: BrakeModel, key: str) -> float:
    """The model's own value of a scatter key (NaN if it has none)."""
    if key == "friction.mu_difference":
        f = model.friction.to_dict()
        return f.get("mu_static", math.nan) - f.get("mu_dynamic", math.nan)
    section, _, name = key.partition(".")
    if section == "friction":
        return float(model.friction.to_dict().get(name, math.nan))
    if key == "brake.pressure_area":
        return math.nan if model.pressure_area is None else float(model.pressure_area)
    try:
        value = _table(copy.deepcopy(model.structure.to_tables()), section, key).get(name)
    except ParameterError:
        return math.nan
    return float(value) if isinstance(value, float | int) else math.nan


def _first_down(x: np.ndarray, f: np.ndarray) -> float:
    """Where ``f`` first falls from > 0 to <= 0 along ``x`` (linear interpolation)."""
    for j in range(x.size - 1):
        a, b = f[j], f[j + 1]
        if np.isfinite(a) and np.isfinite(b) and a > 0 >= b:
            return float(x[j] + (x[j + 1] - x[j]) * a / (a - b))
    return math.nan


def critical_curves(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """The boundaries of a map along its lines.

    ``p_c23``, ``p_c12`` (per speed line): the map's ``boundary_23`` and ``boundary_12``.
    ``omega_c23`` (per load line): the speed above which steady sliding is stable again
    (the largest real eigenvalue interpolated linearly to zero between speed lines);
    ``omega_c12``: the speed above which the stick-slip cycle from stick ceases, between
    the last speed line with a cycle and the next, interpolated on the refined I/II
    boundary where both lines have one (else the midpoint). NaN where a line does not
    cross the boundary inside the grid.
    """
    load = next(d for d in ds.region.dims if d != "speed")
    speeds = ds.speed.values
    loads = ds[load].values
    region = ds.region.values
    maxre = np.where(region > 0, ds.max_real_eigenvalue.values, np.nan)
    cycle = ds.stick_slip.values & (region > 0)
    b12 = ds.boundary_12.values
    w23 = np.array([_first_down(speeds, maxre[:, k]) for k in range(loads.size)])
    w12 = np.full(loads.size, np.nan)
    for k, p in enumerate(loads):
        for j in range(speeds.size - 1):
            if cycle[j, k] and not cycle[j + 1, k] and region[j + 1, k] > 0:
                lo, hi = b12[j], b12[j + 1]
                if np.isfinite(lo) and np.isfinite(hi) and lo <= p < hi:
                    w12[k] = speeds[j] + (speeds[j + 1] - speeds[j]) * (p - lo) / (hi - lo)
                else:
                    w12[k] = 0.5 * (speeds[j] + speeds[j + 1])
                break
    return {
        "p_c23": ds.boundary_23.values.astype(float),
        "p_c12": b12.astype(float),
        "omega_c23": w23,
        "omega_c12": w12,
    }


def compute_sample(
    model: BrakeModel,
    grid: MapGrid,
    options: MapOptions,
    keys: tuple[str, ...],
    task: SampleTask,
) -> dict:
    """The map of one sample: regions, failures and critical curves (depends only on the
    arguments)."""
    ds = creep_groan_map(with_values(model, keys, task.values), grid, options, workers=1)
    out = {"tile": task.index, "region": ds.region.values, "failure": ds.failure.values}
    out.update(critical_curves(ds))
    return out


def run_samples(
    model: BrakeModel,
    grid: MapGrid,
    options: MapOptions,
    keys: tuple[str, ...],
    tasks: Sequence[SampleTask],
    *,
    digest: str,
    workers: int = 1,
    scheduler: str | None = None,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    cluster_timeout: float = 60.0,
    notify: Callable[[str], None] | None = None,
) -> dict[int, dict]:
    """Every task's result by index: from the checkpoints, the rest computed.

    ``digest`` identifies the study (checkpoints of another are refused on resume).

    Raises
    ------
    WorkLost
        A worker or the scheduler went away; the finished samples are kept.
    """
    results: dict[int, dict] = {}
    ckpt = Checkpoints(checkpoint_dir, digest, resume) if checkpoint_dir is not None else None
    try:
        if ckpt is not None:
            for t in tasks:
                r = ckpt.load(t.index)
                if r is not None:
                    results[t.index] = r
        if progress is not None:
            progress(len(results), len(tasks))

        def on_result(res: dict) -> None:
            if ckpt is not None:
                ckpt.save(res)
            results[int(res["tile"])] = res
            if progress is not None:
                progress(len(results), len(tasks))

        run_tasks(
            compute_sample,
            (model, grid, options, tuple(keys)),
            [t for t in tasks if t.index not in results],
            on_result,
            workers=workers,
            scheduler=scheduler,
            cluster_timeout=cluster_timeout,
            notify=notify,
            kernels=("switch",) if model.friction.set_valued else ("cycles",),
            key=f"creepgroan-sample-{digest[:12]}",
        )
    except WorkLost as exc:
        kept = "; no sample map was finished"
        if ckpt is not None:
            ckpt.drop_if_empty()
            if ckpt.count():
                kept = (
                    f"; {ckpt.count()} of {len(tasks)} sample maps are kept in "
                    f"{str(ckpt.dir)!r}: run again with --resume (resume=True) to continue"
                )
        raise WorkLost(exc.where, exc.what + kept) from None
    except BaseException:
        if ckpt is not None:
            ckpt.drop_if_empty()
        raise
    return results
