"""``creepgroan manoeuvre``: a drive manoeuvre through the map of creep groan (thesis 6.3).

Reads a TOML manoeuvre file (:mod:`creepgroan.countermeasures.manoeuvre_file`), computes
(or reads, ``--map``) the map of creep groan of its brake, runs the manoeuvre both ways —
the path on the map with region-II memory and the coupled simulation of vehicle and brake —
and, with an ABS, also without it. Prints one line per case with both groan times.
"""

from __future__ import annotations

import argparse

from creepgroan.errors import ParameterError
from creepgroan.progress import ProgressBar

#: Model parameters a map read with ``--map`` must share with the manoeuvre's brake.
_MAP_KEYS = ("shaft.", "pad.", "friction.", "brake.pressure_area", "structure", "friction_law")


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "manoeuvre",
        help="drive-off, stopping, cadence braking, ABS: creep groan along a manoeuvre",
        description=(
            "Run the manoeuvre of FILE.toml (vehicle, brake, pedal pressure, optional ABS): "
            "the time in creep groan from the map with region-II memory and from the fully "
            "coupled simulation of vehicle and brake; with an ABS also without it."
        ),
    )
    p.add_argument("file", metavar="FILE.toml", help="manoeuvre file (docs/manoeuvres.md)")
    p.add_argument("--out", metavar="FILE.nc", help="write the results as NetCDF")
    p.add_argument("--plot", metavar="FILE.png", help="draw the manoeuvre on the map")
    p.add_argument(
        "--map",
        metavar="MAP.nc",
        help="use this map of creep groan (from `creepgroan map --out`) instead of computing one",
    )
    p.add_argument("--workers", metavar="K", help="worker processes for the map (all cores)")
    p.set_defaults(run=run)
    return p


def _check_map(groan_map, model, path: str) -> None:
    from creepgroan.simulation import model_attributes

    if "region" not in groan_map or "pressure" not in groan_map["region"].dims:
        raise ParameterError("--map", f"{path!r} is not a map of creep groan over pressure [bar]")
    mine = model_attributes(model)
    for key, value in mine.items():
        if not key.startswith(_MAP_KEYS):
            continue
        theirs = groan_map.attrs.get(key)
        if theirs is None:
            raise ParameterError(
                "--map", f"{path!r} does not record {key}; compute the map with creepgroan map"
            )
        same = (
            theirs == value
            if isinstance(value, str)
            else abs(float(theirs) - float(value)) <= 1e-9 * max(1.0, abs(float(value)))
        )
        if not same:
            raise ParameterError(
                "--map",
                f"{path!r} is the map of another brake: {key} = {theirs} there, {value} in the "
                "manoeuvre file",
            )


def run(args) -> int:
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, integer
    from creepgroan.countermeasures.vehicle import manoeuvre_summary

    workers = None
    if args.workers is not None:
        workers = integer("--workers", args.workers, minimum=1)
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        ds = _run(args, workers, out, plot)
    print(manoeuvre_summary(ds))
    return 0


def _run(args, workers: int | None, out: str | None, plot: str | None):
    from creepgroan.countermeasures.manoeuvre_file import load_manoeuvre
    from creepgroan.countermeasures.vehicle import default_map_grid, run_manoeuvre
    from creepgroan.io.netcdf import read_netcdf, write_netcdf

    spec = load_manoeuvre(args.file)
    man = spec.manoeuvre
    if args.map:
        groan_map = read_netcdf(args.map)
        _check_map(groan_map, man.model, args.map)
    else:
        from creepgroan.analysis.maps import creep_groan_map

        grid = spec.map_grid or default_map_grid(man)
        groan_map = creep_groan_map(man.model, grid, workers=workers)
    bar = ProgressBar("manoeuvre", "case")
    try:
        ds = run_manoeuvre(
            man, groan_map, spec.settings, compare_abs=spec.compare_abs, progress=bar
        )
    finally:
        bar.close()
    ds.attrs["manoeuvre_file"] = spec.text
    ds.attrs["manoeuvre_title"] = spec.title
    if out is not None:
        write_netcdf(ds, out)
    if plot is not None:
        from creepgroan.plot.manoeuvres import save_manoeuvre_plot

        save_manoeuvre_plot(ds, plot)
    return ds
