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


# ----------------------------------------------------------------------------------------
# Arguments of the public API: the type first, then the value, with the argument's name
# ----------------------------------------------------------------------------------------


def type_name(value) -> str:
    """A short description of ``value``'s type for an error message."""
    if isinstance(value, str):
        return f"the text {value!r}"
    return (
        f"{type(value).__name__} {value!r}"
        if isinstance(value, (int, float))
        else (type(value).__name__)
    )


def instance(where: str, value, kind, what: str):
    """``value`` if it is a ``kind``, else a ParameterError naming ``where``."""
    if not isinstance(value, kind):
        raise ParameterError(where, f"expected {what}, got {type_name(value)}")
    return value


def real(where: str, value, what: str = "a number") -> float:
    """A finite real number given as a number (not a text, not a list, not a bool)."""
    scalar = isinstance(value, (int, float, np.integer, np.floating)) or (
        isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"
    )
    if isinstance(value, (bool, np.bool_)) or not scalar:
        raise ParameterError(where, f"expected {what}, got {type_name(value)}")
    return finite(where, value)


def real_positive(where: str, value, unit: str = "") -> float:
    x = real(where, value)
    if x <= 0.0:
        raise ParameterError(where, f"must be > 0{unit}, got {x!r}")
    return x


def real_nonnegative(where: str, value, unit: str = "", what: str = "a number") -> float:
    x = real(where, value, what)
    if x < 0.0:
        raise ParameterError(where, f"must be >= 0{unit}, got {x!r}")
    return x


def count(where: str, value, minimum: int = 1) -> int:
    """An integer >= ``minimum`` given as an integer (``workers=3``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(where, f"expected an integer >= {minimum}, got {type_name(value)}")
    if value < minimum:
        raise ParameterError(where, f"must be an integer >= {minimum}, got {int(value)}")
    return int(value)


def optional_count(where: str, value, minimum: int = 1) -> int | None:
    return None if value is None else count(where, value, minimum)


def tolerance(where: str, value) -> float | np.ndarray:
    """A positive tolerance: one number, or one finite positive number per state."""
    if np.ndim(value) == 0:
        return real_positive(where, value)
    a = finite_array(where, value)
    if np.any(a <= 0):
        raise ParameterError(where, "every tolerance must be > 0")
    return a
