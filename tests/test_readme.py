"""Every command of the README runs as written on the sample data (``examples/data/``).

The README's ``sh`` blocks are parsed; each line starting with ``creepgroan`` (joined with
its ``\\`` continuation lines, split as a shell would) runs in-process from a scratch
directory holding ``examples/`` (a link to the checkout's) and an empty ``out/``, and must
exit 0. A block under the comment ``<!-- readme-test: slow -->`` (minutes of fitting) runs
only with ``CREEPGROAN_README_SLOW=1``. Also checks that the sample files are small.
"""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SLOW = "<!-- readme-test: slow -->"


def readme_commands(text: str) -> list[tuple[str, bool]]:
    """``(command line, slow)`` of every ``creepgroan`` line of the ``sh`` blocks."""
    out = []
    for m in re.finditer(r"(?P<before>[^\n]*\n)?```sh\n(?P<body>.*?)```", text, re.S):
        slow = SLOW in (m["before"] or "")
        body = re.sub(r"\\\n\s*", " ", m["body"])
        for line in body.splitlines():
            line = line.split("  #", 1)[0].strip()
            if line.startswith("creepgroan "):
                out.append((line, slow))
    return out


COMMANDS = readme_commands(README.read_text(encoding="utf-8"))


def test_the_readme_has_runnable_commands_on_the_sample_data():
    lines = [c for c, _ in COMMANDS]
    for command in ("simulate", "detect", "observe", "identify", "fit-frf", "map-experimental"):
        assert any(c.split()[1] == command for c in lines), command
    assert sum("examples/data/" in c for c in lines) >= 6
    total = sum(p.stat().st_size for p in (ROOT / "examples" / "data").iterdir())
    assert total < 1.5e6, f"examples/data holds {total / 1e6:.2f} MB"


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    (d / "examples").symlink_to(ROOT / "examples")
    (d / "out").mkdir()
    return d


@pytest.mark.parametrize(("line", "slow"), COMMANDS, ids=[c[:60] for c, _ in COMMANDS])
def test_readme_command_runs_as_written(line, slow, scratch, monkeypatch, cli, capsys):
    if slow and os.environ.get("CREEPGROAN_README_SLOW") != "1":
        pytest.skip("a slow README example (set CREEPGROAN_README_SLOW=1 to run it)")
    monkeypatch.chdir(scratch)
    code = cli(shlex.split(line)[1:])
    captured = capsys.readouterr()
    assert code == 0, f"{line}\n{captured.err}"
