"""Running map tiles on a Dask distributed cluster."""

from __future__ import annotations

from creepgroan.errors import ParameterError


def run_on_cluster(address, func, model, grid, options, todo):
    """Submit one task per tile to the scheduler at ``address``; yield results as they finish."""
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - dependency declared
        raise ParameterError("--scheduler", "needs the 'distributed' package") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise ParameterError("--scheduler", f"cannot reach {address}: {exc}") from None
    try:
        futures = [
            client.submit(
                func, model, grid, options, t, pure=False, key=f"creepgroan-tile-{t.index}"
            )
            for t in todo
        ]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()
