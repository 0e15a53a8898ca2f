"""``creepgroan identify friction``: the bristle law from a measured record (thesis 4.2).

Reads a record (NetCDF: a ``creepgroan simulate --out`` file or any Dataset with
``time``, ``torsion_angle``, ``torsion_rate``), identifies
``(mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` by minimising W(X) of Eq. 4.2 and
writes a complete model file (structure of MODEL, identified law, the record's
operating point) that ``simulate`` and ``map`` take as it is.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from creepgroan.errors import ParameterError
from creepgroan.io.records import read_record

# ``observe`` reads its records with the same function.
__all__ = ["add_parser", "read_record", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "identify",
        help="identify friction-law parameters from a measured record",
        description="Identify model parameters from measurements (thesis chapter 4).",
    )
    what = p.add_subparsers(dest="what", metavar="WHAT", parser_class=type(p))
    what.required = True
    f = what.add_parser(
        "friction",
        help="the bristle law's five parameters by global optimisation of W(X) (Eq. 4.2)",
        description=(
            "Fit mu_d, mu_s - mu_d, v_s, sigma0 and sigma1 of the bristle law to the torsion "
            "angle and rate of DATA, simulating MODEL's structure from the record's first "
            "(stick) sample (Eq. 4.3); write the identified model as a TOML model file."
        ),
    )
    f.add_argument(
        "data", metavar="DATA", help="record: NetCDF result, or CSV/HDF5/TDMS/UFF with --channels"
    )
    f.add_argument("--channels", metavar="MAP.toml", help="channel map of a rig file")
    f.add_argument(
        "--model", required=True, metavar="MODEL", help="preset name or .toml: the structure"
    )
    f.add_argument(
        "--method", default="cma", help="global method: cma (default), ga-100, de or ga (Table 4.2)"
    )
    f.add_argument("--seed", default="0", help="random seed (0): same seed, same result")
    f.add_argument("--window", metavar="T0:T1", help="time window of the record [s]")
    f.add_argument(
        "--workers", metavar="K", help="worker processes for the evaluations (all cores)"
    )
    f.add_argument(
        "--bound",
        metavar="NAME=LO:HI",
        action="append",
        default=[],
        help=(
            "replace a search bound (repeatable); NAME one of mu_dynamic, mu_difference, "
            "stribeck_velocity, bristle_stiffness, bristle_damping"
        ),
    )
    f.add_argument(
        "--max-evaluations",
        metavar="N",
        help="cap the global search at about N simulations (default: the method's own)",
    )
    f.add_argument("--rtol", default="1e-5", help="integrator tolerance of the search (1e-5)")
    f.add_argument(
        "--set",
        metavar="SECTION.KEY=VALUE",
        action="append",
        default=[],
        help="override a value of MODEL (repeatable)",
    )
    f.add_argument("--plot", metavar="FILE.png", help="draw the fit (Fig. 4.5, 4.8)")
    f.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    f.add_argument("--out", required=True, metavar="FILE.toml", help="identified model file")
    f.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.cli._args import workers
    from creepgroan.cli._common import PICTURES, TOML, Outputs, integer, number, save_figure
    from creepgroan.identify.bristle import METHODS, identify_bristle, parse_bounds, with_budget
    from creepgroan.io.presets import resolve_model

    if args.method not in METHODS:
        raise ParameterError("--method", f"unknown {args.method!r}; allowed: {', '.join(METHODS)}")
    seed = integer("--seed", args.seed)
    rtol = number("--rtol", args.rtol, positive=True)
    if not rtol < 1:
        raise ParameterError("--rtol", f"must be < 1, got {args.rtol}")
    method = args.method
    if args.max_evaluations is not None:
        method = with_budget(method, integer("--max-evaluations", args.max_evaluations))
    bounds = parse_bounds(args.bound)
    with Outputs() as outs:
        out = outs.file("--out", args.out, TOML)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        data = read_record(args.data, channels=args.channels)
        result = identify_bristle(
            data,
            model,
            method=method,
            seed=seed,
            window=args.window,
            bounds=bounds or None,
            workers=workers(args.workers),
            rtol=rtol,
            progress=not args.no_progress,
        )
        Path(out).write_text(result.model_text())
        if plot is not None:
            save_figure(result.plot(), plot)
    print(result.summary())
    print(f"wrote {args.out}", file=sys.stderr)
    return 0
