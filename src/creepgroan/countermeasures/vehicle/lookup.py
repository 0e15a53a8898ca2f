"""The time in creep groan read from a map: regions along a path, the memory of region II
and the map-based manoeuvre (way (a) of :mod:`creepgroan.countermeasures.vehicle`).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from creepgroan.analysis.limit_cycle import REGION_I, REGION_II, REGION_III, REGION_SLIP_CYCLE
from creepgroan.analysis.maps import MapGrid
from creepgroan.countermeasures.abs import AbsController
from creepgroan.countermeasures.vehicle.model import (
    Manoeuvre,
    _break_away_torque,
    steady_brake_torque,
)
from creepgroan.errors import ParameterError

# ---------------------------------------------------------------------------------------------
# regions along a path and the memory of region II


class RegionLookup:
    """Regions of a map of creep groan at arbitrary (speed, load) points.

    On a speed line whose regions rise monotonically I -> II -> III with load (at most one
    Hopf crossing, no class 4, no failed cell), the region follows from the line's boundary
    curves ``boundary_12`` and ``boundary_23``, interpolated linearly in speed between the
    two neighbouring lines where both are finite (else the nearer line's value): ``III``
    at or above the II/III boundary, ``II`` at or above the I/II boundary, else ``I``. A
    missing boundary means the line has no such transition inside the map. Elsewhere the
    nearest cell decides. Points outside the map take the nearest edge and are reported.

    Parameters
    ----------
    groan_map : xarray.Dataset
        From :func:`creepgroan.analysis.maps.creep_groan_map` (or read back from NetCDF).
    """

    def __init__(self, groan_map: xr.Dataset) -> None:
        if "region" not in groan_map:
            raise ParameterError("map", "not a map of creep groan (no 'region' variable)")
        dims = groan_map["region"].dims
        if len(dims) != 2 or dims[0] != "speed":
            raise ParameterError("map", f"expected region over (speed, load), got dims {dims}")
        self.load_kind = dims[1]
        self.speeds = np.asarray(groan_map["speed"].values, dtype=float)
        self.loads = np.asarray(groan_map[self.load_kind].values, dtype=float)
        self.region = np.asarray(groan_map["region"].values, dtype=np.int8)
        ns = self.speeds.size
        self.b12 = np.asarray(groan_map.get("boundary_12", np.full(ns, np.nan)), dtype=float)
        self.b23 = np.asarray(groan_map.get("boundary_23", np.full(ns, np.nan)), dtype=float)
        n_hopf = np.asarray(groan_map.get("n_hopf", np.zeros(ns)), dtype=int)
        monotone = np.all(np.diff(self.region, axis=1) >= 0, axis=1)
        valid = np.all((self.region >= REGION_I) & (self.region <= REGION_III), axis=1)
        self.simple = monotone & valid & (n_hopf <= 1)

    def _nearest(self, grid: np.ndarray, x: np.ndarray) -> np.ndarray:
        if grid.size == 1:
            return np.zeros(x.shape, dtype=int)
        i = np.clip(np.searchsorted(grid, x), 1, grid.size - 1)
        left = grid[i - 1]
        right = grid[i]
        return np.where(np.abs(x - left) <= np.abs(right - x), i - 1, i)

    def _boundary(self, curve: np.ndarray, speed: np.ndarray, nearest: np.ndarray):
        s = self.speeds
        out = curve[nearest].copy()
        if s.size == 1:
            return out
        i = np.clip(np.searchsorted(s, speed), 1, s.size - 1)
        lo, hi = curve[i - 1], curve[i]
        inside = (speed >= s[0]) & (speed <= s[-1]) & np.isfinite(lo) & np.isfinite(hi)
        frac = np.clip((speed - s[i - 1]) / (s[i] - s[i - 1]), 0.0, 1.0)
        return np.where(inside, lo + frac * (hi - lo), out)

    def __call__(self, speed, load) -> tuple[np.ndarray, np.ndarray]:
        """Regions (int8, 1..4, 0 failed) and a flag "outside the map" at the points."""
        w, p = np.broadcast_arrays(np.asarray(speed, float), np.asarray(load, float))
        i = self._nearest(self.speeds, w)
        j = self._nearest(self.loads, p)
        cell = self.region[i, j]
        b12 = self._boundary(self.b12, w, i)
        b23 = self._boundary(self.b23, w, i)
        if self.speeds.size > 1:
            k = np.clip(np.searchsorted(self.speeds, w), 1, self.speeds.size - 1)
            use = self.simple[k - 1] & self.simple[k]
        else:
            use = np.broadcast_to(self.simple[0], w.shape)
        with np.errstate(invalid="ignore"):
            unstable = np.isfinite(b23) & (p >= b23)
            cycle = np.isfinite(b12) & (p >= b12)
        refined = np.where(unstable, REGION_III, np.where(cycle, REGION_II, REGION_I))
        out = np.where(use, refined, cell).astype(np.int8)
        outside = (
            (w < self.speeds[0])
            | (w > self.speeds[-1])
            | (p < self.loads[0])
            | (p > self.loads[-1])
        )
        return out, outside


def path_regions(groan_map: xr.Dataset, speed, load) -> np.ndarray:
    """Regions of the map of creep groan along a path (see :class:`RegionLookup`).

    Parameters
    ----------
    groan_map : xarray.Dataset
    speed : array_like
        Wheel (motor) speed [rad/s].
    load : array_like
        Pressure [bar] (or normal force [N], the map's load).

    Returns
    -------
    numpy.ndarray of int8
    """
    return RegionLookup(groan_map)(speed, load)[0]


def groan_with_memory(regions, initial_groan: bool) -> np.ndarray:
    """Creep groan along a path with the memory of region II.

    Region III sets groan (unstable equilibrium: the stick-slip cycle is all there is),
    region I and the pure-slip class 4 clear it (no stick-slip cycle), region II and failed
    cells keep the previous state.

    Parameters
    ----------
    regions : array_like of int
        Regions along the path, in time order.
    initial_groan : bool
        The state before the first sample.

    Returns
    -------
    numpy.ndarray of bool
    """
    r = np.asarray(regions)
    state = np.full(r.shape, -1, dtype=np.int8)
    state[r == REGION_III] = 1
    state[(r == REGION_I) | (r == REGION_SLIP_CYCLE)] = 0
    idx = np.where(state >= 0, np.arange(r.size), -1)
    last = np.maximum.accumulate(idx) if r.size else idx
    out = np.where(last >= 0, state[np.maximum(last, 0)] == 1, bool(initial_groan))
    return out.astype(bool)


def groan_time(time, flag) -> float:
    """Time spent in groan [s]: each flagged sample counts until the next sample."""
    t = np.asarray(time, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if t.size < 2:
        return 0.0
    dt = np.diff(t)
    return float(np.sum(dt[f[:-1]]))


def groan_intervals(time, flag) -> list[tuple[float, float]]:
    """The stretches of groan as ``(start, stop)`` [s] (stop: the first sample without)."""
    t = np.asarray(time, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if t.size == 0:
        return []
    edges = np.flatnonzero(f[1:] != f[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [f.size]))
    out = []
    for a, b in zip(starts, stops, strict=True):
        if f[a]:
            out.append((float(t[a]), float(t[b]) if b < t.size else float(t[-1])))
    return out


def _initial_groan(region: int, initial: str) -> bool:
    if initial == "stick":
        return region in (REGION_II, REGION_III)
    return region == REGION_III


# ---------------------------------------------------------------------------------------------
# (a) the map-based manoeuvre


def default_map_grid(manoeuvre: Manoeuvre, n_speed: int = 50, n_pressure: int = 41):
    """A map grid covering a manoeuvre: speed 0.02 .. max(1, 1.1 x top speed) rad/s, pressure
    0 .. 1.05 x the largest pedal pressure (at least 1 bar)."""

    top = float(np.max(_vehicle_path(manoeuvre.without_abs(), 0.01)["speed"]))
    w_max = max(1.0, 1.1 * top)
    p_max = max(1.0, 1.05 * max(manoeuvre.pedal.values))
    return MapGrid.linspace((0.02, w_max, n_speed), (0.0, p_max, n_pressure), "pressure")


def _vehicle_path(
    manoeuvre: Manoeuvre,
    step: float,
    lookup: RegionLookup | None = None,
) -> dict[str, np.ndarray]:
    """RK4 of Eq. 6.14 with the steady-sliding brake torque; with an ABS the ECU acts on the
    map's groan state (needs ``lookup``)."""
    m = manoeuvre
    veh = m.vehicle
    model = m.model
    j = veh.inertia(float(model.structure.shaft.inertia))
    abs_ = m.abs
    n = max(1, math.ceil(m.duration / step - 1e-9))
    times = np.minimum(np.arange(n + 1) * step, m.duration)
    omega = np.empty(n + 1)
    press = np.empty(n + 1)
    release = np.zeros(n + 1, dtype=bool)
    omega[0] = m.initial_speed
    press[0] = float(m.pedal(0.0))
    ctrl = AbsController(abs_, press[0]) if abs_ is not None else None
    groan = np.zeros(n + 1, dtype=bool)
    region = np.zeros(n + 1, dtype=np.int8)
    if ctrl is not None:
        region[0] = lookup(omega[0], press[0])[0]
        groan[0] = _initial_groan(int(region[0]), m.initial)
        if groan[0]:
            ctrl.observe([0.0], [True])

    def rate(t, w, p):
        if w <= 0.0:
            # standing: the brakes hold up to their break-away torque
            free = float(veh.net_torque(t, 0.0, 0.0))
            return max(free - veh.brakes * _break_away_torque(model, p), 0.0) / j
        return float(veh.net_torque(t, w, steady_brake_torque(model, w, p))) / j

    valve = False
    period = -1
    for k in range(n):
        t0, t1 = times[k], times[k + 1]
        h = t1 - t0
        stages = np.array([t0, t0 + 0.5 * h, t1])
        if ctrl is not None:
            # the ECU switches the valves at multiples of its control period
            now = math.floor(t0 / abs_.control_period + 1e-9)
            if now != period:
                period = now
                valve = ctrl.groan(t0)
            rel, ps = ctrl.advance(t0, t1, m.pedal, stages, release=valve)
            release[k] = rel
        else:
            ps = m.pedal(stages)
        w = omega[k]
        k1 = rate(t0, w, ps[0])
        k2 = rate(t0 + 0.5 * h, w + 0.5 * h * k1, ps[1])
        k3 = rate(t0 + 0.5 * h, w + 0.5 * h * k2, ps[1])
        k4 = rate(t1, w + h * k3, ps[2])
        omega[k + 1] = max(w + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0, 0.0)
        press[k + 1] = ps[2]
        if ctrl is not None:
            region[k + 1] = lookup(omega[k + 1], press[k + 1])[0]
            r = int(region[k + 1])
            if omega[k] <= 0.0 < omega[k + 1]:
                g = _initial_groan(r, "stick")  # moving off: the standing brake stuck
            elif r == REGION_III:
                g = True
            elif r in (REGION_I, REGION_SLIP_CYCLE):
                g = False
            else:
                g = bool(groan[k])
            groan[k + 1] = g and omega[k + 1] > 0.0
            if groan[k + 1]:
                ctrl.observe([t1], [True])
    if ctrl is not None:
        release[n] = ctrl.groan(times[n])
    return {
        "time": times,
        "speed": omega,
        "pressure": press,
        "release": release,
        "region": region,
        "groan": groan,
    }


def map_based_manoeuvre(
    manoeuvre: Manoeuvre, groan_map: xr.Dataset, *, step: float = 1e-3
) -> xr.Dataset:
    """Way (a): the vehicle path on the map of creep groan, groan with region-II memory.

    Parameters
    ----------
    manoeuvre : Manoeuvre
    groan_map : xarray.Dataset
        A map over speed and pressure of the same brake.
    step : float, default 1e-3
        RK4 step of Eq. 6.14 [s]. With an ABS the ECU acts on the map's groan state: it
        switches the valves at the first step of each of its control periods.

    Returns
    -------
    xarray.Dataset
        dim ``path_time`` [s]: ``path_speed`` (wheel speed, rad/s), ``path_pressure`` and
        ``path_pedal_pressure`` [bar], ``path_brake_torque`` [N m] (one brake, steady
        sliding), ``path_vehicle_speed`` [m/s], ``path_region``, ``path_groan``,
        ``path_outside_map`` and, with an ABS, ``path_abs_release``; attribute
        ``groan_time_map`` [s].
    """
    lookup = RegionLookup(groan_map)
    if lookup.load_kind != "pressure":
        raise ParameterError("map", "a manoeuvre needs a map over speed and pressure [bar]")
    path = _vehicle_path(manoeuvre, step, lookup)
    t, w, p = path["time"], path["speed"], path["pressure"]
    region, outside = lookup(w, p)
    outside &= w > 0.0  # a standing vehicle (Omega = 0) is not on the map and does not groan
    if manoeuvre.abs is None:
        # a standing vehicle does not groan, and its brake sticks: a restart begins from stick
        groan = np.zeros(t.size, dtype=bool)
        moving = w > 0.0
        edges = np.flatnonzero(moving[1:] != moving[:-1]) + 1
        starts = np.concatenate(([0], edges))
        stops = np.concatenate((edges, [t.size]))
        for a, b in zip(starts, stops, strict=True):
            if moving[a]:
                initial = manoeuvre.initial if a == 0 else "stick"
                groan[a:b] = groan_with_memory(region[a:b], _initial_groan(int(region[a]), initial))
    else:
        groan = path["groan"]
    torque = steady_brake_torque(manoeuvre.model, w, p)
    veh = manoeuvre.vehicle
    dim = "path_time"
    ds = xr.Dataset(
        {
            "path_speed": (dim, w, {"units": "rad/s", "long_name": "wheel speed Omega"}),
            "path_pressure": (dim, p, {"units": "bar", "long_name": "brake pressure"}),
            "path_pedal_pressure": (
                dim,
                manoeuvre.pedal(t),
                {"units": "bar", "long_name": "pedal pressure p_d"},
            ),
            "path_brake_torque": (
                dim,
                torque,
                {"units": "N m", "long_name": "steady-sliding torque of one brake"},
            ),
            "path_vehicle_speed": (
                dim,
                veh.wheel_radius * w,
                {"units": "m/s", "long_name": "vehicle speed r_w Omega"},
            ),
            "path_region": (
                dim,
                region,
                {"long_name": "region of the map of creep groan on the path", "units": "1"},
            ),
            "path_groan": (dim, groan, {"long_name": "creep groan (map, region-II memory)"}),
            "path_outside_map": (dim, outside, {"long_name": "path point outside the map"}),
        },
        coords={dim: (dim, t, {"units": "s", "long_name": "time"})},
    )
    if manoeuvre.abs is not None:
        ds["path_abs_release"] = (
            dim,
            path["release"],
            {"long_name": "ABS release valve open (map-based ECU)"},
        )
    ds.attrs["groan_time_map"] = groan_time(t, groan)
    ds.attrs["path_outside_map_fraction"] = float(np.mean(outside))
    return ds
