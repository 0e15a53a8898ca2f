"""``creepgroan fit-frf``: a measured FRF to the ``[[modes]]`` of a modal model (thesis 5.2-5.3)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from creepgroan.cli._common import number
from creepgroan.errors import ParameterError


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "fit-frf",
        help="identify pad modes from a hammer-test FRF and write [[modes]] tables",
        description=(
            "Fit the modes alpha_i s/(s^2 + d_i s + k_i) of Eq. 5.9 to the FRF in FILE (UFF 58 "
            "or CSV 'frequency [Hz],real,imag'; accelerance is divided by j omega), rank them "
            "by their H2 norm alpha_i/sqrt(2 d_i) and keep those above --reduce (Eq. 5.10). "
            "The [[modes]] tables written to --out drop into a 'modal' model file."
        ),
    )
    p.add_argument("file", metavar="FILE", help="FRF file: .uff/.unv (dataset 58) or .csv")
    p.add_argument(
        "--method", default="lscf", help="lscf (stabilization chart, default) or rfp (thesis)"
    )
    p.add_argument(
        "--modes", default="auto", metavar="auto|N", help="number of modes, or auto (default)"
    )
    p.add_argument("--band", metavar="F1:F2", help="frequency band to fit [Hz] (default: all)")
    p.add_argument(
        "--reduce",
        metavar="EPS",
        help="keep modes with H2 norm > EPS [s^0.5/kg], or > P%% of the largest ('5%%')",
    )
    p.add_argument("--index", metavar="I", help="which FRF of a universal file (0-based)")
    p.add_argument(
        "--minus",
        metavar="J|FILE",
        help="subtract the suspension FRF (index J in FILE, or another file): Eq. 5.22",
    )
    p.add_argument(
        "--response",
        metavar="KIND",
        help="displacement, velocity or acceleration, if the file does not say (velocity)",
    )
    p.add_argument(
        "--weighting",
        default="relative",
        help="error weights: relative (1/|H|, noise proportional to the FRF; default) or "
        "uniform (additive noise)",
    )
    p.add_argument("--max-order", metavar="N", help="highest model order of the chart")
    p.add_argument(
        "--exponential-tau",
        metavar="TAU",
        help="time constant [s] of an exponential window in the measurement (corrected)",
    )
    p.add_argument(
        "--residuals", action="store_true", help="fit residual terms for out-of-band modes"
    )
    p.add_argument("--plot", metavar="FILE.png", help="draw the fit (Fig. 5.5)")
    p.add_argument("--chart", metavar="FILE.png", help="draw the stabilization chart")
    p.add_argument("--out", metavar="modes.toml", required=True, help="write the [[modes]] here")
    p.set_defaults(run=run)
    return p


def _modes(text: str) -> int | str:
    if text == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        raise ParameterError("--modes", f"expected auto or an integer >= 1, got {text!r}") from None


def _minus(text: str | None) -> int | str | None:
    """``--minus J|FILE``: an index into FILE or another file."""
    if text is None or not text.lstrip("-").isdigit():
        return text
    return int(text)


#: Library keywords and their flags (errors of the library are shown at the flag).
_FLAGS = [
    (f, k, None, None, None)
    for f, k in (("--method", "method"), ("--modes", "n_modes"), ("--band", "band"),
                 ("--reduce", "reduce"), ("--index", "index"), ("--minus", "minus"),
                 ("--response", "response"), ("--weighting", "weighting"),
                 ("--max-order", "max_order"), ("--exponential-tau", "exponential_tau"))
]  # fmt: skip


def run(args) -> int:
    from creepgroan.cli._args import located, pair
    from creepgroan.cli._common import PICTURES, TOML, Outputs, integer, save_figure
    from creepgroan.identify.frf_modes import identify_modes

    options = {
        "method": args.method,
        "n_modes": _modes(args.modes),
        "band": pair("--band", args.band, form="F1:F2 [Hz]", order="F2 > F1"),
        "reduce": args.reduce,
        "minus": _minus(args.minus),
        "response": args.response,
        "weighting": args.weighting,
        "residuals": args.residuals,
    }
    if args.index is not None:
        options["index"] = integer("--index", args.index, minimum=0)
    if args.max_order is not None:
        options["max_order"] = int(number("--max-order", args.max_order, positive=True))
    if args.exponential_tau is not None:
        options["exponential_tau"] = number(
            "--exponential-tau", args.exponential_tau, positive=True
        )
    if args.chart and args.method == "rfp" and options["n_modes"] != "auto":
        raise ParameterError("--chart", "RFP with a fixed --modes has no stabilization chart")
    with Outputs() as outs:
        out = outs.file("--out", args.out, TOML)
        plot = outs.file("--plot", args.plot, PICTURES)
        chart = outs.file("--chart", args.chart, PICTURES)
        with located(_FLAGS):
            result = identify_modes(args.file, **options)
        for line in result.warnings():
            print(f"warning: {line}; not written to {args.out}", file=sys.stderr)
        Path(out).write_text(result.to_toml())
        if plot is not None:
            save_figure(result.plot(), plot)
        if chart is not None:
            save_figure(result.chart(), chart)
    print(result.summary())
    print(f"wrote {args.out} ({len(result.kept)} [[modes]] tables)")
    return 0
