"""``creepgroan simulate``: one time simulation, NetCDF out, pictures, a summary line."""

from __future__ import annotations

import argparse

from creepgroan.cli._common import level, number
from creepgroan.progress import ProgressBar


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "simulate",
        help="simulate a brake model in time",
        description=(
            "Simulate MODEL (a preset name or a TOML model file) and print one summary "
            "line: stick-slip yes/no, dominant frequency, peak-to-peak torsion, stick fraction."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name (see `creepgroan presets`) or .toml")
    p.add_argument("--speed", metavar="W", help="motor speed [rad/s], or a ramp A:B")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--pressure", metavar="P", help="brake pressure [bar], or a ramp A:B")
    load.add_argument("--normal-force", metavar="N", help="normal force [N], or a ramp A:B")
    p.add_argument("--duration", metavar="T", default="1.0", help="simulated time [s] (1)")
    p.add_argument(
        "--initial",
        default="stick",
        help="initial state: stick (just below break-away), equilibrium or rest (stick)",
    )
    p.add_argument(
        "--sample-rate", metavar="HZ", default="20000", help="output sample rate [Hz] (20000)"
    )
    p.add_argument("--rtol", default="1e-8", help="relative tolerance of the integrator (1e-8)")
    p.add_argument(
        "--solver",
        default="radau",
        help="stiff integrator for smooth laws: radau (default), rodas4, rodas5p",
    )
    p.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a model-file value (repeatable), e.g. --set shaft.damping=2.5",
    )
    p.add_argument("--out", metavar="FILE.nc", help="write the time histories as NetCDF")
    p.add_argument("--plots", metavar="DIR", help="write PNG pictures into DIR")
    p.add_argument("--time-range", metavar="A:B", help="draw the pictures of A..B s only")
    p.add_argument(
        "--force",
        action="store_true",
        help="run beyond the size limit (docs/errors.md) or below the safe sample rate",
    )
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.cli._common import NETCDF, Outputs
    from creepgroan.errors import ParameterError
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model
    from creepgroan.simulation import INITIAL_STATES, check_samples, simulate_description

    duration = number("--duration", args.duration, positive=True)
    sample_rate = number("--sample-rate", args.sample_rate, positive=True)
    rtol = number("--rtol", args.rtol, positive=True)
    if args.initial not in INITIAL_STATES:
        raise ParameterError(
            "--initial", f"unknown {args.initial!r}; allowed: {', '.join(INITIAL_STATES)}"
        )
    from creepgroan.solvers.smooth import SOLVERS

    if args.solver not in SOLVERS:
        raise ParameterError("--solver", f"unknown {args.solver!r}; allowed: {', '.join(SOLVERS)}")
    check_samples(duration, sample_rate, force=args.force, where="--sample-rate")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plots = outs.directory("--plots", args.plots)
        model = resolve_model(args.model, args.set)
        speed = level("--speed", args.speed, duration)
        pressure = level("--pressure", args.pressure, duration)
        normal_force = level("--normal-force", args.normal_force, duration)
        with ProgressBar("simulate", "s", enabled=duration >= 5) as progress:
            # the Dataset's parts: written to NetCDF without importing xarray (start-up)
            ds = simulate_description(
                model,
                duration,
                speed=speed,
                pressure=pressure,
                normal_force=normal_force,
                initial=args.initial,
                sample_rate=sample_rate,
                rtol=rtol,
                progress=progress,
                solver=SOLVERS[args.solver](),
                force=args.force,
            )
        if out is not None:
            write_netcdf(ds, out)
        if plots is not None:
            from creepgroan.cli._args import pair
            from creepgroan.plot.simulation import save_simulation_plots

            save_simulation_plots(
                ds.to_xarray(), plots, time_range=pair("--time-range", args.time_range)
            )
    from creepgroan.signals.stickslip import summarize

    print(summarize(ds).line())
    return 0
