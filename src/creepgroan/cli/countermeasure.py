"""``creepgroan countermeasure``: dither, shaft damping and design sweeps (thesis 6.1, 6.2).

``dither`` (a voltage ramp, or maps with ``--amplitudes``), ``excite`` (the kHz excitation in
the time domain), ``damping`` (maps overlaid, groan area, critical speeds) and ``sweep``
(design variants ranked by the groan area). Each parses its options, calls one function of
:mod:`creepgroan.countermeasures.studies` (whose defaults the options show and use), prints
the result's summary and writes its Dataset and picture.
"""

from __future__ import annotations

import argparse

from creepgroan.cli import _args as a
from creepgroan.progress import ProgressBar

# (flag, keyword of the study function, metavar, parser of _args.PARSERS, help)
_MAPS = [
    ("--envelope-speed", None, "A:B", "pair", "operating envelope: speeds [rad/s] (the grid's)"),
    ("--envelope-load", None, "A:B", "pair", "operating envelope: loads [bar or N] (the grid's)"),
    ("--envelope", None, "W,P;W,P;...", "text", "operating envelope as a polygon (speed, load)"),
    ("--workers", "workers", "K", "integer", "local worker processes per map (all cores)"),
    ("--exhaustive", None, None, "flag", "full cycle search at every map cell"),
]
MEASURES = {
    "dither": ("active pad/carrier: voltage ramp with U_c1, U_c2 (or maps with --amplitudes)", [
        ("--direction", "direction", "D", "text", "out-of-plane (active pad) or in-plane"),
        ("--gain", "gain", "G", "positive", "amplitude per volt [1/V]"),
        ("--frequency", "frequency", "HZ", "positive", "excitation frequency [Hz]"),
        ("--max-voltage", "u_max", "U", "positive", "top of the ramp [V] (1.5 x averaged U_c1)"),
        ("--ramp-time", "ramp_time", "T", "positive", "time per leg [s]"),
        ("--hold", "hold", "T", "nonnegative", "time at the top [s]"),
        ("--steps", "steps", "K", "integer", "staircase steps per leg"),
        ("--disturbance", "disturbance", "X", "nonnegative", "relative load ripple RMS"),
        ("--seed", "seed", "K", "integer", "seed of the load ripple"),
        ("--amplitudes", "amplitudes", "A:B:N", "values", "maps at these alpha or beta values"),
        ("--workers", "workers", "K", "integer", "worker processes per (speed, load) map")]),
    "excite": ("the actual kHz excitation in the time domain vs the averaged model", [
        ("--direction", "direction", "D", "text", "out-of-plane or in-plane"),
        ("--frequencies", "frequencies", "F1,F2,...", "positives", "[Hz] (required)"),
        ("--bracket", "bracket", "A:B", "pair", "amplitudes a_n [-] or b [m] (required)"),
        ("--iterations", "iterations", "K", "integer", "bisection steps"),
        ("--duration", "duration", "T", "positive", "each run [s]"),
        ("--corrugation-length", "corrugation_length", "A", "positive", "in plane: a [m]")]),
    "damping": ("shaft damping: maps overlaid, groan area, critical speeds (Fig. 6.9, 6.11)", [
        ("--damping", "dampings", "D1,D2,...", "nonnegatives", "shaft dampings [N m s]"),
        ("--critical-at", "critical_pressure", "P", "positive-or-none",
         "pressure [bar] or force [N] of the critical speeds, or none"), *_MAPS]),
    "sweep": ("rank design variants by the groan area (table, tornado picture)", [
        ("--vary", "vary", "KEY=V1,V2,...", "append",
         "a model-file key and its values, repeatable (required)"), *_MAPS]),
}  # fmt: skip


def add_parser(sub) -> argparse.ArgumentParser:
    from creepgroan.countermeasures import studies

    p = sub.add_parser(
        "countermeasure",
        help="countermeasures: dither (active pad), shaft damping, design sweeps",
        description="Countermeasures against creep groan (thesis 6.1, 6.2).",
    )
    measures = p.add_subparsers(dest="measure", metavar="MEASURE", parser_class=type(p))
    measures.required = True
    for name, (text, options) in MEASURES.items():
        m = measures.add_parser(name, help=text, description=text)
        a.add_model_and_grid(m, ranges_only=name in ("damping", "sweep"))
        a.add_options(m, options, getattr(studies, name))
        m.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.analysis.maps import MapOptions
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, save_figure
    from creepgroan.countermeasures import studies
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    options = MEASURES[args.measure][1]
    maps = args.measure in ("damping", "sweep")
    axes = a.grid_values(args, ranges_only=maps)
    kwargs = a.parsed_options(args, options)
    lead = ()
    if maps:
        (kind, loads), speeds = list(axes.items())[1], axes["speed"]
        lead = (a.envelope(args, kind, speeds, loads),)
        kwargs["options"] = MapOptions(exhaustive=args.exhaustive)
    study = getattr(studies, args.measure)
    long = args.measure == "dither" and args.amplitudes is None
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        with ProgressBar(args.measure, enabled=long) as meter, a.located(options):
            if long:
                kwargs["progress"] = meter
            result = study(model, *lead, **axes, **kwargs)
        if out is not None:
            write_netcdf(result.to_dataset(), out)
        if plot is not None:
            save_figure(result.plot(), plot)
    print(result.summary())
    return 0
