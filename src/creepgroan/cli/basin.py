"""``creepgroan basin``: the boundary between the attractors of region II (Coulomb, 1-DOF)."""

from __future__ import annotations

import argparse

from creepgroan.cli._common import number


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "basin",
        help="basin boundary of region II in the phase plane (1-DOF Coulomb, Fig. 3.5)",
        description=(
            "Integrate the slip solution backwards from the critical point (dtheta_e, Omega0) "
            "(thesis Eq. 3.13): trajectories inside that curve go to the equilibrium, those "
            "outside to the stick-slip cycle. Needs a one-dof Coulomb model "
            "(e.g. --set model.type=one-dof)."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument("--speed", metavar="W", help="motor speed [rad/s]")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--pressure", metavar="P", help="brake pressure [bar]")
    load.add_argument("--normal-force", metavar="N", help="normal force [N]")
    p.add_argument("--out", metavar="FILE.nc")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[])
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.analysis.basin import basin_boundary
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    speed = None if args.speed is None else number("--speed", args.speed, positive=True)
    p = None if args.pressure is None else number("--pressure", args.pressure, nonnegative=True)
    f = (
        None
        if args.normal_force is None
        else number("--normal-force", args.normal_force, nonnegative=True)
    )
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        model = model.at(speed=speed, pressure=p, normal_force=f)
        ds = basin_boundary(model)
        if out is not None:
            write_netcdf(ds, out)
        if plot is not None:
            from creepgroan.plot.basin import plot_basin

            save_figure(plot_basin(ds), plot)
    region = "II (equilibrium and stick-slip cycle coexist)" if ds.attrs["region"] == 2 else "I"
    print(
        f"region {region}; critical point ({ds.attrs['critical_angle']:.6g} rad, "
        f"{ds.attrs['speed']:.6g} rad/s); boundary from "
        f"{float(ds.boundary_angle.min()):.6g} to {float(ds.boundary_angle.max()):.6g} rad, "
        f"{float(ds.time_before[-1]):.6g} s of backward slip"
    )
    return 0
