"""The task list of ``creepgroan warmup`` (``solvers.kernels._warm_tasks``): every cold group
compiled exactly once, after the groups it needs, and the radau helper's half only where it
can run beside ``radau``."""

from __future__ import annotations

import itertools

import pytest

from creepgroan.solvers.kernels import _RADAU_HELPER, GROUPS, NEEDS, _warm_tasks

COLD_SETS = [list(GROUPS), ["radau", "cycles"], ["stability", "switch", "cycles"], ["rodas"]]


@pytest.mark.parametrize(("cold", "jobs"), list(itertools.product(COLD_SETS, [1, 2, 4])))
def test_every_cold_group_once_after_what_it_needs(cold, jobs):
    tasks = _warm_tasks(cold, jobs)
    groups = [g for task in tasks for g in task if g != _RADAU_HELPER]
    assert sorted(groups) == sorted(cold)
    seen: set[str] = set()
    for task in tasks:
        for g in task:
            for need in NEEDS.get(g, ()):
                assert need not in cold or need in seen or need in task[: task.index(g)]
        seen.update(task)
    helper = [t for t in tasks if t == (_RADAU_HELPER,)]
    assert len(helper) == (1 if "radau" in cold and jobs >= 2 else 0)
