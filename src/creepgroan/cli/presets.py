"""``creepgroan presets``: list the shipped parameter sets, or print one as TOML."""

from __future__ import annotations

import argparse
import sys


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``presets [show NAME]`` to the subcommand registry.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``creepgroan`` subparsers.

    Returns
    -------
    argparse.ArgumentParser
    """
    p = sub.add_parser(
        "presets",
        help="list the thesis parameter sets, or print one",
        description=(
            "Without arguments: one line per preset (name, model type, friction law, title). "
            "`presets show NAME` prints the preset's TOML model file, comments included; "
            "save it, edit it and pass the file wherever a preset name is accepted."
        ),
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    show = actions.add_parser(
        "show", help="print a preset's TOML file", description="Print a preset's TOML file as is."
    )
    show.add_argument("name", metavar="NAME", help="preset name (see `creepgroan presets`)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    """Run ``creepgroan presets``; returns the exit code (0)."""
    from creepgroan.io.presets import list_presets, preset_summary, preset_text

    if getattr(args, "action", None) == "show":
        sys.stdout.write(preset_text(args.name))
        return 0
    rows = [preset_summary(name) for name in list_presets()]
    widths = [max((len(r[k]) for r in rows), default=0) for k in ("name", "type", "friction")]
    for r in rows:
        cells = [r[k].ljust(w) for k, w in zip(("name", "type", "friction"), widths, strict=True)]
        print("  ".join([*cells, r["title"]]).rstrip())
    return 0
