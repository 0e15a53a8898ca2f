"""``creepgroan observe``: the friction force of a measured record by the PI observer (4.3).

Runs the observer of Eq. 4.4-4.7 on the measured torsion angle and rate of DATA
with MODEL's shaft, segments the observed force into stick and slip (Fig. 4.17)
and compares it with the friction force of each model simulated from the
record's initial state (Table 4.4).
"""

from __future__ import annotations

import argparse

from creepgroan.errors import ParameterError


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "observe",
        help="observe the friction force of a measured record (PI observer, Eq. 4.4-4.7)",
        description=(
            "Estimate the friction force from the measured torsion angle and rate of DATA "
            "with MODEL's disk-shaft model (a proportional-integral observer), mark stick "
            "and slip, and compare with the friction force of models (Table 4.4)."
        ),
    )
    p.add_argument(
        "data", metavar="DATA", help="record: NetCDF result, or CSV/HDF5/TDMS/UFF with --channels"
    )
    p.add_argument("--channels", metavar="MAP.toml", help="channel map of a rig file")
    p.add_argument(
        "--model", required=True, metavar="MODEL", help="preset name or .toml: the shaft"
    )
    gains = p.add_mutually_exclusive_group()
    gains.add_argument(
        "--poles",
        metavar="P1,P2,P3",
        help="observer poles [rad/s], e.g. --poles=-3000,-3750,-4500 (complex: -500+2000j)",
    )
    gains.add_argument(
        "--bandwidth",
        metavar="W",
        help="poles at -W*(1, 1.25, 1.5) [rad/s] (default W = 3000)",
    )
    gains.add_argument(
        "--thesis-gains",
        action="store_true",
        help="the thesis' gains L1 = diag(1e3, 1e3), L2 = [1e7, 1e7]",
    )
    p.add_argument(
        "--outputs", default="angle+rate", help="measured outputs: angle+rate (default) or angle"
    )
    p.add_argument("--discretization", default="zoh", help="zoh (default), foh or bilinear")
    p.add_argument("--window", metavar="T0:T1", help="time window of the record [s]")
    p.add_argument(
        "--stick-tolerance",
        default="0.1",
        help="stick while |v_hat| < X r Omega0 (0.1)",
    )
    p.add_argument(
        "--compare",
        metavar="MODEL",
        action="append",
        default=None,
        help="compare with this model's friction force (repeatable; default MODEL)",
    )
    p.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a value of MODEL (repeatable)",
    )
    p.add_argument("--out", metavar="FILE.nc", help="write the observed force (and comparison)")
    p.add_argument("--plot", metavar="FILE.png", help="draw the observed force (Fig. 4.17)")
    p.set_defaults(run=run)
    return p


def parse_poles(text: str) -> list[complex]:
    """``P1,P2,P3`` (real or complex numbers) [rad/s]."""
    parts = [x.strip() for x in text.split(",") if x.strip()]
    try:
        poles = [complex(x.replace(" ", "")) for x in parts]
    except ValueError:
        raise ParameterError("--poles", f"expected numbers P1,P2,P3, got {text!r}") from None
    if len(poles) != 3:
        raise ParameterError("--poles", f"needs 3 poles, got {len(poles)}")
    return poles


_FLAGS = [
    (flag, keyword, None, None, None)
    for flag, keyword in (("--outputs", "outputs"), ("--discretization", "discretization"),
                          ("--stick-tolerance", "stick_tolerance"), ("--bandwidth", "bandwidth"))
]  # fmt: skip


def run(args) -> int:
    from creepgroan.cli._args import located
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, number, save_figure
    from creepgroan.identify.observation import observe_record
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    options = {
        "outputs": args.outputs,
        "discretization": args.discretization,
        "stick_tolerance": number("--stick-tolerance", args.stick_tolerance, positive=True),
        "gains": "thesis" if args.thesis_gains else "place",
        "window": args.window,
        "channels": args.channels,
    }
    if args.poles:
        options["poles"] = parse_poles(args.poles)
    elif args.bandwidth:
        options["bandwidth"] = number("--bandwidth", args.bandwidth, positive=True)
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        compare = [resolve_model(m) for m in (args.compare or [])]
        with located(_FLAGS):
            result = observe_record(args.data, model, compare=compare, **options)
        if out is not None:
            write_netcdf(result.to_dataset(), out)
        if plot is not None:
            save_figure(result.plot(), plot)
    print(result.summary())
    return 0
