"""``creepgroan bifurcation``: eigenvalue and stick-slip amplitude along speed or load."""

from __future__ import annotations

import argparse

from creepgroan.errors import ParameterError

#: Most points of a sweep (each one is a cycle search).
MAX_POINTS = 2000


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "bifurcation",
        help="largest eigenvalue and stick-slip amplitude along speed or pressure",
        description=(
            "Sweep one of --speed, --pressure, --normal-force as A:B:N (N points), hold the "
            "other at a value (default: the model's); print and draw the largest real "
            "eigenvalue of steady sliding and the stick-slip cycle (thesis Fig. 3.13)."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument("--speed", metavar="W|A:B:N", help="motor speed [rad/s] or a sweep")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--pressure", metavar="P|A:B:N", help="brake pressure [bar] or a sweep")
    load.add_argument("--normal-force", metavar="N|A:B:N", help="normal force [N] or a sweep")
    p.add_argument("--log", action="store_true", help="space the sweep logarithmically")
    p.add_argument("--out", metavar="FILE.nc")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[])
    p.set_defaults(run=run)
    return p


def _value_or_sweep(option: str, text: str | None, log: bool):
    import numpy as np

    from creepgroan.cli._common import number
    from creepgroan.cli.map import parse_range

    if text is None:
        return None
    if text.count(":") == 2:
        a, b, n = parse_range(option, text)
        if log:
            if a <= 0:
                raise ParameterError(option, "a logarithmic sweep needs A > 0")
            return np.geomspace(a, b, n)
        return np.linspace(a, b, n)
    return number(option, text, nonnegative=True)


def run(args) -> int:
    import numpy as np

    from creepgroan.analysis.bifurcation import bifurcation
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    speeds = _value_or_sweep("--speed", args.speed, args.log)
    pressures = _value_or_sweep("--pressure", args.pressure, args.log)
    forces = _value_or_sweep("--normal-force", args.normal_force, args.log)
    if sum(np.ndim(x) == 1 for x in (speeds, pressures, forces) if x is not None) != 1:
        raise ParameterError("bifurcation", "sweep exactly one quantity (A:B:N)")
    n = max(np.size(x) for x in (speeds, pressures, forces) if x is not None)
    if n > MAX_POINTS:
        raise ParameterError(
            "bifurcation", f"{n} points: more than {MAX_POINTS} (each needs a cycle search)"
        )
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        ds = bifurcation(model, speeds=speeds, pressures=pressures, normal_forces=forces)
        if out is not None:
            write_netcdf(ds, out)
        if plot is not None:
            from creepgroan.plot.bifurcation import plot_bifurcation

            save_figure(plot_bifurcation(ds), plot)
    name = ds.attrs["swept"]
    names = {0: "failed", 1: "I", 2: "II", 3: "III", 4: "4"}
    unit = ds[name].attrs["units"]
    print(f"{name} [{unit}]  max Re(lambda) [1/s]  region  peak-to-peak [rad]  frequency [Hz]")
    for i in range(ds.sizes[name]):
        print(
            f"{ds[name].values[i]:10.4g}  {ds.max_real_eigenvalue.values[i]:12.5g}  "
            f"{names[int(ds.region.values[i])]:>6}  {ds.amplitude.values[i]:12.4g}  "
            f"{ds.frequency.values[i]:10.4g}"
        )
    return 0
