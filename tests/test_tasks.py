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
