"""The local worker pools of :func:`creepgroan.analysis.tasks.run_tasks`: not forked.

A forked child inherits every lock of its parent in the state it had at the fork: one that
another thread held stays held for ever in the child. The pools' workers start from a fork
server (or are spawned) and so see a fresh lock; they take over the parent's warning filters
(as a forked worker did) through the pool's initializer.
"""

from __future__ import annotations

import threading
import warnings

import pytest

from creepgroan.analysis.tasks import run_tasks

#: Held by a thread of the test process while the pool starts.
LOCK = threading.Lock()


class TaskWarning(UserWarning):
    """Warned by a task."""


def _try_lock(task: int) -> dict:
    acquired = LOCK.acquire(timeout=0.5)
    if acquired:
        LOCK.release()
    return {"index": task, "acquired": acquired}


def _warn(task: int) -> dict:
    warnings.warn("a task's warning", TaskWarning, stacklevel=1)
    return {"index": task}


def _run(func, todo) -> list[dict]:
    results: list[dict] = []
    run_tasks(func, (), todo, results.append, workers=2, kernels=())
    return sorted(results, key=lambda r: r["index"])


def test_workers_do_not_inherit_a_lock_another_thread_holds():
    held, done = threading.Event(), threading.Event()

    def hold():
        with LOCK:
            held.set()
            done.wait(60)

    thread = threading.Thread(target=hold)
    thread.start()
    try:
        held.wait(60)
        assert not _try_lock(-1)["acquired"], "held here"
        results = _run(_try_lock, [0, 1])
    finally:
        done.set()
        thread.join()
    assert [r["acquired"] for r in results] == [True, True]


def test_workers_take_over_the_warning_filters():
    with warnings.catch_warnings():
        warnings.simplefilter("error", TaskWarning)
        with pytest.raises(TaskWarning, match="a task's warning"):
            _run(_warn, [0, 1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TaskWarning)
        assert [r["index"] for r in _run(_warn, [0, 1])] == [0, 1]


UNGUARDED = """
import numpy as np
import creepgroan
from creepgroan.analysis.maps import MapGrid, creep_groan_map

grid = MapGrid(tuple(np.linspace(0.1, 0.6, 8)), tuple(np.linspace(1, 12, 8)), "pressure")  # 2 tiles
creep_groan_map(creepgroan.load_preset("idealized-brake"), grid, workers=2)
"""


def test_a_script_without_main_guard_is_told_what_to_do(tmp_path):
    """A script that starts a pool at import time (no ``__main__`` guard) stops every worker
    at its start, since each worker's interpreter imports it again; the error says how to
    write the script instead of only that a worker was lost."""
    import os
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert proc.returncode != 0
    lost = [ln for ln in proc.stderr.splitlines() if ln.startswith("creepgroan.errors.WorkLost")]
    assert len(lost) == 1, proc.stderr[-2000:]
    assert 'if __name__ == "__main__":' in lost[0] and "workers=1" in lost[0]
