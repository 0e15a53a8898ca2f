"""``creepgroan robustness``: the probability of creep groan when parameters scatter."""

from __future__ import annotations

import sys
from pathlib import Path

from creepgroan.cli import _args
from creepgroan.errors import ParameterError, Terminated
from creepgroan.io.scatter import parse_scatter
from creepgroan.progress import ProgressBar


def add_parser(sub):
    p = sub.add_parser(
        "robustness",
        help="groan probability under scattered parameters, with Sobol sensitivity indices",
        description=(
            "Maps of creep groan for samples of scattered parameters: the probability of "
            "each region, of groan (III, or II from stick) and of history-dependent groan "
            "(II) with binomial intervals, the spread of the boundary curves, and "
            "first-order and total Sobol indices (docs/robustness.md)."
        ),
    )
    _args.add_model_and_grid(p, ranges_only=False)
    p.add_argument(
        "--scatter", metavar="KEY=DIST", action="append", required=True,
        help="a model-file key and its distribution: normal:MEAN:SD, uniform:LO:HI, "
        "lognormal:MEDIAN:SIGMA, truncnormal:MEAN:SD:LO:HI (model-file units; "
        "friction.mu_difference = mu_static - mu_dynamic); repeatable",
    )  # fmt: skip
    p.add_argument("--samples", metavar="N", default="64", help="base sample size n (64)")
    p.add_argument("--method", choices=("sobol", "lhs", "mc"), default="sobol")
    p.add_argument("--seed", metavar="S", default="0", help="random seed (0)")
    p.add_argument("--confidence", metavar="C", default="0.95", help="interval level (0.95)")
    p.add_argument("--interval", choices=("wilson", "clopper-pearson"), default="wilson")
    p.add_argument("--reference-load", metavar="X", help="load line of the critical speeds")
    p.add_argument("--workers", metavar="K", help="local worker processes (all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler (tcp://host:port)")
    p.add_argument("--cluster-timeout", metavar="T", default="60", help="seconds (60)")
    p.add_argument("--resume", action="store_true", help="continue from the checkpoints")
    p.add_argument("--force", action="store_true", help="lift the size limits")
    p.add_argument("--rtol", default="1e-6", help="integrator tolerance of the cycle search")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.analysis.limit_cycle import CycleSettings
    from creepgroan.analysis.maps import Checkpoints, MapGrid, MapOptions
    from creepgroan.analysis.robustness import groan_robustness
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, integer, number, save_figure
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    speeds, kind, loads = _args.grid_axes(args, allow_scalar=True)
    scatter = [parse_scatter(t) for t in args.scatter]
    samples = integer("--samples", args.samples, minimum=2)
    seed = integer("--seed", args.seed, minimum=0)
    confidence = number("--confidence", args.confidence, positive=True)
    ref = None if args.reference_load is None else number("--reference-load", args.reference_load)
    workers = None if args.workers is None else integer("--workers", args.workers, minimum=1)
    rtol = number("--rtol", args.rtol, positive=True)
    timeout = number("--cluster-timeout", args.cluster_timeout, positive=True)
    if args.resume and not args.out:
        raise ParameterError("--resume", "needs --out (the checkpoints live beside it)")
    checkpoint = f"{args.out}.samples" if args.out else None
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        bar = ProgressBar("sample maps", "map")
        try:
            result = groan_robustness(
                model, scatter, MapGrid(speeds, loads, kind), samples, method=args.method,
                seed=seed, options=MapOptions(cycle=CycleSettings(rtol=rtol)),
                confidence=confidence, interval=args.interval, reference_load=ref,
                workers=workers, scheduler=args.scheduler, checkpoint_dir=checkpoint,
                resume=args.resume, cluster_timeout=timeout, force=args.force, progress=bar,
                notify=lambda text: print(f"robustness: {text}", file=sys.stderr),
            )  # fmt: skip
            bar.close()
            # An interrupt while the result is written still finds every sample map kept.
            if out is not None:
                write_netcdf(result.to_dataset(), out)
            if plot is not None:
                save_figure(result.plot(), plot)
        except KeyboardInterrupt as exc:
            bar.close()
            outs.rollback()
            term = isinstance(exc, Terminated)
            print(
                f"error: robustness: stopped by {'SIGTERM' if term else 'Ctrl-C'}; "
                + _kept(checkpoint),
                file=sys.stderr,
            )
            return 143 if term else 130
        finally:
            bar.close()
    if checkpoint is not None:
        Checkpoints.discard(checkpoint)
    print(result.summary())
    return 0


def _kept(checkpoint: str | None) -> str:
    if checkpoint is None:
        return "no checkpoints (give --out to keep finished sample maps)"
    d = Path(checkpoint)
    n = len(list(d.glob("tile-?????.npz"))) if d.is_dir() else 0
    if not n:
        return "no sample map was finished"
    return f"{n} finished sample maps are kept in {checkpoint!r}; run again with --resume"
