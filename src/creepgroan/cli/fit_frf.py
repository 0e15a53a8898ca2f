"""``creepgroan fit-frf``: a measured FRF to the ``[[modes]]`` of a modal model (thesis 5.2-5.3)."""

from __future__ import annotations

import argparse
import math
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


def _band(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise ParameterError("--band", f"expected F1:F2 [Hz], got {text!r}")
    lo = number("--band", parts[0], nonnegative=True)
    hi = number("--band", parts[1], positive=True)
    if not hi > lo:
        raise ParameterError("--band", f"needs F2 > F1, got {text!r}")
    return lo, hi


def _modes(text: str) -> int | str:
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        raise ParameterError("--modes", f"expected auto or an integer >= 1, got {text!r}") from None
    if n < 1:
        raise ParameterError("--modes", f"expected auto or an integer >= 1, got {text!r}")
    return n


def _threshold(text: str | None) -> tuple[float, bool] | None:
    """``--reduce``: (value, relative?)."""
    if text is None:
        return None
    if text.endswith("%"):
        pct = number("--reduce", text[:-1], nonnegative=True)
        if pct >= 100:
            raise ParameterError("--reduce", f"a percentage below 100 %, got {text!r}")
        return pct / 100.0, True
    return number("--reduce", text, nonnegative=True), False


def _index(option: str, text: str | None) -> int | None:
    if text is None:
        return None
    try:
        i = int(text)
    except ValueError:
        raise ParameterError(option, f"expected an integer >= 0, got {text!r}") from None
    if i < 0:
        raise ParameterError(option, f"expected an integer >= 0, got {text!r}")
    return i


def run(args) -> int:
    from creepgroan.cli._common import PICTURES, TOML, Outputs
    from creepgroan.identify.frf import RESPONSES

    if args.method not in ("lscf", "rfp"):
        raise ParameterError("--method", f"expected lscf or rfp, got {args.method!r}")
    if args.weighting not in ("relative", "uniform"):
        raise ParameterError("--weighting", f"expected relative or uniform, got {args.weighting!r}")
    n_modes = _modes(args.modes)
    band = _band(args.band)
    threshold = _threshold(args.reduce)
    index = _index("--index", args.index)
    if args.response is not None and args.response not in RESPONSES:
        raise ParameterError(
            "--response", f"expected one of {', '.join(RESPONSES)}, got {args.response!r}"
        )
    max_order = None
    if args.max_order is not None:
        max_order = int(number("--max-order", args.max_order, positive=True))
        if max_order < 2:
            raise ParameterError("--max-order", "must be >= 2")
    tau = None
    if args.exponential_tau is not None:
        tau = number("--exponential-tau", args.exponential_tau, positive=True)
    if args.chart and args.method == "rfp" and n_modes != "auto":
        raise ParameterError("--chart", "RFP with a fixed --modes has no stabilization chart")
    with Outputs() as outs:
        out = outs.file("--out", args.out, TOML)
        plot = outs.file("--plot", args.plot, PICTURES)
        chart = outs.file("--chart", args.chart, PICTURES)
        n = _fit(args, n_modes, band, threshold, index, max_order, tau, out, plot, chart)
    print(f"wrote {args.out} ({n} [[modes]] tables)")
    return 0


def _fit(args, n_modes, band, threshold, index, max_order, tau, out, plot, chart) -> int:
    from creepgroan.identify.frf import relative_frf, to_velocity
    from creepgroan.identify.modal_reduction import fit_frf, modes_toml, reduce_modes
    from creepgroan.io.frf_files import read_frf

    ds = read_frf(args.file, index=index, response=args.response)
    what = f"{args.file}" + (f" [{index}]" if index is not None else "")
    if args.minus is not None:
        try:
            j = int(args.minus)
        except ValueError:
            suspension = read_frf(args.minus, response=args.response)
            what += f" minus {args.minus}"
        else:
            if j < 0:
                raise ParameterError(
                    "--minus", f"expected an index >= 0 or a file, got {args.minus!r}"
                )
            suspension = read_frf(args.file, index=j, response=args.response)
            what += f" minus [{j}]"
        ds = relative_frf(ds, suspension)
    velocity = to_velocity(ds)
    if tau is None and float(ds.attrs.get("exponential_tau", 0.0)) > 0:
        tau = float(ds.attrs["exponential_tau"])
    fit = fit_frf(
        velocity.frequency.values,
        velocity.frf.values,
        method=args.method,
        n_modes=n_modes,
        band=band,
        weighting=args.weighting,
        max_order=max_order,
        residuals=args.residuals,
        exponential_tau=tau,
    )
    if not fit.modes:
        raise ParameterError(
            args.file, "no physical mode found; widen --band, raise --max-order or give --modes N"
        )
    kept, eps = fit.modes, None
    if threshold is not None:
        value, relative = threshold
        eps = value * max(m.h2_norm for m in fit.modes) if relative else value
        kept, _ = reduce_modes(fit.modes, eps)
        if not kept:
            raise ParameterError("--reduce", f"no mode has an H2 norm above {eps:.4g}")
    passive = tuple(m for m in kept if m.alpha > 0)
    for m in kept:
        if not m.alpha > 0:
            print(
                f"warning: the mode at {m.natural_frequency_hz:.2f} Hz has alpha = "
                f"{m.alpha:.4g} <= 0 and is left out of {args.out} (a modal model needs "
                "alpha > 0)",
                file=sys.stderr,
            )
    if not passive:
        raise ParameterError(args.file, "no mode with alpha > 0 to write")
    err_full = fit.relative_error()
    err_kept = fit.relative_error(passive)
    header = [
        f"[[modes]] identified by creepgroan fit-frf from {what}",
        f"method {fit.method}, band {fit.band[0]:g}-{fit.band[1]:g} Hz, "
        f"{len(fit.modes)} modes fitted (RMS relative error {100 * err_full:.2f} %)",
    ]
    if eps is not None:
        header.append(
            f"reduced by H2 norm > {eps:.4g} s^0.5/kg (Eq. 5.10): {len(passive)} modes "
            f"(RMS relative error {100 * err_kept:.2f} %)"
        )
    header.append("velocity FRF: sum alpha_i s / (s^2 + d_i s + k_i) [s/kg] (Eq. 5.9)")
    text = modes_toml(passive, header)
    Path(out).write_text(text)
    if plot is not None:
        from creepgroan.plot.frf import save_frf_fit_plot

        coherence = (velocity.frequency, velocity.coherence) if "coherence" in velocity else None
        save_frf_fit_plot(plot, fit, passive if eps is not None else None, coherence=coherence)
    if chart is not None:
        from creepgroan.plot.frf import save_stabilization_chart

        save_stabilization_chart(chart, fit)
    _report(fit, passive, eps, err_full, err_kept)
    return len(passive)


def _report(fit, kept, eps, err_full, err_kept) -> None:
    kept_ids = {id(m) for m in kept}
    line = (
        f"fit-frf: {fit.method}, band {fit.band[0]:g}-{fit.band[1]:g} Hz, {len(fit.modes)} modes, "
        f"RMS relative error {100 * err_full:.2f} %"
    )
    if eps is not None:
        line += f"; H2 > {eps:.3g}: {len(kept)} modes, error {100 * err_kept:.2f} %"
    print(line)
    print(
        f"{'mode':>4} {'f [Hz]':>9} {'zeta':>7} {'alpha [1/kg]':>13} {'d [1/s]':>10} "
        f"{'k [1/s^2]':>11} {'H2 [s^.5/kg]':>12}  kept"
    )
    for i, m in enumerate(fit.modes):
        h2 = m.h2_norm
        print(
            f"{i + 1:>4} {m.natural_frequency_hz:>9.2f} {m.damping_ratio:>7.4f} {m.alpha:>13.5g} "
            f"{m.damping:>10.5g} {m.stiffness:>11.5g} "
            f"{h2 if math.isfinite(h2) else float('inf'):>12.4g}  "
            f"{'yes' if id(m) in kept_ids else 'no'}"
        )
