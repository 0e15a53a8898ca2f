"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import math

from creepgroan.errors import ParameterError
from creepgroan.models import Schedule


def number(option: str, text: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ParameterError(option, f"expected a number, got {text!r}") from None
    if not math.isfinite(x):
        raise ParameterError(option, f"must be finite, got {text!r}")
    if positive and x <= 0:
        raise ParameterError(option, f"must be > 0, got {text!r}")
    if nonnegative and x < 0:
        raise ParameterError(option, f"must be >= 0, got {text!r}")
    return x


def level(option: str, text: str | None, duration: float) -> float | Schedule | None:
    """A constant ``X`` or a linear ramp ``A:B`` over the whole run."""
    if text is None:
        return None
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 2:
            raise ParameterError(option, f"expected a number or a ramp A:B, got {text!r}")
        a = number(option, parts[0], nonnegative=True)
        b = number(option, parts[1], nonnegative=True)
        return Schedule.ramp(0.0, duration, a, b)
    return number(option, text, nonnegative=True)
