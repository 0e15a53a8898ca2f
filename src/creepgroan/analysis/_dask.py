"""Running map tiles on a Dask distributed cluster.

``address`` is a scheduler (``tcp://host:port``) or ``"local"``: a cluster of worker
processes started here, on the loopback interface only (scheduler and dashboard bind
to 127.0.0.1), and closed again when the map ends, however it ends.

The local cluster's workers run one task at a time (one thread each: a task keeps a core
busy and holds the interpreter lock inside the compiled kernels). Its housekeeping is
slowed down (:data:`LOCAL_CLUSTER_CONFIG`): left at Dask's defaults, the event-loop checks,
the memory and system monitors, work stealing and the statistical profiler (for the
dashboard) of an idle two-worker cluster keep about a tenth of a core busy, time taken from
the tasks on a small machine; each task here is a whole sample map or map tile (seconds),
so nothing is lost by looking less often.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable

from creepgroan.errors import ParameterError, WorkLost

#: Seconds allowed to reach a scheduler.
CONNECT_TIMEOUT = 10.0

#: Dask settings of the local cluster (its scheduler and nannies here, its workers through
#: the nannies); a standing cluster takes them from its own configuration, e.g.
#: ``DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=1s`` in its environment.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing-interval": "1s",
}


def _connect(address: str, workers: int):
    from distributed import Client

    if address == "local":
        import dask
        from distributed import LocalCluster

        # The nannies hand the configuration in force to the worker processes they start.
        with dask.config.set(LOCAL_CLUSTER_CONFIG):
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
            )
        try:
            return Client(cluster, timeout=CONNECT_TIMEOUT), cluster
        except BaseException:
            cluster.close()
            raise
    if not isinstance(address, str) or "://" not in address:
        raise ParameterError(
            "--scheduler", f"expected an address tcp://host:port or 'local', got {address!r}"
        )
    try:
        return Client(address, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ParameterError("--scheduler", f"cannot reach {address}: {reason}") from None


def _wait_for_workers(client, address: str, timeout: float, notify) -> None:
    if client.scheduler_info().get("workers"):
        return
    if notify is not None:
        notify(f"waiting for workers on the scheduler at {address} (up to {timeout:g} s)")
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ParameterError(
            "--scheduler",
            f"no worker joined the scheduler at {address} within {timeout:g} s "
            "(--cluster-timeout); start workers with `dask worker ADDRESS`",
        ) from None


def run_on_cluster(
    address: str,
    func: Callable,
    args: tuple,
    todo,
    on_result: Callable[[dict], None],
    *,
    workers: int = 1,
    timeout: float = 60.0,
    notify: Callable[[str], None] | None = None,
    key: str = "creepgroan-tile",
) -> None:
    """Run ``func(*args, tile)`` for every tile of ``todo`` on the cluster at ``address``.

    Task keys are ``f"{key}-{tile.index}"``.

    ``on_result`` gets each result as it finishes. A scheduler or worker that goes away
    ends the run with :class:`~creepgroan.errors.WorkLost`; an interrupt cancels the
    tasks and closes the client (and a local cluster) before it propagates.
    """
    try:
        import distributed  # noqa: F401
    except ImportError:  # pragma: no cover - dependency declared
        raise ParameterError("--scheduler", "needs the 'distributed' package") from None
    with _quiet_distributed():
        _run(address, func, args, todo, on_result, workers, timeout, notify, key)


@contextlib.contextmanager
def _quiet_distributed():
    """Dask logs a lost connection as tracebacks; the map says it in one line instead."""
    names = ["distributed"] + [
        name for name in logging.root.manager.loggerDict if name.startswith("distributed.")
    ]
    loggers = [logging.getLogger(name) for name in names]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _run(address, func, args, todo, on_result, workers, timeout, notify, key) -> None:
    from distributed import as_completed
    from distributed.client import FutureCancelledError
    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker

    client, cluster = _connect(address, workers)
    futures = []
    try:
        _wait_for_workers(client, address, timeout, notify)
        futures = [client.submit(func, *args, t, pure=False, key=f"{key}-{t.index}") for t in todo]
        for fut in as_completed(futures):
            on_result(fut.result())
    except KilledWorker as exc:
        raise WorkLost(
            "--scheduler", f"the workers running tile tasks died repeatedly ({exc})"
        ) from None
    except (FutureCancelledError, CommClosedError, OSError, TimeoutError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise WorkLost("--scheduler", f"lost the scheduler at {address} ({reason})") from None
    finally:
        with contextlib.suppress(Exception):
            client.cancel(futures)
        with contextlib.suppress(Exception):
            client.close(timeout=5)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=10)
