"""``creepgroan ramp``: a slow ramp up and back down; where creep groan starts and stops.

Registered in ``creepgroan.cli.main.COMMANDS`` as ``"ramp": "creepgroan.cli.ramp"``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from creepgroan.cli._args import pair
from creepgroan.cli._common import number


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


def _check_plot_path(path: str) -> Path:
    """Fail early if ``path`` is not a writable picture file name (.png, .pdf, .svg)."""
    from creepgroan.cli.detect import check_plot_path

    return check_plot_path(path)


def run(args) -> int:
    from creepgroan.analysis.ramps import ramp_experiment
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.errors import ParameterError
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
    if quantity == "speed" and low <= 0:
        raise ParameterError("--speed", f"the ramp needs A > 0 rad/s, got {text!r}")
    ramp_time = number("--ramp-time", args.ramp_time, positive=True)
    hold = number("--hold", args.hold, nonnegative=True)
    disturbance = number("--disturbance", args.disturbance, nonnegative=True)
    if disturbance >= 0.1:
        raise ParameterError("--disturbance", f"must lie in [0, 0.1), got {args.disturbance!r}")
    threshold = number("--threshold", args.threshold, positive=True)
    if threshold > 1:
        raise ParameterError("--threshold", f"must lie in (0, 1], got {args.threshold!r}")
    sample_rate = number("--sample-rate", args.sample_rate, positive=True)
    rtol = number("--rtol", args.rtol, positive=True)
    try:
        seed = int(args.seed)
    except ValueError:
        raise ParameterError("--seed", f"expected an integer, got {args.seed!r}") from None
    fixed = None
    if args.at is not None:
        fixed = number("--at", args.at, positive=quantity != "speed", nonnegative=True)
    duration = 2 * ramp_time + hold
    check_samples(duration, sample_rate, force=args.force, where="--sample-rate")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        if quantity == "pressure" and model.pressure_area is None:
            raise ParameterError(
                "--pressure", "the model has no [brake] pressure_area; ramp --normal-force instead"
            )
        bar = _Progress() if duration >= 5 else None
        try:
            result = ramp_experiment(
                model,
                quantity,
                low,
                high,
                ramp_time,
                hold=hold,
                fixed=fixed,
                disturbance=disturbance,
                seed=seed,
                threshold=threshold,
                sample_rate=sample_rate,
                rtol=rtol,
                progress=bar,
            )
        finally:
            if bar is not None:
                bar.close()
        if plot is not None:
            save_figure(result.plot(), plot)
        if out is not None:
            write_netcdf(result.to_dataset(), out)
    for line in result.lines():
        print(line)
    return 0


def _render(fig, path: Path) -> str:
    """Save ``fig`` to a temporary file beside ``path`` (renamed once everything succeeded)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150, format=path.suffix.lstrip(".").lower())
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


class _Progress:
    """A tqdm bar on stderr fed with the fraction done."""

    def __init__(self) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=1000, desc="ramp", unit="‰", file=sys.stderr, leave=False)
        self._done = 0

    def __call__(self, fraction: float) -> None:
        n = int(fraction * 1000)
        self._bar.update(n - self._done)
        self._done = n

    def close(self) -> None:
        self._bar.close()
