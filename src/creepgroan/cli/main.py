"""The ``creepgroan`` command: thin subcommands over the Python API.

Each subcommand module defines ``add_parser(subparsers)`` returning its parser
with ``set_defaults(run=...)``; ``run(args)`` returns the exit code. Every
:class:`~creepgroan.errors.CreepgroanError` becomes one line
``error: <where>: <what>`` on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import os
import sys
import warnings

from creepgroan.errors import CreepgroanError, SuspiciousParameterWarning, Terminated

#: Subcommand name -> module (under creepgroan.cli) that defines it.
COMMANDS: dict[str, str] = {
    "basin": "creepgroan.cli.basin",
    "bifurcation": "creepgroan.cli.bifurcation",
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


def main(argv: list[str] | None = None) -> int:
    with warnings.catch_warnings():
        # The CLI shows the model warnings (e.g. mu_s < mu_d) as a line on stderr,
        # whatever the interpreter's warning filters say.
        warnings.simplefilter("always", SuspiciousParameterWarning)
        stray: list[str] = []
        warnings.showwarning = functools.partial(_show_warning, stray=stray)
        return _main(argv, stray)


def _main(argv: list[str] | None, stray: list[str] | None = None) -> int:
    stray = [] if stray is None else stray
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        code = int(args.run(args) or 0)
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
