"""``creepgroan continuation``: periodic orbits from the Hopf point through grazing to the fold."""

from __future__ import annotations

import argparse

from creepgroan.errors import ParameterError


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "continuation",
        help="continue periodic orbits from the Hopf point (fold = I/II boundary)",
        description=(
            "Follow the branch of periodic orbits born at the Hopf point of steady sliding "
            "along --speed A:B [rad/s], --pressure A:B [bar], --normal-force A:B [N] or "
            "--param SECTION.KEY=A:B (SI), by shooting and pseudo-arclength continuation; "
            "print the Hopf, grazing and fold points, write the branch and draw it. "
            "With a set-valued law (Coulomb, Stribeck: the switch method) the branch is the "
            "one of stick-slip orbits, from a simulated cycle to its fold or grazing. "
            "With --boundary I/II or II/III, trace that boundary of the map over --speed A:B "
            "(--points speeds) instead; for a set-valued law the I/II curve is the end of the "
            "stick-slip branch (its grazing fold, or where its stick time vanishes), and "
            "Coulomb friction has no II/III boundary (steady sliding stays stable)."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    swept = p.add_mutually_exclusive_group()
    swept.add_argument("--speed", metavar="A:B", help="continue in the motor speed [rad/s]")
    swept.add_argument("--pressure", metavar="A:B", help="continue in the brake pressure [bar]")
    swept.add_argument("--normal-force", metavar="A:B", help="continue in the normal force [N]")
    swept.add_argument("--param", metavar="SECTION.KEY=A:B", help="continue in a model-file key")
    p.add_argument(
        "--at", metavar="pressure=P|normal_force=N|speed=W", action="append", default=[],
        help="hold this operating value (default: the model's)",
    )  # fmt: skip
    p.add_argument("--boundary", choices=("I/II", "II/III"), help="trace a boundary curve")
    p.add_argument("--points", metavar="K", default="12", help="speeds of a boundary curve")
    p.add_argument("--out", metavar="FILE.nc")
    p.add_argument("--plot", metavar="FILE.png")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[])
    p.set_defaults(run=run)
    return p


def _held(items: list[str]) -> dict[str, float]:
    from creepgroan.cli._common import number

    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or name not in ("pressure", "normal_force", "speed"):
            raise ParameterError(
                "--at", f"expected pressure=P, normal_force=N or speed=W, got {item!r}"
            )
        out[name] = number("--at", value.strip(), nonnegative=True)
    if "pressure" in out and "normal_force" in out:
        raise ParameterError("--at", "hold pressure or normal_force, not both")
    return out


def _swept(args) -> tuple[str, tuple[float, float]]:
    from creepgroan.cli._args import pair

    for name in ("speed", "pressure", "normal_force"):
        text = getattr(args, name)
        if text is not None:
            return name, pair(f"--{name.replace('_', '-')}", text)
    if args.param is not None:
        key, sep, rng = args.param.partition("=")
        if not sep or "." not in key:
            raise ParameterError("--param", f"expected SECTION.KEY=A:B, got {args.param!r}")
        return key.strip(), pair("--param", rng)
    raise ParameterError(
        "continuation", "give the range: --speed A:B, --pressure A:B, --normal-force A:B or --param"
    )


def run(args) -> int:
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, integer, save_figure
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    name, (lo, hi) = _swept(args)
    held = _held(args.at)
    points = integer("--points", args.points, minimum=2)
    if args.boundary is not None and (name != "speed" or held):
        raise ParameterError("--boundary", "traces a boundary over --speed A:B, holding nothing")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        if args.boundary is not None:
            from creepgroan.analysis.continuation import boundary_curve

            result = boundary_curve(model, args.boundary, lo, hi, points=points)
        else:
            from creepgroan.analysis.continuation import continuation

            result = continuation(model, name, lo, hi, **held)
        print(result.summary())
        if out is not None:
            write_netcdf(result.to_dataset(), out)
        if plot is not None:
            save_figure(result.plot(), plot)
    return 0
