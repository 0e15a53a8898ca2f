"""Parsing helpers of the countermeasure and identify commands (numbers come from
:func:`creepgroan.cli._common.number`): integers, lists, pairs, ranges, worker counts."""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import re
import shlex
import sys

import numpy as np

from creepgroan.cli._common import integer, number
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
    from creepgroan.cli.map import parse_range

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


@contextlib.contextmanager
def progress_meter(desc: str, enabled: bool = True):
    """A progress callable ``f(fraction)`` drawing a tqdm bar on stderr (on a terminal and
    outside CI), or None when ``enabled`` is false; the bar is closed on exit."""
    if not enabled:
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(total=1000, desc=desc, unit="‰", file=sys.stderr, leave=False,
               disable=None if os.environ.get("CI") is None else True)  # fmt: skip
    done = [0]

    def update(fraction: float) -> None:
        n = int(fraction * 1000)
        bar.update(n - done[0])
        done[0] = n

    try:
        yield update
    finally:
        bar.close()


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


# ----------------------------------------------------------------------------------------
# Units on the command line: every command's quantity options, converted before it runs
# ----------------------------------------------------------------------------------------

#: Options that take a quantity (attribute -> kind of :data:`creepgroan.io.units.CLI_QUANTITIES`;
#: a tuple: the value's dimension decides among them, see :func:`_kinds`).
QUANTITY_OPTIONS: dict[str, str | tuple[str, ...]] = {
    "speed": "speed",
    "pressure": "pressure",
    "normal_force": "normal_force",
    "at": ("speed", "pressure", "normal_force"),
    "envelope_speed": "speed",
    "envelope_load": ("pressure", "normal_force"),
}


def _plain(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return text.strip().lower() == "none"
    return True


def _kinds(args, attribute: str) -> tuple[str, ...]:
    kinds = QUANTITY_OPTIONS[attribute]
    if attribute == "at":  # ramp: the held quantity is the one not ramped
        ramped_speed = getattr(args, "speed", None) is not None
        return ("pressure", "normal_force") if ramped_speed else ("speed",)
    if attribute == "envelope_load":
        return ("normal_force",) if getattr(args, "normal_force", None) else ("pressure",)
    return kinds if isinstance(kinds, tuple) else (kinds,)


def _wheel_radius(args):
    """The model's wheel radius [m] (its file's ``[meta] wheel_radius``), or None."""
    from creepgroan.io.presets import resolve_model
    from creepgroan.io.units import wheel_radius_of

    name = getattr(args, "model", None)
    if not isinstance(name, str):
        return None
    return wheel_radius_of(resolve_model(name, getattr(args, "set", None) or ()).notes)


def _converted(option: str, text: str, kinds, args) -> str:
    from creepgroan.io.units import CLI_QUANTITIES, quantity

    parts = text.split(":")
    ends = parts[:2] if len(parts) == 3 else parts  # the N of A:B:N is a count
    if all(_plain(p) for p in ends):
        return text
    if any(_plain(p) for p in ends):
        raise ParameterError(
            option,
            f"give a unit on every value of {text!r} or on none "
            '(e.g. "0.1 MPa:1.2 MPa:40"; a plain number is in the unit of the help)',
        )
    model = getattr(args, "model", "") or ""
    radius = functools.cache(lambda: _wheel_radius(args))
    out = []
    for part in ends:
        errors = []
        for kind in kinds:
            try:
                value = quantity(part, kind, option, wheel_radius=radius, model=str(model))
                break
            except ParameterError as exc:
                if "wheel radius" in exc.what:
                    raise
                errors.append(exc)
        else:
            if len(errors) == 1:
                raise errors[0]
            what = " or ".join(CLI_QUANTITIES[k].what for k in kinds)
            allowed = "; ".join(CLI_QUANTITIES[k].allowed for k in kinds)
            raise ParameterError(option, f'"{part}" is not {what} (allowed units: {allowed})')
        out.append(format(value, ".15g"))
    return ":".join(out + parts[len(ends) :])


def quantities_to_numbers(args) -> None:
    """Replace the quantity options given with units (``--pressure "0.9 MPa"``, ``--speed
    "30 rpm"``, ``--speed "1.5 km/h"``, ranges ``"0.1 MPa:1.2 MPa:40"``) by plain numbers in
    the units of the commands' help (bar, rad/s, N, s), in place, before the command runs.

    A vehicle speed becomes the disk speed ``v / r_w`` with the model file's
    ``[meta] wheel_radius``; a model without one is an error naming it.
    """
    for attribute in QUANTITY_OPTIONS:
        text = getattr(args, attribute, None)
        if isinstance(text, str):
            option = "--" + attribute.replace("_", "-")
            setattr(args, attribute, _converted(option, text, _kinds(args, attribute), args))


def display_units(text: str | None, args) -> dict[str, tuple[str, float]]:
    """``--units MPa,rpm``: the units of printed values and picture axes, as
    ``{library unit: (shown unit, factor)}`` (``{"bar": ("MPa", 0.1)}``); empty when absent.

    ``km/h`` shows a disk speed as the vehicle speed ``omega r_w`` (the model's
    ``[meta] wheel_radius``).
    """
    from creepgroan.io.units import DISPLAY_UNITS

    if text is None:
        return {}
    base = {"pressure": "bar", "speed": "rad/s"}
    allowed = ", ".join(u for units in DISPLAY_UNITS.values() for u in units)
    out: dict[str, tuple[str, float]] = {}
    for item in (t.strip() for t in text.split(",")):
        kind = next((k for k, units in DISPLAY_UNITS.items() if item in units), None)
        if kind is None:
            raise ParameterError(
                "--units", f"unknown unit {item!r} (allowed: {allowed}; e.g. --units MPa,rpm)"
            )
        factor = DISPLAY_UNITS[kind][item]
        if factor is None:
            radius = _wheel_radius(args)
            if radius is None:
                raise ParameterError(
                    "--units",
                    "km/h needs the wheel radius, which the model does not give "
                    '(add [meta] wheel_radius = "0.3 m" to the model file)',
                )
            factor = 3.6 * radius
        if base[kind] in out:
            raise ParameterError("--units", f"two units for a {kind} in {text!r}")
        out[base[kind]] = (item, factor)
    return out


_NUMBER = r"(?<![\w.])(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)(\s*)"


def _shown_number(x: float, original: str) -> str:
    mantissa = re.split("[eE]", original)[0]
    digits = len(re.sub(r"\D", "", mantissa).lstrip("0")) or 1
    return f"{x:.{max(3, digits)}g}"


def printed_in_units(text: str, units: dict[str, tuple[str, float]]) -> str:
    """``text`` with every ``<number> bar`` (and ``<number> rad/s`` of a speed: "speed" or
    "Omega" shortly before it on the line) shown in ``units`` (see :func:`display_units`)."""
    for unit, (shown, factor) in units.items():
        if shown == unit:
            continue
        pattern = re.compile(_NUMBER + re.escape(unit) + r"(?![\w/^*²])")

        def swap(m, factor=factor, shown=shown, unit=unit):
            before = m.string[max(0, m.start() - 40) : m.start()].rsplit("\n", 1)[-1].lower()
            if unit == "rad/s" and "speed" not in before and "omega" not in before:
                return m[0]
            return _shown_number(float(m[1]) * factor, m[1]) + m[2] + shown

        text = pattern.sub(swap, text)
    return text


class _ShownInUnits:
    """A text stream that writes what it is given through :func:`printed_in_units`."""

    def __init__(self, stream, units) -> None:
        self._stream = stream
        self._units = units

    def write(self, text: str) -> int:
        self._stream.write(printed_in_units(text, self._units))
        return len(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _model_toml(args) -> str | None:
    from creepgroan.io.presets import resolve_model
    from creepgroan.models.serialize import dump_model

    name = getattr(args, "model", None)
    if not isinstance(name, str):
        return None
    return dump_model(resolve_model(name, getattr(args, "set", None) or ()))


def run_in_units(args, argv=None) -> int:
    """Run the command ``args.run(args)`` with its quantity options converted to numbers
    (:func:`quantities_to_numbers`), its command line (``argv``) and model known to the
    result writers (:data:`creepgroan.io.netcdf.PROVENANCE`) and, with ``--units``, its
    printed values and picture axes in those units."""
    from creepgroan.io.netcdf import PROVENANCE

    quantities_to_numbers(args)
    units = display_units(getattr(args, "units", None), args)
    words = sys.argv[1:] if argv is None else argv
    line = " ".join(shlex.quote(str(w)) for w in ["creepgroan", *words])
    token = PROVENANCE.set(
        {"history": line, "model_toml": functools.cache(lambda: _model_toml(args))}
    )
    try:
        if not units:
            return args.run(args)
        from creepgroan.plot.units import units_shown

        stdout = sys.stdout
        sys.stdout = _ShownInUnits(stdout, units)
        try:
            with units_shown(units):
                return args.run(args)
        finally:
            sys.stdout = stdout
    finally:
        PROVENANCE.reset(token)
