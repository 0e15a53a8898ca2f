"""Scattered parameters as text: ``KEY=KIND:A:B...`` with units as in model files."""

from __future__ import annotations

import re

from creepgroan.analysis.robustness import DERIVED_KEYS, DISTRIBUTIONS, Distribution, Scatter
from creepgroan.errors import ParameterError
from creepgroan.io.units import KEY_UNITS, KeyUnit, convert

__all__ = ["parse_scatter"]


def parse_scatter(text: str) -> Scatter:
    """``KEY=KIND:A:B...`` as ``--scatter`` takes it -> :class:`Scatter` (with its units).

    Each number is in the key's model-file unit (:data:`~creepgroan.io.units.KEY_UNITS`) or
    carries its own (``"uniform:2 N*m*s:2.5 N*m*s"``); ``lognormal``'s SIGMA is a plain
    number (of the logarithm). ``friction.mu_difference`` is dimensionless.

    Raises
    ------
    ParameterError
        Located at ``--scatter KEY``: an unknown kind or key, a wrong count of numbers,
        a unit that does not convert, numbers the distribution refuses.
    """
    key, sep, dist = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ParameterError("--scatter", f"expected KEY=DIST, got {text!r}")
    kind, *fields = dist.strip().split(":")
    if kind not in DISTRIBUTIONS:
        raise ParameterError(
            f"--scatter {key}",
            f"unknown distribution {kind!r}; allowed: normal:MEAN:SD, uniform:LO:HI, "
            "lognormal:MEDIAN:SIGMA, truncnormal:MEAN:SD:LO:HI",
        )
    names = DISTRIBUTIONS[kind]
    if len(fields) != len(names):
        raise ParameterError(
            f"--scatter {key}", f"{kind} takes {':'.join(n.upper() for n in names)}, got {dist!r}"
        )
    base = re.sub(r"\[\d+\]", "", key)
    spec = KeyUnit("", "a friction coefficient difference") if key in DERIVED_KEYS else None
    spec = spec or KEY_UNITS.get(base)
    if spec is None:
        raise ParameterError(
            f"--scatter {key}", "not a model-file key (docs/model-file.md lists them)"
        )
    values = [
        convert(f, "" if name == "sigma" else spec.unit, f"--scatter {key}", spec.what)
        for f, name in zip(fields, names, strict=True)
    ]
    try:
        return Scatter(
            key, Distribution(kind, tuple(values)), units=spec.unit or "1", what=spec.what
        )
    except ParameterError as exc:
        raise ParameterError(f"--scatter {key}", exc.what) from None
