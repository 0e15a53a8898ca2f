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


def run(args) -> int:

    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, number
    from creepgroan.identify.observer import (
        DISCRETIZATIONS,
        OUTPUTS,
    )

    if args.outputs not in OUTPUTS:
        raise ParameterError("--outputs", f"unknown {args.outputs!r}; allowed: angle+rate, angle")
    if args.discretization not in DISCRETIZATIONS:
        raise ParameterError(
            "--discretization",
            f"unknown {args.discretization!r}; allowed: {', '.join(DISCRETIZATIONS)}",
        )
    tol = number("--stick-tolerance", args.stick_tolerance, positive=True)
    if not tol < 1:
        raise ParameterError("--stick-tolerance", f"must lie in (0, 1), got {args.stick_tolerance}")
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        lines = _observe(args, tol, out, plot)
    for line in lines:
        print(line)
    return 0


def _observe(args, tol: float, out_path: str | None, plot_path: str | None) -> list[str]:
    import numpy as np

    from creepgroan.cli._common import number, save_figure
    from creepgroan.cli.identify import read_record
    from creepgroan.identify.bristle import prepare_record
    from creepgroan.identify.observer import compare_friction, default_poles, observe
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    model = resolve_model(args.model, args.set)
    poles = None
    if args.poles:
        poles = parse_poles(args.poles)
    elif args.bandwidth:
        poles = default_poles(
            model.structure.shaft, number("--bandwidth", args.bandwidth, positive=True)
        )
    compare = [resolve_model(m) for m in (args.compare or [])] or [model]
    data = read_record(args.data, channels=args.channels)
    record = prepare_record(data, model, window=args.window)
    observed = observe(
        record,
        model,
        poles=poles,
        gains="thesis" if args.thesis_gains else "place",
        outputs=args.outputs,
        discretization=args.discretization,
        stick_tolerance=tol,
    )
    names = {}
    for m in compare:
        key = m.name or "model"
        while key in names:
            key += "'"
        names[key] = m
    table = compare_friction(observed, names, record)
    if out_path is not None:
        out = observed.copy()
        for name in ("slip_mean", "stick_max", "stick_min", "rms_difference"):
            out[f"comparison_{name}"] = table[name]
        out["comparison_relative_rms_difference"] = table["relative_rms_difference"]
        out["comparison_friction_force"] = table["friction_force"]
        out = out.assign_coords(source=("source", np.asarray(table["source"].values, dtype=str)))
        write_netcdf(out, out_path)
    if plot_path is not None:
        from creepgroan.plot.identify import plot_observed_friction

        save_figure(plot_observed_friction(observed, table), plot_path)
    poles_txt = ", ".join(
        f"{re:.4g}" if im == 0 else f"{re:.4g}{im:+.4g}j"
        for re, im in zip(observed.attrs["poles_real"], observed.attrs["poles_imag"], strict=True)
    )
    stick = np.asarray(observed["stick"].values, dtype=bool)
    conv = np.asarray(observed["converged"].values, dtype=bool)
    settle_ms = 1e3 * observed.attrs["settling_time"]
    fraction = stick[conv].mean() if conv.any() else float("nan")
    lines = [
        f"observer poles [rad/s]: {poles_txt}  settling: {settle_ms:.3g} ms"
        f"  stick fraction: {fraction:.3f} (observed |v| < {100 * tol:g} % of r Omega0)",
        f"{'source':<24}{'slip mean [N]':>15}{'stick max [N]':>15}{'RMS diff [N]':>14}{'[%]':>8}",
    ]
    for i, src in enumerate(table["source"].values):
        lines.append(
            f"{src!s:<24}{table['slip_mean'].values[i]:>15.2f}{table['stick_max'].values[i]:>15.2f}"
            f"{table['rms_difference'].values[i]:>14.2f}"
            f"{100 * table['relative_rms_difference'].values[i]:>8.2f}"
        )
    return lines
