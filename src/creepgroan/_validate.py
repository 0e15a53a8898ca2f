"""Small validators shared by the parameter dataclasses (run once, before any kernel)."""

from __future__ import annotations

import math

import numpy as np

from creepgroan.errors import ParameterError


def finite(where: str, value: float) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(where, f"expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ParameterError(where, f"must be finite, got {x!r}")
    return x


def positive(where: str, value: float, what: str = "") -> float:
    x = finite(where, value)
    if x <= 0.0:
        raise ParameterError(where, f"must be > 0{what}, got {x!r}")
    return x


def nonnegative(where: str, value: float, what: str = "") -> float:
    x = finite(where, value)
    if x < 0.0:
        raise ParameterError(where, f"must be >= 0{what}, got {x!r}")
    return x


def friction_coefficient(where: str, value: float) -> float:
    x = finite(where, value)
    if not 0.0 <= x <= 2.0:
        raise ParameterError(where, f"friction coefficient must lie in [0, 2], got {x!r}")
    return x


def finite_array(where: str, values, ndim: int = 1) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(where, f"expected numbers, got {values!r}") from None
    if a.ndim != ndim:
        raise ParameterError(where, f"expected a {ndim}-d list of numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(where, "all values must be finite (no NaN or inf)")
    return a
