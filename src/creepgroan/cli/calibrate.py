"""``creepgroan calibrate``: fit a model to measured critical points of its map.

Registered in ``creepgroan.cli.main.COMMANDS`` as ``"calibrate": "creepgroan.cli.calibrate"``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "calibrate",
        help="fit model parameters to measured critical points (p_c23, p_c12, Omega_c23 ...)",
        description=(
            "Fit model-file parameters so that the model's II/III and I/II boundaries pass "
            "through measured critical points (thesis 4.2, 5.4). POINTS is a CSV with the "
            "header 'boundary,speed [rad/s],pressure [bar]' (or normal_force [N]; optional "
            "columns ramp, weight, set, source), or a table of the experimental map "
            "('speed [rad/s],p_c12 [bar],p_c23 [bar]'). Prints point | measured | model | "
            "residual | leave-one-out error, the parameters with Gauss-Newton 95 %% intervals "
            "and their correlation. See docs/calibration.md."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or model .toml file")
    p.add_argument("points", metavar="POINTS", nargs="?", help="CSV of measured critical points")
    p.add_argument(
        "--from-ramps",
        metavar="REC",
        nargs="+",
        default=[],
        help="pressure-ramp recordings (up and down at constant speed): p_c23 and p_c12",
    )
    p.add_argument("--channels", metavar="MAP.toml", help="channel map of the ramp recordings")
    p.add_argument(
        "--free",
        metavar="KEY,KEY",
        help="model-file keys to fit (default: brake.pressure_area, friction.mu_static, "
        "friction.stribeck_velocity, those the model has)",
    )
    p.add_argument(
        "--bounds",
        metavar="KEY=LO:HI",
        action="append",
        default=[],
        help="bounds of a free key (default: a factor 10 around the start, physical limits)",
    )
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a model-file value before fitting",
    )
    p.add_argument("--method", choices=("lm", "de"), default="lm", help="lm (default) or de")
    p.add_argument("--seed", metavar="S", help="seed of differential evolution")
    p.add_argument("--no-loo", action="store_true", help="skip the leave-one-out predictions")
    p.add_argument(
        "--loo-refit",
        action="store_true",
        help="leave-one-out by a full refit per point (slow); default: one Gauss-Newton step "
        "from the fit unless a parameter is weak",
    )
    p.add_argument("--out", metavar="FILE.toml", help="write the calibrated model file")
    p.add_argument("--plot", metavar="FILE.png", help="picture: boundaries, points, residuals")
    p.set_defaults(run=run)
    return p


def _bounds(items) -> dict:
    from creepgroan.cli._common import number
    from creepgroan.errors import ParameterError

    out = {}
    for item in items:
        if "=" not in item or ":" not in item.split("=", 1)[1]:
            raise ParameterError(f"--bounds {item}", "expected KEY=LO:HI")
        key, rng = item.split("=", 1)
        lo, hi = rng.split(":", 1)
        a = number(f"--bounds {key}", lo, positive=True)
        b = number(f"--bounds {key}", hi, positive=True)
        if not a < b:
            raise ParameterError(f"--bounds {key}", f"needs LO < HI, got {rng}")
        out[key.strip()] = (a, b)
    return out


def run(args) -> int:
    from creepgroan.cli._common import PICTURES, TOML, Outputs, save_figure
    from creepgroan.errors import ParameterError
    from creepgroan.identify.calibration import calibrate
    from creepgroan.io.calibration_points import (
        points_from_ramps,
        read_calibration_points,
    )
    from creepgroan.io.presets import resolve_model

    seed = None
    if args.seed is not None:
        try:
            seed = int(args.seed)
        except ValueError:
            raise ParameterError("--seed", f"expected an integer, got {args.seed!r}") from None
    with Outputs() as outs:
        out = outs.file("--out", args.out, TOML)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        if args.points is None and not args.from_ramps:
            raise ParameterError("POINTS", "give a CSV of critical points or --from-ramps REC ...")
        points = read_calibration_points(args.points) if args.points else []
        if args.from_ramps:
            points += points_from_ramps(args.from_ramps, model, args.channels)
        free = None
        if args.free is not None:
            free = [k.strip() for k in args.free.split(",") if k.strip()]
            if not free:
                raise ParameterError("--free", "expected KEY,KEY,...")
        bounds = _bounds(args.bounds)
        result = calibrate(
            model,
            points,
            free,
            bounds=bounds,
            method=args.method,
            seed=seed,
            leave_one_out=not args.no_loo,
            loo_refit=True if args.loo_refit else None,
            log=lambda line: print(f"... {line}", file=sys.stderr, flush=True),
        )
        print(result.summary())
        if plot is not None:
            save_figure(result.plot(), plot)
        if out is not None:
            Path(out).write_text(result.to_toml(), encoding="utf-8")
    if args.out:
        print(f"wrote {args.out}")
    return 0
