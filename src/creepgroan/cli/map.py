"""``creepgroan map``: the map of creep groan over speed and pressure (or normal force)."""

from __future__ import annotations

import argparse
import os
import sys

from creepgroan.cli._args import add_model_and_grid
from creepgroan.errors import ParameterError
from creepgroan.progress import ProgressBar


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "map",
        help="the map of creep groan: regions I/II/III over speed and pressure",
        description=(
            "Classify a grid of operating points into region I (stable, no stick-slip), "
            "II (stable steady sliding and a stick-slip cycle), III (unstable, stick-slip) "
            "and 4 (unstable, pure slip oscillation). A:B:N means N points from A to B."
        ),
    )
    add_model_and_grid(p, ranges_only=True)
    p.add_argument("--workers", metavar="K", help="local worker processes (all cores)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler (tcp://host:port) to run tiles on"
    )
    p.add_argument(
        "--cluster-timeout",
        metavar="T",
        default="60",
        help="seconds to wait for the scheduler's first worker (60)",
    )
    p.add_argument(
        "--resume", action="store_true", help="continue from the checkpoints beside --out"
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="compute a grid beyond the size limit (docs/map.md: 250,000 cells, 20,000 exhaustive)",
    )
    p.add_argument(
        "--exhaustive", action="store_true", help="full cycle search at every cell (the check)"
    )
    p.add_argument("--rtol", default="1e-6", help="integrator tolerance of the cycle search")
    p.add_argument(
        "--boundaries", choices=("grid", "continuation"), default="grid",
        help="draw the I/II and II/III boundaries of the grid, or from continuation",
    )  # fmt: skip
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    import numpy as np

    from creepgroan.analysis.limit_cycle import REGION_NAMES, CycleSettings
    from creepgroan.analysis.maps import (
        Checkpoints,
        MapGrid,
        MapOptions,
        check_map_size,
        creep_groan_map,
    )
    from creepgroan.cli._common import NETCDF, PICTURES, Outputs, integer, number, parse_range
    from creepgroan.errors import Terminated
    from creepgroan.io.netcdf import write_netcdf
    from creepgroan.io.presets import resolve_model

    speed = parse_range("--speed", args.speed)
    if speed[0] <= 0:
        raise ParameterError("--speed", "map speeds must be > 0 rad/s")
    if args.pressure is not None:
        kind, load = "pressure", parse_range("--pressure", args.pressure)
    else:
        kind, load = "normal_force", parse_range("--normal-force", args.normal_force)
    check_map_size(speed[2], load[2], exhaustive=args.exhaustive, force=args.force)
    workers = None
    if args.workers is not None:
        workers = integer("--workers", args.workers, minimum=1)
    rtol = number("--rtol", args.rtol, positive=True)
    cluster_timeout = number("--cluster-timeout", args.cluster_timeout, positive=True)
    if args.resume and not args.out:
        raise ParameterError("--resume", "needs --out (the checkpoints live beside it)")
    checkpoint = f"{args.out}.tiles" if args.out else None
    if checkpoint is not None and os.path.exists(checkpoint) and not os.path.isdir(checkpoint):
        raise ParameterError(
            "--out", f"{checkpoint!r} (the checkpoints of {args.out!r}) is not a directory"
        )
    with Outputs() as outs:
        out = outs.file("--out", args.out, NETCDF)
        plot = outs.file("--plot", args.plot, PICTURES)
        model = resolve_model(args.model, args.set)
        grid = MapGrid(
            tuple(np.linspace(*speed)) if speed[2] > 1 else (speed[0],),
            tuple(np.linspace(*load)) if load[2] > 1 else (load[0],),
            kind,
        )
        options = MapOptions(exhaustive=args.exhaustive, cycle=CycleSettings(rtol=rtol))
        bar = ProgressBar("map tiles", "tile")
        try:
            ds = creep_groan_map(
                model,
                grid,
                options,
                workers=workers,
                scheduler=args.scheduler,
                checkpoint_dir=checkpoint,
                resume=args.resume,
                progress=bar,
                force=args.force,
                cluster_timeout=cluster_timeout,
                notify=_notice,
            )
            bar.close()
            # An interrupt while the result is written still finds every tile kept.
            if args.boundaries == "continuation":
                from creepgroan.analysis.continuation import continuation_boundaries

                ds = continuation_boundaries(model, ds)
                if ds.attrs["boundaries_note"]:
                    _notice(f"continuation boundaries: {ds.attrs['boundaries_note']}")
            if out is not None:
                write_netcdf(ds, out)
            if plot is not None:
                from creepgroan.plot.maps import save_map_plot

                save_map_plot(ds, plot)
        except KeyboardInterrupt as exc:
            bar.close()
            outs.rollback()
            signal_name = "SIGTERM" if isinstance(exc, Terminated) else "Ctrl-C"
            print(f"error: map: stopped by {signal_name}; {_kept(checkpoint)}", file=sys.stderr)
            return 143 if isinstance(exc, Terminated) else 130
        finally:
            bar.close()
    if checkpoint is not None:
        Checkpoints.discard(checkpoint)
    counts = {REGION_NAMES[k]: int((ds.region.values == k).sum()) for k in REGION_NAMES}
    print(
        f"map: {grid.shape[0]} x {grid.shape[1]} cells ({ds.attrs['mode']}); "
        + ", ".join(f"{k}: {v}" for k, v in counts.items() if v)
    )
    failed = ds.failure.values[ds.region.values == 0]
    if failed.size:
        reasons = sorted(set(str(x) for x in failed if str(x)))
        print(f"failed cells: {failed.size}; " + "; ".join(reasons[:3]), file=sys.stderr)
    return 0


def _kept(checkpoint: str | None) -> str:
    from pathlib import Path

    if checkpoint is None:
        return "no checkpoints (give --out to keep finished tiles)"
    n = len(list(Path(checkpoint).glob("tile-?????.npz"))) if Path(checkpoint).is_dir() else 0
    if not n:
        return "no tile was finished"
    return f"{n} finished tiles are kept in {checkpoint!r}; run again with --resume to continue"


def _notice(text: str) -> None:
    print(f"map: {text}", file=sys.stderr, flush=True)
