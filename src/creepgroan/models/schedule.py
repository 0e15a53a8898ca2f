"""Operating inputs that may vary in time: constants, ramps, piecewise-linear schedules."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from creepgroan._validate import finite_array
from creepgroan.errors import ParameterError


@dataclass(frozen=True)
class Schedule:
    """A piecewise-linear function of time, held constant outside its knots.

    Parameters
    ----------
    times : tuple of float
        Knot times [s], strictly increasing (one knot: a constant).
    values : tuple of float
        Values at the knots, in the unit of the quantity scheduled.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        t, v = self.times, self.values
        if (
            type(t) is tuple
            and type(v) is tuple
            and len(t) == len(v) == 1
            and type(t[0]) is float
            and type(v[0]) is float
            and math.isfinite(t[0])
            and math.isfinite(v[0])
        ):
            return  # a constant already in the stored form (the maps build many)
        t = finite_array("schedule.times", self.times)
        v = finite_array("schedule.values", self.values)
        if t.size == 0 or t.size != v.size:
            raise ParameterError(
                "schedule", f"needs as many times as values (>= 1), got {t.size} and {v.size}"
            )
        if np.any(np.diff(t) <= 0):
            raise ParameterError("schedule.times", "must be strictly increasing")
        object.__setattr__(self, "times", tuple(float(x) for x in t))
        object.__setattr__(self, "values", tuple(float(x) for x in v))

    @classmethod
    def constant(cls, value: float) -> Schedule:
        return cls((0.0,), (float(value),))

    @classmethod
    def ramp(cls, t0: float, t1: float, v0: float, v1: float) -> Schedule:
        """Linear ramp from ``v0`` at ``t0`` to ``v1`` at ``t1``."""
        return cls((float(t0), float(t1)), (float(v0), float(v1)))

    @classmethod
    def coerce(cls, value: float | Schedule) -> Schedule:
        return value if isinstance(value, Schedule) else cls.constant(value)

    @property
    def is_constant(self) -> bool:
        return len(set(self.values)) == 1

    def __call__(self, t):
        """Value at time(s) ``t``."""
        return np.interp(t, self.times, self.values)

    def rate(self, t):
        """Slope at time(s) ``t`` (right-sided at knots; 0 outside the knots)."""
        t = np.asarray(t, dtype=float)
        if len(self.times) == 1:
            return np.zeros_like(t)
        ts, vs = self.arrays()
        slopes = np.diff(vs) / np.diff(ts)
        k = np.searchsorted(ts, t, side="right") - 1
        inside = (k >= 0) & (k < slopes.size)
        return np.where(inside, slopes[np.clip(k, 0, slopes.size - 1)], 0.0)

    def scaled(self, factor: float) -> Schedule:
        return Schedule(self.times, tuple(v * factor for v in self.values))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Knots as float64 arrays, the layout of the compiled input evaluation."""
        return np.asarray(self.times, dtype=float), np.asarray(self.values, dtype=float)

    def to_toml(self) -> float | dict[str, list[float]]:
        if len(self.times) == 1:
            return self.values[0]
        return {"time": list(self.times), "value": list(self.values)}
