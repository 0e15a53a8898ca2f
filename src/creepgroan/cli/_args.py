"""Parsing helpers of the countermeasure and identify commands (numbers come from
:func:`creepgroan.cli._common.number`): integers, lists, pairs, ranges, worker counts."""

from __future__ import annotations

import contextlib
import inspect
import os

import numpy as np

from creepgroan.cli._common import integer, number, parse_range
from creepgroan.errors import ParameterError


def workers(text: str | None, option: str = "--workers", default_all: bool = True) -> int | None:
    """``--workers K``: K >= 1; absent: all cores (or None, the library's default)."""
    if text is None:
        return (os.cpu_count() or 1) if default_all else None
    return integer(option, text, minimum=1)


def numbers(option: str, text: str, **kw) -> list[float]:
    """``A,B,C``: comma-separated numbers (``number``'s checks apply to each)."""
    parts = [t for t in text.split(",") if t.strip()]
    if not parts:
        raise ParameterError(option, f"expected comma-separated numbers, got {text!r}")
    return [number(option, t.strip(), **kw) for t in parts]


def pair(
    option: str, text: str | None, *, form: str = "A:B", order: str = "A < B"
) -> tuple[float, float] | None:
    """``A:B`` with ``0 <= A < B``, or None; ``form`` and ``order`` word the errors."""
    if text is None:
        return None
    parts = text.split(":")
    if len(parts) != 2:
        raise ParameterError(option, f"expected {form}, got {text!r}")
    a = number(option, parts[0], nonnegative=True)
    b = number(option, parts[1], nonnegative=True)
    if not b > a:
        raise ParameterError(option, f"needs {order}, got {text!r}")
    return a, b


def values(option: str, text: str) -> tuple[float, ...]:
    """``A:B:N`` (N values from A to B) or one number ``X`` (>= 0)."""
    if ":" in text:
        a, b, n = parse_range(option, text)
        return tuple(float(x) for x in np.linspace(a, b, n)) if n > 1 else (a,)
    return (number(option, text, nonnegative=True),)


def grid_axes(args, *, allow_scalar: bool) -> tuple[tuple[float, ...], str, tuple[float, ...]]:
    """``--speed`` and ``--pressure``/``--normal-force`` as value tuples and the load kind."""
    speeds = values("--speed", args.speed)
    if args.pressure is not None:
        kind, loads = "pressure", values("--pressure", args.pressure)
    else:
        kind, loads = "normal_force", values("--normal-force", args.normal_force)
    if not allow_scalar and (len(speeds) < 2 or len(loads) < 2):
        raise ParameterError(
            "--speed" if len(speeds) < 2 else f"--{kind.replace('_', '-')}",
            "a map needs a range A:B:N with N >= 2",
        )
    if speeds[0] <= 0:
        raise ParameterError("--speed", "speeds must be > 0 rad/s")
    return speeds, kind, loads


def envelope(args, kind: str, speeds, loads):
    """The operating envelope of ``--envelope`` (a polygon) or ``--envelope-speed`` and
    ``--envelope-load`` (a rectangle; each defaults to the grid's range), inside the grid."""
    from creepgroan.countermeasures.design import Envelope

    if args.envelope is not None:
        if args.envelope_speed is not None or args.envelope_load is not None:
            raise ParameterError(
                "--envelope", "give a polygon or --envelope-speed/--envelope-load, not both"
            )
        corners = []
        for item in args.envelope.split(";"):
            xy = item.split(",")
            if len(xy) != 2:
                raise ParameterError(
                    "--envelope", f"expected W,P;W,P;... corners, got {args.envelope!r}"
                )
            corners.append(tuple(number("--envelope", v, nonnegative=True) for v in xy))
        env = Envelope(tuple(corners), kind)
    else:
        ws = pair("--envelope-speed", args.envelope_speed) or (speeds[0], speeds[-1])
        ps = pair("--envelope-load", args.envelope_load) or (loads[0], loads[-1])
        env = Envelope.rectangle(ws, **{kind: ps})
    w_lo, w_hi, p_lo, p_hi = env.bounds
    eps = 1e-9
    if w_lo < speeds[0] - eps or w_hi > speeds[-1] + eps or p_lo < loads[0] - eps:
        raise ParameterError("--envelope", "the operating envelope must lie inside the map grid")
    if p_hi > loads[-1] + eps:
        raise ParameterError("--envelope", "the operating envelope must lie inside the map grid")
    return env


def add_model_and_grid(p, *, ranges_only: bool) -> None:
    """MODEL, ``--set``, the speed and load grid, ``--out`` and ``--plot``."""
    p.add_argument("model", metavar="MODEL", help="preset name or .toml model file")
    p.add_argument(
        "--set", metavar="SECTION.KEY=VALUE", action="append", default=[], help="override a value"
    )
    what = "A:B:N" if ranges_only else "A:B:N or a number"
    p.add_argument("--speed", metavar=what, required=True, help="motor speeds [rad/s]")
    load = p.add_mutually_exclusive_group(required=True)
    load.add_argument("--pressure", metavar=what, help="brake pressures [bar]")
    load.add_argument("--normal-force", metavar=what, help="normal forces [N]")
    p.add_argument("--out", metavar="FILE.nc", help="write the result as NetCDF")
    p.add_argument("--plot", metavar="FILE.png", help="write the picture")


def grid_values(args, *, ranges_only: bool) -> dict[str, tuple[float, ...]]:
    """``{"speed": (...), "pressure" or "normal_force": (...)}`` of the grid options."""
    speeds, kind, loads = grid_axes(args, allow_scalar=not ranges_only)
    return {"speed": speeds, kind: loads}


def _positive_or_none(option: str, text: str) -> float | None:
    return None if text.strip().lower() == "none" else number(option, text, positive=True)


#: How an option's text becomes the library's value.
PARSERS = {
    "text": lambda option, text: text,
    "append": lambda option, items: list(items),
    "flag": lambda option, value: bool(value),
    "positive": lambda option, text: number(option, text, positive=True),
    "nonnegative": lambda option, text: number(option, text, nonnegative=True),
    "integer": integer,
    "values": values,
    "pair": pair,
    "positives": lambda option, text: numbers(option, text, positive=True),
    "nonnegatives": lambda option, text: numbers(option, text, nonnegative=True),
    "positive-or-none": _positive_or_none,
}


def add_options(p, options, function) -> None:
    """Add ``(flag, keyword, metavar, parser, help)`` options; each help shows the default of
    ``function``'s keyword (the library's default is the command's: absent options are not
    passed on). A help ending in "(required)" makes the option required."""
    defaults = inspect.signature(function).parameters
    for flag, keyword, metavar, parser, text in options:
        if parser == "flag":
            p.add_argument(flag, action="store_true", help=text)
            continue
        default = defaults[keyword].default if keyword in defaults else None
        if default not in (None, inspect.Parameter.empty) and not text.endswith(")"):
            shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else default
            text = f"{text} ({shown})"
        kw = {"action": "append"} if parser == "append" else {}
        p.add_argument(flag, metavar=metavar, help=text, required=text.endswith("(required)"), **kw)


def parsed_options(args, options) -> dict:
    """The given options as the library's keywords (absent ones left to its defaults)."""
    out = {}
    for flag, keyword, _, parser, _ in options:
        value = getattr(args, flag.lstrip("-").replace("-", "_"))
        if keyword is not None and value is not None:
            out[keyword] = PARSERS[parser](flag, value)
    return out


@contextlib.contextmanager
def located(options):
    """Re-locate the library's errors at the command's options: ``where`` names a keyword
    (``u_max``, ``vary pad.mass=-1``), the message names its flag (``--max-voltage``)."""
    flags = {"speed": "--speed", "pressure": "--pressure", "normal_force": "--normal-force"}
    flags |= {keyword: flag for flag, keyword, *_ in options if keyword is not None}
    try:
        yield
    except ParameterError as exc:
        head, sep, rest = exc.where.partition(" ")
        if head in flags:
            raise ParameterError(flags[head] + sep + rest, exc.what) from None
        raise
