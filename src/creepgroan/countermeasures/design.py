"""Design against creep groan: shaft damping (thesis 6.2), a risk figure, parameter sweeps.

Risk figure. The thesis judges a countermeasure by how much of the map of creep groan it
clears: "the area of regions II and III is decreased ... damping materials reduce the risk
of creep groan generation" (6.2, Fig. 6.9). :func:`groan_risk` makes that a number: the area
of regions II + III [rad/s x bar] inside an operating envelope (a speed x load rectangle or
any polygon), and its fraction of the envelope. Each map cell stands for the rectangle
between the midpoints to its neighbours (clipped to the grid's extent); the area is the
exact overlap of those rectangles with the envelope, region by region, so the figure is
exact for the gridded map and converges with the grid as the boundary's length times half a
cell.

* :func:`compare_variants`: maps of several brake variants on one grid, overlaid
  (Fig. 6.9), their risk and its change against the first (the baseline), and the critical
  speeds at a given pressure (Fig. 6.11: ``Omega_c23`` from the eigenvalues, ``Omega_c12``
  from the stick-slip cycle search);
* :func:`damping_study`: the same for shaft damping values (2 and 2.5 N m s in the thesis);
* :func:`parameter_sweep`: any model parameter, addressed as a model-file key
  (``shaft.damping``, ``friction.mu_static``, ``pad.stiffness``, ``friction.bristle_damping``,
  ``modes[0].damping``, ... and ``friction.mu_difference`` for ``mu_s - mu_d`` at fixed
  ``mu_d``), each variant built through the model file (same validation and errors as
  ``--set``), ranked by the risk figure (table, tornado picture).

This module is part of the numerical core: it never imports matplotlib.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.analysis.limit_cycle import cycle_boundary
from creepgroan.analysis.maps import creep_groan_map
from creepgroan.analysis.stability import critical_speed
from creepgroan.errors import CreepgroanError, ParameterError
from creepgroan.io.model_file import loads_model
from creepgroan.models import BrakeModel
from creepgroan.models.serialize import dump_model

__all__ = [
    "DERIVED_KEYS",
    "Envelope",
    "GroanRisk",
    "compare_variants",
    "critical_speeds",
    "damping_study",
    "damping_summary",
    "groan_risk",
    "parameter_sweep",
    "parameter_value",
    "parse_variations",
    "sweep_table",
    "variant",
]

_LOAD_UNITS = {"pressure": "bar", "normal_force": "N"}

#: Sweep keys that are not model-file keys, and what they set.
DERIVED_KEYS = {
    "friction.mu_difference": "mu_s - mu_d [-]: sets mu_static = mu_dynamic + value",
}


# ---------------------------------------------------------------------------------------------
# operating envelope and the risk figure


def _shoelace(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _clip(poly: list[tuple[float, float]], axis: int, bound: float, keep_above: bool):
    """Sutherland-Hodgman: the part of ``poly`` on one side of a line ``q[axis] = bound``."""
    out: list[tuple[float, float]] = []
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        p_in = p[axis] >= bound if keep_above else p[axis] <= bound
        q_in = q[axis] >= bound if keep_above else q[axis] <= bound
        if p_in:
            out.append(p)
        if p_in != q_in:
            t = (bound - p[axis]) / (q[axis] - p[axis])
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _overlap(poly: list[tuple[float, float]], x0: float, x1: float, y0: float, y1: float):
    """Area of ``poly`` (simple polygon) inside the rectangle ``[x0, x1] x [y0, y1]``."""
    part = poly
    for axis, bound, above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):
        part = _clip(part, axis, bound, above)
        if len(part) < 3:
            return 0.0
    return abs(_shoelace(np.asarray(part)))


@dataclass(frozen=True)
class Envelope:
    """An operating envelope in the (speed, load) plane: where the brake is used.

    Parameters
    ----------
    vertices : tuple of (float, float)
        Corners ``(speed [rad/s], load)`` of a simple polygon, in order (either sense).
    load_kind : {"pressure", "normal_force"}
        The load axis: pressure [bar] or normal force [N].
    """

    vertices: tuple[tuple[float, float], ...]
    load_kind: str = "pressure"

    def __post_init__(self) -> None:
        if self.load_kind not in _LOAD_UNITS:
            raise ParameterError(
                "envelope", f"load must be pressure or normal_force, got {self.load_kind!r}"
            )
        try:
            v = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("envelope", "vertices must be (speed, load) pairs") from None
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
            raise ParameterError(
                "envelope", "needs at least 3 finite (speed, load) vertices of a polygon"
            )
        if abs(_shoelace(v)) <= 0:
            raise ParameterError("envelope", "the polygon has zero area")
        object.__setattr__(self, "vertices", tuple((float(a), float(b)) for a, b in v))

    @classmethod
    def rectangle(
        cls,
        speed: tuple[float, float],
        pressure: tuple[float, float] | None = None,
        normal_force: tuple[float, float] | None = None,
    ) -> Envelope:
        """The rectangle ``speed[0]..speed[1]`` x ``pressure[0]..pressure[1]`` (or force)."""
        if (pressure is None) == (normal_force is None):
            raise ParameterError("envelope", "give the pressure range or the normal-force range")
        kind = "pressure" if pressure is not None else "normal_force"
        load = pressure if pressure is not None else normal_force
        (w0, w1), (p0, p1) = (tuple(map(float, speed)), tuple(map(float, load)))
        if not (w1 > w0 and p1 > p0):
            raise ParameterError(
                "envelope", f"needs increasing ranges, got speed {speed} and {kind} {load}"
            )
        return cls(((w0, p0), (w1, p0), (w1, p1), (w0, p1)), kind)

    @property
    def area(self) -> float:
        """[rad/s x bar] (or rad/s x N)."""
        return abs(_shoelace(np.asarray(self.vertices)))

    @property
    def is_rectangle(self) -> bool:
        """An axis-parallel rectangle (its overlaps with the cells have a closed form)."""
        v = np.asarray(self.vertices)
        if v.shape[0] != 4:
            return False
        xs, ys = np.unique(v[:, 0]), np.unique(v[:, 1])
        return (
            xs.size == 2
            and ys.size == 2
            and abs(self.area - np.ptp(xs) * np.ptp(ys)) < (1e-12 * self.area)
        )

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(speed_min, speed_max, load_min, load_max)``."""
        v = np.asarray(self.vertices)
        return (
            float(v[:, 0].min()),
            float(v[:, 0].max()),
            float(v[:, 1].min()),
            float(v[:, 1].max()),
        )

    def cell_areas(self, speeds, loads) -> np.ndarray:
        """Overlap [rad/s x load] of the envelope with each cell of a grid (shape speeds x loads).

        A cell spans the midpoints to its neighbours, clipped to the grid's extent.
        """
        we = _cell_edges(np.asarray(speeds, dtype=float))
        pe = _cell_edges(np.asarray(loads, dtype=float))
        w_lo, w_hi, p_lo, p_hi = self.bounds
        if self.is_rectangle:
            dw = np.clip(np.minimum(we[1:], w_hi) - np.maximum(we[:-1], w_lo), 0.0, None)
            dp = np.clip(np.minimum(pe[1:], p_hi) - np.maximum(pe[:-1], p_lo), 0.0, None)
            return np.outer(dw, dp)
        poly = list(self.vertices)
        out = np.zeros((we.size - 1, pe.size - 1))
        for i in range(we.size - 1):
            if we[i + 1] <= w_lo or we[i] >= w_hi:
                continue
            for j in range(pe.size - 1):
                if pe[j + 1] <= p_lo or pe[j] >= p_hi:
                    continue
                out[i, j] = _overlap(poly, we[i], we[i + 1], pe[j], pe[j + 1])
        return out


def _cell_edges(x: np.ndarray) -> np.ndarray:
    if x.size == 1:
        return np.array([x[0], x[0]])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0]], mid, [x[-1]]])


@dataclass(frozen=True)
class GroanRisk:
    """The risk figure of one map inside an operating envelope.

    Attributes
    ----------
    groan_area : float
        Area of regions II + III inside the envelope [rad/s x bar (or N)].
    area_ii, area_iii, area_slip_cycle, area_failed : float
        By region (class 4: unstable, pure slip; 0: the computation failed).
    envelope_area : float
    fraction : float
        ``groan_area / envelope_area``.
    """

    groan_area: float
    area_ii: float
    area_iii: float
    area_slip_cycle: float
    area_failed: float
    envelope_area: float

    @property
    def fraction(self) -> float:
        return self.groan_area / self.envelope_area


def groan_risk(groan_map: xr.Dataset, envelope: Envelope) -> GroanRisk:
    """Area of regions II + III of ``groan_map`` inside ``envelope`` (module docstring).

    Raises
    ------
    ParameterError
        If the envelope's load kind differs from the map's, or it reaches beyond the grid.
    """
    load = envelope.load_kind
    if load not in groan_map.region.dims:
        other = "normal_force" if load == "pressure" else "pressure"
        raise ParameterError("envelope", f"the envelope is over {load} but the map over {other}")
    speeds = groan_map["speed"].values
    loads = groan_map[load].values
    w_lo, w_hi, p_lo, p_hi = envelope.bounds
    tol_w = 1e-9 * max(1.0, abs(speeds[-1]))
    tol_p = 1e-9 * max(1.0, abs(loads[-1]))
    if (
        w_lo < speeds[0] - tol_w
        or w_hi > speeds[-1] + tol_w
        or p_lo < loads[0] - tol_p
        or (p_hi > loads[-1] + tol_p)
    ):
        raise ParameterError(
            "envelope",
            f"reaches beyond the map (speed {w_lo:g}..{w_hi:g} rad/s, {load} "
            f"{p_lo:g}..{p_hi:g} {_LOAD_UNITS[load]}; map {speeds[0]:g}..{speeds[-1]:g} x "
            f"{loads[0]:g}..{loads[-1]:g})",
        )
    cells = envelope.cell_areas(speeds, loads)
    region = groan_map.region.transpose("speed", load).values

    def area(*codes: int) -> float:
        return float(cells[np.isin(region, codes)].sum())

    return GroanRisk(
        groan_area=area(2, 3),
        area_ii=area(2),
        area_iii=area(3),
        area_slip_cycle=area(4),
        area_failed=area(0),
        envelope_area=envelope.area,
    )


# ---------------------------------------------------------------------------------------------
# variants and critical speeds


def critical_speeds(
    model: BrakeModel,
    pressure: float | None = None,
    *,
    normal_force: float | None = None,
    bracket: tuple[float, float] = (0.05, 1.5),
    settings=None,
    rel_tol: float = 1e-3,
) -> tuple[float, float]:
    """``(Omega_c23, Omega_c12)`` [rad/s] at one load (Fig. 6.11, 4.10).

    ``Omega_c23``: steady sliding loses stability below it (eigenvalues, Brent's method);
    ``Omega_c12``: the stick-slip cycle from stick ceases above it (bisection,
    :func:`~creepgroan.analysis.cycle_boundary`, relative tolerance ``rel_tol``). NaN where
    the bracket holds no such boundary.
    """

    if (pressure is None) == (normal_force is None):
        raise ParameterError("critical_speeds", "give the pressure [bar] or the normal force [N]")
    n = float(model.pressure_to_force(pressure)) if pressure is not None else float(normal_force)
    lo, hi = float(bracket[0]), float(bracket[1])
    try:
        w23 = critical_speed(model, n, lo, hi)
    except ParameterError:
        w23 = math.nan
    load_model = model.at(normal_force=n)
    try:
        w12 = cycle_boundary(
            load_model, (lo, hi), normal_force=n, settings=settings, rel_tol=rel_tol
        )
    except ParameterError:
        w12 = math.nan
    return float(w23), float(w12)


def variant(model: BrakeModel, key: str, value: float) -> BrakeModel:
    """``model`` with one parameter changed, addressed as a model-file key.

    Goes through the model file (``dump_model`` -> ``--set key=value`` -> ``loads_model``),
    so every value is validated and located as in a model file. ``friction.mu_difference``
    (:data:`DERIVED_KEYS`) sets ``mu_static = mu_dynamic + value``.
    """

    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(key, f"must be finite, got {value!r}")
    if key == "friction.mu_difference":
        mu_d = getattr(model.friction, "mu_dynamic", None)
        if mu_d is None or not hasattr(model.friction, "mu_static"):
            raise ParameterError(key, f"the {model.friction.name!r} law has no mu_s and mu_d")
        key, value = "friction.mu_static", float(mu_d) + value
    text = dump_model(model)
    return loads_model(text, model.name, [f"{key}={value!r}"], source=f"variant {key}")


def parameter_value(model: BrakeModel, key: str) -> float:
    """The current value of a sweep key in ``model`` (NaN if the file does not set it)."""

    if key == "friction.mu_difference":
        f = model.friction
        return float(getattr(f, "mu_static", math.nan) - getattr(f, "mu_dynamic", math.nan))
    node = tomllib.loads(dump_model(model))
    for part in key.split("."):
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?", part)
        if m is None or not isinstance(node, dict) or m.group(1) not in node:
            return math.nan
        node = node[m.group(1)]
        if m.group(2) is not None:
            i = int(m.group(2))
            if not isinstance(node, list) or i >= len(node):
                return math.nan
            node = node[i]
    return float(node) if isinstance(node, int | float) else math.nan


def _map_of(model, grid, options, workers):

    return creep_groan_map(model, grid, options, workers=workers)


def compare_variants(
    variants: Mapping[str, BrakeModel],
    grid,
    envelope: Envelope,
    *,
    options=None,
    workers: int | None = None,
    critical_pressure: float | None = None,
    critical_bracket: tuple[float, float] = (0.05, 1.5),
    progress: Callable[[int, int], None] | None = None,
) -> xr.Dataset:
    """Maps, risk figures and critical speeds of brake variants (Fig. 6.9, 6.11).

    Parameters
    ----------
    variants : mapping of str to BrakeModel
        Label -> model; the first is the baseline of the changes.
    grid : MapGrid
    envelope : Envelope
        Over the grid's load kind.
    options : MapOptions, optional
    workers : int, optional
    critical_pressure : float, optional
        Also compute ``Omega_c23`` and ``Omega_c12`` at this pressure [bar] (or normal force
        [N] for a force grid) inside ``critical_bracket`` [rad/s].
    progress : callable, optional
        ``progress(done, total)`` over the variants.

    Returns
    -------
    xarray.Dataset
        dims ``variant`` x ``speed`` x load: ``region``, ``max_real_eigenvalue``; over
        ``variant`` x ``speed``: ``boundary_23``, ``boundary_12``; over ``variant``:
        ``groan_area``, ``area_II``, ``area_III``, ``groan_fraction``, ``groan_area_change``
        (against the first variant), ``relative_change``, and with a critical pressure
        ``omega_c23`` and ``omega_c12`` [rad/s]; the envelope's vertices.
    """
    if not variants:
        raise ParameterError("variants", "give at least one brake variant")
    labels = list(variants)
    maps = []
    risks = []
    crit = []
    for k, label in enumerate(labels):
        ds = _map_of(variants[label], grid, options, workers)
        maps.append(ds)
        risks.append(groan_risk(ds, envelope))
        if critical_pressure is not None:
            m = variants[label]
            if grid.load_kind == "pressure":
                crit.append(critical_speeds(m, critical_pressure, bracket=critical_bracket))
            else:
                crit.append(
                    critical_speeds(m, normal_force=critical_pressure, bracket=critical_bracket)
                )
        if progress is not None:
            progress(k + 1, len(labels))
    load = grid.load_kind
    keep = ["region", "max_real_eigenvalue", "stick_slip", "boundary_23", "boundary_12"]
    out = xr.concat([m[keep] for m in maps], dim="variant", combine_attrs="override").assign_coords(
        variant=("variant", labels, {"long_name": "brake variant"})
    )
    unit = f"rad/s x {_LOAD_UNITS[load]}"
    base = risks[0].groan_area
    out["groan_area"] = (
        "variant",
        [r.groan_area for r in risks],
        {"units": unit, "long_name": "area of regions II + III inside the envelope"},
    )
    out["area_II"] = ("variant", [r.area_ii for r in risks], {"units": unit})
    out["area_III"] = ("variant", [r.area_iii for r in risks], {"units": unit})
    out["area_failed"] = ("variant", [r.area_failed for r in risks], {"units": unit})
    out["groan_fraction"] = (
        "variant",
        [r.fraction for r in risks],
        {"units": "1", "long_name": "groan area over envelope area"},
    )
    out["groan_area_change"] = (
        "variant",
        [r.groan_area - base for r in risks],
        {"units": unit, "long_name": f"change against {labels[0]!r}"},
    )
    out["relative_change"] = (
        "variant",
        [(r.groan_area - base) / base if base > 0 else math.nan for r in risks],
        {"units": "1", "long_name": f"relative change against {labels[0]!r}"},
    )
    if critical_pressure is not None:
        out["omega_c23"] = (
            "variant",
            [c[0] for c in crit],
            {"units": "rad/s", "long_name": "II/III critical speed (eigenvalues)"},
        )
        out["omega_c12"] = (
            "variant",
            [c[1] for c in crit],
            {"units": "rad/s", "long_name": "I/II critical speed (stick-slip cycle)"},
        )
        out.attrs["critical_load"] = float(critical_pressure)
        out.attrs["critical_load_units"] = _LOAD_UNITS[load]
    out["envelope_vertices"] = (
        ("vertex", "axis"),
        np.asarray(envelope.vertices),
        {"long_name": f"operating envelope (speed [rad/s], {load} [{_LOAD_UNITS[load]}])"},
    )
    out = out.assign_coords(axis=("axis", ["speed", load]))
    out.attrs.update({k: v for k, v in maps[0].attrs.items() if k in ("mode", "regions")})
    out.attrs["model_name"] = variants[labels[0]].name
    out.attrs["baseline"] = labels[0]
    out.attrs["envelope_area"] = envelope.area
    for label in labels:
        out.attrs[f"model_toml.{label}"] = dump_model(variants[label])
    return out


def damping_study(
    model: BrakeModel,
    grid,
    envelope: Envelope,
    dampings: Sequence[float] = (2.0, 2.5),
    *,
    options=None,
    workers: int | None = None,
    critical_pressure: float | None = 8.0,
    critical_bracket: tuple[float, float] = (0.05, 1.5),
    progress: Callable[[int, int], None] | None = None,
) -> xr.Dataset:
    """Shaft damping as a countermeasure (thesis 6.2, Fig. 6.9, 6.11).

    :func:`compare_variants` over ``shaft.damping`` values [N m s] (the first is the
    baseline), labelled ``"d = <value> N m s"``; ``shaft_damping`` is a coordinate over
    ``variant``.
    """
    values = [float(d) for d in dampings]
    if not values:
        raise ParameterError("dampings", "give at least one shaft damping")
    variants = {f"d = {d:g} N m s": variant(model, "shaft.damping", d) for d in values}
    if len(variants) != len(values):
        raise ParameterError("dampings", "the damping values must differ")
    ds = compare_variants(
        variants,
        grid,
        envelope,
        options=options,
        workers=workers,
        critical_pressure=critical_pressure,
        critical_bracket=critical_bracket,
        progress=progress,
    )
    return ds.assign_coords(
        shaft_damping=("variant", values, {"units": "N m s", "long_name": "shaft damping"})
    )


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
    progress: Callable[[int, int], None] | None = None,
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


def damping_summary(ds: xr.Dataset) -> str:
    """The text of ``creepgroan countermeasure damping``: per damping the groan area and its
    change, and the critical speeds where :func:`damping_study` computed them."""
    unit = ds["groan_area"].attrs["units"]
    critical = ds.attrs.get("critical_load")
    out = []
    for k, label in enumerate(ds["variant"].values):
        sel = ds.isel(variant=k)
        rel = float(sel["relative_change"])
        line = (
            f"{label}: groan area II + III {float(sel['groan_area']):.4g} {unit} "
            f"({100 * float(sel['groan_fraction']):.1f} % of the envelope"
            + ("" if k == 0 or math.isnan(rel) else f", {100 * rel:+.1f} %")
            + ")"
        )
        if critical is not None and "omega_c23" in ds:
            u = ds.attrs["critical_load_units"]
            line += (
                f"; at {critical:g} {u}: Omega_c23 {float(sel['omega_c23']):.4g} rad/s, "
                f"Omega_c12 {float(sel['omega_c12']):.4g} rad/s"
            )
        out.append(line)
    return "\n".join(out)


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
