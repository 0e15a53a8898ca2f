"""The ``creepgroan`` command: thin subcommands over the Python API.

Each subcommand module defines ``add_parser(subparsers)`` returning its parser
with ``set_defaults(run=...)``; ``run(args)`` returns the exit code. Every
:class:`~creepgroan.errors.CreepgroanError` becomes one line
``error: <where>: <what>`` on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from creepgroan.errors import CreepgroanError, SuspiciousParameterWarning

#: Subcommand name -> module (under creepgroan.cli) that defines it.
COMMANDS: dict[str, str] = {
    "basin": "creepgroan.cli.basin",
    "bifurcation": "creepgroan.cli.bifurcation",
    "calibrate": "creepgroan.cli.calibrate",
    "countermeasure": "creepgroan.cli.countermeasure",
    "detect": "creepgroan.cli.detect",
    "fit-frf": "creepgroan.cli.fit_frf",
    "identify": "creepgroan.cli.identify",
    "manoeuvre": "creepgroan.cli.manoeuvre",
    "map": "creepgroan.cli.map",
    "map-experimental": "creepgroan.cli.map_experimental",
    "observe": "creepgroan.cli.observe",
    "presets": "creepgroan.cli.presets",
    "ramp": "creepgroan.cli.ramp",
    "simulate": "creepgroan.cli.simulate",
    "stability": "creepgroan.cli.stability",
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors in the project's one-line form."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised via CLI tests
        raise CreepgroanError(self.prog, message)


def build_parser() -> argparse.ArgumentParser:
    from creepgroan import __version__

    parser = _Parser(
        prog="creepgroan",
        description="Predict, diagnose and suppress creep groan of disk brakes.",
    )
    parser.add_argument("--version", action="version", version=f"creepgroan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in COMMANDS.values():
        importlib.import_module(module).add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    prefix = "warning" if issubclass(category, SuspiciousParameterWarning) else category.__name__
    print(f"{prefix}: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    with warnings.catch_warnings():
        # The CLI shows the model warnings (e.g. mu_s < mu_d) as a line on stderr,
        # whatever the interpreter's warning filters say.
        warnings.simplefilter("always", SuspiciousParameterWarning)
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.run(args) or 0)
    except CreepgroanError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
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
