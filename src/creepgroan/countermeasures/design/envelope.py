"""The operating envelope of a brake and the risk figure: the area of regions II + III of a
map inside it. See :mod:`creepgroan.countermeasures.design`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from creepgroan.errors import ParameterError

_LOAD_UNITS = {"pressure": "bar", "normal_force": "N"}

#: Sweep keys that are not model-file keys, and what they set.
DERIVED_KEYS = {
    "friction.mu_difference": "mu_s - mu_d [-]: sets mu_static = mu_dynamic + value",
}


# ---------------------------------------------------------------------------------------------
# operating envelope and the risk figure


def _shoelace(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _clip(poly: list[tuple[float, float]], axis: int, bound: float, keep_above: bool):
    """Sutherland-Hodgman: the part of ``poly`` on one side of a line ``q[axis] = bound``."""
    out: list[tuple[float, float]] = []
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        p_in = p[axis] >= bound if keep_above else p[axis] <= bound
        q_in = q[axis] >= bound if keep_above else q[axis] <= bound
        if p_in:
            out.append(p)
        if p_in != q_in:
            t = (bound - p[axis]) / (q[axis] - p[axis])
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _overlap(poly: list[tuple[float, float]], x0: float, x1: float, y0: float, y1: float):
    """Area of ``poly`` (simple polygon) inside the rectangle ``[x0, x1] x [y0, y1]``."""
    part = poly
    for axis, bound, above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):
        part = _clip(part, axis, bound, above)
        if len(part) < 3:
            return 0.0
    return abs(_shoelace(np.asarray(part)))


@dataclass(frozen=True)
class Envelope:
    """An operating envelope in the (speed, load) plane: where the brake is used.

    Parameters
    ----------
    vertices : tuple of (float, float)
        Corners ``(speed [rad/s], load)`` of a simple polygon, in order (either sense).
    load_kind : {"pressure", "normal_force"}
        The load axis: pressure [bar] or normal force [N].
    """

    vertices: tuple[tuple[float, float], ...]
    load_kind: str = "pressure"

    def __post_init__(self) -> None:
        if self.load_kind not in _LOAD_UNITS:
            raise ParameterError(
                "envelope", f"load must be pressure or normal_force, got {self.load_kind!r}"
            )
        try:
            v = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError("envelope", "vertices must be (speed, load) pairs") from None
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
            raise ParameterError(
                "envelope", "needs at least 3 finite (speed, load) vertices of a polygon"
            )
        if abs(_shoelace(v)) <= 0:
            raise ParameterError("envelope", "the polygon has zero area")
        object.__setattr__(self, "vertices", tuple((float(a), float(b)) for a, b in v))

    @classmethod
    def rectangle(
        cls,
        speed: tuple[float, float],
        pressure: tuple[float, float] | None = None,
        normal_force: tuple[float, float] | None = None,
    ) -> Envelope:
        """The rectangle ``speed[0]..speed[1]`` x ``pressure[0]..pressure[1]`` (or force)."""
        if (pressure is None) == (normal_force is None):
            raise ParameterError("envelope", "give the pressure range or the normal-force range")
        kind = "pressure" if pressure is not None else "normal_force"
        load = pressure if pressure is not None else normal_force
        (w0, w1), (p0, p1) = (tuple(map(float, speed)), tuple(map(float, load)))
        if not (w1 > w0 and p1 > p0):
            raise ParameterError(
                "envelope", f"needs increasing ranges, got speed {speed} and {kind} {load}"
            )
        return cls(((w0, p0), (w1, p0), (w1, p1), (w0, p1)), kind)

    @property
    def area(self) -> float:
        """[rad/s x bar] (or rad/s x N)."""
        return abs(_shoelace(np.asarray(self.vertices)))

    @property
    def is_rectangle(self) -> bool:
        """An axis-parallel rectangle (its overlaps with the cells have a closed form)."""
        v = np.asarray(self.vertices)
        if v.shape[0] != 4:
            return False
        xs, ys = np.unique(v[:, 0]), np.unique(v[:, 1])
        return (
            xs.size == 2
            and ys.size == 2
            and abs(self.area - np.ptp(xs) * np.ptp(ys)) < (1e-12 * self.area)
        )

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(speed_min, speed_max, load_min, load_max)``."""
        v = np.asarray(self.vertices)
        return (
            float(v[:, 0].min()),
            float(v[:, 0].max()),
            float(v[:, 1].min()),
            float(v[:, 1].max()),
        )

    def cell_areas(self, speeds, loads) -> np.ndarray:
        """Overlap [rad/s x load] of the envelope with each cell of a grid (shape speeds x loads).

        A cell spans the midpoints to its neighbours, clipped to the grid's extent.
        """
        we = _cell_edges(np.asarray(speeds, dtype=float))
        pe = _cell_edges(np.asarray(loads, dtype=float))
        w_lo, w_hi, p_lo, p_hi = self.bounds
        if self.is_rectangle:
            dw = np.clip(np.minimum(we[1:], w_hi) - np.maximum(we[:-1], w_lo), 0.0, None)
            dp = np.clip(np.minimum(pe[1:], p_hi) - np.maximum(pe[:-1], p_lo), 0.0, None)
            return np.outer(dw, dp)
        poly = list(self.vertices)
        out = np.zeros((we.size - 1, pe.size - 1))
        for i in range(we.size - 1):
            if we[i + 1] <= w_lo or we[i] >= w_hi:
                continue
            for j in range(pe.size - 1):
                if pe[j + 1] <= p_lo or pe[j] >= p_hi:
                    continue
                out[i, j] = _overlap(poly, we[i], we[i + 1], pe[j], pe[j + 1])
        return out


def _cell_edges(x: np.ndarray) -> np.ndarray:
    if x.size == 1:
        return np.array([x[0], x[0]])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0]], mid, [x[-1]]])


@dataclass(frozen=True)
class GroanRisk:
    """The risk figure of one map inside an operating envelope.

    Attributes
    ----------
    groan_area : float
        Area of regions II + III inside the envelope [rad/s x bar (or N)].
    area_ii, area_iii, area_slip_cycle, area_failed : float
        By region (class 4: unstable, pure slip; 0: the computation failed).
    envelope_area : float
    fraction : float
        ``groan_area / envelope_area``.
    """

    groan_area: float
    area_ii: float
    area_iii: float
    area_slip_cycle: float
    area_failed: float
    envelope_area: float

    @property
    def fraction(self) -> float:
        return self.groan_area / self.envelope_area


def groan_risk(groan_map: xr.Dataset, envelope: Envelope) -> GroanRisk:
    """Area of regions II + III of ``groan_map`` inside ``envelope`` (module docstring).

    Raises
    ------
    ParameterError
        If the envelope's load kind differs from the map's, or it reaches beyond the grid.
    """
    load = envelope.load_kind
    if load not in groan_map.region.dims:
        other = "normal_force" if load == "pressure" else "pressure"
        raise ParameterError("envelope", f"the envelope is over {load} but the map over {other}")
    speeds = groan_map["speed"].values
    loads = groan_map[load].values
    w_lo, w_hi, p_lo, p_hi = envelope.bounds
    tol_w = 1e-9 * max(1.0, abs(speeds[-1]))
    tol_p = 1e-9 * max(1.0, abs(loads[-1]))
    if (
        w_lo < speeds[0] - tol_w
        or w_hi > speeds[-1] + tol_w
        or p_lo < loads[0] - tol_p
        or (p_hi > loads[-1] + tol_p)
    ):
        raise ParameterError(
            "envelope",
            f"reaches beyond the map (speed {w_lo:g}..{w_hi:g} rad/s, {load} "
            f"{p_lo:g}..{p_hi:g} {_LOAD_UNITS[load]}; map {speeds[0]:g}..{speeds[-1]:g} x "
            f"{loads[0]:g}..{loads[-1]:g})",
        )
    cells = envelope.cell_areas(speeds, loads)
    region = groan_map.region.transpose("speed", load).values

    def area(*codes: int) -> float:
        return float(cells[np.isin(region, codes)].sum())

    return GroanRisk(
        groan_area=area(2, 3),
        area_ii=area(2),
        area_iii=area(3),
        area_slip_cycle=area(4),
        area_failed=area(0),
        envelope_area=envelope.area,
    )
