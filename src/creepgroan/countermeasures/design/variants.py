"""Design variants of a brake model: one parameter changed, their maps and critical speeds
side by side, shaft damping as a countermeasure (thesis 6.2).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from creepgroan.analysis.limit_cycle import cycle_boundary
from creepgroan.analysis.maps import creep_groan_map
from creepgroan.analysis.stability import critical_speed
from creepgroan.countermeasures.design.envelope import _LOAD_UNITS, Envelope, groan_risk
from creepgroan.errors import ParameterError
from creepgroan.io.model_file import loads_model
from creepgroan.models import BrakeModel
from creepgroan.models.serialize import dump_model
from creepgroan.progress import Progress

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
    progress: Progress | None = None,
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
    progress: Progress | None = None,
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
