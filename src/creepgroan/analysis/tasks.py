"""Running independent tasks of a map or study: checkpoints, process pools, Dask.

A map is cut into tiles (:mod:`creepgroan.analysis.maps`), a robustness study into
sample maps (:mod:`creepgroan.analysis.robustness`); each task depends only on its own
inputs. :func:`run_tasks` runs them in this process, in a pool of local processes or on
a Dask scheduler, and :class:`Checkpoints` keeps the finished ones on disk (with a
SHA-256 of their arrays) for ``--resume``. Ctrl-C and SIGTERM end the workers before the
exception travels on; a lost worker raises :class:`~creepgroan.errors.WorkLost`.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import shutil
import signal
import sys
import warnings
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from creepgroan.errors import DataWarning, ParameterError, WorkLost
from creepgroan.solvers.kernels import ensure_compiled


def _checksum(arrays: dict) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        if key == "checksum":
            continue
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class Checkpoints:
    """Finished tiles saved beside the output (``<out>.tiles/``), for ``--resume``.

    Each tile file carries the SHA-256 of its arrays; a tile that is truncated,
    unreadable or does not match its checksum is recomputed (with a
    :class:`~creepgroan.errors.DataWarning`). Temporary files of an interrupted save
    are removed when the checkpoints are opened.
    """

    def __init__(self, directory: str | Path, digest: str, resume: bool) -> None:
        self.dir = Path(directory)
        self.created = False
        stamp = self.dir / "fingerprint"
        if self.dir.exists() and not self.dir.is_dir():
            raise ParameterError(
                "checkpoints", f"{str(self.dir)!r} exists and is not a directory; remove it"
            )
        if self.dir.exists() and not resume:
            shutil.rmtree(self.dir)
        if self.dir.exists():
            if not stamp.is_file() or stamp.read_text().strip() != digest:
                raise ParameterError(
                    "--resume",
                    f"the checkpoints in {str(self.dir)!r} belong to another map "
                    "(model, grid or options differ); run without --resume to start over",
                )
            for leftover in self.dir.glob("*.tmp.npz"):
                leftover.unlink(missing_ok=True)
        else:
            try:
                self.dir.mkdir(parents=True)
                self.created = True
                tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_text(digest)
                os.replace(tmp, stamp)
            except OSError as exc:
                self.drop_if_empty()
                raise ParameterError(
                    "checkpoints",
                    f"cannot write {str(self.dir)!r}: {exc.strerror or type(exc).__name__}",
                ) from None

    def path(self, index: int) -> Path:
        return self.dir / f"tile-{index:05d}.npz"

    def count(self) -> int:
        """Finished tiles on disk."""
        return sum(1 for _ in self.dir.glob("tile-?????.npz")) if self.dir.is_dir() else 0

    def load(self, index: int) -> dict | None:
        p = self.path(index)
        if not p.is_file():
            return None
        try:
            with open(p, "rb") as fh, np.load(fh, allow_pickle=False) as z:
                out = {k: z[k] for k in z.files}
            good = "checksum" in out and str(out.pop("checksum")) == _checksum(out)
            if good:
                out["failure"] = out["failure"].astype(object)
                out["tile"] = int(out["tile"])
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
            good = False
        if not good:
            warnings.warn(
                f"checkpoint {str(p)!r} is damaged (truncated or not matching its checksum); "
                "computing that tile again",
                DataWarning,
                stacklevel=2,
            )
            p.unlink(missing_ok=True)
            return None
        return out

    def save(self, result: dict) -> None:
        p = self.path(int(result["tile"]))
        tmp = p.with_suffix(f".{os.getpid()}.tmp.npz")
        arrays = dict(result)
        arrays["failure"] = np.asarray(result["failure"], dtype=str)
        arrays["tile"] = np.asarray(arrays["tile"])
        arrays["checksum"] = np.asarray(_checksum(arrays))
        try:
            np.savez(tmp, **arrays)
            os.replace(tmp, p)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise

    def drop_if_empty(self) -> None:
        """Remove a directory this run created if no tile was finished (a failed start)."""
        if self.created and self.count() == 0:
            shutil.rmtree(self.dir, ignore_errors=True)

    @staticmethod
    def discard(directory: str | Path | None) -> None:
        """Remove the checkpoints once the map is written."""
        if directory is not None:
            shutil.rmtree(directory, ignore_errors=True)


def pool_context(modules: Sequence[str] = ()):
    """The multiprocessing context of the worker pools: ``forkserver``, else ``spawn``.

    ``fork`` would copy a process that may have other threads (OpenBLAS starts them on
    import, Dask and the explorer's web server run their own): a lock one of them held
    stays locked in the child, which can then hang. The fork server is a fresh
    interpreter that imports the main module and ``modules`` (those of the task
    function: numpy, numba and the solvers' faces with them) once, and forks each worker
    from itself, ready to run. Where there is none (Windows), the workers are spawned.
    """
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # Python's default preload (the main module) is kept; the list only matters when
        # the fork server starts (once per process).
        names = ["__main__", *(m for m in modules if isinstance(m, str))]
        ctx.set_forkserver_preload(list(dict.fromkeys(names)))
        return ctx
    return mp.get_context("spawn")


def worker_state() -> tuple:
    """What a worker takes over from this process: its warning filters (:func:`worker_init`)."""
    kept = []
    for entry in warnings.filters:
        try:  # a category defined where a worker cannot import it stays behind
            pickle.dumps(entry)
        except Exception:
            continue
        kept.append(entry)
    return (tuple(kept),)


def worker_init(state: tuple = ()) -> None:
    """Initializer of a pool's worker processes: Ctrl-C is the parent's, SIGTERM ends.

    ``state`` is :func:`worker_state` of the parent: a worker that is not forked from it
    starts with Python's default warning filters, and would otherwise print what the
    parent turns into errors or silences.
    """
    # The parent decides about Ctrl-C (it ends the workers); a worker that is told to
    # stop (SIGTERM) ends at once, without a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if state:
        (filters,) = state
        warnings.resetwarnings()
        for action, message, category, module, lineno in reversed(filters):
            warnings.filterwarnings(action, _pattern(message), category, _pattern(module), lineno)


def _pattern(field) -> str:
    """A warning filter's message or module as text (a compiled pattern, text, or None)."""
    return "" if field is None else getattr(field, "pattern", field)


def stop_pool(pool) -> None:
    """End a process pool now: cancel what is queued, terminate and reap the workers."""
    # Before Python 3.14 (terminate_workers) the executor has no public way to end
    # running workers; its process table is the only handle on them.
    table = getattr(pool, "_processes", None) or {}
    procs = list(table.values())
    # shutdown(wait=False) forgets the manager thread; joined below, it cannot race the
    # interpreter's exit handler (which would wake it through a pipe it is closing).
    manager = getattr(pool, "_executor_manager_thread", None)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.join(timeout=5)
        if proc.is_alive():  # pragma: no cover - ignored SIGTERM
            proc.kill()
            proc.join(timeout=5)
    pool.shutdown(wait=True)
    if manager is not None:
        manager.join(timeout=10)


def _unguarded_script() -> bool:
    """Whether the main module is a script file, which the workers import again: one that
    starts a pool at import time (no ``__main__`` guard) stops every worker at its start."""
    main = sys.modules.get("__main__")
    return bool(getattr(main, "__file__", None)) and getattr(main, "__spec__", None) is None


def _run_pool(func, args, todo, workers, on_result) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(todo)),
        mp_context=pool_context((getattr(func, "__module__", None),)),
        initializer=worker_init,
        initargs=(worker_state(),),
    )
    finished = False
    done = 0
    try:
        futures = [pool.submit(func, *args, t) for t in todo]
        for fut in as_completed(futures):
            on_result(fut.result())
            done += 1
        finished = True
    except BrokenProcessPool:
        what = "a worker process was lost (killed, or out of memory)"
        if not done and _unguarded_script():
            what += (
                "; if this runs from a Python script, put the script's work under "
                '`if __name__ == "__main__":` (workers start from a fresh interpreter '
                "that imports the script), or pass workers=1"
            )
        raise WorkLost("workers", what) from None
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:
            stop_pool(pool)


def run_tasks(
    func: Callable,
    args: tuple,
    todo: Sequence,
    on_result: Callable[[dict], None],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    cluster_timeout: float = 60.0,
    notify: Callable[[str], None] | None = None,
    kernels: tuple[str, ...] = ("cycles",),
    key: str = "creepgroan-tile",
) -> None:
    """Run ``func(*args, task)`` for every task of ``todo`` as the map runs its tiles.

    ``todo`` holds picklable tasks with an ``index``; ``on_result`` gets each result as it
    finishes (in any order). One process (``workers <= 1``), a pool of ``workers`` local
    processes, or the Dask scheduler at ``scheduler`` (``"local"``: a local cluster of
    ``workers`` processes; task keys ``f"{key}-{index}"``). The ``kernels`` are compiled
    once before local workers start. A lost worker or scheduler raises
    :class:`~creepgroan.errors.WorkLost`; Ctrl-C and SIGTERM end the workers first.
    """
    if not todo:
        return
    if scheduler is not None:
        from creepgroan.analysis._dask import run_on_cluster

        run_on_cluster(
            scheduler,
            func,
            args,
            todo,
            on_result,
            workers=workers,
            timeout=cluster_timeout,
            notify=notify,
            key=key,
        )
        return
    # Compile (visibly, once) before the workers start, rather than in each of them.
    ensure_compiled(kernels)
    if workers <= 1 or len(todo) == 1:
        for t in todo:
            on_result(func(*args, t))
        return
    _run_pool(func, args, todo, workers, on_result)
