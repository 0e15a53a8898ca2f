"""``creepgroan ramp``: a slow ramp up and back down; where creep groan starts and stops.

Registered in ``creepgroan.cli.main.COMMANDS`` as ``"ramp": "creepgroan.cli.ramp"``.
"""

from __future__ import annotations

import argparse

from creepgroan.cli._args import pair
from creepgroan.cli._common import number
from creepgroan.progress import ProgressBar


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "ramp",
        help="ramp pressure, normal force or speed up and down; detect critical values",
        description=(
            "Ramp one operating quantity of MODEL slowly from A to B and back to A (thesis "
            "3.2.2, 4.2, 5.4), starting from steady sliding at A, and print one line per "
            "detected critical value (where creep groan starts and stops) and the width of "
            "the hysteresis (region II). Pressure/force up: groan starts at c23, stops on the "
            "way down at c12; speed up: groan stops at Omega_c12, starts on the way down at "
            "Omega_c23."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name (see `creepgroan presets`) or .toml")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--pressure", metavar="A:B", help="ramp the brake pressure [bar]")
    what.add_argument("--speed", metavar="A:B", help="ramp the motor speed [rad/s], A > 0")
    what.add_argument("--normal-force", metavar="A:B", help="ramp the normal force [N]")
    p.add_argument(
        "--at",
        metavar="W_or_P",
        help=(
            "the held quantity: speed [rad/s] for a pressure/force ramp, pressure [bar] for a "
            "speed ramp (normal force [N] if the model has no pressure area); default the "
            "model's operating point"
        ),
    )
    p.add_argument("--ramp-time", metavar="T", default="60", help="duration of each leg [s] (60)")
    p.add_argument("--hold", metavar="T", default="0", help="time held at B [s] (0)")
    p.add_argument(
        "--disturbance",
        metavar="X",
        default="1e-3",
        help="relative RMS of the random load ripple that seeds the groan (1e-3; 0: none)",
    )
    p.add_argument("--seed", metavar="K", default="0", help="seed of the load ripple (0)")
    p.add_argument(
        "--threshold",
        metavar="X",
        default="0.3",
        help="groan: envelope above X times the stick-slip peak-to-peak estimate (0.3)",
    )
    p.add_argument(
        "--sample-rate", metavar="HZ", default="2000", help="simulation sample rate [Hz] (2000)"
    )
    p.add_argument("--rtol", default="1e-8", help="relative tolerance of the integrator (1e-8)")
    p.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a model-file value (repeatable), e.g. --set shaft.damping=2.5",
    )
    p.add_argument("--out", metavar="FILE.nc", help="write time histories and detection (NetCDF)")
    p.add_argument("--plot", metavar="FILE.png", help="write the ramp picture with its STFT")
    p.add_argument(
        "--force", action="store_true", help="run beyond the size limit (docs/errors.md)"
    )
    p.set_defaults(run=run)
    return p


#: Flags and the keywords of :func:`~creepgroan.analysis.ramps.ramp_experiment` they set.
_FLAGS = (
    ("--ramp-time", "ramp_time"),
    ("--hold", "hold"),
    ("--disturbance", "disturbance"),
    ("--threshold", "threshold"),
    ("--at", "fixed"),
    ("--sample-rate", "sample_rate"),
)


def run(args) -> int:
    from creepgroan.analysis.ramps import ramp_experiment
    from creepgroan.cli._args import located
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, integer, save_figure
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model
    from creepgroan.simulation import check_samples

    if args.pressure is not None:
        quantity, option, text = "pressure", "--pressure", args.pressure
    elif args.speed is not None:
        quantity, option, text = "speed", "--speed", args.speed
    else:
        quantity, option, text = "normal_force", "--normal-force", args.normal_force
    low, high = pair(
        option, text, form="a ramp A:B (low:high)", order="A < B (the ramp goes A -> B -> A)"
    )
    ramp_time = number("--ramp-time", args.ramp_time, positive=True)
    hold = number("--hold", args.hold, nonnegative=True)
    sample_rate = number("--sample-rate", args.sample_rate, positive=True)
    options = {
        "hold": hold,
        "disturbance": number("--disturbance", args.disturbance, nonnegative=True),
        "seed": integer("--seed", args.seed),
        "threshold": number("--threshold", args.threshold, positive=True),
        "sample_rate": sample_rate,
        "rtol": number("--rtol", args.rtol, positive=True),
    }
    if args.at is not None:
        options["fixed"] = number("--at", args.at, positive=quantity != "speed", nonnegative=True)
    duration = 2 * ramp_time + hold
    check_samples(duration, sample_rate, force=args.force, where="--sample-rate")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        flags = [(f, k, None, None, None) for f, k in _FLAGS] + [
            (option, "ramp", None, None, None),
            (option, "brake.pressure_area", None, None, None),
        ]
        with ProgressBar("ramp", "s", enabled=duration >= 5) as bar, located(flags):
            result = ramp_experiment(model, quantity, low, high, ramp_time, progress=bar, **options)
        if plot is not None:
            save_figure(result.plot(), plot)
        if out is not None:
            write_netcdf(result.to_dataset(), out)
    for line in result.lines():  # summary(), line by line
        print(line)
    return 0
