"""``creepgroan report``: compute a study and write it as one self-contained HTML document.

The study file (TOML, ``docs/report.md``) names the model, the map grid, the measured
critical points, marked operating points and the diagrams to draw; the report holds the
maps with the measured points, the critical-points table (model against measurement),
bifurcation diagrams, time histories, phase portraits and spectra, the FRF and
identification results when given, every parameter and the provenance.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "report",
        help="compute a study (TOML) and write one self-contained HTML report",
        description=(
            "Compute what STUDY.toml asks for (maps, critical points, diagrams, runs at "
            "marked points) and write it as one HTML file that needs no network to view."
        ),
    )
    p.add_argument("study", metavar="STUDY.toml", help="the study file (docs/report.md)")
    p.add_argument("--out", metavar="FILE.html", required=True, help="the report to write")
    p.add_argument("--workers", metavar="K", help="worker processes of the maps (1)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from creepgroan.cli._common import Outputs, integer
    from creepgroan.report import build_report, load_study

    workers = 1 if args.workers is None else integer("--workers", args.workers, minimum=1)
    with Outputs() as outs:
        out = outs.file("--out", args.out, (".html", ".htm"))
        study = load_study(args.study)
        bar = _Progress()
        try:
            report = build_report(
                study,
                command_line=shlex.join(["creepgroan", *sys.argv[1:]]),
                progress=bar,
                workers=workers,
            )
        finally:
            bar.close()
        with open(out, "w", encoding="utf-8") as fh:
            fh.write(report.html)
    print(report.summary())
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.1f} MB)")
    return 0


class _Progress:
    """tqdm over the study's work units on stderr."""

    def __init__(self) -> None:
        self._bar = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                desc="report",
                file=sys.stderr,
                leave=False,
                disable=None if os.environ.get("CI") is None else True,
            )
        self._bar.n = done
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
