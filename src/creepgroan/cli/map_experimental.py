"""``creepgroan map-experimental``: the experimental map from boundary points (thesis Fig. 5.13).

Registered in ``creepgroan.cli.main.COMMANDS`` as
``"map-experimental": "creepgroan.cli.map_experimental"``.
"""

from __future__ import annotations

import argparse

from creepgroan.cli._common import number


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "map-experimental",
        help="fit the map's boundaries to measured critical pressures (table or ramp files)",
        description=(
            "Fit polynomial regressions to the measured boundary points (speed, p_c12) of "
            "the I/II boundary and (speed, p_c23) of the II/III boundary (thesis 5.4, Fig. "
            "5.13). POINTS is one table (.csv with columns 'speed [rad/s],p_c12 [bar],p_c23 "
            "[bar]', or .toml with [[point]] tables) or one or more pressure-ramp recordings "
            "(up and back down at constant speed), from which p_c23 (groan starts on the way "
            "up) and p_c12 (groan stops on the way down) are detected. With --over the "
            "simulated map is drawn underneath and compared. See docs/measurements.md."
        ),
    )
    p.add_argument("points", metavar="POINTS", nargs="+", help="a table, or ramp recordings")
    p.add_argument("--degree", metavar="D", default="2", help="polynomial degree (2)")
    p.add_argument(
        "--confidence", metavar="C", default="0.95", help="level of the confidence bands (0.95)"
    )
    p.add_argument("--channels", metavar="MAP.toml", help="channel map of the ramp recordings")
    p.add_argument(
        "--model",
        metavar="MODEL",
        help="preset or model file: stick-slip scale and friction radius for ramp recordings",
    )
    p.add_argument("--over", metavar="MAP.nc", help="a simulated map (creepgroan map --out)")
    p.add_argument("--plot", metavar="FILE.png", help="write the picture (Fig. 5.13)")
    p.add_argument("--out", metavar="FILE.nc", help="write the fitted boundaries (NetCDF)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.cli._args import located
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.errors import ParameterError
    from creepgroan.identify.experimental_map import map_from_measurements
    from creepgroan.io.netcdf import read_netcdf, write_netcdf
    from creepgroan.io.presets import resolve_model

    degree = number("--degree", args.degree, nonnegative=True)
    if degree != int(degree):
        raise ParameterError("--degree", f"expected an integer 0..10, got {args.degree!r}")
    flags = [("--degree", "degree", None, None, None), ("--confidence", "confidence", *[None] * 3)]
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        with located(flags):
            result = map_from_measurements(
                args.points,
                degree=int(degree),
                confidence=number("--confidence", args.confidence, positive=True),
                channels=args.channels,
                model=resolve_model(args.model, []) if args.model else None,
                over=read_netcdf(args.over) if args.over else None,
                over_name=args.over or "",
            )
        if plot is not None:
            save_figure(result.plot(), plot)
        if out is not None:
            write_netcdf(result.to_dataset(), out)
    print(result.summary())
    return 0
