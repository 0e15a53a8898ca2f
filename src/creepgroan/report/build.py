"""Compute a study and write it up as one HTML document (``creepgroan report``).

Every number in the report comes from the library: the maps from
:func:`creepgroan.analysis.maps.creep_groan_map`, the model's critical points from
:func:`creepgroan.identify.boundaries.model_boundary`, the diagrams from
:func:`creepgroan.analysis.bifurcation.bifurcation`, the time histories from
:func:`creepgroan.simulation.simulate`, the FRF fit from
:func:`creepgroan.identify.modal_reduction.fit_frf`.
"""

from __future__ import annotations

import datetime as _dt
import importlib
import importlib.util
import math
import platform
import sys
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from creepgroan._version import __version__
from creepgroan.analysis.bifurcation import bifurcation
from creepgroan.analysis.limit_cycle import REGION_NAMES
from creepgroan.analysis.maps import MapGrid, MapOptions, creep_groan_map, tiles
from creepgroan.errors import ParameterError
from creepgroan.identify.boundaries import model_boundary
from creepgroan.identify.frf import to_velocity
from creepgroan.identify.modal_reduction import fit_frf
from creepgroan.io.calibration_points import CalibrationPoint, read_calibration_points
from creepgroan.io.frf_files import read_frf
from creepgroan.io.presets import resolve_model
from creepgroan.io.records import read_record
from creepgroan.io.units import KEY_UNITS
from creepgroan.models import BrakeModel
from creepgroan.models.serialize import dump_model
from creepgroan.report.html import escape, figure_html, page, table_html
from creepgroan.report.study import Study
from creepgroan.signals.spectrum import dominant_frequency
from creepgroan.simulation import simulate

__all__ = ["CONTINUATION_MODULE", "Report", "build_report", "continuation_available"]

#: The optional analysis a ``[continuation]`` section calls (included only where it exists).
CONTINUATION_MODULE = "creepgroan.analysis.continuation"

#: Relative tolerance of the model's I/II critical points in the table.
POINT_REL_TOL = 1e-3


def continuation_available() -> bool:
    """Whether this installation has :data:`CONTINUATION_MODULE`."""
    try:
        return importlib.util.find_spec(CONTINUATION_MODULE) is not None
    except ModuleNotFoundError:
        return False


@dataclass
class CriticalPoint:
    """One row of the critical-points table: a measured point and the model's value."""

    point: CalibrationPoint
    model: float
    note: str = ""

    @property
    def error(self) -> float:
        """Relative difference model - measured [1] (NaN without a model value)."""
        return (self.model - self.point.measured) / self.point.measured


@dataclass
class Report:
    """A computed study: the HTML document and what it found.

    Attributes
    ----------
    study : Study
    html : str
        The self-contained document.
    maps : dict of str to xarray.Dataset
        The maps, by label.
    critical_points : list of CriticalPoint
    simulations : dict of str to xarray.Dataset
        The runs at the marked points, by label.
    """

    study: Study
    html: str
    maps: dict[str, xr.Dataset] = field(default_factory=dict)
    critical_points: list[CriticalPoint] = field(default_factory=list)
    simulations: dict[str, xr.Dataset] = field(default_factory=dict)
    sections: list[str] = field(default_factory=list)

    def summary(self) -> str:
        lines = [f"report: {self.study.title}"]
        for label, ds in self.maps.items():
            counts = {REGION_NAMES[k]: int((ds.region.values == k).sum()) for k in REGION_NAMES}
            text = ", ".join(f"{k}: {v}" for k, v in counts.items() if v)
            lines.append(f"  map {label}: {ds.region.shape[0]} x {ds.region.shape[1]} ({text})")
        for cp in self.critical_points:
            model = f"{cp.model:.4g}" if math.isfinite(cp.model) else "-"
            err = f" ({100 * cp.error:+.1f} %)" if math.isfinite(cp.model) else f" ({cp.note})"
            lines.append(
                f"  {cp.point.name}: measured {cp.point.measured:g}, model {model} "
                f"{cp.point.unit}{err}"
            )
        lines.append(f"  sections: {', '.join(self.sections)}")
        return "\n".join(lines)


class _Counter:
    def __init__(self, total: int, progress: Callable[[int, int], None] | None) -> None:
        self.total = total
        self.done = 0
        self.progress = progress
        self.report(0)

    def report(self, step: int = 1) -> None:
        self.done = min(self.total, self.done + step)
        if self.progress is not None:
            self.progress(self.done, self.total)


def _grid(study: Study) -> MapGrid:
    m = study.map
    return MapGrid.linspace(m.speed, m.load, m.load_kind)


def _options(study: Study) -> MapOptions:
    return MapOptions(exhaustive=study.map.exhaustive, tile_lines=study.map.tile_lines)


def _check(study: Study, model: BrakeModel, variants: dict[str, BrakeModel]) -> None:
    """What would fail late, found before any computation."""
    if study.map is not None:
        _grid(study)  # checks the grid
        if study.map.load_kind == "pressure" and model.pressure_area is None:
            raise ParameterError(
                f"{study.path}: [map] pressure", "the model has no [brake] pressure_area"
            )
    if study.bifurcations and model.friction.set_valued:
        raise ParameterError(
            f"{study.path}: [[bifurcation]]",
            f"the bifurcation diagram needs a smooth law, the model's is {model.friction.name}",
        )
    for p in study.points:
        if p.load_kind == "pressure" and model.pressure_area is None:
            raise ParameterError(
                f"{study.path}: [[points]] {p.label}", "the model has no [brake] pressure_area"
            )


def _matching_map(point: CalibrationPoint, maps: dict[str, tuple[tuple[str, ...], xr.Dataset]]):
    for label, (overrides, ds) in maps.items():
        if sorted(overrides) == sorted(point.overrides) and point.load_kind in ds.region.dims:
            return label
    return None


def build_report(
    study: Study,
    *,
    command_line: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    workers: int | None = 1,
    date: str | None = None,
) -> Report:
    """Compute everything ``study`` asks for and lay it out as one HTML document.

    Parameters
    ----------
    study : Study
        From :func:`creepgroan.report.study.load_study`.
    command_line : str, optional
        Recorded in the provenance (default: this process' arguments).
    progress : callable, optional
        ``progress(done, total)`` over the work units (map tiles, critical points,
        simulations, diagrams, fits).
    workers : int, optional
        Worker processes of the maps (``None``: all cores).
    date : str, optional
        The date recorded (default: now, UTC, ISO 8601).

    Returns
    -------
    Report

    Raises
    ------
    ParameterError
        A bad model, override, file or request of the study (before the long work where
        it can be seen in advance).
    """
    from creepgroan.plot.bifurcation import plot_bifurcation
    from creepgroan.plot.simulation import (
        plot_phase_portrait,
        plot_spectrum,
        plot_time_histories,
    )
    from creepgroan.plot.study import plot_map_with_points

    model = resolve_model(study.model, study.overrides)
    variants = {
        v.label: resolve_model(study.model, study.overrides + v.overrides) for v in study.variants
    }
    _check(study, model, variants)
    measured = read_calibration_points(study.measured) if study.measured is not None else []
    n_tiles = len(tiles(_grid(study), _options(study))) if study.map is not None else 0
    total = (
        n_tiles * (1 + len(variants))
        + len(measured)
        + len(study.points)
        + len(study.bifurcations)
        + (study.frf is not None)
        + (study.identification is not None)
        + (study.continuation is not None and continuation_available())
    )
    counter = _Counter(max(total, 1), progress)
    report = Report(study, "")
    sections: list[tuple[str, str, str]] = []

    # -- critical points (first: their predictions go onto the maps) --------------------
    rows = []
    for cp in measured:
        m = resolve_model(study.model, study.overrides + cp.overrides)
        try:
            value = model_boundary(m, cp, rel_tol=POINT_REL_TOL)
            note = ""
        except ParameterError as exc:
            value, note = float("nan"), exc.what
        report.critical_points.append(CriticalPoint(cp, value, note))
        counter.report()

    # -- maps ---------------------------------------------------------------------------
    if study.map is not None:
        grid, options = _grid(study), _options(study)
        runs = {"study model": (study.overrides, model)}
        runs.update(
            {
                label: (study.overrides + v.overrides, variants[label])
                for label, v in ((v.label, v) for v in study.variants)
            }
        )
        maps: dict[str, tuple[tuple[str, ...], xr.Dataset]] = {}
        for label, (overrides, m) in runs.items():
            start = counter.done
            ds = creep_groan_map(
                m,
                grid,
                options,
                workers=workers,
                progress=lambda d, t, s=start: (
                    setattr(counter, "done", s + d),
                    counter.report(0),
                ),
            )
            counter.done = start + n_tiles
            report.maps[label] = ds
            maps[label] = (tuple(o for o in overrides if o not in study.overrides), ds)
        body = [
            f"<p>Regions over motor speed and {escape(grid.load_kind.replace('_', ' '))}: "
            "I stable steady sliding without a stick-slip cycle, II stable steady sliding "
            "beside a stick-slip cycle (hysteresis), III unstable steady sliding with "
            "stick-slip (thesis 3.2.1 and Fig. 4.9). Filled markers: measured critical "
            "points; open markers: the model's values of the same points.</p>"
        ]
        for i, (label, (over, ds)) in enumerate(maps.items()):
            on = [c for c in report.critical_points if _matching_map(c.point, {label: (over, ds)})]
            meas = [(c.point.boundary, c.point.speed, c.point.load, c.point.name) for c in on]
            pred = [
                (
                    c.point.boundary,
                    c.model if c.point.ramp == "speed" else c.point.speed,
                    c.point.load if c.point.ramp == "speed" else c.model,
                )
                for c in on
                if math.isfinite(c.model)
            ]
            counts = {REGION_NAMES[k]: int((ds.region.values == k).sum()) for k in REGION_NAMES}
            title = f"{label}" + (f" ({', '.join(over)})" if over else "")
            fig = plot_map_with_points(ds, meas, pred, title=f"map of creep groan: {title}")
            body.append(figure_html(fig, f"Map of creep groan, {title}", f"map-{i}"))
            body.append(
                table_html(
                    ["region", "cells"],
                    [(k, v) for k, v in counts.items() if v],
                    f"map-{i}-counts",
                )
            )
        sections.append(("maps", "Maps of creep groan", "".join(body)))

    if report.critical_points:
        rows = []
        for c in report.critical_points:
            p = c.point
            ok = math.isfinite(c.model)
            rows.append(
                (
                    p.quantity,
                    p.condition,
                    p.measured,
                    c.model if ok else "-",
                    p.unit,
                    f"{100 * c.error:+.1f} %" if ok else c.note,
                    p.source,
                )
            )
        errs = [abs(c.error) for c in report.critical_points if math.isfinite(c.model)]
        worst = f"{100 * max(errs):.1f} %" if errs else "-"
        sections.append(
            (
                "critical-points",
                "Critical points: model against measurement",
                "<p>The model's value of each measured point's ramped coordinate, on the "
                "point's boundary (II/III: loss of stability of steady sliding, thesis "
                "Eq. 3.45; I/II: the stick-slip cycle appears). "
                f"Worst relative difference: {worst}. Source: "
                f"<code>{escape(study.measured.name)}</code>.</p>"
                + table_html(
                    ["point", "held", "measured", "model", "unit", "model - measured", "source"],
                    rows,
                    "critical-points-table",
                ),
            )
        )

    # -- bifurcation diagrams -----------------------------------------------------------
    if study.bifurcations:
        body = []
        for i, b in enumerate(study.bifurcations):
            values = np.linspace(*b.values)
            kwargs = {"speeds": None, "pressures": None, "normal_forces": None}
            key = {"speed": "speeds", "pressure": "pressures", "normal_force": "normal_forces"}
            kwargs[key[b.sweep]] = values
            for name, v in b.held.items():
                kwargs[key[name]] = v
            ds = bifurcation(model, **kwargs)
            units = {"speed": "rad/s", "pressure": "bar", "normal_force": "N"}
            held = ", ".join(f"{k.replace('_', ' ')} {v:g} {units[k]}" for k, v in b.held.items())
            caption = f"{b.label}: along {b.sweep.replace('_', ' ')}" + (
                f" at {held}" if held else ""
            )
            body.append(
                figure_html(plot_bifurcation(ds, title=caption), caption, f"bifurcation-{i}")
            )
            counter.report()
        sections.append(
            (
                "bifurcation",
                "Bifurcation diagrams",
                "<p>Largest real part of the eigenvalues of steady sliding (red) and the "
                "peak-to-peak amplitude of the stick-slip cycle started from stick (blue), "
                "regions shaded (thesis Fig. 3.13).</p>" + "".join(body),
            )
        )

    # -- marked points ------------------------------------------------------------------
    if study.points:
        body = []
        for i, p in enumerate(study.points):
            load = {p.load_kind: p.load}
            ds = simulate(model, p.duration, speed=p.speed, sample_rate=p.sample_rate, **load)
            report.simulations[p.label] = ds
            half = ds.isel(time=slice(ds.sizes["time"] // 2, None))
            rate = half["torsion_rate"].values
            f0 = dominant_frequency(rate, p.sample_rate, min_frequency=1.0)
            ptp = float(np.ptp(half["torsion_angle"].values))
            stick = float(half["stick"].values.mean()) if "stick" in half else float("nan")
            unit = "bar" if p.load_kind == "pressure" else "N"
            where = f"{p.label}: {p.speed:g} rad/s, {p.load:g} {unit}"
            body.append(f"<h3>{escape(where)}</h3>")
            body.append(
                table_html(
                    ["quantity (second half of the run)", "value"],
                    [
                        ("dominant frequency of the torsion rate [Hz]", f0),
                        ("torsion angle, peak-to-peak [rad]", ptp),
                        ("stick fraction [1]", stick),
                        ("simulated time [s]", p.duration),
                    ],
                    f"point-{i}-table",
                )
            )
            body.append(
                figure_html(plot_time_histories(ds), f"time histories, {where}", f"point-{i}-time")
            )
            body.append(
                figure_html(plot_phase_portrait(ds), f"phase portrait, {where}", f"point-{i}-phase")
            )
            body.append(figure_html(plot_spectrum(ds), f"spectrum, {where}", f"point-{i}-spectrum"))
            counter.report()
        sections.append(("points", "Marked operating points", "".join(body)))

    if study.frf is not None:
        sections.append(("frf", "FRF identification", _frf_section(study.frf)))
        counter.report()
    if study.identification is not None:
        sections.append(
            ("identification", "Friction identification", _identification_section(study, model))
        )
        counter.report()
    if study.continuation is not None and continuation_available():
        sections.append(("continuation", "Continuation", _continuation_section(study, model)))
        counter.report()

    sections.append(("parameters", "Parameters of the model", _parameters(model, study)))
    sections.append(("provenance", "Provenance", _provenance(study, model, command_line, date)))
    if study.description:
        sections.insert(0, ("about", "About this study", f"<p>{escape(study.description)}</p>"))
    report.sections = [s[0] for s in sections]
    report.html = page(study.title, sections)
    return report


def _frf_section(frf: dict) -> str:
    from creepgroan.plot.frf import plot_frf_fit

    ds = read_frf(frf["file"], index=frf.get("index"))
    velocity = to_velocity(ds)
    fit = fit_frf(
        velocity.frequency.values,
        velocity.frf.values,
        n_modes=frf.get("modes", "auto"),
        band=frf.get("band"),
    )
    if not fit.modes:
        raise ParameterError(str(frf["file"]), "no physical mode found; widen band or give modes")
    rows = [
        (
            i + 1,
            math.sqrt(m.stiffness) / (2 * math.pi),
            m.damping / (2 * math.sqrt(m.stiffness)),
            m.alpha,
            m.damping,
            m.stiffness,
        )
        for i, m in enumerate(fit.modes)
    ]
    table = table_html(
        ["mode", "f [Hz]", "damping ratio", "alpha [1/kg]", "d [1/s]", "k [1/s^2]"],
        rows,
        "frf-modes",
    )
    name = frf["file"].name
    return (
        f"<p>Modes of Eq. 5.9 fitted ({escape(fit.method)}) to <code>{escape(name)}</code> "
        f"over {fit.band[0]:g} to {fit.band[1]:g} Hz.</p>"
        + table
        + figure_html(plot_frf_fit(fit), f"FRF fit, {name}", "frf-fit")
    )


def _friction_rows(model: BrakeModel, identified: BrakeModel) -> list[tuple]:
    study_fr = tomllib.loads(dump_model(model)).get("friction", {})
    ident_fr = tomllib.loads(dump_model(identified)).get("friction", {})
    rows = []
    for key in sorted(set(study_fr) | set(ident_fr)):
        a, b = study_fr.get(key), ident_fr.get(key)
        rel = (
            f"{100 * (b - a) / a:+.1f} %"
            if isinstance(a, float) and isinstance(b, float) and a
            else ""
        )
        unit = KEY_UNITS[f"friction.{key}"].unit if f"friction.{key}" in KEY_UNITS else ""
        rows.append((key, unit, "-" if a is None else a, "-" if b is None else b, rel))
    return rows


def _identification_section(study: Study, model: BrakeModel) -> str:
    from creepgroan.plot.study import plot_record_against_model

    d = study.identification
    if "recording" in d:
        return _identification_run(study, model)
    record = read_record(d["record"], option=f"{study.path}: [identification] record")
    identified = resolve_model(d["model"])
    rows = _friction_rows(model, identified)
    t = record["time"].values
    duration = float(min(t[-1] - t[0], 2.0))
    fs = float(1.0 / np.median(np.diff(t)))
    sim = simulate(identified, duration, sample_rate=fs, force=True)
    label = d.get("label", "identified model")
    return (
        f"<p>Friction parameters of the study model and of <code>{escape(label)}</code> "
        f"(identified from <code>{escape(d['record'].name)}</code>, thesis 4.2).</p>"
        + table_html(["key", "unit", "study model", label, "difference"], rows, "identified")
        + figure_html(
            plot_record_against_model(record, sim),
            f"record against the {label}",
            "identification-fit",
        )
    )


def _identification_run(study: Study, model: BrakeModel) -> str:
    """Run ``creepgroan identify friction`` on the study's ``recording`` (thesis 4.2): the
    five bristle parameters with their 95 % intervals, the fit picture (Figs. 4.5, 4.8)."""
    from creepgroan.identify.bristle import identify_bristle, with_budget
    from creepgroan.io.model_file import loads_model

    d = study.identification
    where = f"{study.path}: [identification]"
    if "model" in d:
        structure = resolve_model(d["model"], d["set"])
    else:  # the study's model (with its overrides) gives the structure
        structure = resolve_model(study.model, study.overrides + d["set"])
    channels = str(d["channels"]) if "channels" in d else None
    record = read_record(d["recording"], option=f"{where} recording", channels=channels)
    method = d["method"]
    if "max_evaluations" in d:
        method = with_budget(method, d["max_evaluations"])
    result = identify_bristle(
        record,
        structure,
        method=method,
        seed=d.get("seed", 0),
        window=d.get("window"),
        workers=d.get("workers", 1),
        progress=False,
    )
    label = d.get("label", "identified model")
    identified = loads_model(result.model_text(), label)
    estimates = [
        (
            e.symbol,
            e.unit,
            e.value,
            e.lower,
            e.upper,
            f"+-{100 * e.relative_halfwidth:.2g} %"
            if math.isfinite(e.relative_halfwidth) and e.relative_halfwidth <= 10
            else "undetermined",
            "weak" if e.weakly_determined else "",
        )
        for e in result.estimates
    ]
    window = d.get("window")
    if isinstance(window, tuple):
        window = f"{window[0]:g}:{window[1]:g}"
    span = f", window {window} s" if window else ""
    return (
        f"<p>The bristle law identified from <code>{escape(d['recording'].name)}</code> by "
        f"minimising W(X) of Eq. 4.2 ({escape(result.method)}, seed {result.seed}, "
        f"{result.n_evaluations} simulations{escape(span)}; thesis 4.2): estimates with "
        "Gauss-Newton 95 % intervals.</p>"
        + table_html(
            ["parameter", "unit", "estimate", "95 % low", "95 % high", "half-width", "flag"],
            estimates,
            "identification-estimates",
        )
        + f"<pre>{escape(result.summary())}</pre>"
        + "<p>Against the study model's friction law:</p>"
        + table_html(
            ["key", "unit", "study model", label, "difference"],
            _friction_rows(model, identified),
            "identified",
        )
        + figure_html(
            result.plot(), f"identification fit, {d['recording'].name}", "identification-fit"
        )
    )


def _continuation_section(study: Study, model: BrakeModel) -> str:
    """``continuation(model, **section)`` of :data:`CONTINUATION_MODULE`: its summary, its
    picture (``plot()``, else every curve of ``to_dataset()``)."""
    from creepgroan.plot.study import plot_curves

    module = importlib.import_module(CONTINUATION_MODULE)
    func = getattr(module, "continuation", None)
    if func is None:
        return (
            f'<p class="note">{escape(CONTINUATION_MODULE)} offers no continuation() '
            "function; the request was not run.</p>"
        )
    try:
        result = func(model, **study.continuation)
    except TypeError as exc:
        raise ParameterError(f"{study.path}: [continuation]", str(exc)) from None
    text = result.summary() if hasattr(result, "summary") else ""
    body = f"<pre>{escape(text)}</pre>" if text else ""
    if hasattr(result, "plot"):
        fig = result.plot()
    else:
        ds = result.to_dataset() if hasattr(result, "to_dataset") else result
        fig = plot_curves(ds) if isinstance(ds, xr.Dataset) else None
    if fig is not None:
        body += figure_html(fig, "continuation", "continuation-plot")
    return body


def _parameters(model: BrakeModel, study: Study) -> str:
    tree = tomllib.loads(dump_model(model))
    rows = []
    for section, body in tree.items():
        if section == "meta" or not isinstance(body, dict):
            continue
        for key, value in body.items():
            unit = KEY_UNITS[f"{section}.{key}"].unit if f"{section}.{key}" in KEY_UNITS else ""
            if isinstance(value, list | dict):
                value = str(value)
            rows.append((section, key, value, unit))
    extra = ""
    if study.variants:
        extra = table_html(
            ["variant", "overrides"],
            [(v.label, ", ".join(v.overrides)) for v in study.variants],
            "variants",
        )
    return (
        f"<p>Model <code>{escape(model.name)}</code>"
        + (f" with {escape(', '.join(study.overrides))}" if study.overrides else "")
        + " (SI units unless the unit says otherwise).</p>"
        + table_html(["section", "key", "value", "unit"], rows, "parameters-table")
        + extra
    )


def _provenance(study: Study, model: BrakeModel, command_line: str | None, date: str | None):
    if command_line is None:
        command_line = " ".join(sys.argv)
    when = date or _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    rows = [
        ("creepgroan version", __version__),
        ("command line", command_line),
        ("date (UTC)", when),
        ("study file", str(study.path)),
        ("Python", platform.python_version()),
        ("NumPy", np.__version__),
        (
            "continuation",
            "included" if continuation_available() else f"{CONTINUATION_MODULE} not installed",
        )
        if study.continuation is not None
        else ("continuation", "not requested"),
    ]
    return (
        table_html(["item", "value"], rows, "provenance-table")
        + "<h3>Study file</h3><pre>"
        + escape(study.text)
        + '</pre><h3>Model file (as used)</h3><pre id="model-toml">'
        + escape(dump_model(model))
        + "</pre>"
    )
