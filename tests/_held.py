"""The command line in a child process with its later tasks held: tests of interruptions.

A tile of a map, or a sample map of a study, takes a fraction of a second: a signal sent
once the first task is on disk could otherwise find the command already finished.
:func:`start_held` runs the real ``creepgroan`` command line from a small script that
replaces one task function: tasks with ``index >= first_held`` wait until
:func:`release` is called. The pool's workers import the script as their main module and
so make the same change; a Dask worker gets the held function by value and finds the real
one in its own, unchanged module.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import importlib, os, sys, time
from creepgroan.cli.main import main

MODULE, NAME, FIRST_HELD, RELEASE = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
target = importlib.import_module(MODULE)


def held(*args):
    while args[-1].index >= FIRST_HELD and not os.path.exists(RELEASE):
        time.sleep(0.01)
    module = importlib.import_module(MODULE)
    return getattr(module, "unheld_" + NAME, getattr(module, NAME))(*args)


setattr(target, "unheld_" + NAME, getattr(target, NAME))
setattr(target, NAME, held)
if __name__ == "__main__":
    sys.exit(main(sys.argv[5:]))
"""


def start_held(
    tmp_path: Path, task: str, first_held: int, argv: list[str], *, env=None, stderr=None
) -> subprocess.Popen:
    """``creepgroan ARGV`` in ``tmp_path`` with the tasks of ``task`` (``module:function``,
    its last argument the task) from index ``first_held`` on held until :func:`release`."""
    module, name = task.split(":")
    script = tmp_path / "hold.py"
    script.write_text(SCRIPT)
    return subprocess.Popen(
        [sys.executable, str(script), module, name, str(first_held), str(tmp_path / "release"),
         *argv],
        cwd=tmp_path, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL if stderr is None else stderr, env=env,
    )  # fmt: skip


def release(tmp_path: Path) -> None:
    """Let the held tasks run (a Dask worker then finishes its task and can stop)."""
    (tmp_path / "release").touch()
