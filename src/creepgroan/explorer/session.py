"""The explorer's state, without the web page: the model, its edited parameters, the map
computed in the background (coarse first, then refined) and the runs at clicked cells.

The heavy work calls the library: the map's tiles
(:func:`creepgroan.analysis.maps.compute_tile`, one speed line each, assembled by
:func:`~creepgroan.analysis.maps.assemble` as :func:`~creepgroan.analysis.maps.creep_groan_map`
does) run in a pool of ``workers`` local processes kept for the explorer's life, so that a
recomputation after a parameter change uses every core without starting processes again;
:func:`creepgroan.simulation.simulate` gives a cell's run. At most ``workers`` tiles are
queued at a time, so a newer request waits only for the tiles already running.
:meth:`Explorer.close` ends the workers. Parameter values are applied as the command
line's ``--set`` overrides, so a bad value raises the same
:class:`~creepgroan.errors.ParameterError` (and shows the same message) as
``creepgroan map MODEL --set section.key=VALUE``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import tomllib
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.analysis.map_size import check_map_size
from creepgroan.analysis.maps import MapGrid, MapOptions, assemble, compute_tile, tiles
from creepgroan.analysis.tasks import pool_context, stop_pool, worker_init, worker_state
from creepgroan.errors import CreepgroanError, ParameterError, WorkLost
from creepgroan.io.presets import resolve_model
from creepgroan.models import BrakeModel
from creepgroan.models.serialize import dump_model
from creepgroan.signals.spectrum import amplitude_spectrum
from creepgroan.simulation import simulate
from creepgroan.solvers.kernels import ensure_compiled

__all__ = ["PARAMETERS", "Explorer", "MapState", "Parameter", "PointRun"]


@dataclass(frozen=True)
class Parameter:
    """An input of the page: ``key`` is the model-file key it sets (``--set KEY=VALUE``)."""

    name: str
    key: str
    label: str
    unit: str


#: The inputs of the page. ``friction.mu_static`` is set as mu_dynamic + the difference.
PARAMETERS: tuple[Parameter, ...] = (
    Parameter("damping", "shaft.damping", "shaft damping d_theta", "N m s"),
    Parameter("delta_mu", "friction.mu_static", "mu_static - mu_dynamic", "1"),
    Parameter("stribeck", "friction.stribeck_velocity", "Stribeck velocity v_s", "m/s"),
    Parameter("area", "brake.pressure_area", "pressure area", "m^2"),
    Parameter("pad_stiffness", "pad.stiffness", "pad stiffness k_x", "N/m"),
)


class _Cancelled(Exception):
    """A newer request replaced this map."""


@dataclass
class MapState:
    """What the page shows of the map: the latest finished stage and the progress."""

    generation: int = 0
    stage: str = "idle"  # "coarse", "fine", "done", "failed", "idle"
    done: int = 0
    total: int = 0
    dataset: xr.Dataset | None = None
    shown_stage: str = ""
    error: str = ""
    version: int = 0  # counts the finished maps (coarse and fine) of every generation


@dataclass
class PointRun:
    """A run at one cell and what the page plots of it."""

    speed: float
    pressure: float
    dataset: xr.Dataset
    frequency: np.ndarray
    amplitude: np.ndarray


def _tree(model: BrakeModel) -> dict:
    return tomllib.loads(dump_model(model))


class Explorer:
    """One model being explored.

    Parameters
    ----------
    model : str
        Preset name or model file (as the commands take it).
    speed : (float, float)
        Map speeds [rad/s], > 0.
    load : (float, float)
        Map pressures [bar].
    coarse, fine : int
        Points per axis of the first and of the refined map.
    duration : float
        Simulated time of a clicked cell [s].
    workers : int, optional
        Processes computing the map (default: all cores, at most one per speed line of
        the refined map); 1 computes it in this process.
    """

    def __init__(
        self,
        model: str,
        *,
        speed: tuple[float, float] = (0.05, 1.0),
        load: tuple[float, float] = (0.5, 12.0),
        coarse: int = 12,
        fine: int = 36,
        duration: float = 1.0,
        sample_rate: float = 5000.0,
        workers: int | None = None,
    ) -> None:
        self.reference = model
        self.base = resolve_model(model)
        if self.base.pressure_area is None:
            raise ParameterError("brake.pressure_area", "the explorer maps over pressure")
        self.grids = {
            "coarse": MapGrid.linspace((*speed, coarse), (*load, coarse), "pressure"),
            "fine": MapGrid.linspace((*speed, fine), (*load, fine), "pressure"),
        }
        for grid in self.grids.values():  # the size limits of `creepgroan map`
            check_map_size(*grid.shape)
        self.duration = float(duration)
        self.sample_rate = float(sample_rate)
        self.model = self.base
        self.overrides: tuple[str, ...] = ()
        self.warnings: list[str] = []
        self.state = MapState()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        if workers is not None and (isinstance(workers, bool) or int(workers) != workers):
            raise ParameterError("workers", f"expected an integer >= 1, got {workers!r}")
        if workers is not None and workers < 1:
            raise ParameterError("workers", f"expected an integer >= 1, got {workers!r}")
        # no more processes than speed lines of the refined map (its tiles)
        self.workers = min(int(workers or os.cpu_count() or 1), len(self.grids["fine"].speeds))
        self._pool = None
        self._pool_lock = threading.Lock()

    # -- parameters ----------------------------------------------------------------------

    def available(self) -> dict[str, bool]:
        """Which inputs the model has (a 1-DOF model has no pad, Coulomb no v_s)."""
        tree = _tree(self.base)
        return {
            p.name: p.key.split(".")[1] in tree.get(p.key.split(".")[0], {}) for p in PARAMETERS
        }

    def values(self) -> dict[str, float | None]:
        """The current value of each input (``None`` where the model has no such key)."""
        tree = _tree(self.model)
        out: dict[str, float | None] = {}
        for p in PARAMETERS:
            section, key = p.key.split(".")
            v = tree.get(section, {}).get(key)
            if p.name == "delta_mu" and v is not None:
                v = v - tree["friction"]["mu_dynamic"]
            out[p.name] = v
        return out

    def overrides_for(self, texts: dict[str, str]) -> tuple[str, ...]:
        """The ``--set`` items of the page's texts (empty or unchanged inputs are skipped)."""
        have = self.available()
        items = []
        for p in PARAMETERS:
            text = texts.get(p.name)
            if text is None or not str(text).strip() or not have[p.name]:
                continue
            text = str(text).strip()
            if p.name == "delta_mu":
                try:
                    delta = float(text)
                except ValueError:
                    raise ParameterError(
                        "mu_static - mu_dynamic", f"expected a number, got {text!r}"
                    ) from None
                if not math.isfinite(delta):
                    raise ParameterError("mu_static - mu_dynamic", f"must be finite, got {text!r}")
                text = repr(float(_tree(self.base)["friction"]["mu_dynamic"]) + delta)
            items.append(f"{p.key}={text}")
        return tuple(items)

    def apply(self, texts: dict[str, str]) -> BrakeModel:
        """Build the model with the page's values and start its map; raises on a bad value.

        On an error the previous model and map stay as they were.
        """
        overrides = self.overrides_for(texts)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            model = resolve_model(self.reference, overrides)
        self.warnings = [f"warning: {w.message}" for w in caught]
        self.model, self.overrides = model, overrides
        self.start_map()
        return model

    def model_toml(self) -> str:
        """The current model as a model file."""
        return dump_model(self.model)

    # -- the map -------------------------------------------------------------------------

    def start_map(self) -> int:
        """(Re)compute the map of the current model in the background; returns its number."""
        self.cancel()
        with self._lock:
            gen = self.state.generation + 1
            self.state = MapState(
                generation=gen,
                stage="coarse",
                dataset=self.state.dataset,
                shown_stage=self.state.shown_stage,
                version=self.state.version,
            )
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run, args=(gen, self.model, self._stop), name="map", daemon=True
        )
        self._thread.start()
        return gen

    def cancel(self, timeout: float = 30.0) -> None:
        """Stop the running map (it ends after its current speed line)."""
        self._stop.set()
        if self._thread is not None and self._thread.is_alive():
            self._thread.join(timeout)
        self._thread = None

    def wait(self, timeout: float | None = None) -> MapState:
        """Block until the running map is finished (for scripts and tests)."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.state

    def close(self) -> None:
        """Stop the map and end the worker processes (the explorer can start new ones)."""
        self._stop.set()
        with self._pool_lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            stop_pool(pool)  # the running tiles are not waited for
        self.cancel(timeout=10.0)

    def _executor(self):
        with self._pool_lock:
            if self._pool is None:
                # not forked: the web server runs threads (analysis.tasks.pool_context)
                self._pool = ProcessPoolExecutor(
                    max_workers=self.workers,
                    mp_context=pool_context((compute_tile.__module__,)),
                    initializer=worker_init,
                    initargs=(worker_state(),),
                )
            return self._pool

    def _tiles(self, model: BrakeModel, grid: MapGrid, options: MapOptions, progress) -> list:
        """The tiles' results in order; ``progress(done, total)`` after each."""
        todo = tiles(grid, options)
        results: dict[int, dict] = {}
        progress(0, len(todo))
        if self.workers <= 1:
            for t in todo:
                results[t.index] = compute_tile(model, grid, options, t)
                progress(len(results), len(todo))
            return [results[t.index] for t in tiles(grid, options)]
        pool = self._executor()
        queue = list(todo)
        running: set = set()
        try:
            while queue or running:
                while queue and len(running) < self.workers:
                    running.add(pool.submit(compute_tile, model, grid, options, queue.pop(0)))
                done, running = wait(running, timeout=0.1, return_when=FIRST_COMPLETED)
                for fut in done:
                    res = fut.result()
                    results[int(res["tile"])] = res
                progress(len(results), len(todo))  # raises _Cancelled for a newer request
        except BrokenProcessPool:
            with self._pool_lock:
                if self._pool is not pool:  # closed while this map ran
                    raise _Cancelled from None
                self._pool = None
            raise WorkLost(
                "workers", "a map worker process was lost (killed, or out of memory)"
            ) from None
        except RuntimeError:
            if self._pool is not pool:  # closed while this map ran
                raise _Cancelled from None
            raise
        finally:
            for fut in running:
                fut.cancel()
        return [results[t.index] for t in tiles(grid, options)]

    def _run(self, gen: int, model: BrakeModel, stop: threading.Event) -> None:
        options = MapOptions(tile_lines=1)
        if self.workers > 1:
            # compile the kernels here once, before the workers load them from the cache
            ensure_compiled(("switch",) if model.friction.set_valued else ("cycles",))
        for stage in ("coarse", "fine"):
            grid = self.grids[stage]

            def progress(done: int, total: int, stage=stage) -> None:
                if stop.is_set():
                    raise _Cancelled
                with self._lock:
                    if self.state.generation == gen:
                        self.state.stage, self.state.done, self.state.total = stage, done, total

            try:
                parts = self._tiles(model, grid, options, progress)
                ds = assemble(model, grid, options, parts)
            except _Cancelled:
                return
            except CreepgroanError as exc:
                with self._lock:
                    if self.state.generation == gen:
                        self.state.stage, self.state.error = "failed", f"error: {exc}"
                return
            with self._lock:
                if self.state.generation != gen:
                    return
                self.state.dataset, self.state.shown_stage = ds, stage
                self.state.version += 1
                self.state.stage = "done" if stage == "fine" else "fine"
                if stage == "coarse":
                    self.state.done, self.state.total = 0, len(self.grids["fine"].speeds)

    def snapshot(self) -> MapState:
        with self._lock:
            s = self.state
            return dataclasses.replace(s)

    # -- a cell --------------------------------------------------------------------------

    def run_point(self, speed: float, pressure: float) -> PointRun:
        """Simulate the current model at one cell from stick; the spectrum of the second
        half of the torsion rate."""
        ds = simulate(
            self.model,
            self.duration,
            speed=float(speed),
            pressure=float(pressure),
            sample_rate=self.sample_rate,
            rtol=1e-7,
        )
        half = ds["torsion_rate"].values[ds.sizes["time"] // 2 :]
        freq, amp = amplitude_spectrum(half, self.sample_rate)
        return PointRun(float(speed), float(pressure), ds, freq, amp)
