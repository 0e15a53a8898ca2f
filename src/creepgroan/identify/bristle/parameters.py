"""The parameter vector X of Eq. 4.2 and its search box (the unit cube the global methods
search). See :mod:`creepgroan.identify.bristle`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from creepgroan.errors import ParameterError

# ---------------------------------------------------------------------------------------------
# the parameters X of Eq. 4.2


@dataclass(frozen=True)
class ParameterSpec:
    """One entry of the parameter vector ``X``.

    Attributes
    ----------
    name : str
        Key (the :class:`~creepgroan.friction.Bristle` field, or ``mu_difference``).
    symbol : str
        The thesis' symbol.
    unit : str
    log : bool
        Searched on a log scale.
    """

    name: str
    symbol: str
    unit: str
    log: bool


#: ``X = (mu_d, mu_s - mu_d, v_s, sigma0, sigma1)`` in the order of Table 4.3 / Fig. 4.4.
PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("mu_dynamic", "mu_d", "", False),
    ParameterSpec("mu_difference", "mu_s - mu_d", "", False),
    ParameterSpec("stribeck_velocity", "v_s", "m/s", True),
    ParameterSpec("bristle_stiffness", "sigma0", "N/m", True),
    ParameterSpec("bristle_damping", "sigma1", "N s/m", True),
)
_NAMES = tuple(p.name for p in PARAMETERS)


@dataclass(frozen=True)
class SearchSpace:
    """The box of ``X`` and its map to the unit cube the global methods search.

    ``u = (X - lo) / (hi - lo)`` on a linear scale, ``(log X - log lo) / (log hi
    - log lo)`` on a log scale.

    Parameters
    ----------
    lower, upper : tuple of float
        Bounds of ``X`` (physical units), ``lower < upper``; ``> 0`` where log.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower, dtype=float)
        hi = np.asarray(self.upper, dtype=float)
        if lo.shape != (len(PARAMETERS),) or hi.shape != lo.shape:
            raise ParameterError("bounds", f"need {len(PARAMETERS)} lower and upper bounds")
        for spec, a, b in zip(PARAMETERS, lo, hi, strict=True):
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ParameterError(
                    f"bounds.{spec.name}", f"needs finite lower < upper, got {a:g}:{b:g}"
                )
            if spec.log and a <= 0:
                raise ParameterError(
                    f"bounds.{spec.name}", f"is searched on a log scale: needs lower > 0, got {a:g}"
                )
            if spec.name == "mu_difference" and a < 0:
                raise ParameterError(
                    f"bounds.{spec.name}", f"mu_s - mu_d must stay >= 0, got lower {a:g}"
                )
            if spec.name == "mu_dynamic" and (a < 0 or b > 2):
                raise ParameterError(f"bounds.{spec.name}", "must lie within [0, 2]")
        object.__setattr__(self, "lower", tuple(float(x) for x in lo))
        object.__setattr__(self, "upper", tuple(float(x) for x in hi))

    @property
    def _log(self) -> np.ndarray:
        return np.array([p.log for p in PARAMETERS])

    def _ends(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.array(self.lower), np.array(self.upper)
        log = self._log
        lo = np.where(log, np.log10(np.where(log, lo, 1.0)), lo)
        hi = np.where(log, np.log10(np.where(log, hi, 1.0)), hi)
        return lo, hi

    def natural(self, x) -> np.ndarray:
        """``X`` in natural coordinates: ``log10 X`` where searched on a log scale."""
        x = np.asarray(x, dtype=float)
        return np.where(self._log, np.log10(np.abs(x) + (x == 0)), x)

    def natural_span(self) -> np.ndarray:
        """``d(natural)/du``: the box's width in natural coordinates."""
        lo, hi = self._ends()
        return hi - lo

    def to_physical(self, u) -> np.ndarray:
        """Unit-cube point(s) ``u`` (last axis: parameters) to ``X``."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        lo, hi = self._ends()
        w = lo + u * (hi - lo)
        return np.where(self._log, 10.0**w, w)

    def to_unit(self, x) -> np.ndarray:
        """``X`` to the unit cube (not clipped)."""
        lo, hi = self._ends()
        return (self.natural(x) - lo) / (hi - lo)

    def with_bounds(self, changes: Mapping[str, tuple[float, float]]) -> SearchSpace:
        """The same box with some parameters' bounds replaced (keys of :data:`PARAMETERS`)."""
        lo, hi = list(self.lower), list(self.upper)
        for key, (a, b) in changes.items():
            if key not in _NAMES:
                raise ParameterError(
                    "bounds", f"unknown parameter {key!r}; allowed: {', '.join(_NAMES)}"
                )
            i = _NAMES.index(key)
            lo[i], hi[i] = float(a), float(b)
        return SearchSpace(tuple(lo), tuple(hi))
