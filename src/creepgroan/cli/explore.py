"""``creepgroan explore``: a local web page to explore a model's map by clicking and editing.

The page shows the map of creep groan (a coarse map first, then a refined one), the time
history, phase portrait and spectrum of the cell that is clicked, and inputs for the key
parameters that recompute the map; the current model can be downloaded as TOML. Ctrl-C or
SIGTERM ends it.
"""

from __future__ import annotations

import argparse
import signal
import sys


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "explore",
        help="a local web page: the map, a clicked cell's run, parameters to edit",
        description=(
            "Serve an interactive map explorer of MODEL on HOST:PORT (loopback by default; "
            "port 0 picks a free one) and print its URL. Ctrl-C or SIGTERM stops it."
        ),
    )
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (127.0.0.1)")
    p.add_argument("--port", default="0", help="TCP port, 0: a free one (0)")
    p.add_argument("--speed", metavar="A:B", default="0.05:1.0", help="map speeds [rad/s]")
    p.add_argument("--pressure", metavar="A:B", default="0.5:12", help="map pressures [bar]")
    p.add_argument("--coarse", metavar="N", default="12", help="points per axis, first map (12)")
    p.add_argument("--fine", metavar="N", default="36", help="points per axis, refined map (36)")
    p.add_argument("--duration", metavar="T", default="1.0", help="run of a clicked cell [s]")
    p.add_argument(
        "--workers", metavar="K", help="processes computing the map (default: all cores)"
    )
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.cli._args import pair, workers
    from creepgroan.cli._common import integer, number, sigterm_as_interrupt
    from creepgroan.errors import ParameterError
    from creepgroan.explorer import Explorer

    port = integer("--port", args.port, minimum=0)
    if port > 65535:
        raise ParameterError("--port", f"must be an integer from 0 to 65535, got {args.port!r}")
    speed = pair("--speed", args.speed)
    if speed[0] <= 0:
        raise ParameterError("--speed", "map speeds must be > 0 rad/s")
    pressure = pair("--pressure", args.pressure)
    coarse = integer("--coarse", args.coarse, minimum=2)
    fine = integer("--fine", args.fine, minimum=2)
    duration = number("--duration", args.duration, positive=True)
    explorer = Explorer(
        args.model,
        speed=speed,
        load=pressure,
        coarse=coarse,
        fine=fine,
        duration=duration,
        workers=workers(args.workers),
    )
    from creepgroan.explorer.app import serve

    def ready(url: str) -> None:
        print(f"explore: {explorer.base.name} at {url} (Ctrl-C to stop)", flush=True)

    # "Ctrl-C to stop" holds even when started with SIGINT ignored (a parent that ignores
    # it, such as a shell's background job, passes that on through exec).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with sigterm_as_interrupt():
            serve(explorer, args.host, port, ready=ready)
    except OSError as exc:
        raise ParameterError(
            "--host/--port", f"cannot listen on {args.host}:{port}: {exc.strerror or exc}"
        ) from None
    except KeyboardInterrupt:
        pass  # the server's own loop usually takes it; either way a clean stop
    finally:
        signal.signal(signal.SIGINT, previous)
    print("explore: stopped", file=sys.stderr, flush=True)
    return 0
