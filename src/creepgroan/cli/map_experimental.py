"""``creepgroan map-experimental``: the experimental map from boundary points (thesis Fig. 5.13).

Registered in ``creepgroan.cli.main.COMMANDS`` as
``"map-experimental": "creepgroan.cli.map_experimental"``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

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


def _is_table(path: str) -> bool:
    suffix = Path(path).suffix.lower()
    if suffix == ".toml":
        return True
    if suffix not in (".csv", ".txt"):
        return False
    try:
        with open(path, encoding="utf-8-sig") as fh:
            for line in fh:
                if line.strip() and not line.lstrip().startswith("#"):
                    return "p_c12" in line or "p_c23" in line
    except (OSError, UnicodeDecodeError):
        return False
    return False


def _poly_text(name: str, coef) -> str:
    terms = []
    for k, c in enumerate(coef):
        if not math.isfinite(c):
            continue
        power = "" if k == 0 else (" Omega" if k == 1 else f" Omega^{k}")
        terms.append(f"{c:+.4g}{power}")
    body = " ".join(terms).lstrip("+")
    return f"{name}(Omega) = {body} bar"


def run(args) -> int:
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs

    degree_f = number("--degree", args.degree, nonnegative=True)
    if degree_f != int(degree_f) or degree_f > 10:
        from creepgroan.errors import ParameterError

        raise ParameterError("--degree", f"expected an integer 0..10, got {args.degree!r}")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        lines = _run(args, out, plot)
    for line in lines:
        print(line)
    return 0


def _run(args, out, plot) -> list[str]:
    from creepgroan.cli._common import save_figure
    from creepgroan.errors import ParameterError
    from creepgroan.identify.experimental_map import (
        BOUNDARIES,
        compare_with_map,
        experimental_map,
        ramp_boundary,
        read_boundary_points,
    )
    from creepgroan.io.netcdf import read_netcdf, write_netcdf

    degree = int(number("--degree", args.degree, nonnegative=True))
    confidence = number("--confidence", args.confidence, positive=True)
    if not confidence < 1:
        raise ParameterError("--confidence", f"must lie in (0, 1), got {args.confidence!r}")
    tables = [p for p in args.points if _is_table(p)]
    over = None
    if args.over:
        over = read_netcdf(args.over)
        if "region" not in over or "pressure" not in over.dims:
            raise ParameterError(
                args.over, "not a map of creep groan over speed x pressure (creepgroan map --out)"
            )
    lines = []
    if tables:
        if len(args.points) != 1:
            raise ParameterError(
                "POINTS", "give one table of boundary points, or only ramp recordings"
            )
        points = read_boundary_points(tables[0])
    else:
        from creepgroan.identify.experimental_map import BoundaryPoints
        from creepgroan.io.measurements import read_measurement

        model = None
        if args.model:
            from creepgroan.io.presets import resolve_model

            model = resolve_model(args.model, [])
        results = []
        for path in args.points:
            ds = read_measurement(path, args.channels, require=("pressure", "torsion_angle"))
            r = ramp_boundary(ds, model)
            results.append(r)

            def val(x):
                return "not detected" if not math.isfinite(x) else f"{x:.4g} bar"

            lines.append(
                f"{path}: Omega = {r.speed:.4g} rad/s  p_c23 = {val(r.p_c23)}  "
                f"p_c12 = {val(r.p_c12)}"
            )
        points = BoundaryPoints(
            [r.speed for r in results],
            [r.p_c12 for r in results],
            [r.p_c23 for r in results],
            ", ".join(args.points),
        )
    exp = experimental_map(points, degree, confidence=confidence)
    for name in BOUNDARIES:
        if f"{name}_coef" not in exp:
            lines.append(f"{name}: no points")
            continue
        n = exp.attrs[f"{name}.n_points"]
        sd = exp.attrs[f"{name}.residual_std"]
        d = exp.attrs[f"{name}.degree"]
        note = "" if d == degree else f", degree lowered to {d} (too few speeds)"
        resid = "n/a" if not math.isfinite(sd) else f"{sd:.3g} bar"
        lines.append(
            f"{_poly_text(name, exp[f'{name}_coef'].values)}  ({n} points, residual {resid}{note})"
        )
    if over is not None:
        cmp = compare_with_map(exp, over)

        def rms(x):
            return "n/a" if not math.isfinite(x) else f"{x:.3g} bar"

        agree = cmp["agreement"]
        atext = "n/a" if not math.isfinite(agree) else f"{100 * agree:.1f} %"
        lines.append(
            f"against {args.over}: RMS difference I/II {rms(cmp['rms_12'])}, "
            f"II/III {rms(cmp['rms_23'])}; regions agree on {atext} of "
            f"{int(cmp['cells'])} cells"
        )
        exp.attrs.update({f"compare.{k}": float(v) for k, v in cmp.items()})
    if plot is not None:
        from creepgroan.plot.measurements import plot_experimental_map

        save_figure(plot_experimental_map(exp, over), plot)
    if out is not None:
        write_netcdf(exp, out)
    return lines
