"""``creepgroan stability``: steady sliding, its eigenvalues, stable or not."""

from __future__ import annotations

import argparse

from creepgroan.cli._common import number


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "stability",
        help="equilibrium and Jacobian eigenvalues at one operating point",
        description=(
            "Print the steady-sliding equilibrium of MODEL, the eigenvalues of the Jacobian "
            "there and whether it is stable (the II/III criterion of the map of creep groan)."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument("--speed", metavar="W", help="motor speed [rad/s]")
    load = p.add_mutually_exclusive_group()
    load.add_argument("--pressure", metavar="P", help="brake pressure [bar]")
    load.add_argument("--normal-force", metavar="N", help="normal force [N]")
    p.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a model-file value (repeatable)",
    )
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.analysis.stability import stability
    from creepgroan.io.presets import resolve_model

    model = resolve_model(args.model, args.set)
    speed = None if args.speed is None else number("--speed", args.speed, nonnegative=True)
    pressure = (
        None if args.pressure is None else number("--pressure", args.pressure, nonnegative=True)
    )
    force = (
        None
        if args.normal_force is None
        else number("--normal-force", args.normal_force, nonnegative=True)
    )
    print(stability(model, speed=speed, pressure=pressure, normal_force=force).report())
    return 0
