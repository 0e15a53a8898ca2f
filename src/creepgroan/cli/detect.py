"""``creepgroan detect``: stick/slip phases and creep-groan events of a measured record.

Registered in ``creepgroan.cli.main.COMMANDS`` as ``"detect": "creepgroan.cli.detect"``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from creepgroan.cli._common import number


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "detect",
        help="find stick/slip phases and creep-groan events in a measurement file",
        description=(
            "Read a measurement (CSV 'name [unit]' columns, HDF5, NI TDMS, UFF 58/58b time "
            "series or NetCDF), segment it into stick and slip phases from the torsion rate "
            "(measured, or derived from the angle by a zero-phase filtered derivative) and the "
            "motor speed, and print every creep-groan event: start, end, dominant frequency, "
            "amplitude, stick fraction, and the pad-acceleration impulses at stick->slip and "
            "slip->stick. With --model (or --radius) and a pad acceleration channel the "
            "criterion is the sliding velocity. See docs/measurements.md."
        ),
    )
    p.add_argument("file", metavar="FILE", help="measurement file (.csv .h5 .tdms .uff .mat .nc)")
    p.add_argument(
        "--channels", metavar="MAP.toml", help="channel map: file channels -> quantities"
    )
    p.add_argument("--format", help="file format if the suffix does not tell (csv, hdf5, ...)")
    p.add_argument(
        "--speed", metavar="W", help="motor speed [rad/s] if the file has no speed channel"
    )
    p.add_argument(
        "--model",
        metavar="MODEL",
        help="preset or model file: its friction radius enables the sliding-velocity criterion",
    )
    p.add_argument("--radius", metavar="R", help="friction radius [m] (instead of --model)")
    p.add_argument(
        "--k", metavar="K", default="4", help="stick threshold in noise standard deviations (4)"
    )
    p.add_argument(
        "--cutoff",
        metavar="HZ",
        help="low-pass of the torsion rate [Hz] (500, at most a quarter of the sample rate)",
    )
    p.add_argument(
        "--rate",
        choices=("auto", "measured", "derived"),
        default="auto",
        help="use the measured torsion rate or derive it from the angle (auto: measured if any)",
    )
    p.add_argument("--plot", metavar="FILE.png", help="write the event picture")
    p.add_argument("--out", metavar="FILE.nc", help="write the record with the detection (NetCDF)")
    p.set_defaults(run=run)
    return p


def check_plot_path(path: str) -> Path:
    """Fail early if ``path`` is not a writable picture file name (.png, .pdf, .svg)."""
    from creepgroan.cli._common import PICTURES
    from creepgroan.errors import ParameterError
    from creepgroan.io.netcdf import check_writable

    if Path(path).suffix.lower() not in PICTURES:
        raise ParameterError("--plot", f"expected a .png (or .pdf, .svg) file name, got {path!r}")
    return check_writable(path, "--plot")


def run(args) -> int:
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.errors import ParameterError
    from creepgroan.io.measurements import read_measurement
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.signals.events import DEFAULT_CUTOFF, detect

    speed = number("--speed", args.speed) if args.speed is not None else None
    radius = number("--radius", args.radius, positive=True) if args.radius is not None else None
    if radius is not None and args.model is not None:
        raise ParameterError("--radius", "give --model or --radius, not both")
    k = number("--k", args.k, positive=True)
    cutoff = None if args.cutoff is None else number("--cutoff", args.cutoff, positive=True)
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = None
        if args.model is not None:
            from creepgroan.io.presets import resolve_model

            model = resolve_model(args.model, [])
            radius = float(model.structure.shaft.radius)
        ds = read_measurement(args.file, args.channels, format=args.format)
        fs = float(ds.attrs["sample_rate"])
        if cutoff is None:
            cutoff = min(DEFAULT_CUTOFF, 0.25 * fs)
        if cutoff >= 0.45 * fs:
            raise ParameterError(
                "--cutoff",
                f"{cutoff:g} Hz must lie below 0.45 x the sample rate ({0.45 * fs:g} Hz)",
            )
        detection = detect(ds, speed=speed, radius=radius, k=k, cutoff=cutoff, rate=args.rate)
        if plot is not None:
            from creepgroan.plot.measurements import plot_events

            save_figure(plot_events(ds, detection), plot)
        if out is not None:
            write_netcdf(detection.to_dataset(ds), out)
    for line in detection.lines():
        print(line)
    return 0
