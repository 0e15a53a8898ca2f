"""The map of creep groan: regions I, II, III (and 4) over speed and load.

Fast mode (the default) classifies a grid without simulating every cell:

* the II/III boundary comes from the eigenvalues of steady sliding at every
  cell, refined along each speed line by root finding on the continuous load;
* along each speed line, cells of equal stability form segments; inside a
  segment the stick-slip cycle exists above one load and not below it (the
  cycle needs enough load to reach stick), so that transition is found by a
  search over the cells — warm-started at the neighbouring line's transition,
  then widened and bisected — and refined on the continuous load for the
  I/II boundary curve.

``exhaustive=True`` runs the cycle search at every cell instead: the check of
the fast mode. The grid is cut into tiles of whole speed lines; a tile is the
unit of parallel work (processes, or a Dask cluster), of checkpointing and of
resuming, and it depends only on its own inputs, so a map is the same however
it was scheduled or interrupted.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from creepgroan._validate import instance, optional_count, positive
from creepgroan._version import __version__
from creepgroan.analysis.limit_cycle import (
    REGION_FAILED,
    REGION_NAMES,
    CycleSettings,
    StickSlipCycle,
    cycle_on_system,
    region_of,
)
from creepgroan.analysis.map_size import (  # noqa: F401 - part of this module's API
    BYTES_PER_CELL,
    MAX_CELLS,
    MAX_CELLS_EXHAUSTIVE,
    check_map_size,
    map_size,
)
from creepgroan.analysis.stability import max_real_eigenvalues
from creepgroan.analysis.tasks import Checkpoints, run_tasks
from creepgroan.errors import CreepgroanError, ParameterError, WorkLost
from creepgroan.models import BAR, BrakeModel, Schedule
from creepgroan.models.serialize import dump_model
from creepgroan.simulation import model_attributes
from creepgroan.solvers.radau import STATUS_MESSAGES
from creepgroan.solvers.smooth import CompiledSystem

LOAD_KINDS = ("pressure", "normal_force")
LOAD_UNITS = {"pressure": "bar", "normal_force": "N"}


@dataclass(frozen=True)
class MapGrid:
    """The operating points of a map.

    Attributes
    ----------
    speeds : tuple of float
        Motor speeds [rad/s], > 0, increasing.
    loads : tuple of float
        Pressures [bar] or normal forces [N], >= 0, increasing.
    load_kind : {"pressure", "normal_force"}
    """

    speeds: tuple[float, ...]
    loads: tuple[float, ...]
    load_kind: str = "pressure"

    def __post_init__(self) -> None:
        s = np.asarray(self.speeds, dtype=float)
        p = np.asarray(self.loads, dtype=float)
        if self.load_kind not in LOAD_KINDS:
            raise ParameterError("load", f"must be one of {LOAD_KINDS}, got {self.load_kind!r}")
        for name, a in (("speed", s), (self.load_kind, p)):
            if a.ndim != 1 or a.size < 1 or not np.all(np.isfinite(a)):
                raise ParameterError(name, "needs at least one finite value")
            if np.any(np.diff(a) <= 0):
                raise ParameterError(name, "values must increase")
        if s[0] <= 0:
            raise ParameterError("speed", f"map speeds must be > 0 rad/s, got {s[0]}")
        if p[0] < 0:
            raise ParameterError(self.load_kind, f"must be >= 0, got {p[0]}")
        object.__setattr__(self, "speeds", tuple(float(x) for x in s))
        object.__setattr__(self, "loads", tuple(float(x) for x in p))

    @classmethod
    def linspace(cls, speed: tuple[float, float, int], load: tuple[float, float, int], kind: str):
        return cls(tuple(np.linspace(*speed)), tuple(np.linspace(*load)), kind)

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.speeds), len(self.loads)


@dataclass(frozen=True)
class MapOptions:
    """How a map is computed.

    Attributes
    ----------
    exhaustive : bool
        Cycle search at every cell (the check) instead of the boundary search.
    cycle : CycleSettings
    tile_lines : int
        Speed lines per tile (unit of parallel work and checkpoints).
    refine : int
        Bisection steps on the continuous load for each I/II boundary point.
    """

    exhaustive: bool = False
    cycle: CycleSettings = field(default_factory=CycleSettings)
    tile_lines: int = 4
    refine: int = 3

    def __post_init__(self) -> None:
        if self.tile_lines < 1:
            raise ParameterError("tile_lines", "must be >= 1")
        if self.refine < 0:
            raise ParameterError("refine", "must be >= 0")


# ----------------------------------------------------------------------------------------
# One speed line
# ----------------------------------------------------------------------------------------


class _Line:
    """Evaluations along one speed line, memoised."""

    def __init__(self, model: BrakeModel, mech, speed: float, grid: MapGrid, options: MapOptions):
        self.model = model
        self.mech = mech
        self.speed = speed
        self.grid = grid
        self.options = options
        self.loads = np.asarray(grid.loads)
        self.cycles: dict[int, StickSlipCycle] = {}
        self.failures: dict[int, str] = {}

    def force(self, load: float) -> float:
        if self.grid.load_kind == "normal_force":
            return float(load)
        return float(self.model.pressure_to_force(load))

    def system(self, load: float) -> CompiledSystem:
        return CompiledSystem.from_parts(
            self.mech,
            self.model.friction,
            Schedule.constant(self.speed),
            Schedule.constant(self.force(load)),
        )

    def max_real(self, load) -> np.ndarray | float:
        loads = np.atleast_1d(np.asarray(load, dtype=float))
        forces = (
            loads if self.grid.load_kind == "normal_force" else self.model.pressure_to_force(loads)
        )
        out = max_real_eigenvalues(self.mech, self.model.friction, self.speed, forces)
        return out if np.ndim(load) else float(out[0])

    def cycle_at(self, load: float) -> StickSlipCycle:
        return cycle_on_system(
            self.system(load), self.model.structure.shaft, "stick", self.options.cycle
        )

    def has_cycle(self, i: int) -> bool:
        if i not in self.cycles:
            c = self.cycle_at(self.loads[i])
            self.cycles[i] = c
            if c.status != 0:
                self.failures[i] = _failure_reason(c.status, self.loads[i], self.grid.load_kind)
        return self.cycles[i].exists

    def first_cycle(self, a: int, b: int, guess: int | None) -> int:
        """Smallest ``i`` in ``[a, b]`` with a cycle (``b + 1`` if none), cycle monotone in load."""
        g = b if guess is None else int(np.clip(guess, a, b))
        if self.has_cycle(g):
            hi = g  # has cycle
            step = 1
            lo = g - step
            while lo >= a and self.has_cycle(lo):
                hi = lo
                step *= 2
                lo = hi - step
            lo = max(lo, a - 1)  # lo: no cycle (or a - 1)
        else:
            lo = g
            step = 1
            hi = g + step
            while hi <= b and not self.has_cycle(hi):
                lo = hi
                step *= 2
                hi = lo + step
            if hi > b:
                hi = b + 1
                if lo + 1 <= b:
                    # Nothing found up to the widening point; the top decides.
                    if not self.has_cycle(b):
                        return b + 1
                    hi = b
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self.has_cycle(mid):
                hi = mid
            else:
                lo = mid
        return hi

    def refine_boundary(self, lo: float, hi: float) -> float:
        """Bisect the cycle's existence between loads ``lo`` (none) and ``hi`` (cycle)."""
        for _ in range(self.options.refine):
            mid = 0.5 * (lo + hi)
            if self.cycle_at(mid).exists:
                hi = mid
            else:
                lo = mid
        return 0.5 * (lo + hi)


_STATUS_HINTS = {
    1: "the cycle is too stiff for the tolerance; try a looser --rtol",
    2: "the state blew up; check the model's parameters at this point",
    3: "the cycle search needed too many steps; try a looser --rtol",
    4: "the Jacobian is singular here; check the model's parameters",
}


def _failure_reason(status: int, load: float, kind: str) -> str:
    what = STATUS_MESSAGES.get(int(status), f"integrator status {status}")
    hint = _STATUS_HINTS.get(int(status), "")
    return f"cycle search at {load:g} {LOAD_UNITS[kind]} failed: {what}" + (
        f" ({hint})" if hint else ""
    )


def _hopf_loads(line: _Line, maxre: np.ndarray) -> list[float]:
    loads = line.loads
    out = []
    for i in range(loads.size - 1):
        if (maxre[i] > 0) != (maxre[i + 1] > 0):
            try:
                out.append(
                    float(brentq(line.max_real, loads[i], loads[i + 1], xtol=1e-9, rtol=1e-10))
                )
            except ValueError:  # pragma: no cover - sign change lost to round-off
                out.append(float(0.5 * (loads[i] + loads[i + 1])))
    return out


def _segments(unstable: np.ndarray) -> list[tuple[int, int, bool]]:
    segs = []
    start = 0
    for i in range(1, unstable.size + 1):
        if i == unstable.size or unstable[i] != unstable[start]:
            segs.append((start, i - 1, bool(unstable[start])))
            start = i
    return segs


def _line_result(line: _Line, guess: int | None) -> tuple[dict, int | None]:
    loads = line.loads
    n = loads.size
    maxre = line.max_real(loads)
    unstable = maxre > 0
    exists = np.zeros(n, dtype=bool)
    boundary_12 = np.nan
    next_guess = guess
    if line.options.exhaustive:
        for i in range(n):
            exists[i] = line.has_cycle(i)
    for a, b, seg_unstable in _segments(unstable):
        if line.options.exhaustive:
            first = next((i for i in range(a, b + 1) if exists[i]), b + 1)
        else:
            seg_guess = a if seg_unstable else guess
            first = line.first_cycle(a, b, seg_guess)
            exists[first : b + 1] = True
        if not seg_unstable and np.isnan(boundary_12) and a < first <= b:
            boundary_12 = line.refine_boundary(loads[first - 1], loads[first])
            next_guess = first
    region = np.array(
        [region_of(bool(unstable[i]), bool(exists[i])) for i in range(n)], dtype=np.int8
    )
    amp = np.full(n, np.nan)
    freq = np.full(n, np.nan)
    stick = np.full(n, np.nan)
    computed = np.zeros(n, dtype=bool)
    failure = np.array([""] * n, dtype=object)
    for i, c in line.cycles.items():
        computed[i] = True
        amp[i] = c.amplitude
        freq[i] = c.frequency
        stick[i] = c.stick_fraction
    for i, why in line.failures.items():
        region[i] = REGION_FAILED
        failure[i] = why
    hopf = _hopf_loads(line, maxre)
    return (
        {
            "region": region,
            "max_real_eigenvalue": maxre,
            "stick_slip": exists,
            "amplitude": amp,
            "frequency": freq,
            "stick_fraction": stick,
            "cycle_computed": computed,
            "failure": failure,
            "boundary_23": hopf[0] if hopf else np.nan,
            "n_hopf": len(hopf),
            "boundary_12": boundary_12,
        },
        next_guess,
    )


# ----------------------------------------------------------------------------------------
# Tiles
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Tile:
    """Speed lines ``start:stop`` of the grid."""

    index: int
    start: int
    stop: int


def tiles(grid: MapGrid, options: MapOptions) -> list[Tile]:
    n = len(grid.speeds)
    k = options.tile_lines
    return [Tile(i, s, min(s + k, n)) for i, s in enumerate(range(0, n, k))]


_CELL_VARS = (
    "region",
    "max_real_eigenvalue",
    "stick_slip",
    "amplitude",
    "frequency",
    "stick_fraction",
    "cycle_computed",
    "failure",
)
_LINE_VARS = ("boundary_23", "n_hopf", "boundary_12")


def compute_tile(model: BrakeModel, grid: MapGrid, options: MapOptions, tile: Tile) -> dict:
    """All cells of one tile (speed lines ``tile.start:tile.stop``), as arrays.

    Depends only on its arguments (warm starts stay inside the tile).
    """
    mech = model.structure.mechanics()
    lines = []
    guess = None
    for j in range(tile.start, tile.stop):
        line = _Line(model, mech, grid.speeds[j], grid, options)
        try:
            res, guess = _line_result(line, guess)
        except CreepgroanError as exc:
            n = len(grid.loads)
            res = _failed_line(n, str(exc))
        lines.append(res)
    out = {k: np.stack([ln[k] for ln in lines]) for k in _CELL_VARS}
    out.update({k: np.array([ln[k] for ln in lines]) for k in _LINE_VARS})
    out["tile"] = tile.index
    return out


def _failed_line(n: int, why: str) -> dict:
    return {
        "region": np.zeros(n, dtype=np.int8),
        "max_real_eigenvalue": np.full(n, np.nan),
        "stick_slip": np.zeros(n, dtype=bool),
        "amplitude": np.full(n, np.nan),
        "frequency": np.full(n, np.nan),
        "stick_fraction": np.full(n, np.nan),
        "cycle_computed": np.zeros(n, dtype=bool),
        "failure": np.array([why] * n, dtype=object),
        "boundary_23": np.nan,
        "n_hopf": 0,
        "boundary_12": np.nan,
    }


# ----------------------------------------------------------------------------------------
# Size guard
# ----------------------------------------------------------------------------------------

# ----------------------------------------------------------------------------------------
# Checkpoints
# ----------------------------------------------------------------------------------------


def fingerprint(model: BrakeModel, grid: MapGrid, options: MapOptions) -> str:
    """A digest of everything a map depends on (resuming needs the same one)."""
    payload = {
        "version": __version__,
        "model": dump_model(model),
        "grid": dataclasses.asdict(grid),
        "options": dataclasses.asdict(options),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


# ----------------------------------------------------------------------------------------
# Running a map
# ----------------------------------------------------------------------------------------


def _run_tiles(
    model,
    grid,
    options,
    todo: list[Tile],
    workers: int,
    scheduler: str | None,
    on_result: Callable[[dict], None],
    cluster_timeout: float,
    notify: Callable[[str], None] | None,
) -> None:
    run_tasks(
        compute_tile,
        (model, grid, options),
        todo,
        on_result,
        workers=workers,
        scheduler=scheduler,
        cluster_timeout=cluster_timeout,
        notify=notify,
        kernels=("switch",) if model.friction.set_valued else ("cycles",),
    )


def creep_groan_map(
    model: BrakeModel,
    grid: MapGrid,
    options: MapOptions | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    force: bool = False,
    cluster_timeout: float = 60.0,
    notify: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Compute the map of creep groan of ``model`` over ``grid``.

    Parameters
    ----------
    model : BrakeModel
        Its operating point is ignored. Set-valued laws (Coulomb) give the
        thesis' two Coulomb regions (Fig. 3.4): steady sliding with a constant
        kinetic coefficient is always stable, so only I and II occur.
    grid : MapGrid
    options : MapOptions, optional
    workers : int, optional
        Local worker processes (default: all cores), >= 1.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``); tiles
        run there instead. ``"local"`` starts a local Dask cluster of
        ``workers`` processes on the loopback interface (dashboard on 127.0.0.1).
    checkpoint_dir : path, optional
        Save each finished tile there; with ``resume`` continue from them.
    progress : callable, optional
        ``progress(done_tiles, total_tiles)``.
    force : bool
        Compute a grid beyond :data:`MAX_CELLS` (:data:`MAX_CELLS_EXHAUSTIVE` in
        exhaustive mode) cells.
    cluster_timeout : float
        Seconds to wait for a scheduler's first worker [s].
    notify : callable, optional
        ``notify(text)`` for messages while waiting (e.g. for workers).

    Returns
    -------
    xarray.Dataset
        dims ``speed`` [rad/s] and ``pressure`` [bar] or ``normal_force`` [N].

    Raises
    ------
    ParameterError
        Bad arguments, a grid beyond the size limit, an unreachable scheduler.
    WorkLost
        A worker process or the scheduler went away; finished tiles are kept in
        ``checkpoint_dir`` and ``resume=True`` continues from them.
    """
    instance("model", model, BrakeModel, "a BrakeModel (creepgroan.load_model or load_preset)")
    instance("grid", grid, MapGrid, "a MapGrid")
    options = options or MapOptions()
    instance("options", options, MapOptions, "a MapOptions")
    workers = optional_count("workers", workers) or os.cpu_count() or 1
    cluster_timeout = positive("cluster_timeout", cluster_timeout, " s")
    if grid.load_kind == "pressure" and model.pressure_area is None:
        raise ParameterError("brake.pressure_area", "a map over pressure needs the pressure area")
    check_map_size(*grid.shape, exhaustive=options.exhaustive, force=force)
    all_tiles = tiles(grid, options)
    results: dict[int, dict] = {}
    ckpt = None
    if checkpoint_dir is not None:
        ckpt = Checkpoints(checkpoint_dir, fingerprint(model, grid, options), resume)
    try:
        if ckpt is not None:
            for t in all_tiles:
                r = ckpt.load(t.index)
                if r is not None:
                    results[t.index] = r
        if progress is not None:
            progress(len(results), len(all_tiles))

        def on_result(res: dict) -> None:
            results[int(res["tile"])] = res
            if ckpt is not None:
                ckpt.save(res)
            if progress is not None:
                progress(len(results), len(all_tiles))

        todo = [t for t in all_tiles if t.index not in results]
        _run_tiles(
            model, grid, options, todo, workers, scheduler, on_result, cluster_timeout, notify
        )
    except WorkLost as exc:
        if ckpt is not None:
            ckpt.drop_if_empty()
        if ckpt is not None and ckpt.count():
            kept = (
                f"; {ckpt.count()} of {len(all_tiles)} tiles are kept in {str(ckpt.dir)!r}: "
                "run again with --resume (resume=True) to continue"
            )
        else:
            kept = "; no tile was finished"
        raise WorkLost(exc.where, exc.what + kept) from None
    except BaseException:
        if ckpt is not None:
            ckpt.drop_if_empty()
        raise
    ds = assemble(model, grid, options, [results[t.index] for t in all_tiles])
    return ds


def assemble(
    model: BrakeModel, grid: MapGrid, options: MapOptions, parts: list[dict]
) -> xr.Dataset:
    """The map Dataset from its tiles (in tile order)."""
    cat = {k: np.concatenate([p[k] for p in parts]) for k in (*_CELL_VARS, *_LINE_VARS)}
    load = grid.load_kind
    dims = ("speed", load)
    unit = LOAD_UNITS[load]
    ds = xr.Dataset(
        {
            "region": (
                dims,
                cat["region"].astype(np.int8),
                {
                    "long_name": "region of the map of creep groan",
                    "flag_values": np.array([0, 1, 2, 3, 4], dtype=np.int8),
                    "flag_meanings": "failed I II III pure_slip_cycle",
                    "units": "1",
                },
            ),
            "max_real_eigenvalue": (
                dims,
                cat["max_real_eigenvalue"],
                {"units": "1/s", "long_name": "largest real part of the eigenvalues"},
            ),
            "stick_slip": (dims, cat["stick_slip"].astype(bool), {"long_name": "stick-slip cycle"}),
            "amplitude": (
                dims,
                cat["amplitude"],
                {"units": "rad", "long_name": "peak-to-peak torsion angle of the cycle"},
            ),
            "frequency": (dims, cat["frequency"], {"units": "Hz", "long_name": "cycle frequency"}),
            "stick_fraction": (
                dims,
                cat["stick_fraction"],
                {"units": "1", "long_name": "stick time over the period"},
            ),
            "cycle_computed": (
                dims,
                cat["cycle_computed"].astype(bool),
                {"long_name": "the cycle search ran at this cell"},
            ),
            "failure": (dims, cat["failure"].astype(str), {"long_name": "why a cell failed"}),
            "boundary_23": (
                ("speed",),
                cat["boundary_23"],
                {"units": unit, "long_name": "II/III boundary (Hopf), lowest crossing"},
            ),
            "boundary_12": (
                ("speed",),
                cat["boundary_12"],
                {"units": unit, "long_name": "I/II boundary (stick-slip cycle appears)"},
            ),
            "n_hopf": (("speed",), cat["n_hopf"].astype(np.int16), {"units": "1"}),
        },
        coords={
            "speed": (
                "speed",
                np.asarray(grid.speeds),
                {"units": "rad/s", "long_name": "motor speed"},
            ),
            load: (
                load,
                np.asarray(grid.loads),
                {"units": unit, "long_name": load.replace("_", " ")},
            ),
        },
    )
    ds.attrs.update(model_attributes(model))
    ds.attrs.update(
        {
            "creepgroan_version": __version__,
            "mode": "exhaustive" if options.exhaustive else "fast",
            "regions": "; ".join(f"{k}: {v}" for k, v in REGION_NAMES.items()),
            "cycle_rtol": options.cycle.rtol,
            "cycle_tol": options.cycle.tol,
            "note": (
                "amplitude, frequency and stick_fraction are given where cycle_computed is true"
            ),
        }
    )
    if load == "pressure":
        ds["normal_force"] = (
            ("pressure",),
            np.asarray(grid.loads) * BAR * model.pressure_area,
            {"units": "N"},
        )
    return ds
