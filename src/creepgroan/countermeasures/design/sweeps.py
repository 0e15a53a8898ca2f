"""Parameter sweeps: variants ranked by the groan area in the envelope, their table and the
parsing of ``KEY=V1,V2,...`` items.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from creepgroan.countermeasures.design.envelope import _LOAD_UNITS, Envelope, groan_risk
from creepgroan.countermeasures.design.variants import _map_of, parameter_value, variant
from creepgroan.errors import CreepgroanError, ParameterError
from creepgroan.models import BrakeModel
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress

# ---------------------------------------------------------------------------------------------
# parameter sweeps


def parameter_sweep(
    model: BrakeModel,
    parameters: Mapping[str, Sequence[float]],
    grid,
    envelope: Envelope,
    *,
    options=None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> xr.Dataset:
    """Rank design variants by the risk figure: one parameter changed at a time.

    Parameters
    ----------
    model : BrakeModel
        The baseline design.
    parameters : mapping of str to sequence of float
        Model-file key -> values to try (``{"shaft.damping": [1.5, 2.5], ...}``); keys as in
        ``--set`` plus :data:`DERIVED_KEYS`.
    grid : MapGrid
    envelope : Envelope
    options, workers :
        Of the maps.
    progress : callable, optional
        ``progress(done, total)`` over the maps (baseline included).

    Returns
    -------
    xarray.Dataset
        dim ``variant``: ``parameter`` (key), ``value``, ``baseline_value``, ``groan_area``,
        ``groan_fraction``, ``groan_area_change`` and ``relative_change`` against the
        baseline, ``rank`` (1 = smallest groan area), ``failed_area``; scalars
        ``baseline_groan_area`` and ``baseline_groan_fraction``. A variant whose model is
        invalid stops the sweep with that value's located error, before any map is computed.
    """
    if not parameters:
        raise ParameterError("parameters", "give at least one parameter to sweep")
    plan: list[tuple[str, float, BrakeModel]] = []
    for key, values in parameters.items():
        vals = np.atleast_1d(np.asarray(values, dtype=float))
        if vals.size == 0:
            raise ParameterError(key, "give at least one value")
        for v in vals:
            try:
                plan.append((key, float(v), variant(model, key, float(v))))
            except CreepgroanError as exc:
                raise ParameterError(f"{key}={float(v)!r}", exc.what) from None
    total = len(plan) + 1
    base_map = _map_of(model, grid, options, workers)
    base = groan_risk(base_map, envelope)
    if progress is not None:
        progress(1, total)
    risks = []
    for k, (_, _, m) in enumerate(plan):
        risks.append(groan_risk(_map_of(m, grid, options, workers), envelope))
        if progress is not None:
            progress(k + 2, total)
    area = np.array([r.groan_area for r in risks])
    order = np.argsort(area, kind="stable")
    rank = np.empty(area.size, dtype=np.int64)
    rank[order] = np.arange(1, area.size + 1)
    load = grid.load_kind
    unit = f"rad/s x {_LOAD_UNITS[load]}"
    ds = xr.Dataset(
        {
            "parameter": ("variant", np.array([p[0] for p in plan], dtype=str)),
            "value": ("variant", np.array([p[1] for p in plan])),
            "baseline_value": (
                "variant",
                np.array([parameter_value(model, p[0]) for p in plan]),
            ),
            "groan_area": (
                "variant",
                area,
                {"units": unit, "long_name": "area of regions II + III inside the envelope"},
            ),
            "groan_fraction": ("variant", area / envelope.area, {"units": "1"}),
            "groan_area_change": ("variant", area - base.groan_area, {"units": unit}),
            "relative_change": (
                "variant",
                (area - base.groan_area) / base.groan_area
                if base.groan_area > 0
                else area * np.nan,
                {"units": "1"},
            ),
            "rank": ("variant", rank, {"long_name": "1 = smallest groan area"}),
            "failed_area": ("variant", np.array([r.area_failed for r in risks]), {"units": unit}),
            "baseline_groan_area": ((), base.groan_area, {"units": unit}),
            "baseline_groan_fraction": ((), base.fraction, {"units": "1"}),
            "envelope_vertices": (("vertex", "axis"), np.asarray(envelope.vertices)),
        },
        coords={
            "variant": ("variant", np.arange(len(plan))),
            "axis": ("axis", ["speed", load]),
        },
    )

    ds.attrs.update(
        {
            "model_name": model.name,
            "model_toml": dump_model(model),
            "envelope_area": envelope.area,
            "grid": f"{len(grid.speeds)} speeds x {len(grid.loads)} {load}",
            "mode": base_map.attrs.get("mode", ""),
        }
    )
    return ds


def sweep_table(sweep: xr.Dataset) -> list[str]:
    """The ranking as text lines, best design first (what ``countermeasure sweep`` prints)."""
    unit = str(sweep["groan_area"].attrs.get("units", ""))
    base = float(sweep["baseline_groan_area"])
    lines = [
        f"baseline: groan area {base:.4g} {unit} "
        f"({100 * float(sweep['baseline_groan_fraction']):.1f} % of the envelope)",
        f"{'rank':>4}  {'parameter':<28} {'value':>11} {'(baseline)':>11} "
        f"{'groan area':>11} {'change':>8}",
    ]
    order = np.argsort(sweep["rank"].values, kind="stable")
    for i in order:
        rel = float(sweep["relative_change"].values[i])
        lines.append(
            f"{int(sweep['rank'].values[i]):>4}  {sweep['parameter'].values[i]!s:<28} "
            f"{float(sweep['value'].values[i]):>11.4g} "
            f"{float(sweep['baseline_value'].values[i]):>11.4g} "
            f"{float(sweep['groan_area'].values[i]):>11.4g} "
            f"{'n/a' if math.isnan(rel) else f'{100 * rel:+.1f} %':>8}"
        )
    return lines


def parse_variations(
    model: BrakeModel, items: Sequence[str], *, where: str = "vary"
) -> dict[str, list[float]]:
    """``KEY=V1,V2,...`` items (model-file keys, ``friction.mu_difference``) as the
    ``parameters`` of :func:`parameter_sweep`, every variant checked before any map.

    Raises
    ------
    ParameterError
        Located ``<where>``, ``<where> KEY`` (a value that is not a number) or
        ``<where> KEY=V`` (a variant the model refuses).
    """
    parameters: dict[str, list[float]] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(where, f"expected KEY=V1,V2,..., got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key or "." not in key:
            raise ParameterError(where, f"expected section.key=values, got {item!r}")
        if key in parameters:
            raise ParameterError(where, f"{key} is given twice")
        parts = [t.strip() for t in text.split(",") if t.strip()]
        if not parts:
            raise ParameterError(
                f"{where} {key}", f"expected comma-separated numbers, got {text!r}"
            )
        try:
            parameters[key] = [float(t) for t in parts]
        except ValueError:
            raise ParameterError(f"{where} {key}", f"expected a number, got {text!r}") from None
        if not all(math.isfinite(v) for v in parameters[key]):
            raise ParameterError(f"{where} {key}", f"must be finite, got {text!r}")
    for key, values in parameters.items():
        for v in values:
            try:
                variant(model, key, v)
            except ParameterError as exc:
                raise ParameterError(f"{where} {key}={v:g}", exc.what) from None
    return parameters
