"""The ``creepgroan`` command: thin subcommands over the Python API.

Each subcommand module defines ``add_parser(subparsers)`` returning its parser
with ``set_defaults(run=...)``; ``run(args)`` returns the exit code. Every
:class:`~creepgroan.errors.CreepgroanError` becomes one line
``error: <where>: <what>`` on stderr and exit code 2.

A command is registered by one line in :data:`COMMANDS`. Only the module of the
command that runs is imported: ``creepgroan --help`` lists every command with
the first line of its module's docstring, read from the source file without
importing it, so that start-up does not pay for the numerical stack.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import functools
import importlib
import importlib.util
import logging
import os
import sys
import warnings

from creepgroan.errors import CreepgroanError, SuspiciousParameterWarning, Terminated

#: Subcommand name -> module (under creepgroan.cli) that defines it.
COMMANDS: dict[str, str] = {
    "basin": "creepgroan.cli.basin",
    "bifurcation": "creepgroan.cli.bifurcation",
    "calibrate": "creepgroan.cli.calibrate",
    "continuation": "creepgroan.cli.continuation",
    "countermeasure": "creepgroan.cli.countermeasure",
    "detect": "creepgroan.cli.detect",
    "explore": "creepgroan.cli.explore",
    "fit-frf": "creepgroan.cli.fit_frf",
    "identify": "creepgroan.cli.identify",
    "manoeuvre": "creepgroan.cli.manoeuvre",
    "map": "creepgroan.cli.map",
    "map-experimental": "creepgroan.cli.map_experimental",
    "observe": "creepgroan.cli.observe",
    "presets": "creepgroan.cli.presets",
    "ramp": "creepgroan.cli.ramp",
    "report": "creepgroan.cli.report",
    "robustness": "creepgroan.cli.robustness",
    "simulate": "creepgroan.cli.simulate",
    "stability": "creepgroan.cli.stability",
    "warmup": "creepgroan.cli.warmup",
}


#: Commands without quantities (no ``--units``, no unit conversion).
_NO_UNITS = ("presets", "warmup")


def _add_units_option(parser: argparse.ArgumentParser) -> None:
    """``--units`` on a command's parser (or on each of its subcommands' parsers)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for action in subs:
        for child in dict.fromkeys(action.choices.values()):
            _add_units_option(child)
    if not subs:
        parser.add_argument(
            "--units",
            metavar="U,U",
            help="units of printed values and picture axes: bar|MPa|kPa, rad/s|rpm|km/h "
            "(e.g. MPa,rpm; km/h with the model file's [meta] wheel_radius)",
        )


def _add_digits_option(parser: argparse.ArgumentParser) -> None:
    """``--significant-digits`` on a command's parser (or its subcommands') whose ``--out``
    writes a result file (``FILE.nc``: NetCDF, CSV or MATLAB)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for action in subs:
        for child in dict.fromkeys(action.choices.values()):
            _add_digits_option(child)
    out = parser._option_string_actions.get("--out")
    if not subs and out is not None and str(out.metavar or "").endswith(".nc"):
        parser.add_argument(
            "--significant-digits",
            metavar="N",
            help="NetCDF --out: keep N significant digits of the float variables (lossy, "
            "CF 1.11 quantization; default: lossless)",
        )


@contextlib.contextmanager
def _significant_digits(args):
    """Run with ``--significant-digits`` known to the NetCDF writer."""
    text = getattr(args, "significant_digits", None)
    if text is None:
        yield
        return
    from creepgroan.cli._common import integer
    from creepgroan.io.netcdf import SIGNIFICANT_DIGITS, significant_bits

    digits = integer("--significant-digits", text, minimum=1)
    significant_bits(digits)  # checks the range
    token = SIGNIFICANT_DIGITS.set(digits)
    try:
        yield
    finally:
        SIGNIFICANT_DIGITS.reset(token)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors in the project's one-line form."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised via CLI tests
        raise CreepgroanError(self.prog, message)


class _Version(argparse.Action):
    """``--version``, reading the installed version only when asked (it costs 0.1 s)."""

    def __call__(self, parser, namespace, values, option_string=None):
        import creepgroan

        print(f"creepgroan {creepgroan.__version__}")
        parser.exit()


def summary(name: str) -> str:
    """One line about command ``name``: its module docstring's first line, not imported.

    The leading ``\\`\\`creepgroan NAME\\`\\`:`` of the docstring is dropped.
    """
    module = COMMANDS[name]
    doc = None
    loaded = sys.modules.get(module)
    if loaded is not None:
        doc = loaded.__doc__
    else:
        spec = importlib.util.find_spec(module)
        if spec is not None and spec.origin and spec.origin.endswith(".py"):
            with open(spec.origin, encoding="utf-8") as fh:
                doc = _leading_docstring(fh)
    line = (doc or "").strip().split("\n", 1)[0].strip()
    if line.startswith("``") and "``:" in line:
        line = line.split("``:", 1)[1].strip()
    return line.rstrip(".")


def _leading_docstring(lines) -> str | None:
    """The docstring at the top of a module's source, parsing only as far as it reaches."""
    text = ""
    for raw in lines:
        text += raw
        stripped = text.lstrip()
        if not stripped or stripped.startswith("#"):
            continue
        try:
            tree = ast.parse(text)
        except SyntaxError:
            continue  # the docstring goes on
        return ast.get_docstring(tree)
    return None


def _selected(argv: list[str]) -> str | None:
    """The command named on the command line (the first word), if it is a known one."""
    for word in argv:
        if word.startswith("-"):
            continue
        return word if word in COMMANDS else None
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The ``creepgroan`` parser.

    With ``argv`` naming a command, only that command's module is imported and
    its full parser built; the other commands stay one-line entries. Without
    ``argv`` (``None``), every command's parser is built.
    """
    parser = _Parser(
        prog="creepgroan",
        description="Predict, diagnose and suppress creep groan of disk brakes.",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    chosen = None if argv is None else _selected(argv)
    for name, module in COMMANDS.items():
        if argv is None or name == chosen:
            command = importlib.import_module(module).add_parser(sub)
            if name not in _NO_UNITS:
                _add_units_option(command)
            _add_digits_option(command)
        elif chosen is None:
            sub.add_parser(name, help=summary(name), add_help=False)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None, *, stray=None):
    if category.__module__.startswith("creepgroan") or stray is None:
        prefix = (
            "warning" if issubclass(category, SuspiciousParameterWarning) else category.__name__
        )
        print(f"{prefix}: {message}", file=sys.stderr)
    else:
        # Third-party warnings (numpy, scipy, h5py ...) wait: folded into an error line,
        # or shown after a successful run.
        text = " ".join(str(message).split())
        if f"{category.__name__}: {text}" not in stray:
            stray.append(f"{category.__name__}: {text}")


class _StrayLogs(logging.Handler):
    """Third-party log records (e.g. npTDMS on a damaged file) wait like their warnings."""

    def __init__(self, stray: list[str]) -> None:
        super().__init__(logging.WARNING)
        self.stray = stray

    def emit(self, record: logging.LogRecord) -> None:
        text = f"{record.name}: {' '.join(record.getMessage().split())}"
        if text not in self.stray:
            self.stray.append(text)


@contextlib.contextmanager
def _root_logging(handler: logging.Handler):
    """The root logger's handlers are ``handler`` alone while a command runs."""
    root = logging.getLogger()
    saved = root.handlers[:]
    root.handlers = [handler]
    try:
        yield
    finally:
        root.handlers = saved


def main(argv: list[str] | None = None) -> int:
    stray: list[str] = []
    with warnings.catch_warnings(), _root_logging(_StrayLogs(stray)):
        # The CLI shows the model warnings (e.g. mu_s < mu_d) as a line on stderr,
        # whatever the interpreter's warning filters say.
        warnings.simplefilter("always", SuspiciousParameterWarning)
        warnings.showwarning = functools.partial(_show_warning, stray=stray)
        return _main(argv, stray)


def _main(argv: list[str] | None, stray: list[str] | None = None) -> int:
    stray = [] if stray is None else stray
    if argv is None:
        argv = sys.argv[1:]
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        with _significant_digits(args):
            if args.command in _NO_UNITS:
                code = int(args.run(args) or 0)
            else:  # quantities with units become numbers, --units applies to what is shown
                from creepgroan.cli._args import run_in_units

                code = int(run_in_units(args, argv) or 0)
        for text in stray:
            print(text, file=sys.stderr)
        return code
    except CreepgroanError as exc:
        extra = f" (while: {'; '.join(stray)})" if stray else ""
        print(f"error: {exc}{extra}", file=sys.stderr)
        return 2
    except Terminated:
        print("error: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `| head`): stop quietly, as other tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
